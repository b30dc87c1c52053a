#!/usr/bin/python3
"""Figures of an ftcmc campaign output (ftcmc campaign ... --out OUT.h5).

usage: campaign_report.py OUT.h5 --out DIR [--scatter KEY1 KEY2]

Writes in DIR:
  failure_vs_<key>.png   failure rate against each dispersed parameter, binned, with 95 % intervals
  metrics_cdf.png        CDFs of the main metrics per variant
  scatter.png            two dispersed parameters coloured by status (default: the first two)
  estimation_errors.png  distributions of the actuator- and gyro-fault estimation errors
  index.md               a Markdown index of the figures with the failure-rate table
"""
import argparse
import math
import os
import sys

import h5py
import numpy as np
from scipy.stats import beta

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

DEG = 180.0 / math.pi


def text(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def load(path):
    with h5py.File(path, "r") as f:
        if "runs" not in f or "summary" not in f:
            raise ValueError(f"{path}: not an ftcmc campaign output (no /runs or /summary)")
        runs = {k: f["runs"][k][()] for k in f["runs"].keys()}
        variants = [text(v) for v in f["summary/variants"][()]]
        keys = [k for k in text(f.attrs.get("dispersed_keys", "")).split(",") if k]
        status_names = [text(v) for v in f["summary/status_names"][()]]
        attrs = {k: text(v) for k, v in f.attrs.items()}
    return runs, variants, keys, status_names, attrs


def clopper_pearson(k, n, conf=0.95):
    a = 1 - conf
    lo = 0.0 if k == 0 else beta.ppf(a / 2, k, n - k + 1)
    hi = 1.0 if k == n else beta.ppf(1 - a / 2, k + 1, n - k)
    return lo, hi


def flown_and_failed(runs, status_names):
    """Runs flown (every status but invalid_input, whose scenario was not flown) and failed among them."""
    invalid = status_names.index("invalid_input") if "invalid_input" in status_names else -1
    flown = runs["status"] != invalid
    return flown, flown & (runs["status"] != 0)


def failure_vs_parameter(runs, variants, key, out, status_names, bins=8):
    x = runs[key]
    flown, failed = flown_and_failed(runs, status_names)
    edges = np.linspace(np.nanmin(x), np.nanmax(x), bins + 1)
    if edges[0] == edges[-1]:
        edges = np.array([edges[0] - 0.5, edges[0] + 0.5])
    centres = 0.5 * (edges[:-1] + edges[1:])
    fig, ax = plt.subplots(figsize=(7, 4))
    for vi, v in enumerate(variants):
        sel = (runs["variant"] == vi) & flown
        rate, lo, hi = [], [], []
        for b in range(len(edges) - 1):
            inb = sel & (x >= edges[b]) & ((x < edges[b + 1]) | (b == len(edges) - 2))
            n = int(inb.sum())
            k = int((failed & inb).sum())
            if n == 0:
                rate.append(np.nan), lo.append(np.nan), hi.append(np.nan)
                continue
            l, h = clopper_pearson(k, n)
            rate.append(k / n), lo.append(l), hi.append(h)
        rate, lo, hi = map(np.array, (rate, lo, hi))
        ax.errorbar(centres + (vi - len(variants) / 2) * 0.01 * (edges[-1] - edges[0]), rate,
                    yerr=[rate - lo, hi - rate], marker="o", capsize=3, label=v)
    ax.set_xlabel(key)
    ax.set_ylabel("failure rate")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"Failure rate against {key} (95 % Clopper-Pearson)")
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)


def metrics_cdf(runs, variants, out):
    metrics = [("att_rms_phi", DEG, "roll RMS error [deg]"), ("att_rms_theta", DEG, "pitch RMS error [deg]"),
               ("att_rms_psi", DEG, "yaw RMS error [deg]"), ("safety_margin", 1, "safety margin [-]"),
               ("recovery_time", 1, "recovery time [s]"), ("altitude_loss", 1, "altitude loss [m]")]
    fig, axes = plt.subplots(2, 3, figsize=(13, 7))
    for ax, (m, scale, lab) in zip(axes.flat, metrics):
        for vi, v in enumerate(variants):
            x = np.sort(runs[m][runs["variant"] == vi] * scale)
            x = x[np.isfinite(x)]
            if len(x):
                ax.step(x, np.arange(1, len(x) + 1) / len(x), where="post", label=v)
        ax.set_xlabel(lab)
        ax.set_ylabel("CDF")
        ax.grid(alpha=0.3)
    axes.flat[0].legend(fontsize=8)
    fig.suptitle("Metric distributions per variant")
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)


def scatter(runs, variants, keys, status_names, out):
    fig, axes = plt.subplots(1, len(variants), figsize=(4.5 * len(variants), 4), squeeze=False)
    kx, ky = keys[0], keys[1]
    for ax, (vi, v) in zip(axes[0], enumerate(variants)):
        sel = runs["variant"] == vi
        for si, sname in enumerate(status_names):
            m = sel & (runs["status"] == si)
            if m.any():
                ax.scatter(runs[kx][m], runs[ky][m], s=10, label=sname, alpha=0.8)
        ax.set_xlabel(kx)
        ax.set_ylabel(ky)
        ax.set_title(v)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)


def estimation_errors(runs, variants, out):
    fig, axes = plt.subplots(2, 3, figsize=(13, 7))
    for ax, (m, scale, lab) in zip(axes.flat, [
            ("actuator_est_rms_e", DEG, "elevator fault est. RMS error [deg]"),
            ("actuator_est_rms_a", DEG, "aileron fault est. RMS error [deg]"),
            ("actuator_est_rms_r", DEG, "rudder fault est. RMS error [deg]"),
            ("gyro_est_rms_p", DEG, "p gyro fault est. RMS error [deg/s]"),
            ("gyro_est_rms_q", DEG, "q gyro fault est. RMS error [deg/s]"),
            ("gyro_est_rms_r", DEG, "r gyro fault est. RMS error [deg/s]")]):
        data = []
        for vi in range(len(variants)):
            x = runs[m][runs["variant"] == vi] * scale
            data.append(x[np.isfinite(x)])
        ax.boxplot(data, labels=variants, showfliers=False)
        ax.set_ylabel(lab)
        ax.tick_params(axis="x", labelsize=7)
        ax.grid(alpha=0.3)
    fig.suptitle("Estimation errors per variant (boxes: quartiles, whiskers: 1.5 IQR)")
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("file")
    ap.add_argument("--out", required=True)
    ap.add_argument("--scatter", nargs=2, metavar=("KEY1", "KEY2"))
    a = ap.parse_args(argv)
    try:
        runs, variants, keys, status_names, attrs = load(a.file)
    except (OSError, ValueError, KeyError) as e:
        print(f"campaign_report: error: {e}", file=sys.stderr)
        return 2
    if a.scatter and any(k not in runs for k in a.scatter):
        print(f"campaign_report: error: --scatter keys must be dispersed keys: {', '.join(keys)}", file=sys.stderr)
        return 2
    os.makedirs(a.out, exist_ok=True)
    figs = []
    for k in keys:
        name = f"failure_vs_{k}.png"
        failure_vs_parameter(runs, variants, k, os.path.join(a.out, name), status_names)
        figs.append((f"Failure rate against {k}", name))
    metrics_cdf(runs, variants, os.path.join(a.out, "metrics_cdf.png"))
    figs.append(("Metric CDFs", "metrics_cdf.png"))
    sk = a.scatter or keys[:2]
    if len(sk) == 2:
        scatter(runs, variants, list(sk), status_names, os.path.join(a.out, "scatter.png"))
        figs.append((f"{sk[0]} against {sk[1]}, by status", "scatter.png"))
    estimation_errors(runs, variants, os.path.join(a.out, "estimation_errors.png"))
    figs.append(("Estimation errors", "estimation_errors.png"))
    with open(os.path.join(a.out, "index.md"), "w") as f:
        f.write(f"# Campaign report: {os.path.basename(a.file)}\n\n")
        f.write(f"Campaign `{attrs.get('campaign', '')}`, scenario `{attrs.get('scenario', '')}`, design "
                f"{attrs.get('design', '')}, seed {attrs.get('seed', '')}, {attrs.get('runs', '')} runs, "
                f"complete: {attrs.get('complete', '')}.\n\n")
        f.write("| variant | runs flown | failures | rate | 95 % CI |\n|---|---|---|---|---|\n")
        flown, failed = flown_and_failed(runs, status_names)
        for vi, v in enumerate(variants):
            sel = (runs["variant"] == vi) & flown
            n, k = int(sel.sum()), int((sel & failed).sum())
            lo, hi = clopper_pearson(k, n) if n else (float("nan"), float("nan"))
            f.write(f"| {v} | {n} | {k} | {k / max(n, 1):.1%} | [{lo:.1%}, {hi:.1%}] |\n")
        for title, name in figs:
            f.write(f"\n## {title}\n\n![{title}]({name})\n")
    print(f"campaign_report: wrote {len(figs)} figures and index.md in {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

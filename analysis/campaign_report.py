#!/usr/bin/python3
"""Figures of an ftcmc campaign output (ftcmc campaign ... --out OUT.h5).

usage: campaign_report.py OUT.h5 --out DIR [--scatter KEY1 KEY2]

Writes in DIR:
  failure_vs_<key>.png   failure rate against each dispersed parameter, binned, with 95 % intervals
  metrics_cdf.png        CDFs of the main metrics per variant
  margins.png            CDFs of the per-criterion margins per variant
  sobol_<metric>.png     first-order and total Sobol' indices with their intervals, per variant
  hsic_<metric>.png      R2-HSIC indices per variant (the p-values are in index.md)
  scatter.png            two dispersed parameters coloured by status (default: the two most
                         influential keys of the stored sensitivity results, else the first two)
  estimation_errors.png  distributions of the actuator- and gyro-fault estimation errors
  index.md               a Markdown index of the figures with the failure-rate and sensitivity tables
  index.html             the same as one self-contained web page (figures embedded, no network)

The sensitivity figures and tables come from the /sensitivity group that `ftcmc sensitivity` writes
into the file; the report computes no index itself. In a saltelli design, the failure rates use the
A and B rows only (independent points; the AB rows reuse their coordinates). A partial file is marked
INCOMPLETE. A search's file (ftcmc falsify, ftcmc rare) gets search.png (its progress), scatter.png
(the evaluated points) and its result in index.md, and no failure rate: its rows are where the search
chose to look. Rows whose indices are out of range are an error (exit 2), never dropped.
"""
import argparse
import os
import sys

import numpy as np
from scipy.stats import beta

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import ftcmc_h5  # noqa: E402
import report_html  # noqa: E402

UNITS = {}  # /runs/<column> -> its units attribute, set by load()
ENUMS = {}  # /runs/<column> of a word choice -> {index: word}, from its enum attribute ("0:none,1:loe")


def shown(column, values):
    """Values of a /runs column in display units (rad -> deg), and the label's unit text."""
    unit, factor = ftcmc_h5.display_units(UNITS.get(column, ""))
    return values * factor, ftcmc_h5.unit_text(UNITS.get(column, ""))


def load(path):
    rows = ftcmc_h5.files().read_rows(path)
    runs = rows["columns"]
    UNITS.update(rows["units"])
    ENUMS.update(rows["enums"])
    attrs = rows["attrs"]
    keys = [k for k in attrs.get("dispersed_keys", "").split(",") if k]
    check_rows(path, runs, rows["variants"], rows["status_names"], attrs)
    return runs, rows["variants"], keys, rows["status_names"], attrs, rows["search"]


def check_rows(path, runs, variants, status_names, attrs):
    """Every row's indices in range, as ftcmc summary checks them: a row the report cannot place is an
    error (exit 2), never dropped in silence."""
    n = len(runs.get("run", []))
    for name in ("run", "variant", "status"):
        if name not in runs or len(runs[name]) != n:
            raise ValueError(f"{path}: /runs/{name} is missing or of another length than /runs/run")
    try:
        lo, hi = int(attrs.get("run_begin", "0")), int(attrs.get("run_end", attrs.get("runs", "0")))
    except ValueError:
        raise ValueError(f"{path}: the run range attributes are not whole numbers")
    for name, top in (("variant", len(variants)), ("status", len(status_names))):
        bad = np.flatnonzero(~((runs[name] >= 0) & (runs[name] < top)))
        if len(bad):
            raise ValueError(f"{path}: /runs/{name}[{bad[0]}] = {runs[name][bad[0]]} is outside 0..{top - 1}")
    bad = np.flatnonzero(~((runs["run"] >= lo) & (runs["run"] < hi)))
    if len(bad):
        raise ValueError(f"{path}: /runs/run[{bad[0]}] = {runs['run'][bad[0]]} is outside {lo}..{hi - 1}")


def by_step(ax, runs, search, margin, column, keep, label, step, xlabel, title):
    """A rare search's margins by its step column (level or stage), step s at x = s + 1 beside the
    threshold it set."""
    if column in runs and margin in runs:
        steps = sorted(set(int(x) for x in runs[column] if keep(int(x))))
        ax.boxplot([runs[margin][runs[column] == st] for st in steps], positions=[st + 1 for st in steps],
                   labels=[label(st, max(steps)) for st in steps], showfliers=False)
    if "threshold" in search:
        ax.plot(np.arange(1, len(search["threshold"]) + 1), search["threshold"], "r.-", label=f"{step} threshold")
        ax.legend(fontsize=8)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(f"{margin} {shown(margin, np.zeros(0))[1]}")
    ax.set_title(title)


def search_figure(runs, search, margin, out):
    """A search's progress: the smallest margin so far (falsify) or each level's threshold (rare)."""
    fig, ax = plt.subplots(figsize=(7, 4))
    if search["group"] == "falsify" and "trace_best" in search:
        ax.plot(np.arange(1, len(search["trace_best"]) + 1), search["trace_best"], marker=".")
        ax.set_xlabel("evaluation")
        ax.set_ylabel(f"smallest {margin} so far {shown(margin, np.zeros(0))[1]}")
        ax.set_title("Falsification: the worst case found against the simulations spent")
    elif "stage" in runs:
        # Importance sampling: each stage's margins and threshold, then the final sample's; stage -1 is
        # the design-point search of --from (at x = 0).
        by_step(ax, runs, search, margin, "stage", lambda st: True,
                lambda st, last: "design point" if st < 0 else "final" if st == last else str(st), "stage", "cross-entropy stage",
                "Importance sampling: the samples' margins by stage, each stage's threshold")
    else:
        # Level -1 is the noise check's flights, not a level.
        by_step(ax, runs, search, margin, "level", lambda lv: lv >= 0, lambda lv, last: str(lv), "level", "subset level",
                "Subset simulation: the samples' margins by level and each level's threshold")
    ax.axhline(0, color="k", lw=0.8)
    ax.grid(alpha=0.3)
    ftcmc_h5.save(fig, out)


def load_sensitivity(path):
    """The results `ftcmc sensitivity` stored under /sensitivity/<method>/<metric>/, sobol first."""
    return ftcmc_h5.files().sensitivity(path)


def influence(r):
    """Per key, the largest index over the variants: ST for Sobol', R2-HSIC for HSIC."""
    t = r["ST"] if r["method"] == "sobol" else r["r2"]
    return np.nanmax(np.where(np.isfinite(t), t, -np.inf), axis=0)


def most_influential(results, keys, n=2):
    """The n most influential keys of the stored result for safety_margin (else the first stored)."""
    if not results:
        return None, None
    pick = next((r for r in results if r["metric"] == "safety_margin"), results[0])
    order = np.argsort(-influence(pick), kind="stable")
    top = [pick["keys"][i] for i in order if pick["keys"][i] in keys][:n]
    return (top, pick) if len(top) == n else (None, None)


def sobol_chart(r, out):
    keys, variants = r["keys"], r["variants"]
    order = np.argsort(-influence(r), kind="stable")
    y = np.arange(len(keys))
    fig, axes = plt.subplots(1, len(variants), figsize=(3.6 * len(variants) + 2.5, 0.32 * len(keys) + 1.6),
                             squeeze=False, sharey=True)
    for vi, (ax, v) in enumerate(zip(axes[0], variants)):
        for off, name, lab in ((-0.2, "S", "first order S"), (0.2, "ST", "total ST")):
            val = r[name][vi, order]
            err = np.vstack([val - r[name + "_low"][vi, order], r[name + "_high"][vi, order] - val])
            ax.barh(y + off, val, height=0.38, xerr=np.clip(err, 0, None), capsize=2, label=lab)
        ax.axvline(0, color="k", lw=0.6)
        ax.set_title(v, fontsize=9)
        ax.set_xlabel(f"index {ftcmc_h5.unit_text('1')}")
        ax.grid(alpha=0.3, axis="x")
    axes[0][0].set_yticks(y, [keys[i] for i in order], fontsize=7)
    axes[0][0].invert_yaxis()
    axes[0][0].legend(fontsize=7)
    conf = float(r["attrs"].get("confidence", 0.95))
    fig.suptitle(f"Sobol' indices of {r['metric']} ({conf:.0%} bootstrap intervals)")
    ftcmc_h5.save(fig, out)


def hsic_chart(r, out):
    keys, variants = r["keys"], r["variants"]
    order = np.argsort(-influence(r), kind="stable")
    y = np.arange(len(keys))
    fig, ax = plt.subplots(figsize=(7.5, 0.32 * len(keys) + 1.6))
    h = 0.8 / len(variants)
    for vi, v in enumerate(variants):
        ax.barh(y - 0.4 + h * (vi + 0.5), r["r2"][vi, order], height=h, label=v)
    ax.set_yticks(y, [keys[i] for i in order], fontsize=7)
    ax.invert_yaxis()
    ax.set_xlabel(f"R2-HSIC {ftcmc_h5.unit_text('1')}")
    ax.grid(alpha=0.3, axis="x")
    ax.legend(fontsize=7)
    ax.set_title(f"R2-HSIC of {r['metric']} (p-values in index.md)")
    ftcmc_h5.save(fig, out)


def sensitivity_tables(r):
    """Markdown: per variant, the keys ranked by ST or R2-HSIC, with intervals or p-values."""
    lines = []
    conf = float(r["attrs"].get("confidence", 0.95))
    for vi, v in enumerate(r["variants"]):
        used = "" if r["used"] is None else f", {int(r['used'][vi])} {'base points' if r['method'] == 'sobol' else 'rows'} used"
        left = "" if r["left_out"] is None else f", {int(r['left_out'][vi])} left out (no value)"
        lines.append(f"\n`{v}`{used}{left}:\n")
        if r["method"] == "sobol":
            lines.append(f"| key | S | {conf:.0%} CI | ST | {conf:.0%} CI |\n|---|---|---|---|---|")
            for i in np.argsort(-r["ST"][vi], kind="stable"):
                lines.append(f"| {r['keys'][i]} | {r['S'][vi, i]:.3f} | [{r['S_low'][vi, i]:.3f}, {r['S_high'][vi, i]:.3f}] "
                             f"| {r['ST'][vi, i]:.3f} | [{r['ST_low'][vi, i]:.3f}, {r['ST_high'][vi, i]:.3f}] |")
        else:
            perms = r["attrs"].get("permutations", "")
            lines.append(f"| key | R2-HSIC | p-value ({perms} permutations) |\n|---|---|---|")
            for i in np.argsort(-r["r2"][vi], kind="stable"):
                lines.append(f"| {r['keys'][i]} | {r['r2'][vi, i]:.4f} | {r['p_value'][vi, i]:.3g} |")
    return "\n".join(lines) + "\n"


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
    words = ENUMS.get(key)
    if words:
        # A word choice: one bin per category, labelled with its word on the axis.
        idx = sorted(words)
        edges = np.array([i - 0.5 for i in idx] + [idx[-1] + 0.5])
    else:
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
                    yerr=[rate - lo, hi - rate], marker="o", capsize=3, label=v, ls="none" if words else "-")
    if words:
        ax.set_xticks(sorted(words), [words[i] for i in sorted(words)])
        ax.set_xlabel(key)
    else:
        ax.set_xlabel(f"{key} {shown(key, x)[1]}")
    ax.set_ylabel(f"failure rate {ftcmc_h5.unit_text('1')}")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"Failure rate against {key} (95 % Clopper-Pearson)")
    ftcmc_h5.save(fig, out)


MARGINS = ("margin_attitude", "margin_heading", "margin_bank", "margin_pitch", "margin_alpha",
           "margin_airspeed_low", "margin_airspeed_high", "margin_altitude")


def margins_cdf(runs, variants, out):
    present = [m for m in MARGINS if m in runs]
    fig, axes = plt.subplots(2, 4, figsize=(16, 7))
    for ax, m in zip(axes.flat, present):
        for vi, v in enumerate(variants):
            x = np.sort(runs[m][runs["variant"] == vi])
            x = x[np.isfinite(x)]
            if len(x):
                ax.step(x, np.arange(1, len(x) + 1) / len(x), where="post", label=v)
        ax.axvline(0, color="k", lw=0.8)
        ax.set_xlabel(f"{m} {shown(m, runs[m])[1]}")
        ax.set_ylabel("CDF")
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(present):]:
        ax.set_visible(False)
    axes.flat[0].legend(fontsize=8)
    fig.suptitle("Per-criterion margins (1 at the trim, 0 at the limit, <= 0: tripped)")
    ftcmc_h5.save(fig, out)


def metrics_cdf(runs, variants, out):
    metrics = [("att_rms_phi", "roll RMS error"), ("att_rms_theta", "pitch RMS error"), ("att_rms_psi", "yaw RMS error"),
               ("safety_margin", "safety margin"), ("recovery_time", "recovery time"), ("altitude_loss", "altitude loss")]
    fig, axes = plt.subplots(2, 3, figsize=(13, 7))
    for ax, (m, lab) in zip(axes.flat, metrics):
        for vi, v in enumerate(variants):
            x = np.sort(shown(m, runs[m][runs["variant"] == vi])[0])
            x = x[np.isfinite(x)]
            if len(x):
                ax.step(x, np.arange(1, len(x) + 1) / len(x), where="post", label=v)
        ax.set_xlabel(f"{lab} {shown(m, runs[m])[1]}")
        ax.set_ylabel("CDF")
        ax.grid(alpha=0.3)
    axes.flat[0].legend(fontsize=8)
    fig.suptitle("Metric distributions per variant")
    ftcmc_h5.save(fig, out)


def scatter(runs, variants, keys, status_names, out):
    fig, axes = plt.subplots(1, len(variants), figsize=(4.5 * len(variants), 4), squeeze=False)
    kx, ky = keys[0], keys[1]
    for ax, (vi, v) in zip(axes[0], enumerate(variants)):
        sel = runs["variant"] == vi
        for si, sname in enumerate(status_names):
            m = sel & (runs["status"] == si)
            if m.any():
                ax.scatter(runs[kx][m], runs[ky][m], s=10, label=sname, alpha=0.8)
        ax.set_xlabel(f"{kx} {shown(kx, runs[kx])[1]}")
        ax.set_ylabel(f"{ky} {shown(ky, runs[ky])[1]}")
        if kx in ENUMS:
            ax.set_xticks(sorted(ENUMS[kx]), [ENUMS[kx][i] for i in sorted(ENUMS[kx])])
        if ky in ENUMS:
            ax.set_yticks(sorted(ENUMS[ky]), [ENUMS[ky][i] for i in sorted(ENUMS[ky])])
        ax.set_title(v)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    ftcmc_h5.save(fig, out)


def estimation_errors(runs, variants, out):
    fig, axes = plt.subplots(2, 3, figsize=(13, 7))
    for ax, (m, lab) in zip(axes.flat, [
            ("actuator_est_rms_e", "elevator fault est. RMS error"),
            ("actuator_est_rms_a", "aileron fault est. RMS error"),
            ("actuator_est_rms_r", "rudder fault est. RMS error"),
            ("gyro_est_rms_p", "p gyro fault est. RMS error"),
            ("gyro_est_rms_q", "q gyro fault est. RMS error"),
            ("gyro_est_rms_r", "r gyro fault est. RMS error")]):
        data, names = [], []
        for vi in range(len(variants)):
            x = shown(m, runs[m][runs["variant"] == vi])[0]
            x = x[np.isfinite(x)]  # NaN: the law makes no such estimate
            if len(x):
                data.append(x)
                names.append(variants[vi])
        if data:
            ax.boxplot(data, labels=names, showfliers=False)
        else:
            ax.text(0.5, 0.5, "no law here makes this estimate", ha="center", va="center", transform=ax.transAxes)
        ax.set_ylabel(f"{lab} {shown(m, runs[m])[1]}")
        ax.tick_params(axis="x", labelsize=7, labelrotation=20)
        ax.grid(alpha=0.3)
    fig.suptitle("Estimation errors per law (boxes: quartiles, whiskers: 1.5 IQR; laws without the estimate left out)")
    ftcmc_h5.save(fig, out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("file")
    ap.add_argument("--out", required=True)
    ap.add_argument("--scatter", nargs=2, metavar=("KEY1", "KEY2"))
    a = ap.parse_args(argv)
    try:
        runs, variants, keys, status_names, attrs, search = load(a.file)
        sens = load_sensitivity(a.file)
    except (OSError, ValueError, KeyError) as e:
        print(f"campaign_report: error: {e}", file=sys.stderr)
        return 2
    if attrs.get("design") == "points":
        return search_report(a, runs, variants, keys, status_names, attrs, search)
    if a.scatter and any(k not in keys for k in a.scatter):
        print(f"campaign_report: error: --scatter keys must be dispersed keys: {', '.join(keys)}", file=sys.stderr)
        return 2
    rows_note = ""
    if "saltelli_block" in runs:
        ab = runs["saltelli_block"] <= 1
        rows_note = (f" Saltelli design: the rates and figures below use its {int(ab.sum())} A and B rows "
                     f"(independent points) of {len(ab)}.")
        runs = {k: v[ab] for k, v in runs.items()}
    os.makedirs(a.out, exist_ok=True)
    figs = []
    for k in keys:
        name = f"failure_vs_{k}.png"
        failure_vs_parameter(runs, variants, k, os.path.join(a.out, name), status_names)
        figs.append((f"Failure rate against {k}", name, ""))
    metrics_cdf(runs, variants, os.path.join(a.out, "metrics_cdf.png"))
    figs.append(("Metric CDFs", "metrics_cdf.png", ""))
    if any(m in runs for m in MARGINS):
        margins_cdf(runs, variants, os.path.join(a.out, "margins.png"))
        figs.append(("Per-criterion margins", "margins.png", ""))
    sens_figs = []
    for r in sens:
        name = f"{r['method']}_{r['metric']}.png"
        (sobol_chart if r["method"] == "sobol" else hsic_chart)(r, os.path.join(a.out, name))
        title = f"{'Sobol' + chr(39) + ' indices' if r['method'] == 'sobol' else 'HSIC'} of {r['metric']}"
        sens_figs.append((title, name, sensitivity_tables(r)))
    top, pick = most_influential(sens, keys)
    sk = a.scatter or top or keys[:2]
    if len(sk) == 2:
        why = ("chosen with --scatter" if a.scatter else
               f"the two most influential keys by {pick['method']} of {pick['metric']}" if top else
               "the first two dispersed keys (run `ftcmc sensitivity` first to rank them)")
        scatter(runs, variants, list(sk), status_names, os.path.join(a.out, "scatter.png"))
        figs.append((f"{sk[0]} against {sk[1]}, by status", "scatter.png", f"Keys: {why}.\n"))
    estimation_errors(runs, variants, os.path.join(a.out, "estimation_errors.png"))
    figs.append(("Estimation errors", "estimation_errors.png", ""))
    with open(os.path.join(a.out, "index.md"), "w") as f:
        f.write(f"# Campaign report: {os.path.basename(a.file)}\n\n")
        lo, hi = int(attrs.get("run_begin", "0")), int(attrs.get("run_end", attrs.get("runs", "0")))
        held = f"{attrs.get('runs', '')} runs" if (lo, hi) == (0, int(attrs.get("runs", "0"))) else \
            f"runs {lo}..{hi - 1} of {attrs.get('runs', '')} (a shard)"
        f.write(f"Campaign `{attrs.get('campaign', '')}`, scenario `{attrs.get('scenario', '')}`, design "
                f"{attrs.get('design', '')}, seed {attrs.get('seed', '')}, {held}, "
                f"complete: {attrs.get('complete', '')}.{rows_note}\n\n")
        if attrs.get("complete") != "1":
            f.write(f"**INCOMPLETE file**: {len(runs['run'])} of {(hi - lo) * len(variants)} rows. The rates and figures are "
                    "of the runs flown so far, which a stop does not choose at random; resume the campaign for its answer.\n\n")
        f.write("| variant | runs flown | failures | rate | 95 % CI |\n|---|---|---|---|---|\n")
        flown, failed = flown_and_failed(runs, status_names)
        for vi, v in enumerate(variants):
            sel = (runs["variant"] == vi) & flown
            n, k = int(sel.sum()), int((sel & failed).sum())
            lo, hi = clopper_pearson(k, n) if n else (float("nan"), float("nan"))
            f.write(f"| {v} | {n} | {k} | {k / max(n, 1):.1%} | [{lo:.1%}, {hi:.1%}] |\n")
        for title, name, body in figs:
            f.write(f"\n## {title}\n\n{body}{chr(10) if body else ''}![{title}]({name})\n")
        f.write("\n## Sensitivity\n\n")
        if not sens:
            f.write("No stored results: `ftcmc sensitivity FILE` computes them (Sobol' indices for a saltelli "
                    "design, HSIC otherwise) and stores them in the file for this report.\n")
        for title, name, body in sens_figs:
            f.write(f"\n### {title}\n\n![{title}]({name})\n{body}")
    report_html.write_html(a.out)
    print(f"campaign_report: wrote {len(figs) + len(sens_figs)} figures, index.md and index.html in {a.out}")
    return 0


def search_report(a, runs, variants, keys, status_names, attrs, search):
    """A search's file: its result and how it got there; its rows are where it chose to look, so no
    failure rate of them is shown (their fraction of failures estimates no probability)."""
    os.makedirs(a.out, exist_ok=True)
    figs = []
    margin = search.get("margin", "safety_margin")
    if search:
        search_figure(runs, search, margin, os.path.join(a.out, "search.png"))
        figs.append(("Search progress", "search.png", ""))
    sk = a.scatter or keys[:2]
    if len(sk) == 2:
        scatter(runs, variants, list(sk), status_names, os.path.join(a.out, "scatter.png"))
        figs.append((f"The evaluated points: {sk[0]} against {sk[1]}, by status", "scatter.png", ""))
    with open(os.path.join(a.out, "index.md"), "w") as f:
        method = ftcmc_h5.text(search.get("method", "")) if search.get("group") == "rare" else ""
        ce = method in ("ce", "is")
        kind = ("cross-entropy importance sampling (ftcmc rare --method ce)" if method == "ce" else
                "importance sampling around a falsification's failures (ftcmc rare --method is)" if method == "is" else
                "subset simulation (ftcmc rare --method subset)" if search.get("group") == "rare" else "falsification (ftcmc falsify)")
        f.write(f"# Search report: {os.path.basename(a.file)}\n\n")
        f.write(f"A {kind} of campaign `{attrs.get('campaign', '')}` for `{', '.join(variants)}`, margin `{margin}`: "
                f"{len(runs['run'])} evaluations of a budget of {attrs.get('runs', '')}, finished: {attrs.get('complete', '')}.\n\n")
        if not search:
            f.write("No result is stored (the search did not finish): resume it.\n")
        elif ce:
            f.write(f"- failure probability p_f = {search.get('pf', '')}, coefficient of variation {search.get('cov', '')} "
                    f"(from the final sample's weights; effective sample size {search.get('ess', '')})"
                    + (f", converged: {search.get('converged', '')}\n" if method == "ce" else "\n"))
            f.write(f"- smallest margin found {search.get('worst_margin', '')} at run {search.get('worst_run', '')}\n")
        elif search["group"] == "rare":
            f.write(f"- failure probability p_f = {search.get('pf', '')}, coefficient of variation {search.get('cov', '')} "
                    f"(upper bound {search.get('cov_upper', '')}), stopped: {search.get('stop', '')}\n")
            if int(search.get("noise_check_points", 0) or 0) > 0:
                reliable = int(search.get("cov_reliable", 1)) == 1
                f.write(f"- noise check: {search.get('noise_flipped', '')} of the {search.get('noise_check_points', '')} passing samples "
                        f"nearest the boundary failed under some of {search.get('noise_draws', '')} fresh noise draws"
                        + ("\n" if reliable else ": the noise decides outcomes there and the stated CoV can understate the spread; "
                           "take the upper bound as the error bar\n"))
            f.write(f"- smallest margin found {search.get('worst_margin', '')} at run {search.get('worst_run', '')}\n")
        else:
            f.write(f"- falsified (a run with margin <= 0): {search.get('falsified', '')}\n")
            f.write(f"- smallest margin found {search.get('best_margin', '')} at run {search.get('best_run', '')} "
                    f"(`ftcmc replay {os.path.basename(a.file)} --run {search.get('best_run', '')}`)\n")
        f.write("\nThe rows are the points the search chose to fly, steered towards failure: their share of failures is not "
                "a failure probability, so no failure rate or interval is given for them.\n")
        for title, name, body in figs:
            f.write(f"\n## {title}\n\n{body}![{title}]({name})\n")
    report_html.write_html(a.out)
    print(f"campaign_report: wrote {len(figs)} figures, index.md and index.html in {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

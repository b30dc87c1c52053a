#!/usr/bin/python3
"""Plots of closed-loop ftcmc runs (ftcmc simulate SCENARIO.ini --out RUN.h5, ftcmc replay ...).

usage: plot_run.py RUN.h5 [RUN2.h5 ...] --out DIR [--labels A,B,...]

One file: that run. Two or more (two laws on one draw, say: ftcmc replay FILE --run K --variant V
for each): each run in its own colour, labelled by its variant (or --labels), the reference once
(from the first file; a run whose reference differs is said). A run's first failure is marked by a
dotted line at its time (t_fail; with failure.stop = false the history goes on past it).

Writes, in DIR:
  attitude.png         phi/theta/psi against their references (the paper's Fig. 3), and the errors
  actuator_faults.png  true against estimated actuator faults delta_fa (Fig. 4)
  sensor_faults.png    true against estimated gyro faults f_s (Fig. 5)
  controls.png         surface commands and applied deflections, throttle, airspeed, icing
"""
import argparse
import os
import sys

import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import ftcmc_h5  # noqa: E402
from ftcmc_h5 import shown, unit_text  # noqa: E402


class Run:
    def __init__(self, path, label=None):
        try:
            self.d, self.attrs = ftcmc_h5.read_history(path)
        except (KeyError, ValueError, TypeError) as e:
            raise ValueError(f"{path}: no /timeseries group of one run ({e}); a campaign's run: ftcmc replay FILE --run K --out RUN.h5") from None
        for need in ("time", "phi", "phi_ref", "actuator_fault_e", "gyro_fault_p"):
            if need not in self.d:
                raise ValueError(f"{path}: /timeseries/{need} missing (not a closed-loop run?)")
        self.path = path
        self.label = label or self.attrs.get("variant", os.path.basename(path))
        t_fail = self.attrs.get("t_fail")
        self.t_fail = float(t_fail) if t_fail not in (None, "") else None

    @property
    def t(self):
        return self.d["time"].values


def title(runs):
    a = runs[0].attrs
    where = f"{a.get('aircraft', '')} - {os.path.basename(a.get('scenario', ''))}"
    if len(runs) == 1:
        return f"{a.get('aircraft', '')} - variant {a.get('variant', '?')} - {os.path.basename(a.get('scenario', ''))}"
    return where + " - " + " vs ".join(r.label for r in runs)


def colour(i, runs):
    return None if len(runs) == 1 else f"C{i}"


def mark_failures(ax, runs):
    for i, r in enumerate(runs):
        if r.t_fail is not None:
            ax.axvline(r.t_fail, color=colour(i, runs) or "C3", ls=":", lw=1.0)


def finish(fig, axes, runs, heading, out):
    for ax in np.ravel(axes):
        ax.grid(alpha=0.3)
        mark_failures(ax, runs)
    for ax in np.atleast_2d(axes)[-1] if np.ndim(axes) > 1 else [np.ravel(axes)[-1]]:
        ax.set_xlabel(ftcmc_h5.label(runs[0].d["time"]))
    failed = [f"{r.label} failed at {r.t_fail:.2f} s" for r in runs if r.t_fail is not None]
    fig.suptitle(heading + " - " + title(runs) + ("\n" + "; ".join(failed) + " (dotted)" if failed else ""))
    ftcmc_h5.save(fig, out, dpi=110)


def fig_attitude(runs, out):
    fig, axes = plt.subplots(3, 2, figsize=(13, 8), sharex=True)
    first = runs[0]
    for i, (a, lab) in enumerate([("phi", "roll"), ("theta", "pitch"), ("psi", "yaw")]):
        ax = axes[i, 0]
        ax.plot(first.t, shown(first.d[a + "_ref"])[0], "k--", lw=1.2, label="reference")
        for j, r in enumerate(runs):
            ax.plot(r.t, shown(r.d[a])[0], lw=1.2, color=colour(j, runs), label="true" if len(runs) == 1 else r.label)
            err = ftcmc_h5.Series((r.d[a].values - r.d[a + "_ref"].values + np.pi) % (2 * np.pi) - np.pi, r.d[a].units, "", a)
            axes[i, 1].plot(r.t, shown(err)[0], lw=1.0, color=colour(j, runs) or "C3", label=r.label)
        ax.set_ylabel(ftcmc_h5.label(first.d[a], lab))
        ax.legend(fontsize=8)
        axes[i, 1].set_ylabel(ftcmc_h5.label(first.d[a], lab + " error"))
        if len(runs) > 1:
            axes[i, 1].legend(fontsize=8)
    finish(fig, axes, runs, "Attitude tracking", out)


def fig_pairs(runs, out, names, truth, est, heading):
    fig, axes = plt.subplots(3, 1, figsize=(11, 8), sharex=True)
    for ax, (suffix, lab) in zip(axes, names):
        for j, r in enumerate(runs):
            one = len(runs) == 1
            ax.plot(r.t, shown(r.d[truth + suffix])[0], "k" if one else f"C{j}", lw=1.4, label="true" if one else f"{r.label} true")
            ax.plot(r.t, shown(r.d[est + suffix])[0], "C1" if one else f"C{j}", ls="-" if one else "--", lw=1.0,
                    label="estimated" if one else f"{r.label} estimated")
        ax.set_ylabel(ftcmc_h5.label(runs[0].d[truth + suffix], lab))
        ax.legend(fontsize=8)
    finish(fig, axes, runs, heading, out)


def fig_controls(runs, out):
    fig, axes = plt.subplots(3, 2, figsize=(13, 8), sharex=True)
    one = len(runs) == 1
    for j, r in enumerate(runs):
        d, t, c = r.d, r.t, colour(j, runs)
        tag = "" if one else r.label + " "
        for ax, (s, lab) in zip(axes[:, 0], [("e", "elevator"), ("a", "aileron"), ("r", "rudder")]):
            ax.plot(t, shown(d[f"delta_{s}_cmd"])[0], lw=0.9, color=c, ls="-" if one else ":", label=tag + "command")
            ax.plot(t, shown(d[f"delta_{s}"])[0], lw=1.2, color=c, label=tag + "applied")
            ax.set_ylabel(ftcmc_h5.label(d[f"delta_{s}"], lab))
        axes[0, 1].plot(t, d["delta_t_cmd"].values, lw=0.9, color=c, ls="-" if one else ":", label=tag + "command")
        axes[0, 1].plot(t, d["delta_t"].values, lw=1.2, color=c, label=tag + "applied")
        axes[1, 1].plot(t, d["Va"].values, lw=1.2, color=c, label=tag + "true")
        if one:
            axes[1, 1].plot(t, d["Va_meas"].values, lw=0.6, alpha=0.7, label="pitot")
        alpha, alpha_unit = shown(d["alpha"])
        if j == 0:
            axes[2, 1].plot(t, d["eta_ice"].values, lw=1.2, color="C4" if one else "k", label=f"eta_ice {unit_text(d['eta_ice'].units)}")
        axes[2, 1].plot(t, alpha / 10, lw=1.0, color="C5" if one else c, label=f"{tag}alpha/10 [{alpha_unit}]")
    axes[0, 1].set_ylabel(ftcmc_h5.label(runs[0].d["delta_t"], "throttle"))
    axes[1, 1].set_ylabel(ftcmc_h5.label(runs[0].d["Va"], "airspeed"))
    axes[2, 1].set_ylabel("icing, alpha")
    for ax in axes.flat:
        ax.legend(fontsize=7)
    finish(fig, axes, runs, "Controls and airspeed", out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="+", metavar="RUN.h5")
    ap.add_argument("--out", required=True, help="output folder (created)")
    ap.add_argument("--labels", help="comma-separated, one per file (default: each run's variant)")
    a = ap.parse_args(argv)
    labels = a.labels.split(",") if a.labels else [None] * len(a.files)
    if len(labels) != len(a.files):
        print(f"plot_run: error: --labels gives {len(labels)} labels for {len(a.files)} files", file=sys.stderr)
        return 2
    try:
        runs = [Run(p, l) for p, l in zip(a.files, labels)]
    except (OSError, ValueError, KeyError) as e:
        print(f"plot_run: error: {e}", file=sys.stderr)
        return 2
    if len(runs) > 1 and len({r.label for r in runs}) < len(runs):
        # The same law twice (two draws, say): tell them apart by file.
        for r in runs:
            r.label = f"{r.label} ({os.path.basename(r.path)})"
    for r in runs[1:]:
        if len(r.t) != len(runs[0].t) or not np.array_equal(r.d["phi_ref"].values, runs[0].d["phi_ref"].values):
            print(f"plot_run: note: {r.path} has another reference or length than {runs[0].path}; the reference drawn is the first's",
                  file=sys.stderr)
    os.makedirs(a.out, exist_ok=True)
    fig_attitude(runs, os.path.join(a.out, "attitude.png"))
    fig_pairs(runs, os.path.join(a.out, "actuator_faults.png"), [("e", "elevator"), ("a", "aileron"), ("r", "rudder")],
              "actuator_fault_", "actuator_fault_est_", "Actuator faults delta_fa")
    fig_pairs(runs, os.path.join(a.out, "sensor_faults.png"), [("p", "roll gyro"), ("q", "pitch gyro"), ("r", "yaw gyro")],
              "gyro_fault_", "gyro_fault_est_", "Gyro faults f_s")
    fig_controls(runs, os.path.join(a.out, "controls.png"))
    print(f"plot_run: wrote attitude.png, actuator_faults.png, sensor_faults.png, controls.png in {a.out}"
          + (f" ({len(runs)} runs overlaid)" if len(runs) > 1 else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/python3
"""Plots of one closed-loop ftcmc run (ftcmc simulate SCENARIO.ini --out RUN.h5).

usage: plot_run.py RUN.h5 --out DIR

Writes, in DIR:
  attitude.png         phi/theta/psi against their references (the paper's Fig. 3), and the errors
  actuator_faults.png  true against estimated actuator faults delta_fa (Fig. 4)
  sensor_faults.png    true against estimated gyro faults f_s (Fig. 5)
  controls.png         surface commands and applied deflections, throttle, airspeed, icing
"""
import argparse
import math
import os
import sys

import h5py
import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

DEG = 180.0 / math.pi


def load(path):
    with h5py.File(path, "r") as f:
        if "timeseries" not in f:
            raise ValueError(f"{path}: no /timeseries group")
        g = f["timeseries"]
        d = {k: np.asarray(g[k][()], dtype=float) for k in g.keys()}
        attrs = {k: (v.decode() if isinstance(v, bytes) else str(v)) for k, v in f.attrs.items()}
    for need in ("time", "phi", "phi_ref", "actuator_fault_e", "gyro_fault_p"):
        if need not in d:
            raise ValueError(f"{path}: /timeseries/{need} missing (not a closed-loop run?)")
    return d, attrs


def title(attrs):
    return f"{attrs.get('aircraft', '')} - variant {attrs.get('variant', '?')} - {os.path.basename(attrs.get('scenario', ''))}"


def fig_attitude(d, attrs, out):
    t = d["time"]
    fig, axes = plt.subplots(3, 2, figsize=(13, 8), sharex=True)
    for i, (a, lab) in enumerate([("phi", "roll"), ("theta", "pitch"), ("psi", "yaw")]):
        ax = axes[i, 0]
        ax.plot(t, d[a + "_ref"] * DEG, "k--", lw=1.2, label="reference")
        ax.plot(t, d[a] * DEG, lw=1.2, label="true")
        ax.set_ylabel(f"{lab} [deg]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        err = (d[a] - d[a + "_ref"] + np.pi) % (2 * np.pi) - np.pi
        axes[i, 1].plot(t, err * DEG, lw=1.0, color="C3")
        axes[i, 1].set_ylabel(f"{lab} error [deg]")
        axes[i, 1].grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    fig.suptitle("Attitude tracking - " + title(attrs))
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def fig_pairs(d, attrs, out, names, truth, est, unit, scale, heading):
    t = d["time"]
    fig, axes = plt.subplots(3, 1, figsize=(11, 8), sharex=True)
    for ax, (suffix, lab) in zip(axes, names):
        ax.plot(t, d[truth + suffix] * scale, "k", lw=1.4, label="true")
        ax.plot(t, d[est + suffix] * scale, "C1", lw=1.0, label="estimated")
        ax.set_ylabel(f"{lab} [{unit}]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(heading + " - " + title(attrs))
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def fig_controls(d, attrs, out):
    t = d["time"]
    fig, axes = plt.subplots(3, 2, figsize=(13, 8), sharex=True)
    for ax, (s, lab) in zip(axes[:, 0], [("e", "elevator"), ("a", "aileron"), ("r", "rudder")]):
        ax.plot(t, d[f"delta_{s}_cmd"] * DEG, lw=0.9, label="command")
        ax.plot(t, d[f"delta_{s}"] * DEG, lw=1.2, label="applied")
        ax.set_ylabel(f"{lab} [deg]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[0, 1].plot(t, d["delta_t_cmd"], lw=0.9, label="command")
    axes[0, 1].plot(t, d["delta_t"], lw=1.2, label="applied")
    axes[0, 1].set_ylabel("throttle [-]")
    axes[0, 1].legend(fontsize=8)
    axes[1, 1].plot(t, d["Va"], lw=1.2, label="true")
    axes[1, 1].plot(t, d["Va_meas"], lw=0.6, alpha=0.7, label="pitot")
    axes[1, 1].set_ylabel("airspeed [m/s]")
    axes[1, 1].legend(fontsize=8)
    axes[2, 1].plot(t, d["eta_ice"], lw=1.2, color="C4", label="eta_ice")
    axes[2, 1].plot(t, d["alpha"] * DEG / 10, lw=1.0, color="C5", label="alpha/10 [deg]")
    axes[2, 1].set_ylabel("icing, alpha")
    axes[2, 1].legend(fontsize=8)
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    fig.suptitle("Controls and airspeed - " + title(attrs))
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("file")
    ap.add_argument("--out", required=True, help="output folder (created)")
    a = ap.parse_args(argv)
    try:
        d, attrs = load(a.file)
    except (OSError, ValueError, KeyError) as e:
        print(f"plot_run: error: {e}", file=sys.stderr)
        return 2
    os.makedirs(a.out, exist_ok=True)
    fig_attitude(d, attrs, os.path.join(a.out, "attitude.png"))
    fig_pairs(d, attrs, os.path.join(a.out, "actuator_faults.png"), [("e", "elevator"), ("a", "aileron"), ("r", "rudder")],
              "actuator_fault_", "actuator_fault_est_", "deg", DEG, "Actuator faults delta_fa")
    fig_pairs(d, attrs, os.path.join(a.out, "sensor_faults.png"), [("p", "roll gyro"), ("q", "pitch gyro"), ("r", "yaw gyro")],
              "gyro_fault_", "gyro_fault_est_", "deg/s", DEG, "Gyro faults f_s")
    fig_controls(d, attrs, os.path.join(a.out, "controls.png"))
    print(f"plot_run: wrote attitude.png, actuator_faults.png, sensor_faults.png, controls.png in {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

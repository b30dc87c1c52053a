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
import os
import sys

import h5py
import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import ftcmc_h5  # noqa: E402
from ftcmc_h5 import shown, unit_text  # noqa: E402


def load(path):
    with h5py.File(path, "r") as f:
        if "timeseries" not in f:
            raise ValueError(f"{path}: no /timeseries group")
        d = ftcmc_h5.read_group(f, "timeseries")
        attrs = {k: ftcmc_h5.text(v) for k, v in f.attrs.items()}
    for need in ("time", "phi", "phi_ref", "actuator_fault_e", "gyro_fault_p"):
        if need not in d:
            raise ValueError(f"{path}: /timeseries/{need} missing (not a closed-loop run?)")
    return d, attrs


def title(attrs):
    return f"{attrs.get('aircraft', '')} - variant {attrs.get('variant', '?')} - {os.path.basename(attrs.get('scenario', ''))}"


def time_axis(d, ax):
    ax.set_xlabel(ftcmc_h5.label(d["time"]))


def fig_attitude(d, attrs, out):
    t = d["time"].values
    fig, axes = plt.subplots(3, 2, figsize=(13, 8), sharex=True)
    for i, (a, lab) in enumerate([("phi", "roll"), ("theta", "pitch"), ("psi", "yaw")]):
        ax = axes[i, 0]
        ref, unit = shown(d[a + "_ref"])
        ax.plot(t, ref, "k--", lw=1.2, label="reference")
        ax.plot(t, shown(d[a])[0], lw=1.2, label="true")
        ax.set_ylabel(ftcmc_h5.label(d[a], lab))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        err = ftcmc_h5.Series((d[a].values - d[a + "_ref"].values + np.pi) % (2 * np.pi) - np.pi, d[a].units, "", a)
        axes[i, 1].plot(t, shown(err)[0], lw=1.0, color="C3")
        axes[i, 1].set_ylabel(ftcmc_h5.label(err, lab + " error"))
        axes[i, 1].grid(alpha=0.3)
    for ax in axes[-1]:
        time_axis(d, ax)
    fig.suptitle("Attitude tracking - " + title(attrs))
    ftcmc_h5.save(fig, out, dpi=110)


def fig_pairs(d, attrs, out, names, truth, est, heading):
    t = d["time"].values
    fig, axes = plt.subplots(3, 1, figsize=(11, 8), sharex=True)
    for ax, (suffix, lab) in zip(axes, names):
        ax.plot(t, shown(d[truth + suffix])[0], "k", lw=1.4, label="true")
        ax.plot(t, shown(d[est + suffix])[0], "C1", lw=1.0, label="estimated")
        ax.set_ylabel(ftcmc_h5.label(d[truth + suffix], lab))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    time_axis(d, axes[-1])
    fig.suptitle(heading + " - " + title(attrs))
    ftcmc_h5.save(fig, out, dpi=110)


def fig_controls(d, attrs, out):
    t = d["time"].values
    fig, axes = plt.subplots(3, 2, figsize=(13, 8), sharex=True)
    for ax, (s, lab) in zip(axes[:, 0], [("e", "elevator"), ("a", "aileron"), ("r", "rudder")]):
        ax.plot(t, shown(d[f"delta_{s}_cmd"])[0], lw=0.9, label="command")
        ax.plot(t, shown(d[f"delta_{s}"])[0], lw=1.2, label="applied")
        ax.set_ylabel(ftcmc_h5.label(d[f"delta_{s}"], lab))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[0, 1].plot(t, d["delta_t_cmd"].values, lw=0.9, label="command")
    axes[0, 1].plot(t, d["delta_t"].values, lw=1.2, label="applied")
    axes[0, 1].set_ylabel(ftcmc_h5.label(d["delta_t"], "throttle"))
    axes[0, 1].legend(fontsize=8)
    axes[1, 1].plot(t, d["Va"].values, lw=1.2, label="true")
    axes[1, 1].plot(t, d["Va_meas"].values, lw=0.6, alpha=0.7, label="pitot")
    axes[1, 1].set_ylabel(ftcmc_h5.label(d["Va"], "airspeed"))
    axes[1, 1].legend(fontsize=8)
    alpha, alpha_unit = shown(d["alpha"])
    axes[2, 1].plot(t, d["eta_ice"].values, lw=1.2, color="C4", label=f"eta_ice {unit_text(d['eta_ice'].units)}")
    axes[2, 1].plot(t, alpha / 10, lw=1.0, color="C5", label=f"alpha/10 [{alpha_unit}]")
    axes[2, 1].set_ylabel("icing, alpha")
    axes[2, 1].legend(fontsize=8)
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        time_axis(d, ax)
    fig.suptitle("Controls and airspeed - " + title(attrs))
    ftcmc_h5.save(fig, out, dpi=110)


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
              "actuator_fault_", "actuator_fault_est_", "Actuator faults delta_fa")
    fig_pairs(d, attrs, os.path.join(a.out, "sensor_faults.png"), [("p", "roll gyro"), ("q", "pitch gyro"), ("r", "yaw gyro")],
              "gyro_fault_", "gyro_fault_est_", "Gyro faults f_s")
    fig_controls(d, attrs, os.path.join(a.out, "controls.png"))
    print(f"plot_run: wrote attitude.png, actuator_faults.png, sensor_faults.png, controls.png in {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

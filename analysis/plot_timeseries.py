#!/usr/bin/python3
"""Plot the states and controls of an ftcmc time-history file (/timeseries) to a PNG.

usage: plot_timeseries.py FILE.h5 [--out PNG] [--title TEXT]

Reads any file with /timeseries/time and the channels written by `ftcmc simulate`; panels whose
channels are missing are left out. Angles are shown in degrees.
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

# (panel title, y label, [(channel, legend, scale)])
PANELS = [
    ("Airspeed", "m/s", [("Va", "Va", 1.0)]),
    ("Height", "m", [("h", "h", 1.0)]),
    ("Aerodynamic angles", "deg", [("alpha", "alpha", DEG), ("beta", "beta", DEG)]),
    ("Attitude", "deg", [("phi", "phi", DEG), ("theta", "theta", DEG), ("psi", "psi", DEG)]),
    ("Body rates", "deg/s", [("p", "p", DEG), ("q", "q", DEG), ("r", "r", DEG)]),
    ("Body velocity", "m/s", [("u", "u", 1.0), ("v", "v", 1.0), ("w", "w", 1.0)]),
    ("Surfaces (applied)", "deg",
     [("delta_e", "elevator", DEG), ("delta_a", "aileron", DEG), ("delta_r", "rudder", DEG)]),
    ("Throttle (applied)", "-", [("delta_t", "throttle", 1.0)]),
]


def load(path):
    with h5py.File(path, "r") as f:
        if "timeseries" not in f or "time" not in f["timeseries"]:
            raise ValueError(f"{path}: no /timeseries/time dataset")
        g = f["timeseries"]
        data = {k: np.asarray(g[k][()], dtype=float) for k in g.keys()}
        attrs = {k: (v.decode() if isinstance(v, bytes) else str(v)) for k, v in f.attrs.items()}
    return data, attrs


def plot(data, attrs, out, title=None):
    panels = [p for p in PANELS if any(ch in data for ch, _, _ in p[2])]
    n = len(panels)
    cols = 2
    rows = max(1, math.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(12, 2.6 * rows), sharex=True, squeeze=False)
    t = data["time"]
    for ax, (name, unit, chans) in zip(axes.flat, panels):
        for ch, label, scale in chans:
            if ch in data:
                ax.plot(t, data[ch] * scale, label=label, lw=1.2)
        ax.set_title(name, fontsize=10)
        ax.set_ylabel(unit)
        ax.grid(True, alpha=0.3)
        if len(chans) > 1:
            ax.legend(fontsize=8, loc="best")
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    heading = title or f"{attrs.get('aircraft', '')}  {attrs.get('initial', '')}".strip()
    fig.suptitle(heading, fontsize=11)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("file", help="HDF5 file with /timeseries")
    ap.add_argument("--out", help="PNG to write (default: FILE with .png)")
    ap.add_argument("--title", help="figure title")
    a = ap.parse_args(argv)
    out = a.out or os.path.splitext(a.file)[0] + ".png"
    try:
        data, attrs = load(a.file)
    except (OSError, ValueError, KeyError) as e:
        print(f"plot_timeseries: error: {e}", file=sys.stderr)
        return 2
    plot(data, attrs, out, a.title)
    print(f"plot_timeseries: wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

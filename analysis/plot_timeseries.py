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

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import ftcmc_h5  # noqa: E402

# (panel title, [(channel, legend)]); the units come from the datasets.
PANELS = [
    ("Airspeed", [("Va", "Va")]),
    ("Height", [("h", "h")]),
    ("Aerodynamic angles", [("alpha", "alpha"), ("beta", "beta")]),
    ("Attitude", [("phi", "phi"), ("theta", "theta"), ("psi", "psi")]),
    ("Body rates", [("p", "p"), ("q", "q"), ("r", "r")]),
    ("Body velocity", [("u", "u"), ("v", "v"), ("w", "w")]),
    ("Surfaces (applied)", [("delta_e", "elevator"), ("delta_a", "aileron"), ("delta_r", "rudder")]),
    ("Throttle (applied)", [("delta_t", "throttle")]),
]


def load(path):
    try:
        return ftcmc_h5.read_history(path)
    except (KeyError, ValueError, TypeError) as e:
        raise ValueError(f"{path}: no /timeseries/time dataset ({e})") from None


def plot(data, attrs, out, title=None):
    panels = [p for p in PANELS if any(ch in data for ch, _ in p[1])]
    n = len(panels)
    cols = 2
    rows = max(1, math.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(12, 2.6 * rows), sharex=True, squeeze=False)
    t = data["time"].values
    for ax, (name, chans) in zip(axes.flat, panels):
        units = set()
        for ch, label in chans:
            if ch in data:
                y, unit = ftcmc_h5.shown(data[ch])
                ax.plot(t, y, label=label, lw=1.2)
                units.add(data[ch].units)
        ax.set_title(name, fontsize=10)
        ax.set_ylabel(" ".join(ftcmc_h5.unit_text(u) for u in sorted(units)))
        ax.grid(True, alpha=0.3)
        if len(chans) > 1:
            ax.legend(fontsize=8, loc="best")
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel(ftcmc_h5.label(data["time"]))
    heading = title or f"{attrs.get('aircraft', '')}  {attrs.get('initial', '')}".strip()
    fig.suptitle(heading, fontsize=11)
    ftcmc_h5.save(fig, out, dpi=110)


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

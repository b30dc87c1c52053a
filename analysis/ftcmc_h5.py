"""What the analysis scripts share: reading an ftcmc HDF5 dataset with the `units` and `long_name`
attributes every one of them carries, converting it for display by its units (radians to degrees),
labels made from those attributes, and saving a figure. No unit is written by hand in a label: a
figure shows what the file says its data are.

    import ftcmc_h5
    with h5py.File("RUN.h5") as f:
        phi = ftcmc_h5.read(f, "timeseries/phi")     # values, units "rad", long_name "roll angle"
    y, unit = ftcmc_h5.shown(phi)                     # values in deg, "deg"
    ax.set_ylabel(ftcmc_h5.label(phi))                # "roll angle [deg]"
"""
import glob
import importlib
import math
import os
import sys
from dataclasses import dataclass

import numpy as np

# Display conversions by the stored units: angles in degrees, as the docs and the terminal show them.
_DISPLAY = {
    "rad": ("deg", 180.0 / math.pi),
    "rad/s": ("deg/s", 180.0 / math.pi),
    "rad/s^2": ("deg/s^2", 180.0 / math.pi),
}


def files():
    """ftcmc's file reader (the module ftcmc.files of the Python package): the installed or built package
    if Python finds it, else the package's source beside these scripts (src/python) or its install
    (PREFIX/lib/python3.X/dist-packages, these scripts being in PREFIX/share/ftcmc/analysis)."""
    try:
        return importlib.import_module("ftcmc.files")
    except ImportError:
        pass
    here = os.path.dirname(os.path.abspath(__file__))
    candidates = [os.path.join(here, os.pardir, "src", "python")]
    candidates += sorted(glob.glob(os.path.join(here, os.pardir, os.pardir, os.pardir, "lib", "python3*", "dist-packages")))
    for c in candidates:
        if os.path.isfile(os.path.join(c, "ftcmc", "files.py")):
            sys.path.insert(0, os.path.normpath(c))
            return importlib.import_module("ftcmc.files")
    raise ImportError("ftcmc's Python package (ftcmc.files) is not found: put its folder on PYTHONPATH")


def read_history(path):
    """The history of a run file (ftcmc simulate) as {channel: Series} with its time, and the file's
    attributes."""
    h = files().history(path)
    data = {"time": Series(h.time.values, h.time.attrs.get("units", ""), h.time.attrs.get("long_name", ""), "time")}
    for k, v in h.data_vars.items():
        data[k] = Series(v.values, v.attrs.get("units", ""), v.attrs.get("long_name", ""), k)
    return data, dict(h.attrs)


def text(v):
    """An attribute or string dataset value as str."""
    return v.decode() if isinstance(v, bytes) else str(v)


@dataclass
class Series:
    """A dataset's values (float64) with its units and long_name."""
    values: np.ndarray
    units: str
    long_name: str
    name: str


def read(f, path, rows=None):
    """The dataset at `path` of an open h5py File or Group, as a Series (rows: a selection of rows)."""
    d = f[path]
    values = np.asarray(d[()] if rows is None else d[rows], dtype=float)
    return Series(values, text(d.attrs.get("units", "")), text(d.attrs.get("long_name", "")), path.rsplit("/", 1)[-1])


def read_group(f, group):
    """Every 1-D numeric dataset of a group, by name."""
    out = {}
    for k, d in f[group].items():
        if hasattr(d, "shape") and len(d.shape) == 1 and d.dtype.kind in "fiu":
            out[k] = read(f, f"{group}/{k}")
    return out


def display_units(units):
    """The units a value of `units` is shown in, and the factor to get there."""
    return _DISPLAY.get(units, (units, 1.0))


def shown(s):
    """The values converted for display, and their display units."""
    unit, factor = display_units(s.units)
    return s.values * factor, unit


def unit_text(units):
    """ "[deg]" for a label; "[-]" for a dimensionless quantity."""
    u = display_units(units)[0]
    return f"[{u if u not in ('', '1') else '-'}]"


def label(s, what=None):
    """A label from the dataset's long_name (or `what`) and its display units."""
    return f"{what or s.long_name or s.name} {unit_text(s.units)}"


def save(fig, path, dpi=100):
    """Lays the figure out, writes it and frees it."""
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    import matplotlib.pyplot as plt  # the caller chose the backend
    plt.close(fig)

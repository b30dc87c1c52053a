"""ftcmc in Python: fly a scenario, evaluate points of a campaign's box on the worker threads, write a
control law in Python, run a campaign, and read ftcmc's HDF5 files as xarray Datasets.

    import ftcmc
    run = ftcmc.simulate("paper")                      # status, metrics (with units), history
    run.history.phi.plot()                             # an xarray.Dataset, dimension time
    c = ftcmc.Campaign("falsify_hard")
    y = c.evaluate(c.sample(64), "ndi_rbf_ndo")        # safety_margin of 64 points, 2 threads
    runs = ftcmc.open("paper_robustness.h5")           # /runs as an xarray.Dataset

The reference is docs/python.md. All quantities are SI and radians, as in the CLI; every array and
Dataset variable carries its units.
"""
import os as _os

from .files import open, history, runs_frame, STATUS_NAMES  # noqa: A001 (ftcmc.open reads a file)

try:
    from . import _ftcmc
except ImportError as _e:  # the reader above works without the compiled module
    _ftcmc = None
    _import_error = _e


def __getattr__(name):
    """Without the compiled module, the simulator's names say why they are missing (the reader works)."""
    if _ftcmc is None and name in __all__:
        raise ImportError(f"ftcmc.{name} needs ftcmc's compiled module _ftcmc, which is not importable (build the target "
                          f"ftcmc_python, and put build/python on PYTHONPATH): {_import_error}")
    raise AttributeError(f"module 'ftcmc' has no attribute {name!r}")


def _find_data_dir():
    """The shipped data (aircraft, scenarios, campaigns): $FTCMC_DATA_DIR, else beside the package in
    the build tree (build/share/ftcmc) or in an install (PREFIX/share/ftcmc)."""
    here = _os.path.dirname(_os.path.abspath(__file__))
    for up in range(2, 8):  # build/python/ftcmc: 2; PREFIX/lib/python3.X/dist-packages/ftcmc: 4; other install folders
        d = _os.path.join(here, *([_os.pardir] * up), "share", "ftcmc")
        if _os.path.isdir(_os.path.join(d, "aircraft")):
            return _os.path.normpath(d)
    return None


if _ftcmc is not None:
    from ._ftcmc import InputError, SolveError  # noqa: F401 (both are ValueError)
    from .api import (simulate, Campaign, Run, Law, register_law, run_campaign, controllers,  # noqa: F401
                      INPUTS, OUTPUTS, CONTEXT, METRICS)
    _d = _find_data_dir()
    if _d:
        _ftcmc._set_data_dir(_d)
    __version__ = _ftcmc.version

# (ftcmc.open is not star-exported: it would shadow the builtin open)
__all__ = ["history", "runs_frame", "simulate", "Campaign", "Run", "Law", "register_law", "run_campaign",
           "controllers", "INPUTS", "OUTPUTS", "CONTEXT", "METRICS", "InputError", "SolveError", "STATUS_NAMES"]

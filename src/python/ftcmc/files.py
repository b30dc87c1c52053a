"""ftcmc's HDF5 files as xarray Datasets: /runs (one row per run and variant) and the stored histories.
Pure Python (h5py, numpy, xarray): it needs no compiled module, so the analysis scripts use it as is.

Every variable carries the file's `units` and `long_name`; the file's provenance (root attributes:
command, campaign text, git commit, ...) is the Dataset's attrs.
"""
import os

import numpy as np

# The run statuses by code, as the CLI names them (src/sim/monitor.h).
STATUS_NAMES = ("ok", "loss_of_control", "stall", "envelope", "non_finite", "solver_failure", "timeout", "invalid_input")


def _text(v):
    if isinstance(v, bytes):
        return v.decode("utf-8", "replace")
    if isinstance(v, np.ndarray) and v.shape == ():
        return _text(v[()])
    return str(v)


def _attrs(obj):
    return {k: _text(v) for k, v in obj.attrs.items()}


def _h5(path):
    import h5py
    if not os.path.exists(path):
        raise FileNotFoundError(f"{path}: no such file")
    try:
        return h5py.File(path, "r")
    except OSError as e:
        raise ValueError(f"{path}: not an HDF5 file ftcmc can read ({e})") from None


def _strings(d):
    return np.array([_text(x) for x in d[()]], dtype=object)


def _read_runs(f, path):
    if "runs" not in f:
        raise ValueError(f"{path}: no /runs group (a run file of `ftcmc simulate`? read it with ftcmc.history({path!r}))")
    g = f["runs"]
    for need in ("run", "variant"):
        if need not in g:
            raise ValueError(f"{path}: /runs/{need} is missing: not a campaign or search file ftcmc wrote")
    n = g["run"].shape[0]
    cols = {}
    for name, d in g.items():
        if not hasattr(d, "shape") or d.shape != (n,):
            continue
        a = _attrs(d)
        if d.dtype.kind in "SOU":
            values = _strings(d)
        else:
            values = d[()]
        cols[name] = (values, a)
    return n, cols


def open(path, grid=None):  # noqa: A001 (ftcmc.open, as xarray.open_dataset)
    """/runs of a campaign or search file as an xarray.Dataset.

    grid=None (default): dimensions (run, variant) when the rows are every run of every variant, as a
    campaign's are (paired variants: ds.safety_margin.sel(variant="ndi")); else, and for a search's
    file (falsify, rare), one dimension `row` with `run` and `variant` as coordinates. grid=True insists on
    the grid, grid=False gives rows. `status` holds the status names, `status_code` the codes;
    `.to_dataframe()` gives the pandas table.
    """
    import xarray as xr
    with _h5(path) as f:
        n, cols = _read_runs(f, path)
        root = _attrs(f)
        listed = [_text(v) for v in f["summary/variants"][()]] if "summary" in f and "variants" in f["summary"] else []
        names_of_status = ([_text(v) for v in f["summary/status_names"][()]]
                           if "summary" in f and "status_names" in f["summary"] else list(STATUS_NAMES))
        searched = any(g in f for g in ("rare", "falsify")) or bool(root.get("search"))
    run = cols.pop("run")[0].astype(np.int64)
    vcode = cols.pop("variant")[0].astype(np.int64)
    vname = cols.pop("variant_name", (None, None))[0]
    names = dict(enumerate(listed))
    if vname is not None:
        for c, nm in zip(vcode, vname):
            names.setdefault(int(c), nm)
    top = max([int(vcode.max()) + 1 if n else 0, len(listed)])
    variants = [names.get(i, str(i)) for i in range(top)]
    if "status" in cols:
        codes, a = cols.pop("status")
        cols.pop("status_name", None)
        codes = codes.astype(np.int32)
        cols["status_code"] = (codes, {"long_name": "run status code", "units": "1", "names": ",".join(names_of_status)})
        cols["status"] = (np.array([names_of_status[c] if 0 <= c < len(names_of_status) else str(c) for c in codes], dtype=object),
                          {"long_name": "run status", "units": ""})
    for k, (v, a) in cols.items():  # every variable with both, as the file's columns nearly all have
        a.setdefault("units", "" if v.dtype == object else "1")
        a.setdefault("long_name", k)
    runs_sorted = np.unique(run)
    is_grid = n > 0 and n == len(runs_sorted) * len(variants) and len(set(zip(run.tolist(), vcode.tolist()))) == n
    if grid is True and not is_grid:
        raise ValueError(f"{path}: the rows are not every run of every variant ({n} rows, {len(runs_sorted)} runs, "
                         f"{len(variants)} variants): open it with grid=False")
    if grid is None:
        grid = is_grid and not searched  # a search's rows are where it chose to look: rows
    data = {}
    if grid:
        ri = np.searchsorted(runs_sorted, run)
        for k, (v, a) in cols.items():
            fill = "" if v.dtype == object else (np.nan if v.dtype.kind == "f" else 0)
            out = np.full((len(runs_sorted), len(variants)), fill, dtype=v.dtype)
            out[ri, vcode] = v
            data[k] = (("run", "variant"), out, a)
        coords = {"run": ("run", runs_sorted, {"long_name": "run index (its design point and noise)", "units": "1"}),
                  "variant": ("variant", np.array(variants, dtype=object), {"long_name": "control law", "units": ""})}
    else:
        for k, (v, a) in cols.items():
            data[k] = (("row",), v, a)
        coords = {"run": ("row", run, {"long_name": "run index", "units": "1"}),
                  "variant": ("row", np.array([variants[c] if c < len(variants) else str(c) for c in vcode], dtype=object),
                              {"long_name": "control law", "units": ""}),
                  "row": ("row", np.arange(n), {"long_name": "row of /runs", "units": "1"})}
    ds = xr.Dataset(data, coords=coords, attrs=root)
    ds.attrs["source"] = os.path.abspath(path)
    return ds


def read_rows(path):
    """The raw rows of a campaign or search file, for tools that check them as they are (the report):
    {"columns": {name: array}, "units": {name: units}, "enums": {name: {index: word}}, "attrs": root
    attributes, "variants": names, "status_names": names, "search": the /rare or /falsify group's
    attributes and arrays ({} for a campaign)}. ValueError for a file that is not one."""
    with _h5(path) as f:
        if "runs" not in f or "summary" not in f:
            raise ValueError(f"{path}: not an ftcmc campaign output (no /runs or /summary)")
        g = f["runs"]
        out = {"columns": {k: g[k][()] for k in g.keys()}, "units": {k: _text(g[k].attrs.get("units", "")) for k in g.keys()},
               "enums": {}, "attrs": _attrs(f), "search": {}}
        for k in g.keys():
            if "enum" in g[k].attrs:
                out["enums"][k] = {int(i): w for i, w in (item.split(":", 1) for item in _text(g[k].attrs["enum"]).split(","))}
        out["variants"] = [_text(v) for v in f["summary/variants"][()]]
        out["status_names"] = [_text(v) for v in f["summary/status_names"][()]]
        for name in ("rare", "falsify"):
            if name in f:
                s = {"group": name, **_attrs(f[name])}
                for d in ("trace_best", "threshold", "conditional_probability"):
                    if d in f[name]:
                        s[d] = f[name][d][()]
                out["search"] = s
    return out


def sensitivity(path):
    """The results `ftcmc sensitivity` stored under /sensitivity/<method>/<metric>/ (Sobol' first):
    a list of {"method", "metric", "keys", "variants", "attrs", the arrays S, S_low, S_high, ST, ST_low,
    ST_high (Sobol') or r2, p_value (HSIC) as (variants x keys), "used", "left_out"}."""
    results = []
    with _h5(path) as f:
        if "sensitivity" not in f:
            return results
        for method in sorted(f["sensitivity"].keys(), key=lambda m: (m != "sobol", m)):
            for metric in sorted(f["sensitivity"][method].keys()):
                g = f["sensitivity"][method][metric]
                r = {"method": method, "metric": metric, "keys": [_text(k) for k in g["keys"][()]],
                     "variants": [_text(v) for v in g["variants"][()]], "attrs": _attrs(g)}
                for name in ("S", "S_low", "S_high", "ST", "ST_low", "ST_high", "r2", "p_value"):
                    if name in g:
                        r[name] = np.atleast_2d(g[name][()])
                used = "base_points" if method == "sobol" else "rows"
                r["used"] = g[used][()] if used in g else None
                r["left_out"] = g[used + "_left_out"][()] if used + "_left_out" in g else None
                results.append(r)
    return results


def runs_frame(path):
    """/runs as a pandas DataFrame, one row per file row (run, variant, status names, every column)."""
    return open(path, grid=False).to_dataframe()


def channels_dataset(names, units, long_names, columns, attrs=None):
    """A history as an xarray.Dataset: dimension time (from the channel `time`), one variable per channel."""
    import xarray as xr
    cols = dict(zip(names, columns))
    if "time" not in cols:
        raise ValueError("a history without a time channel")
    data = {}
    for nm, u, ln in zip(names, units, long_names):
        if nm == "time":
            continue
        data[nm] = ("time", cols[nm], {"units": u, "long_name": ln})
    i = names.index("time")
    coords = {"time": ("time", cols["time"], {"units": units[i], "long_name": long_names[i] or "time"})}
    return xr.Dataset(data, coords=coords, attrs=attrs or {})


def history(path, run=None, variant=None):
    """A stored history as an xarray.Dataset (dimension time, every channel with units and long_name).

    For a campaign or search file: the history of (run, variant), the variant by name or index (may be
    left out when the file flies one). For a run file of `ftcmc simulate`: its /timeseries (run and
    variant not needed). KeyError if the file keeps no history of that run (`ftcmc replay` flies any).
    """
    with _h5(path) as f:
        root = _attrs(f)
        if "timeseries" not in f:
            raise KeyError(f"{path} keeps no history (no /timeseries)")
        t = f["timeseries"]
        if "index_run" not in t:  # a run file: one history, a dataset per channel
            names = [k for k, d in t.items() if hasattr(d, "shape") and len(d.shape) == 1]
            cols = [t[k][()].astype(float) for k in names]
            attrs = [_attrs(t[k]) for k in names]
            return channels_dataset(names, [a.get("units", "") for a in attrs], [a.get("long_name", "") for a in attrs], cols, root)
        runs = t["index_run"][()]
        vars_ = t["index_variant"][()]
        vnames = None
        if "summary" in f and "variants" in f["summary"]:
            vnames = {_text(v): i for i, v in enumerate(f["summary/variants"][()])}
        elif "runs" in f and "variant_name" in f["runs"]:
            vmap = dict(zip(f["runs"]["variant"][()].tolist(), _strings(f["runs"]["variant_name"])))
            vnames = {str(v): k for k, v in vmap.items()}
        if run is None:
            raise TypeError("history(path, run, variant): give the run of a campaign or search file")
        if variant is None:
            vs = sorted(set(vars_.tolist()))
            if len(vs) > 1:
                raise TypeError(f"{path} flies {len(vs)} variants: give the variant")
            vi = vs[0] if vs else 0
        elif isinstance(variant, str):
            if not vnames or variant not in vnames:
                raise KeyError(f"{path}: no variant {variant!r} (variants: {', '.join(sorted(vnames or {}))})")
            vi = vnames[variant]
        else:
            vi = int(variant)
        rows = np.nonzero((runs == int(run)) & (vars_ == vi))[0]
        if len(rows) == 0:
            kept = list(zip(runs.tolist(), vars_.tolist()))[:10]
            raise KeyError(f"{path} keeps no history of run {run}, variant {variant if variant is not None else vi} "
                           f"(kept: {kept}{', ...' if len(runs) > 10 else ''}); `ftcmc replay {path} --run {run}` flies it")
        r = int(rows[0])
        length = int(t["length"][r])
        names = [_text(x) for x in t["channel_names"][()]]
        units = [_text(x) for x in t["channel_units"][()]]
        cols, lnames = [], []
        for nm in names:
            d = t[nm]
            cols.append(d[r, :length].astype(np.float64))
            ln = _text(d.attrs.get("long_name", ""))
            lnames.append(ln.split(" (rows:")[0])
        attrs = dict(root)
        attrs.update({"run": int(run), "variant": vnames and {v: k for k, v in vnames.items()}.get(vi, str(vi)) or str(vi)})
        return channels_dataset(names, units, lnames, cols, attrs)

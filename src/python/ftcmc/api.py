"""The simulator from Python: simulate, Campaign (its box and evaluate), laws in Python, run_campaign."""
import hashlib
import inspect
import os
import warnings

import numpy as np

from . import _ftcmc
from .files import STATUS_NAMES, channels_dataset

# What a law's step receives, in order (t_s, dt_s, then the measurements and the reference: the
# signals of an FMU law, docs/controller.md), and what it returns: the first 3, 4 or all 13 of OUTPUTS.
INPUTS = ("t_s", "dt_s") + tuple(s[0] for s in _ftcmc.law_inputs())
OUTPUTS = tuple(s[0] for s in _ftcmc.law_outputs())
# What a law is given when a run builds it (the trim point, the limits, G = M_delta(trim)^-1 I).
CONTEXT = tuple(s[0][len("ftcmc_"):] for s in _ftcmc.law_context() if not s[0].startswith("ftcmc_G_")) + ("G",)
# The metrics of a run: name -> (units, long_name), in /runs order.
METRICS = {name: (units, long_name) for name, units, long_name in _ftcmc.metric_schema()}
_METRIC_NAMES = tuple(METRICS)


def _sets(set_):
    """{"key": value} (or [(key, value)]) as the CLI's --set key=value, values as the CLI would read them."""
    if set_ is None:
        return []
    items = set_.items() if isinstance(set_, dict) else set_
    out = []
    for k, v in items:
        if not isinstance(k, str):
            raise TypeError(f"set: a key must be a str, not {type(k).__name__}")
        if isinstance(v, bool):
            v = "true" if v else "false"
        elif isinstance(v, (list, tuple)):
            v = ", ".join(str(x) for x in v)
        elif isinstance(v, (float, np.floating)):
            if not np.isfinite(v):
                raise ValueError(f"set: {k} = {v}: a value must be finite")
            v = repr(float(v))  # the shortest text that reads back as the same double
        out.append((k, str(v)))
    return out


def _exists_or_name(name):
    """FileNotFoundError for a path (it has a / or ends in .ini) that is not there; a shipped name is found later."""
    if not isinstance(name, (str, os.PathLike)):
        raise TypeError(f"a scenario or campaign is a name or a path, not {type(name).__name__}")
    name = os.fspath(name)
    if ("/" in name or name.endswith(".ini")) and not os.path.exists(name):
        raise FileNotFoundError(f"{name}: no such file")
    return name


class Run:
    """One simulated scenario: status (a name), reason, metrics {name: value}, units {name: units},
    history (xarray.Dataset, dimension time; None with history=False), warnings (model-validity
    lines, as the CLI prints them), provenance (what the law loaded)."""

    def __init__(self, d):
        self.scenario = d.get("scenario", "")
        self.variant = d["variant"]
        self.status = d["status"]
        self.reason = d["reason"]
        self.t_end = d["t_end"]
        self.t_fail = d["t_fail"]
        self.metrics = dict(d["metrics"])
        self.units = {k: METRICS[k][0] for k in self.metrics}
        self.long_names = {k: METRICS[k][1] for k in self.metrics}
        self.warnings = list(d.get("warnings", ()))
        self.provenance = dict(d.get("provenance", {}))
        ch = d["channels"]
        self.history = None
        if ch:
            self.history = channels_dataset([c[0] for c in ch], [c[1] for c in ch], [c[2] for c in ch], d["columns"],
                                            {"scenario": self.scenario, "variant": self.variant, "status": self.status,
                                             "scenario_text": d.get("scenario_text", "")})

    @property
    def failed(self):
        return self.status not in ("ok", "invalid_input")

    def __repr__(self):
        why = f" - {self.reason}" if self.reason else ""
        return f"<ftcmc.Run {self.variant} on {self.scenario}: {self.status}{why}, safety_margin {self.metrics['safety_margin']:.4g}>"


def simulate(scenario, variant=None, set=None, seed=None, history=True):  # noqa: A002 (the CLI's --set)
    """Flies one scenario (a shipped name such as "paper", or a path) as `ftcmc simulate` does, and
    returns a Run. variant: the law (controller.variant); seed: the noise seed (seeds.seed); set:
    {key: value} as --set. Bad input raises ftcmc.InputError (a ValueError) with the CLI's message."""
    sets = _sets(set)
    if variant is not None:
        sets.append(("controller.variant", str(variant)))
    if seed is not None:
        sets.append(("seeds.seed", str(int(seed))))
    return Run(_ftcmc.simulate(_exists_or_name(scenario), sets, bool(history)))


def _points(points, d, what="points"):
    """A float64 C-contiguous (n, d) array of points, or TypeError/ValueError for another shape or
    dtype (the values themselves are checked by the module, which names the key, file and line)."""
    a = np.asarray(points)
    if a.dtype == object or a.dtype.kind not in "fiu":
        raise TypeError(f"{what} must be real numbers, not dtype {a.dtype}")
    if a.ndim == 1 and d == 1:
        a = a.reshape(-1, 1)
    if a.ndim != 2 or a.shape[1] != d:
        raise ValueError(f"{what} must have shape (n, {d}) (one column per dispersed key), not {a.shape}")
    return np.ascontiguousarray(a, dtype=np.float64)


class Campaign:
    """A campaign file (a shipped name or a path) with set={key: value} overrides, as `ftcmc campaign`
    reads it: its dispersed keys (keys, dispersions, bounds), its variants and seed, and evaluate()."""

    def __init__(self, path_or_name, set=None):  # noqa: A002
        self._c = _ftcmc.Campaign(_exists_or_name(path_or_name), _sets(set))
        self.dispersions = self._c.dispersions
        self.keys = [d["key"] for d in self.dispersions]
        self.units = {d["key"]: d["units"] for d in self.dispersions}
        self.path = self._c.path
        self.text = self._c.text
        self.variants = list(self._c.variants)
        self.seed = self._c.seed
        self.runs = self._c.runs
        self._next_stream = 0

    @property
    def dim(self):
        return len(self.keys)

    def bounds(self):
        """Per key, (lower, upper) of its values: a bounded support's ends, a normal's 1e-6 and 1 - 1e-6
        quantiles (what falsify searches), a choice's smallest and largest value (a continuous
        optimiser over a choice key should work in space="u", where every coordinate is a value)."""
        lo, hi, lo6, hi6 = self.values(np.array([[0.0], [1.0 - 2.0 ** -53], [1e-6], [1 - 1e-6]]) * np.ones(self.dim))
        for j, d in enumerate(self.dispersions):
            if d["kind"] == "choice":
                values = d["params"] if d["numeric"] else range(len(d["choices"]))
                lo[j], hi[j] = min(values), max(values)
            if d["kind"] == "normal":
                lo[j], hi[j] = lo6[j], hi6[j]
            elif d["kind"] in ("uniform", "loguniform"):
                lo[j], hi[j] = d["params"][0], d["params"][1]
            elif d["kind"] == "truncnormal":
                lo[j], hi[j] = d["params"][2], d["params"][3]
        return list(zip(lo.tolist(), hi.tolist()))

    def values(self, u):
        """Values (n, d) of design coordinates u in [0, 1) (each key's inverse CDF, as a run draws them;
        a word choice's value is its index)."""
        return self._c.values(_points(u, self.dim, "u"))

    def coordinates(self, values):
        """Design coordinates u (n, d) of values: the inverse of values(); ValueError outside the box."""
        return self._c.coordinates(_points(values, self.dim, "values"))

    def sample(self, n, seed=0):
        """n points drawn from the campaign's distributions (values), by numpy's generator of `seed`."""
        rng = np.random.default_rng(seed)
        return self.values(rng.integers(1, 2 ** 53, size=(int(n), self.dim)) / 2.0 ** 53)  # u in (0, 1)

    def design(self, n=None, first=0):
        """The campaign's own design coordinates u of runs [first, first + n) (all runs by default):
        evaluate(c.design(), space="u", noise=0) flies the campaign's rows."""
        n = self.runs - first if n is None else n
        return self._c.design(int(first), int(n))

    def replay(self, run, variant=None):
        """Run `run` of the campaign for `variant` (the first by default), flown as the campaign flies it
        (its design point and noise; the same bits as its /runs row), with its whole history at the
        control rate: `ftcmc replay` in Python, for the Python laws too. Returns a Run."""
        variant = self.variants[0] if variant is None else str(variant)
        d = self._c.replay(int(run), variant)
        d["variant"] = variant
        d["scenario"] = self.path
        return Run(d)

    def _coords(self, points, space):
        if space == "value":
            return self._c.coordinates(_points(points, self.dim))
        if space == "u":
            return _points(points, self.dim)
        if space == "normal":
            return self._c.from_normal(_points(points, self.dim))
        raise ValueError(f"space={space!r}: one of 'value', 'u', 'normal'")

    def evaluate(self, points, variant=None, outputs=("safety_margin",), space="value", noise=0, threads=0, full=False):
        """Flies each point (one row per point, one column per key of self.keys) with `variant` (the
        campaign's first by default) on `threads` worker threads (0: every core), the GIL released.

        space: "value" (the keys' values, in self.units), "u" (design coordinates in [0, 1), as the
        campaign's design draws them) or "normal" (standard-normal coordinates z, u = Phi(z), as
        `ftcmc rare` maps them).
        noise: where each point's sensor noise and gusts come from, with the campaign's seed:
          an int k (default 0): point i flies the noise of stream k + i, as run k + i of the campaign
            and evaluation k + i of `ftcmc falsify`/`rare` do (so c.evaluate(c.design(), space="u")
            gives the campaign's rows bit for bit);
          ("fixed", k): every point flies the noise of stream k (common random numbers: outputs that
            differ only by the point);
          "fresh": streams this Campaign object has not used yet (the noise drawn anew, as a Monte
            Carlo estimator needs across calls);
          an integer array, one stream per point (a Saltelli design's rows share their base point's).
        outputs: metric names (ftcmc.METRICS); a str gives a 1-D result. Returns an array (n, len(outputs)),
        or with full=True an xarray.Dataset of every metric, the status names and reasons, and the points.
        Runs that were not flown (invalid_input: a draw the scenario refuses) are NaN, with a warning.
        """
        variant = self.variants[0] if variant is None else variant
        if not isinstance(variant, str):
            raise TypeError(f"variant must be a law's name (str), not {type(variant).__name__}")
        laws = [law["name"] for law in _ftcmc.controllers()]
        if variant not in laws:
            raise _ftcmc.InputError(f"{self.path}: variant '{variant}' is not a registered control law ({', '.join(laws)})")
        single = isinstance(outputs, str)
        outs = [outputs] if single else list(outputs)
        for o in outs:
            if o not in METRICS:
                raise KeyError(f"{o!r} is not a metric ({', '.join(_METRIC_NAMES)})")
        if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or not 0 <= threads <= 1024:
            raise ValueError(f"threads={threads!r}: an int in 0 .. 1024 (0: every core)")
        u = self._coords(points, space)
        streams = self._streams(noise, len(u))
        m, status, reasons = self._c.evaluate(u, str(variant), streams, int(threads))
        bad = status == STATUS_NAMES.index("invalid_input")
        if bad.any():
            i = int(np.argmax(bad))
            warnings.warn(f"{int(bad.sum())} of {len(u)} points were not flown (invalid_input, NaN); point {i}: {reasons[i]}",
                          RuntimeWarning, stacklevel=2)
        law = np.array([r.startswith("Python law '") for r in reasons], dtype=bool)
        if law.any():  # the law's own error, not a failure of the flight: say so, never a silent margin
            i = int(np.argmax(law))
            warnings.warn(f"{int(law.sum())} of {len(u)} points ended by an error of the Python law (solver_failure); "
                          f"point {i}: {reasons[i]}", RuntimeWarning, stacklevel=2)
        if full:
            return self._dataset(u, m, status, reasons, variant, streams)
        idx = [_METRIC_NAMES.index(o) for o in outs]
        y = m[:, idx]
        return y[:, 0] if single else y

    def _streams(self, noise, n):
        """The noise stream of each point (int64, n)."""
        if isinstance(noise, str):
            if noise != "fresh":
                raise ValueError(f"noise={noise!r}: an int k, ('fixed', k), 'fresh' or an array of streams")
            first = self._next_stream
            self._next_stream += n
            return np.arange(first, first + n, dtype=np.int64)
        if isinstance(noise, tuple) and len(noise) == 2 and noise[0] == "fixed":
            k = self._stream(noise[1])
            return np.full(n, k, dtype=np.int64)
        if isinstance(noise, (int, np.integer)) and not isinstance(noise, bool):
            k = self._stream(noise)
            self._next_stream = max(self._next_stream, k + n)
            return np.arange(k, k + n, dtype=np.int64)
        a = np.asarray(noise)
        if a.dtype.kind not in "iu" or a.shape != (n,):
            raise ValueError(f"noise: an int k, ('fixed', k), 'fresh' or an integer array of {n} streams (one per point), not {noise!r:.60}")
        if n and (a.min() < 0 or a.max() > 2 ** 32 - 1):
            raise ValueError("noise: streams must be in 0 .. 2^32 - 1")
        self._next_stream = max(self._next_stream, int(a.max()) + 1 if n else 0)
        return np.ascontiguousarray(a, dtype=np.int64)

    @staticmethod
    def _stream(k):
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 0 <= int(k) <= 2 ** 32 - 1:
            raise ValueError(f"noise: stream {k!r} is not an int in 0 .. 2^32 - 1")
        return int(k)

    def _dataset(self, u, m, status, reasons, variant, streams):
        import xarray as xr
        n = len(u)
        v = self._c.values(u)
        data = {name: (("point",), m[:, j], {"units": METRICS[name][0], "long_name": METRICS[name][1]}) for j, name in enumerate(_METRIC_NAMES)}
        data["status"] = (("point",), np.array([STATUS_NAMES[s] for s in status], dtype=object), {"long_name": "run status"})
        data["status_code"] = (("point",), status, {"long_name": "run status code", "units": "1"})
        data["reason"] = (("point",), np.array(reasons, dtype=object), {"long_name": "why the run ended early"})
        data["stream"] = (("point",), streams, {"long_name": "noise and gust stream (with the campaign seed)", "units": "1"})
        for j, k in enumerate(self.keys):
            data[k] = (("point",), v[:, j], {"units": self.units[k], "long_name": "dispersed: " + self.dispersions[j]["text"]})
            data[f"u({k})"] = (("point",), u[:, j], {"units": "1", "long_name": f"design coordinate of {k}"})
        return xr.Dataset(data, coords={"point": np.arange(n)}, attrs={"campaign": self.path, "variant": variant, "seed": self.seed})

    def __repr__(self):
        if not hasattr(self, "path"):
            return "<ftcmc.Campaign (not read)>"
        return f"<ftcmc.Campaign {self.path}: {self.dim} keys, variants {', '.join(self.variants)}, seed {self.seed}>"


class Law:
    """A control law in Python. Subclass it, define step, register it:

        class Mine(ftcmc.Law):
            settings = {"kp": 4.0, "kd": 2.0}       # keys mine.kp, mine.kd: a scenario sets them, a campaign disperses them
            units = {"kp": "1/s^2", "kd": "1/s"}
            def __init__(self, context, settings):   # once per run
                super().__init__(context, settings)
                self.G = context["G"]
            def step(self, x):                       # each control period: x[i] is ftcmc.INPUTS[i]
                ...
                return np.array([de, da, dr])        # ftcmc.OUTPUTS[:3], [:4] (with throttle) or all 13
        ftcmc.register_law("mine", Mine)

    step receives one float64 array, reused from call to call (copy it to keep it). Without a throttle
    output, ftcmc's airspeed hold flies the throttle ([airspeed] keys). An exception in step ends that
    run as solver_failure with the exception as its reason; the campaign goes on.
    """
    settings = {}
    units = {}
    summary = ""
    fault_estimates = False
    gyro_estimates = False

    def __init__(self, context, settings):
        self.context = context
        self.settings = settings

    def step(self, x):
        raise NotImplementedError(f"{type(self).__name__}.step")


def _origin(cls):
    name = f"{cls.__module__}.{cls.__qualname__}"
    try:
        src = inspect.getsource(cls)
        return f"{name} (source SHA-256 {hashlib.sha256(src.encode()).hexdigest()})"
    except (OSError, TypeError):
        return f"{name} (source not found)"


def register_law(name, cls):
    """Registers the Law subclass `cls` as the law `name` (a-z, 0-9, _): it flies in simulate, evaluate
    and run_campaign beside the shipped laws (variant=name, campaign.variants = name, ...). Registering
    a name again replaces that Python law (a notebook cell run twice)."""
    if not (isinstance(cls, type) and issubclass(cls, Law)):
        raise TypeError(f"register_law({name!r}, ...): give a subclass of ftcmc.Law, not {cls!r}")
    if cls.step is Law.step:
        raise TypeError(f"{cls.__name__} defines no step")
    settings = []
    for k, v in dict(cls.settings).items():
        if not isinstance(k, str) or not k.replace("_", "a").isalnum() or not k.islower():
            raise ValueError(f"{cls.__name__}.settings: {k!r} is not a key name (a-z, 0-9, _)")
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v):
            raise ValueError(f"{cls.__name__}.settings[{k!r}] = {v!r}: a setting's default is a finite number")
        settings.append((k, float(v)))
    units = {str(k): str(v) for k, v in dict(cls.units).items()}
    for k in units:
        if k not in cls.settings:
            raise ValueError(f"{cls.__name__}.units: {k!r} is not one of its settings")
    _ftcmc.register_law(str(name), cls, settings, units, str(cls.summary or cls.__doc__ or "").strip().split("\n")[0],
                        bool(cls.fault_estimates), bool(cls.gyro_estimates), _origin(cls))


def controllers():
    """The registered laws: name, summary, whether they estimate faults, whether they are Python laws."""
    return list(_ftcmc.controllers())


def run_campaign(campaign, out, set=None, runs=None, seed=None, threads=0, resume=False, force=False, quiet=True, shard=None):  # noqa: A002
    """Runs a campaign to its HDF5 file as `ftcmc campaign` does (the same code: journal, resume,
    validity warnings, summary), the Python laws registered in this process among its variants.
    Ctrl-C stops it with the completed runs kept (resume=True continues) and raises KeyboardInterrupt.
    Returns `out` as given (with a shard, the CLI puts the shard's index in place of {shard});
    ftcmc.open(path) reads it."""
    args = [_exists_or_name(campaign), "--out", os.fspath(out), "--threads", str(int(threads))]
    for k, v in _sets(set):
        args += ["--set", f"{k}={v}"]
    if runs is not None:
        args += ["--runs", str(int(runs))]
    if seed is not None:
        args += ["--seed", str(int(seed))]
    if shard is not None:
        args += ["--shard", str(shard)]
    if resume:
        args.append("--resume")
    if force:
        args.append("--force")
    if quiet:
        args.append("--quiet")
    _ftcmc.run_campaign(args)
    return os.fspath(out)

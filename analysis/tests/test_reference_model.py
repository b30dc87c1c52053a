"""ftcmc's plant against an independent implementation of the book's equations (reference_model.py):
forces, moments and derivatives at random states to 1e-6 relative, and 10-s doublet trajectories
to 1e-4."""
import json
import math
import os
import subprocess
import tempfile
import unittest

import numpy as np

from tests import reference_model as ref

CLI = os.environ.get("FTCMC_CLI", "ftcmc")
DATA = os.environ.get("FTCMC_DATA_DIR", "")
SETS = ("aerosonde", "aerosonde_mavsim")
REL_POINT = 1e-6      # the required agreement for forces, moments and derivatives
REL_TRAJECTORY = 1e-4 # the required agreement for 10-s doublets


def ftcmc(*args):
    return subprocess.run([CLI, *args], capture_output=True, text=True, check=True).stdout


def rel_err(got, want):
    got, want = np.asarray(got, float), np.asarray(want, float)
    return np.max(np.abs(got - want) / np.maximum(1.0, np.abs(want)))


class PointChecks(unittest.TestCase):
    def test_random_states(self):
        rng = np.random.default_rng(20261212)
        names = ["pn", "pe", "pd", "u", "v", "w", "phi", "theta", "psi", "p", "q", "r"]
        for name in SETS:
            P = ref.load_aircraft(os.path.join(DATA, "aircraft", name + ".ini"))
            worst = 0.0
            for _ in range(25):
                x = [rng.uniform(-50, 50), rng.uniform(-50, 50), rng.uniform(-200, -20),
                     rng.uniform(12, 35), rng.uniform(-4, 4), rng.uniform(-5, 8),
                     rng.uniform(-1.2, 1.2), rng.uniform(-1.0, 1.0), rng.uniform(-3, 3),
                     rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)]
                d = [rng.uniform(-0.4, 0.4), rng.uniform(-0.4, 0.4), rng.uniform(-0.4, 0.4), rng.uniform(0, 1)]
                out = json.loads(ftcmc("eval", "--aircraft", name, "--json",
                                       "--state", ",".join(repr(v) for v in x),
                                       "--controls", ",".join(repr(v) for v in d)))
                F, M, air = ref.forces_moments(P, np.array(x), d)
                xd = ref.derivatives(P, np.array(x), F, M)
                worst = max(worst, rel_err(out["forces"], F), rel_err(out["moments"], M),
                            rel_err([out["airdata"][k] for k in ("Va", "alpha", "beta")], air),
                            rel_err([out["derivatives"][k] for k in names], xd))
            self.assertLess(worst, REL_POINT, name)

    def test_post_stall_and_high_alpha(self):
        # The sigma blend and flat-plate lift, on both sides of stall.
        for name in SETS:
            P = ref.load_aircraft(os.path.join(DATA, "aircraft", name + ".ini"))
            for alpha in (-0.8, -0.47, 0.3, 0.47, 0.6, 1.2):
                x = [0, 0, -100, 20 * math.cos(alpha), 0.5, 20 * math.sin(alpha), 0.1, 0.2, 0, 0.1, -0.1, 0.05]
                d = [-0.1, 0.05, -0.02, 0.7]
                out = json.loads(ftcmc("eval", "--aircraft", name, "--json", "--state", ",".join(map(repr, x)),
                                       "--controls", ",".join(map(repr, d))))
                F, M, _ = ref.forces_moments(P, np.array(x), d)
                self.assertLess(max(rel_err(out["forces"], F), rel_err(out["moments"], M)), REL_POINT, (name, alpha))


class TrajectoryChecks(unittest.TestCase):
    def test_doublet_trajectories(self):
        doublet = os.path.join(DATA, "inputs", "doublet.csv")
        cols = ["pn", "pe", "pd", "u", "v", "w", "phi", "theta", "psi", "p", "q", "r"]
        for name in SETS:
            P = ref.load_aircraft(os.path.join(DATA, "aircraft", name + ".ini"))
            with tempfile.TemporaryDirectory() as tmp:
                csv = os.path.join(tmp, "run.csv")
                ftcmc("simulate", "--aircraft", name, "--trim-airspeed", "25", "--relative-inputs", "--inputs", doublet,
                      "--duration", "10", "--out", os.path.join(tmp, "run.h5"), "--csv", csv)
                data = np.genfromtxt(csv, delimiter=",", names=True)
            X = np.column_stack([data[c] for c in cols])
            U = np.column_stack([data[c] for c in ("delta_e", "delta_a", "delta_r", "delta_t")])
            t = data["time"]
            x = X[0].copy()
            worst = 0.0
            for k in range(len(t) - 1):
                x = ref.rk4(P, x, U[k], t[k + 1] - t[k])
                worst = max(worst, rel_err(X[k + 1], x))
            self.assertGreater(np.ptp(X[:, 7]), 0.05, "the doublet must excite the aircraft")
            self.assertLess(worst, REL_TRAJECTORY, name)


if __name__ == "__main__":
    unittest.main()

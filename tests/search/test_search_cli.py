"""ftcmc falsify and ftcmc rare end to end: a counterexample is found and replays bit-identically; every
row of a search file replays; the files are the same for any thread count and after a kill -9 and
--resume (h5diff, provenance and wall time left out); the /falsify and /rare groups agree with the
/runs rows; refused input exits 2 and writes nothing. Run with Debian's python3 (h5py, numpy):
FTCMC_CLI is the binary under test."""
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import unittest

import h5py
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from ftcmc_files import CLI, ftcmc, same_file  # noqa: E402

# The hard box with small levels: 3 levels of 100 samples (about 300 simulations) reach p_f ~ 1e-2.
RARE = ("rare", "falsify_hard", "--variant", "ndi_rbf_ndo", "--method", "subset", "--samples-per-level", "100", "--max-levels", "4",
        "--seed", "3")
# The same without a method: the default (ce), or the one a case names.
RARE_ANY = ("rare", "falsify_hard", "--variant", "ndi_rbf_ndo", "--samples-per-level", "100", "--max-levels", "4", "--seed", "3")
# Cross-entropy IS on the same box: stages of 100 and a final sample of 100.
RARE_CE = ("rare", "falsify_hard", "--variant", "ndi_rbf_ndo", "--method", "ce", "--samples-per-level", "100", "--max-levels", "4",
           "--final-samples", "100", "--seed", "3")
# Importance sampling around a falsify file's failure, a final sample of 100.
RARE_IS = ("rare", "falsify_hard", "--variant", "ndi_rbf_ndo", "--method", "is", "--final-samples", "100", "--seed", "3")
# A margin smoke cannot push to 0 in a few runs, so the search spends its whole budget; no histories,
# so that every journal record has about the same size (~600 bytes).
FALSIFY_FULL = ("falsify", "smoke", "--variant", "ndi_rbf_ndo", "--margin", "margin_altitude", "--budget", "24", "--seed", "5",
                "--set", "output.histories=none")


def kill_when_journal_has(cmd, journal, min_bytes, timeout=120):
    """Starts cmd, kills it with SIGKILL once its journal holds min_bytes; returns whether it did."""
    p = subprocess.Popen([CLI, *cmd], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    t0 = time.time()
    try:
        while time.time() - t0 < timeout and p.poll() is None:
            if os.path.exists(journal) and os.path.getsize(journal) >= min_bytes:
                p.send_signal(signal.SIGKILL)
                p.wait()
                return True
            time.sleep(0.01)
        return False
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()


class Search(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="ftcmc-search-")

    def tearDown(self):
        shutil.rmtree(self.dir)

    def path(self, name):
        return os.path.join(self.dir, name)

    def assert_refused(self, cases, command, out):
        """Each (extra args, key) is exit 2 naming the key, with no output and no journal left."""
        for extra, key in cases:
            code, text = ftcmc(*command, *extra, "--out", out)
            self.assertEqual(code, 2, f"{extra}: {text}")
            self.assertIn(key, text)
            self.assertFalse(os.path.exists(out), extra)
            self.assertFalse(os.path.exists(out + ".journal"), extra)

    def replays(self, out, run, variant):
        code, text = ftcmc("replay", out, "--run", str(run), "--variant", variant, "--out", self.path(f"replay{run}.h5"))
        self.assertEqual(code, 0, text)
        self.assertIn("bit-identical", text)

    # falsify

    def test_falsify_finds_a_counterexample_that_replays(self):
        out = self.path("f.h5")
        code, text = ftcmc("falsify", "smoke", "--variant", "ndi", "--budget", "40", "--out", out, "--json", "--quiet")
        self.assertEqual(code, 0, text)
        r = json.loads(text)
        self.assertTrue(r["falsified"])
        self.assertLessEqual(r["best_margin"], 0)
        with h5py.File(out) as f:
            n = len(f["runs/run"])
            self.assertEqual(n, r["simulations"])
            self.assertEqual(f["falsify"].attrs["falsified"], 1)
            self.assertEqual(f["falsify"].attrs["best_run"], r["best_run"])
            margin = f["runs/safety_margin"][()]
            trace = f["falsify/trace_margin"][()]
            np.testing.assert_array_equal(margin, trace)
            # It stops at the first counterexample: only the last row fails.
            self.assertLessEqual(margin[-1], 0)
            self.assertTrue(np.all(margin[:-1] > 0))
            self.assertEqual(r["best_run"], n - 1)
            self.assertNotEqual(f["runs/status"][n - 1], 0)
        self.assertIn(f"ftcmc replay {out} --run {r['best_run']} --variant ndi", r["replay"])
        self.replays(out, r["best_run"], "ndi")

    def test_falsify_over_fault_modes_names_the_worst_case_modes_by_word(self):
        # The mode is a categorical coordinate of the box: the worst case's mode is its word, the
        # row's index into the column's enum, and its inactive parameters are null (NaN in /runs).
        out = self.path("fm.h5")
        code, text = ftcmc("falsify", "fault_modes", "--variant", "indi_ndo", "--budget", "12", "--out", out, "--json", "--quiet")
        self.assertEqual(code, 0, text)
        r = json.loads(text)
        with h5py.File(out) as f:
            for surface in ("elevator", "aileron", "rudder"):
                col = f[f"runs/faults.{surface}.mode"]
                enum = dict(item.split(":", 1) for item in col.attrs["enum"].decode().split(","))
                word = r["best_inputs"][f"faults.{surface}.mode"]
                self.assertEqual(word, enum[str(int(col[r["best_run"]]))])
                if word != "loe":
                    self.assertIn(f"faults.{surface}.loe", r["best_inputs"])
                    self.assertIsNone(r["best_inputs"][f"faults.{surface}.loe"], surface)
        self.replays(out, r["best_run"], "indi_ndo")

    def test_falsify_method_comparison_runs_for_every_method(self):
        for method in ("lhs-cobyla", "lhs-bobyqa", "lhs-sbplx", "crs2", "direct-l", "isres", "random"):
            out = self.path(f"{method}.h5")
            code, text = ftcmc(*FALSIFY_FULL[:6], "--budget", "12", "--method", method, "--out", out, "--json", "--quiet")
            self.assertEqual(code, 0, method + ": " + text)
            r = json.loads(text)
            with h5py.File(out) as f:
                self.assertEqual(f["falsify"].attrs["method"].decode() if isinstance(f["falsify"].attrs["method"], bytes)
                                 else f["falsify"].attrs["method"], method)
                m = f["runs/margin_altitude"][()]
                self.assertEqual(len(m), r["simulations"])
                self.assertEqual(r["best_margin"], np.nanmin(m))
                self.assertEqual(r["best_run"], int(np.nanargmin(m)))
                # Not falsified: the whole budget was spent.
                self.assertFalse(r["falsified"], method)
                self.assertEqual(r["simulations"], 12, method)
                # Every point's coordinates lie in [0, 1) and are those of the value applied.
                u = f["runs/u(faults.elevator.loe)"][()]
                self.assertTrue(np.all((u >= 0) & (u < 1)), method)
                np.testing.assert_allclose(f["runs/faults.elevator.loe"][()], 0.8 * u, rtol=1e-12, atol=1e-15)

    def test_falsify_is_the_same_for_any_thread_count(self):
        a, b = self.path("t1.h5"), self.path("t2.h5")
        for out, threads in ((a, "1"), (b, "2")):
            code, text = ftcmc(*FALSIFY_FULL, "--threads", threads, "--out", out, "--quiet")
            self.assertEqual(code, 0, text)
        with h5py.File(a) as f:
            self.assertEqual(len(f["runs/run"]), 24)
        same_file(self, a, b, self.dir)
        self.replays(a, 17, "ndi_rbf_ndo")

    def test_falsify_cut_at_the_first_counterexample_is_the_same_for_any_thread_count(self):
        # Random search on smoke for ndi fails within a few draws: a batch as wide as the threads is cut
        # after its first counterexample, so the file must not depend on the width.
        outs = []
        for threads in ("1", "2", "3"):
            out = self.path(f"cut{threads}.h5")
            code, text = ftcmc("falsify", "smoke", "--variant", "ndi", "--method", "random", "--budget", "40", "--seed", "2",
                               "--threads", threads, "--out", out, "--json", "--quiet")
            self.assertEqual(code, 0, text)
            self.assertTrue(json.loads(text)["falsified"])
            outs.append(out)
        with h5py.File(outs[0]) as f:
            m = f["runs/safety_margin"][()]
            self.assertLessEqual(m[-1], 0)
            self.assertTrue(np.all(m[:-1] > 0))
        for other in outs[1:]:
            same_file(self, outs[0], other, self.dir)

    def test_falsify_resumes_after_kill(self):
        ref, out = self.path("ref.h5"), self.path("k.h5")
        code, text = ftcmc(*FALSIFY_FULL, "--out", ref, "--quiet")
        self.assertEqual(code, 0, text)
        # The start batch is 6 records (budget / 4); ~15 records of ~600 bytes puts the kill in the local phase.
        self.assertTrue(kill_when_journal_has((*FALSIFY_FULL, "--out", out, "--quiet"), out + ".journal", 9000))
        self.assertFalse(os.path.exists(out))
        code, text = ftcmc(*FALSIFY_FULL, "--out", out, "--quiet")
        self.assertEqual(code, 2, text)  # the journal is there: a fresh run is refused
        code, text = ftcmc(*FALSIFY_FULL, "--out", out, "--resume", "--quiet")
        self.assertEqual(code, 0, text)
        same_file(self, ref, out, self.dir)

    def test_falsify_refuses_bad_input_and_writes_nothing(self):
        out = self.path("bad.h5")
        cases = [
            (("--variant", "pid"), "--variant"),
            (("--variant", "ndi", "--margin", "att_rms_phi"), "--margin"),
            (("--variant", "ndi", "--method", "newton"), "--method"),
            (("--variant", "ndi", "--budget", "0"), "--budget"),
            (("--variant", "ndi", "--set", "faults.elevator.loe=uniform(0, 2)"), "faults.elevator.loe"),
        ]
        self.assert_refused(cases, ("falsify", "smoke"), out)
        code, text = ftcmc("falsify", "smoke", "--variant", "ndi", "--budget", "2", "--out", out, "--quiet")
        self.assertEqual(code, 0, text)
        code, text = ftcmc("falsify", "smoke", "--variant", "ndi", "--budget", "2", "--out", out, "--quiet")
        self.assertEqual(code, 2, text)
        self.assertIn("--force", text)
        # A search file is no campaign shard.
        code, text = ftcmc("merge", "--out", self.path("m.h5"), out)
        self.assertEqual(code, 2, text)
        self.assertIn("search", text)

    # rare

    def test_rare_estimate_agrees_with_its_rows_and_every_level_replays(self):
        out = self.path("r.h5")
        code, text = ftcmc(*RARE, "--out", out, "--json", "--quiet")
        self.assertEqual(code, 0, text)
        r = json.loads(text)
        with h5py.File(out) as f:
            g = f["rare"]
            self.assertEqual(g.attrs["pf"], r["pf"])
            cp = g["conditional_probability"][()]
            thr = g["threshold"][()]
            self.assertEqual(len(cp), len(r["thresholds"]))
            self.assertGreaterEqual(len(cp), 2, "the hard box should need more than one level at N = 100")
            self.assertAlmostEqual(np.prod(cp), r["pf"], delta=1e-15)
            self.assertEqual(g.attrs["converged"], 1)
            self.assertEqual(thr[-1], 0)
            runs = {k: f["runs/" + k][()] for k in ("level", "chain", "step", "accepted", "safety_margin", "status", "run")}
            self.assertEqual(len(runs["run"]), r["simulations"])
            np.testing.assert_array_equal(runs["run"], np.arange(len(runs["run"])))
            n = 100
            self.assertTrue(np.all(runs["level"][:n] == 0))
            np.testing.assert_array_equal(runs["chain"][:n], np.arange(n))
            # Level 0's conditional probability is the fraction of its margins below the threshold.
            self.assertEqual(np.mean(runs["safety_margin"][:n] <= thr[0]), cp[0])
            # An accepted proposal of level j lies below level j-1's threshold; a rejected one above it.
            for j in range(1, len(cp)):
                sel = runs["level"] == j
                acc = runs["accepted"][sel] == 1
                m = runs["safety_margin"][sel]
                self.assertTrue(np.all(m[acc] <= thr[j - 1]))
                self.assertTrue(np.all(~(m[~acc] <= thr[j - 1])))
                self.assertEqual(g["level_evaluations"][j], np.count_nonzero(sel))
            # Failures counted at the last level are failures in /runs.
            last = len(cp) - 1
            fails = (runs["level"] == last) & (runs["safety_margin"] <= 0)
            self.assertTrue(np.all(runs["status"][fails] != 0))
            worst = int(np.nanargmin(runs["safety_margin"]))
            self.assertEqual(r["worst_run"], worst)
            deepest = int(np.flatnonzero(runs["level"] == last)[0])
        for run in (0, deepest, worst):
            self.replays(out, run, "ndi_rbf_ndo")

    def test_rare_noise_check_flies_the_passing_samples_nearest_the_boundary_again(self):
        for gusts, points in (("false", "20"), ("true", "2")):
            out = self.path(f"nc{gusts}.h5")
            code, text = ftcmc(*RARE, "--set", "wind.gusts=" + gusts, "--noise-check", points, "--noise-draws", "5", "--out", out, "--json",
                               "--quiet")
            self.assertEqual(code, 0, text)
            r = json.loads(text)
            with h5py.File(out) as f:
                g = f["rare"]
                runs = {k: f["runs/" + k][()] for k in ("level", "chain", "step", "accepted", "safety_margin", "status", "run")}
                coords = [k for k in f["runs"] if k.startswith("u(")]
                self.assertTrue(coords)
                estimate = runs["level"] >= 0
                check = runs["level"] == -1
                k = int(points)
                self.assertEqual(np.count_nonzero(check), k * 5)
                self.assertEqual(np.count_nonzero(estimate), g.attrs["evaluations"])
                self.assertEqual(len(runs["run"]), r["simulations"])
                # The checked runs are the passing samples of the estimate with the smallest margins.
                m = np.where(estimate & (runs["safety_margin"] > 0), runs["safety_margin"], np.inf)
                nearest = np.lexsort((runs["run"], m))[:k]
                np.testing.assert_array_equal(g["noise_check_runs"][()], nearest)
                failures = []
                for i, checked in enumerate(nearest):
                    rows = np.flatnonzero(check & (runs["chain"] == checked))
                    np.testing.assert_array_equal(runs["step"][rows], np.arange(1, 6))
                    self.assertTrue(np.all(runs["accepted"][rows] == 0))
                    for c in coords:  # the same point, flown under fresh noise
                        self.assertTrue(np.all(f["runs/" + c][rows] == f["runs/" + c][checked]))
                    failures.append(int(np.count_nonzero(runs["safety_margin"][rows] <= 0)))
                np.testing.assert_array_equal(g["noise_check_failures"][()], failures)
                flipped = sum(x > 0 for x in failures)
                self.assertEqual(g.attrs["noise_flipped"], flipped)
                self.assertEqual(r["noise_flipped"], flipped)
                self.assertEqual(g.attrs["cov_reliable"], int(flipped / k < 0.2))
                self.assertEqual(r["cov_reliable"], flipped / k < 0.2)
            if gusts == "true":
                # Seed 3 with gusts: the passing sample nearest the boundary (margin 0.098) fails under
                # 3 of its 5 fresh draws, so the stated CoV is flagged, and the text says what to use.
                self.assertFalse(r["cov_reliable"])
                code, text = ftcmc("summary", out)
                self.assertIn("stated CoV reliable under the noise (1), not (0), not checked (-1): 0", text)
        self.replays(out, int(np.flatnonzero(check)[0]), "ndi_rbf_ndo")
        # No check: the file says so (-1), the JSON has no verdict, and no row is at level -1.
        code, text = ftcmc(*RARE, "--noise-check", "0", "--out", self.path("nc0.h5"), "--json", "--quiet")
        self.assertEqual(code, 0, text)
        self.assertNotIn("cov_reliable", json.loads(text))
        with h5py.File(self.path("nc0.h5")) as f:
            self.assertEqual(f["rare"].attrs["cov_reliable"], -1)
            self.assertFalse(np.any(f["runs/level"][()] == -1))

    def test_rare_is_the_same_for_any_thread_count(self):
        a, b = self.path("t1.h5"), self.path("t2.h5")
        for out, threads in ((a, "1"), (b, "2")):
            code, text = ftcmc(*RARE, "--threads", threads, "--out", out, "--quiet")
            self.assertEqual(code, 0, text)
        same_file(self, a, b, self.dir)

    def test_rare_resumes_after_kills_and_an_interrupt(self):
        ref, out = self.path("ref.h5"), self.path("k.h5")
        code, text = ftcmc(*RARE, "--out", ref, "--quiet")
        self.assertEqual(code, 0, text)
        with h5py.File(ref) as f:
            n = len(f["runs/run"])
            self.assertGreaterEqual(int(f["runs/level"][()].max()), 2, "the kill inside level 1 needs a run of 3 levels")
        journal = out + ".journal"
        # 1. SIGINT: the batch in flight finishes and is journaled, then the run stops with exit 130 and
        #    says how many simulations the journal keeps. The handler is installed before the journal is
        #    created, so the signal is sent after the journal appears; one that lands before the first
        #    batch keeps none, and the run is started again with a longer delay.
        kept, delay = 0, 0.0
        while kept == 0:
            self.assertLess(delay, 60, "no SIGINT landed inside a batch")
            if os.path.exists(journal):
                os.remove(journal)  # the last attempt's, empty: the wait below must see the new one appear
            p = subprocess.Popen([CLI, *RARE, "--out", out], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
            t0 = time.time()
            while not os.path.exists(journal) and time.time() - t0 < 120 and p.poll() is None:
                time.sleep(0.002)
            time.sleep(delay)
            p.send_signal(signal.SIGINT)
            _, err = p.communicate(timeout=120)
            self.assertEqual(p.returncode, 130, err)
            kept = int(err.split("interrupted after ")[1].split()[0])
            delay = 2 * delay + 0.05
        self.assertLess(kept, n)
        per_record = os.path.getsize(journal) / kept
        # 2. kill -9 up to thirty records later, inside a level's chains (batches of 10), and never
        # past the end of the search however many the interrupt left to fly.
        self.assertTrue(kill_when_journal_has((*RARE, "--out", out, "--resume", "--quiet"), journal,
                                              os.path.getsize(journal) + min(30, (n - kept) // 2) * per_record))
        code, text = ftcmc(*RARE, "--out", out, "--resume")
        self.assertEqual(code, 0, text)
        self.assertFalse(os.path.exists(journal))
        same_file(self, ref, out, self.dir)
        with h5py.File(out) as f:
            self.assertEqual(len(f["runs/run"]), n)

    def test_rare_resumes_after_kill_inside_level_0(self):
        ref, out = self.path("ref.h5"), self.path("k0.h5")
        code, text = ftcmc(*RARE, "--out", ref, "--quiet")
        self.assertEqual(code, 0, text)
        # The journal holds its header only while level 0's batch flies.
        self.assertTrue(kill_when_journal_has((*RARE, "--out", out, "--quiet"), out + ".journal", 1))
        code, text = ftcmc(*RARE, "--out", out, "--resume", "--quiet")
        self.assertEqual(code, 0, text)
        same_file(self, ref, out, self.dir)

    def test_rare_ce_estimate_is_its_final_rows_weights_and_the_worst_replays(self):
        out = self.path("ce.h5")
        code, text = ftcmc(*RARE_CE, "--out", out, "--json", "--quiet")
        self.assertEqual(code, 0, text)
        r = json.loads(text)
        with h5py.File(out) as f:
            g = f["rare"]
            self.assertEqual(g.attrs["method"], b"ce")
            self.assertEqual(g.attrs["pf"], r["pf"])
            self.assertEqual(g.attrs["converged"], 1)
            thr = g["threshold"][()]
            self.assertEqual(thr[-1], 0)
            self.assertTrue(np.all(np.diff(thr) < 0), thr)
            runs = {k: f["runs/" + k][()] for k in ("stage", "final", "log_weight", "weight", "safety_margin", "status", "run")}
            n = len(runs["run"])
            self.assertEqual(n, r["simulations"])
            self.assertEqual(n, 100 * len(thr) + 100)
            final = runs["final"] == 1
            self.assertEqual(int(final.sum()), 100)
            self.assertTrue(np.all(final[-100:]))
            self.assertTrue(np.all(runs["stage"][final] == len(thr)))
            np.testing.assert_array_equal(runs["stage"][:n - 100], np.repeat(np.arange(len(thr)), 100))
            self.assertTrue(np.all(runs["log_weight"][:100] == 0))  # stage 0 is the standard normal itself
            np.testing.assert_allclose(runs["weight"], np.exp(runs["log_weight"]), rtol=1e-15)
            # p_f is the mean over the final rows of weight where the margin is <= 0: the same sum,
            # in row order, bit for bit.
            m, w = runs["safety_margin"][final], runs["weight"][final]
            total = 0.0
            for x in w[m <= 0]:
                total += float(x)
            self.assertEqual(total / 100, r["pf"])
            self.assertEqual(int(np.sum(m <= 0)), g.attrs["failures"])
            self.assertTrue(np.all(runs["status"][final][m <= 0] != 0))
            # Each stage's elite: its samples with margin <= its threshold.
            for j, t in enumerate(thr):
                self.assertEqual(int(np.sum(runs["safety_margin"][runs["stage"] == j] <= t)), g["elite"][j])
            self.assertEqual(g["density_mean"].shape, (len(g["density_weight"]), len(f.attrs["dispersed_keys"].split(b","))))
            worst = int(np.nanargmin(runs["safety_margin"]))
            self.assertEqual(r["worst_run"], worst)
        self.replays(out, worst, "ndi_rbf_ndo")
        self.replays(out, n - 1, "ndi_rbf_ndo")
        code, text = ftcmc("summary", out)
        self.assertEqual(code, 0, text)
        self.assertIn("cross-entropy", text)

    def test_rare_ce_is_the_same_for_any_thread_count_and_after_a_kill(self):
        a, b, k = self.path("c1.h5"), self.path("c2.h5"), self.path("ck.h5")
        for out, threads in ((a, "1"), (b, "2")):
            code, text = ftcmc(*RARE_CE, "--threads", threads, "--out", out, "--quiet")
            self.assertEqual(code, 0, text)
        same_file(self, a, b, self.dir)
        # kill -9 while stage 0 flies (the journal holds its header), again once the resumed run has
        # journaled some of its records, then --resume: the same file.
        with h5py.File(a) as f:
            n = len(f["runs/run"])
        journal = k + ".journal"
        self.assertTrue(kill_when_journal_has((*RARE_CE, "--out", k, "--quiet"), journal, 1))
        self.assertTrue(kill_when_journal_has((*RARE_CE, "--out", k, "--resume", "--quiet"), journal, os.path.getsize(journal) + 50000))
        code, text = ftcmc(*RARE_CE, "--out", k, "--resume", "--quiet")
        self.assertEqual(code, 0, text)
        self.assertFalse(os.path.exists(journal))
        same_file(self, a, k, self.dir)
        with h5py.File(k) as f:
            self.assertEqual(len(f["runs/run"]), n)

    def counterexample(self):
        """A falsify file of the hard box with one failing row (seed 1: found in 51 simulations)."""
        out = self.path("fal.h5")
        if not os.path.exists(out):
            code, text = ftcmc("falsify", "falsify_hard", "--variant", "ndi_rbf_ndo", "--budget", "300", "--seed", "1", "--out", out,
                               "--quiet")
            self.assertEqual(code, 0, text)
            self.assertIn("FALSIFIED", text)
        return out

    def test_rare_is_from_a_falsify_file_starts_at_its_failure_moved_to_the_boundary(self):
        from scipy.stats import norm
        fal = self.counterexample()
        out = self.path("is.h5")
        code, text = ftcmc(*RARE_IS, "--from", fal, "--out", out, "--json", "--quiet")
        self.assertEqual(code, 0, text)
        r = json.loads(text)
        with h5py.File(out) as f, h5py.File(fal) as g:
            rare = f["rare"]
            self.assertEqual(rare.attrs["method"], b"is" if isinstance(rare.attrs["method"], bytes) else "is")
            keys = f.attrs["dispersed_keys"]
            keys = (keys.decode() if isinstance(keys, bytes) else keys).split(",")
            stage, final = f["runs/stage"][()], f["runs/final"][()]
            weight, margin = f["runs/weight"][()], f["runs/safety_margin"][()]
            n_dp = int(rare.attrs["design_point_evaluations"])
            self.assertEqual(n_dp, r["design_point_evaluations"])
            self.assertGreater(n_dp, len(keys))  # the zero test, the bisection and the sphere search
            # The design-point search's rows come first, unweighted; then the final sample of 100.
            self.assertTrue(np.all(stage[:n_dp] == -1))
            self.assertTrue(np.all(np.isnan(weight[:n_dp])))
            self.assertTrue(np.all(final[n_dp:] == 1))
            self.assertEqual(len(stage), n_dp + 100)
            self.assertEqual(r["simulations"], n_dp + 100)
            fails = final == 1
            fails &= margin <= 0
            total = 0.0
            for x in weight[fails]:  # the same sum in row order, bit for bit (np.sum pairs its terms)
                total += float(x)
            self.assertEqual(rare.attrs["pf"], total / 100)
            # The start is the falsify file's failing row, in standard-normal space; the design point
            # is on the boundary much nearer the origin.
            gm = g["runs/safety_margin"][()]
            row = int(np.flatnonzero(gm <= 0)[0])
            u = np.array([g["runs/u(" + k + ")"][row] for k in keys])
            z = norm.ppf(np.clip(u, np.finfo(float).tiny, 1 - 2 ** -53))
            start = rare["from_points"][0]
            tail = np.abs(z) > 8  # a coordinate at the edge of its range (u = 0 or 1): the quantiles differ out there
            np.testing.assert_allclose(start[~tail], z[~tail], rtol=1e-9, atol=1e-9)
            np.testing.assert_array_equal(np.sign(start[tail]), np.sign(z[tail]))
            self.assertTrue(np.all(np.abs(start[tail]) > 8))
            dp = rare["design_points"][0]
            self.assertLess(np.linalg.norm(dp), 0.2 * np.linalg.norm(z))
            self.assertAlmostEqual(r["design_point_norms"][0], np.linalg.norm(dp), places=12)
        self.replays(out, 0, "ndi_rbf_ndo")
        self.replays(out, n_dp, "ndi_rbf_ndo")
        # ce from the same file: its stage 0 is drawn around the design point (weights other than 1).
        ce = self.path("cefrom.h5")
        code, text = ftcmc("rare", "falsify_hard", "--variant", "ndi_rbf_ndo", "--method", "ce", "--samples-per-level", "100",
                           "--max-levels", "2", "--final-samples", "100", "--seed", "3", "--from", fal, "--out", ce, "--quiet")
        self.assertEqual(code, 0, text)
        with h5py.File(ce) as f:
            stage, lw = f["runs/stage"][()], f["runs/log_weight"][()]
            n = int(f["rare"].attrs["design_point_evaluations"])
            self.assertEqual(n, n_dp)  # the same search from the same start and seed
            np.testing.assert_array_equal(stage[:n], -1)
            self.assertTrue(np.all(stage[n:n + 100] == 0))
            self.assertTrue(np.all(np.abs(lw[n:n + 100]) > 0))

    def test_rare_is_from_a_falsify_file_resumes_after_a_kill(self):
        fal = self.counterexample()
        ref, out = self.path("isref.h5"), self.path("isk.h5")
        code, text = ftcmc(*RARE_IS, "--from", fal, "--out", ref, "--quiet")
        self.assertEqual(code, 0, text)
        journal = out + ".journal"
        # Killed part way (20 kB of journal, records with histories), then resumed.
        self.assertTrue(kill_when_journal_has((*RARE_IS, "--from", fal, "--out", out, "--quiet"), journal, 20000))
        code, text = ftcmc(*RARE_IS, "--from", fal, "--out", out, "--resume", "--quiet")
        self.assertEqual(code, 0, text)
        same_file(self, ref, out, self.dir)
        code, text = ftcmc(*RARE_IS, "--from", fal, "--threads", "1", "--out", self.path("is1.h5"), "--quiet")
        self.assertEqual(code, 0, text)
        same_file(self, ref, self.path("is1.h5"), self.dir)

    def test_rare_from_refuses_another_box_and_the_wrong_method(self):
        fal = self.counterexample()
        out = self.path("bad.h5")
        for args, key in ((("rare", "falsify_hard", "--variant", "ndi_rbf_ndo", "--method", "subset", "--from", fal), "--from"),
                          (("rare", "falsify_hard", "--variant", "ndi_rbf_ndo", "--method", "is"), "--method"),  # no --from
                          ((*RARE_IS, "--from", fal, "--set", "dispersions.faults.elevator.loe=uniform(0, 0.5)"), "faults.elevator.loe"),
                          ((*RARE_IS, "--from", self.path("none.h5")), "none.h5"),
                          ((*RARE_IS, "--from", fal, "--p0", "0.2"), "--p0"),  # is flies no stage
                          ((*RARE_IS, "--from", fal, "--max-levels", "3"), "--max-levels"),
                          ((*RARE_IS, "--from", fal, "--samples-per-level", "300"), "--samples-per-level")):
            code, text = ftcmc(*args, "--out", out)
            self.assertEqual(code, 2, text)
            self.assertIn(key, text)
            self.assertFalse(os.path.exists(out))

    def test_rare_from_refuses_a_file_that_disperses_a_key_more(self):
        more = self.path("more.h5")
        code, text = ftcmc("falsify", "falsify_hard", "--variant", "ndi_rbf_ndo", "--budget", "6", "--seed", "1",
                           "--set", "dispersions.icing.transient=uniform(5, 10)", "--out", more, "--quiet")
        self.assertEqual(code, 0, text)
        out = self.path("bad.h5")
        code, text = ftcmc(*RARE_IS, "--from", more, "--out", out)
        self.assertEqual(code, 2, text)
        self.assertIn("icing.transient", text)
        self.assertIn("not here", text)
        self.assertFalse(os.path.exists(out))

    def test_rare_refuses_bad_input_and_writes_nothing(self):
        out = self.path("bad.h5")
        cases = [
            (("--method", "subset", "--p0", "0.3"), "--p0"),  # 100 x 0.3 = 30 chains do not divide 100 samples
            (("--p0", "0.7"), "--p0"),
            (("--samples-per-level", "5"), "--samples-per-level"),
            (("--max-levels", "0"), "--max-levels"),
            (("--method", "subset", "--sampler", "gibbs"), "--sampler"),
            (("--method", "importance"), "--method"),
            (("--method", "ce", "--components", "17"), "--components"),
            (("--method", "subset", "--final-samples", "500",), "--final-samples"),  # an option of ce, with subset
            (("--sampler", "acs"), "--sampler"),  # an option of subset, with the default (ce)
            (("--method", "ce", "--final-samples", "1"), "--final-samples"),
            (("--method", "ce", "--p0", "0.005"), "--p0"),  # an elite of 100 x 0.005 = 0.5
            (("--margin", "nonsense"), "--margin"),
            (("--method", "ce", "--noise-check", "5"), "--noise-check"),
            (("--method", "subset", "--noise-draws", "0"), "--noise-draws"),
        ]
        self.assert_refused(cases, RARE_ANY, out)
        # Any registered law flies the box, whether or not the campaign file compares it; a name that
        # is no law is refused with the registered ones.
        code, text = ftcmc("rare", "smoke", "--variant", "no_such_law", "--out", out)
        self.assertEqual(code, 2, text)
        self.assertIn("'no_such_law' is not a registered control law (ndi,", text)
        self.assertFalse(os.path.exists(out))
        code, text = ftcmc("falsify", "smoke", "--variant", "indi", "--budget", "6", "--seed", "2", "--out", out, "--quiet")
        self.assertEqual(code, 0, text)
        self.assertIn("indi", text)  # --quiet silences the progress, not the result
        with h5py.File(out, "r") as f:
            self.assertEqual([v.decode() for v in f["runs/variant_name"][()]], ["indi"] * len(f["runs/run"]))


if __name__ == "__main__":
    unittest.main()

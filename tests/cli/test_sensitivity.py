"""ftcmc sensitivity against numpy: Sobol' indices recomputed by hand from the /runs columns of a
Saltelli campaign (saltelli_sample, saltelli_block, the metric) equal the command's; HSIC's R2 equals
the exact V-statistic computed with numpy on the same rows, failed runs included; the results are
stored in /sensitivity. Run with Debian's python3 (h5py, numpy): FTCMC_CLI is the binary under test."""
import json
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

import h5py
import numpy as np

CLI = os.environ["FTCMC_CLI"]
REPORT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "analysis", "campaign_report.py")


def ftcmc(*args):
    p = subprocess.run([CLI, *args], capture_output=True, text=True)
    return p.returncode, p.stdout, p.stderr


class Sensitivity(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.mkdtemp(prefix="ftcmc-sens-")
        cls.saltelli = os.path.join(cls.dir, "saltelli.h5")
        code, out, err = ftcmc("campaign", "paper_sensitivity", "--runs", "48", "--set", "campaign.variants=ndi, ndi_rbf_ndo",
                               "--out", cls.saltelli, "--quiet")
        assert code == 0, err
        cls.lhs = os.path.join(cls.dir, "lhs.h5")
        code, out, err = ftcmc("campaign", "paper_robustness", "--runs", "150", "--set", "campaign.variants=ndi,ndi_rbf_ndo,indi,indi_ndo",
                               "--out", cls.lhs, "--quiet")
        assert code == 0, err

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.dir)

    def test_sobol_indices_recomputed_from_the_rows_equal_the_command(self):
        for metric in ("safety_margin", "margin_attitude", "failure"):
            code, out, err = ftcmc("sensitivity", self.saltelli, "--metric", metric, "--json", "--bootstrap", "200")
            self.assertEqual(code, 0, err)
            got = json.loads(out)
            self.assertEqual(got["method"], "sobol")
            with h5py.File(self.saltelli) as f:
                runs = {k: f["runs/" + k][()] for k in f["runs"].keys()}
                keys = f.attrs["dispersed_keys"].decode().split(",")
                d = len(keys)
            for v in got["variants"]:
                sel = np.array([n.decode() == v["variant"] for n in runs["variant_name"]])
                k, b = runs["saltelli_sample"][sel], runs["saltelli_block"][sel]
                if metric == "failure":
                    y = (runs["status"][sel] != 0).astype(float)
                else:
                    y = runs[metric][sel]
                N = k.max() + 1
                F = np.full((N, d + 2), np.nan)
                F[k, b] = y
                F = F[np.all(np.isfinite(F), axis=1)]
                fA, fB = F[:, 0], F[:, 1]
                V = np.var(np.concatenate([fA, fB]))   # population variance over A and B together
                self.assertEqual(v["base_points"], len(F))
                for i, key in enumerate(keys):
                    fAB = F[:, 2 + i]
                    S = np.mean(fB * (fAB - fA)) / V     # Saltelli 2010
                    ST = np.mean((fA - fAB) ** 2) / (2 * V)  # Jansen 1999
                    mine = next(x for x in v["keys"] if x["key"] == key)
                    with self.subTest(metric=metric, variant=v["variant"], key=key):
                        self.assertAlmostEqual(mine["S"], S, delta=1e-12 * max(1, abs(S)))
                        self.assertAlmostEqual(mine["ST"], ST, delta=1e-12 * max(1, abs(ST)))
                        self.assertLessEqual(mine["ST_ci"][0], mine["ST_ci"][1])
        with h5py.File(self.saltelli) as f:
            g = f["sensitivity/sobol/safety_margin"]
            self.assertEqual(g["S"].shape, (2, 14))
            self.assertEqual([x.decode() for x in g["variants"][()]], ["ndi", "ndi_rbf_ndo"])

    def test_hsic_on_an_lhs_campaign_counts_every_run_and_matches_numpy(self):
        code, out, err = ftcmc("sensitivity", self.lhs, "--json", "--permutations", "100", "--variant", "ndi")
        self.assertEqual(code, 0, err)
        got = json.loads(out)
        self.assertEqual(got["method"], "hsic")
        with h5py.File(self.lhs) as f:
            sel = np.array([n.decode() == "ndi" for n in f["runs/variant_name"][()]])
            y = f["runs/safety_margin"][()][sel]
            status = f["runs/status"][()][sel]
            x = f["runs/icing.eta_final"][()][sel]
        self.assertEqual(got["variants"][0]["rows"], len(y))   # failed runs included
        self.assertGreater(np.sum(status != 0), 10)

        def gram(a):
            s = np.std(a, ddof=1)   # the sample standard deviation
            return np.exp(-(a[:, None] - a[None, :]) ** 2 / (2 * s * s))

        n = len(y)
        H = np.eye(n) - 1.0 / n
        K, L = H @ gram(x) @ H, H @ gram(y) @ H
        hsic = lambda A, B: np.sum(A * B) / n ** 2
        r2 = hsic(K, L) / np.sqrt(hsic(K, K) * hsic(L, L))
        mine = next(k for k in got["variants"][0]["keys"] if k["key"] == "icing.eta_final")
        self.assertAlmostEqual(mine["r2"], r2, delta=1e-6)

    def test_refusals(self):
        for args, phrase in ((["--method", "sobol"], "need a design = saltelli"), (["--metric", "nope"], "not a /runs metric"),
                             (["--margin", "att_rms_phi"], "not a margin"), (["--variant", "pid"], "not a variant")):
            code, out, err = ftcmc("sensitivity", self.lhs, *args)
            with self.subTest(args=args):
                self.assertEqual(code, 2, err)
                self.assertIn(phrase, err)

    def test_report_shows_the_stored_indices_and_scatters_the_two_most_influential_keys(self):
        for path, method in ((self.saltelli, "sobol"), (self.lhs, "hsic")):
            work = os.path.join(self.dir, "report-" + method + ".h5")
            shutil.copy(path, work)
            code, out, err = ftcmc("sensitivity", work, "--json", "--bootstrap", "100", "--permutations", "99")
            self.assertEqual(code, 0, err)
            got = json.loads(out)
            field = "ST" if method == "sobol" else "r2"
            score = {}
            for v in got["variants"]:
                for k in v["keys"]:
                    score[k["key"]] = max(score.get(k["key"], -1.0), k[field])
            top = sorted(score, key=lambda k: -score[k])[:2]
            outdir = os.path.join(self.dir, "report-" + method)
            r = subprocess.run([sys.executable, REPORT, work, "--out", outdir], capture_output=True, text=True)
            with self.subTest(method=method):
                self.assertEqual(r.returncode, 0, r.stderr)
                self.assertIn(f"{method}_safety_margin.png", os.listdir(outdir))
                with open(os.path.join(outdir, "index.md")) as f:
                    index = f.read()
                self.assertIn("two most influential keys by " + method + " of safety_margin", index)
                self.assertIn(f"## {top[0]} against {top[1]}, by status", index)
                self.assertIn("| " + top[0] + " |", index)
                if method == "sobol":
                    self.assertIn("A and B rows", index)
                    self.assertIn("95% CI", index)
                else:
                    self.assertIn("p-value (99 permutations)", index)


if __name__ == "__main__":
    unittest.main()

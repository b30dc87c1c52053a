"""`ftcmc summary --where/--by/--quantiles`, pooled replicates and `ftcmc runs` give what pandas and
scipy compute from the same /runs rows: counts, rates, Clopper-Pearson intervals, exact McNemar p and
its Holm adjustment, quantiles (type 7), the discordant runs and the listed values bit for bit.
Run with Debian's python3 (h5py, pandas, scipy): FTCMC_CLI is the binary under test."""
import io
import json
import os
import shutil
import sys
import tempfile
import unittest

import h5py
import numpy as np
import pandas as pd
from scipy import stats

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from ftcmc_files import fly_shards, ftcmc  # noqa: E402

DATA = os.environ["FTCMC_DATA_DIR"]
VARIANTS = ["ndi", "ndi_rbf_ndo", "indi"]
CAMPAIGN = """[campaign]
scenario = {scenario}
runs = 60
seed = {seed}
design = lhs
variants = ndi, ndi_rbf_ndo, indi

[dispersions]
faults.elevator.loe = uniform(0, 0.8)
faults.elevator.loe_onset = uniform(5, 40)
faults.aileron.bias_deg = uniform(-6, 6)
icing.eta_final = uniform(0, 0.5)
icing.kprime_scale = uniform(0.5, 1.5)

[failure]
attitude_error_deg = 10

[output]
histories = none
"""
FAILURE = {"loss_of_control", "stall", "envelope", "non_finite", "solver_failure", "timeout"}


def frame(path, file_index=0, run_shift=0):
    with h5py.File(path, "r") as f:
        g = f["runs"]
        cols = {}
        for k in g:
            v = g[k][()]
            cols[k] = [x.decode() for x in v] if v.dtype.kind == "S" else v
    d = pd.DataFrame(cols)
    d["file"] = file_index
    d["pooled_run"] = d["run"] + run_shift
    d["failed"] = d["status_name"].isin(FAILURE)
    d["valid"] = d["status_name"] != "invalid_input"
    return d


def clopper_pearson(k, n):
    lo = 0.0 if k == 0 else stats.beta.ppf(0.025, k, n - k + 1)
    hi = 1.0 if k == n else stats.beta.ppf(0.975, k + 1, n - k)
    return lo, hi


def holm(p):
    order = np.argsort(p, kind="stable")
    out, running, m = np.empty(len(p)), 0.0, len(p)
    for j, i in enumerate(order):
        running = max(running, min(1.0, (m - j) * p[i]))
        out[i] = running
    return out


def expected_summary(d, levels):
    """The summary of rows d as pandas/scipy compute it."""
    out = {"variants": {}, "pairs": []}
    for v in VARIANTS:
        r = d[d["variant_name"] == v]
        valid = r[r["valid"]]
        k, n = int(valid["failed"].sum()), len(valid)
        q = {m: list(np.quantile(r[m].to_numpy(), levels, method="linear")) for m in ("safety_margin", "att_rms_theta")}
        out["variants"][v] = {"runs": len(r), "failures": k, "rate": k / n if n else float("nan"), "ci": clopper_pearson(k, n), "q": q}
    wide = d.pivot(index="pooled_run", columns="variant_name", values="failed")
    valid = d.pivot(index="pooled_run", columns="variant_name", values="valid")
    ps = []
    for i, a in enumerate(VARIANTS):
        for b in VARIANTS[i + 1:]:
            both = wide[[a, b]].notna().all(axis=1) & valid[[a, b]].fillna(False).all(axis=1)
            w = wide[both]
            ab = int((w[a].astype(bool) & ~w[b].astype(bool)).sum())
            ba = int((~w[a].astype(bool) & w[b].astype(bool)).sum())
            p = 1.0 if ab + ba == 0 else min(1.0, stats.binomtest(min(ab, ba), ab + ba, 0.5).pvalue)
            out["pairs"].append({"a": a, "b": b, "ab": ab, "ba": ba, "p": p})
            ps.append(p)
    for pr, h in zip(out["pairs"], holm(np.array(ps))):
        pr["holm"] = h
    return out


class Query(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.base = tempfile.mkdtemp(prefix="ftcmc-query-")
        cls.files = []
        for name, seed in (("a", 11), ("b", 12), ("a_again", 11)):
            ini = os.path.join(cls.base, f"{name}.ini")
            with open(ini, "w") as f:
                f.write(CAMPAIGN.format(scenario=os.path.join(DATA, "scenarios", "paper.ini"), seed=seed))
            out = os.path.join(cls.base, f"{name}.h5")
            if name != "a_again":
                code, text = ftcmc("campaign", ini, "--out", out, "--quiet")
                assert code == 0, text
            cls.files.append((ini, out))

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.base)

    def summary_json(self, *args):
        code, text = ftcmc("summary", *args, "--json")
        self.assertEqual(code, 0, text)
        return json.loads(text)

    def check_group(self, got, want, levels):
        variants = {v["variant"]: v for v in got["variants"]}
        for name, w in want["variants"].items():
            g = variants[name]
            self.assertEqual(g["runs"], w["runs"], name)
            self.assertEqual(g["failures"], w["failures"], name)
            if w["runs"]:
                self.assertAlmostEqual(g["failure_rate"], w["rate"], places=12)
                self.assertAlmostEqual(g["failure_rate_ci95"][0], w["ci"][0], places=9)
                self.assertAlmostEqual(g["failure_rate_ci95"][1], w["ci"][1], places=9)
            self.assertEqual(g["quantile_levels"], levels)
            for m, q in w["q"].items():
                np.testing.assert_allclose(g["quantiles"][m], q, rtol=1e-12, atol=0, err_msg=f"{name} {m}")
        self.assertEqual(len(got["pairs"]), len(want["pairs"]))
        for g, w in zip(got["pairs"], want["pairs"]):
            self.assertEqual((g["a"], g["b"], g["a_fail_b_ok"], g["b_fail_a_ok"]), (w["a"], w["b"], w["ab"], w["ba"]))
            self.assertAlmostEqual(g["mcnemar_p"], w["p"], places=12)
            self.assertAlmostEqual(g["mcnemar_p_holm"], w["holm"], places=12)

    def test_where_and_by_equal_pandas(self):
        path = self.files[0][1]
        d = frame(path)
        where = "faults.elevator.loe > 0.1 and faults.elevator.loe_onset <= 35"
        edges = [0, 0.1, 0.2, 0.34, 0.75]
        levels = [0.01, 0.05, 0.1, 0.5, 0.9]
        got = self.summary_json(path, "--where", where, "--by", "icing.eta_final*icing.kprime_scale:" + ",".join(map(str, edges)),
                                "--quantiles", "1,5,10,50,90")
        sel = d[(d["faults.elevator.loe"] > 0.1) & (d["faults.elevator.loe_onset"] <= 35)]
        x = sel["icing.eta_final"] * sel["icing.kprime_scale"]
        groups = got["groups"]
        self.assertEqual(len(groups), len(edges) - 1)
        for k, g in enumerate(groups):
            lo, hi = edges[k], edges[k + 1]
            inside = (x >= lo) & ((x <= hi) if k == len(edges) - 2 else (x < hi))
            self.assertEqual((g["low"], g["high"]), (lo, hi))
            self.assertEqual(g["summary"]["rows"], int(inside.sum()), g["label"])
            self.check_group(g["summary"], expected_summary(sel[inside], levels), levels)
        # Every selected row falls in one bin (the edges cover the range).
        self.assertEqual(sum(g["summary"]["rows"] for g in groups), len(sel))

    def test_by_a_key_without_bins_groups_its_values_and_equal_bins_span_the_range(self):
        path = self.files[0][1]
        d = frame(path)
        got = self.summary_json(path, "--by", "failed")
        self.assertEqual([g["label"] for g in got["groups"]], ["failed = 0", "failed = 1"])
        self.assertEqual(got["groups"][1]["summary"]["rows"], int(d["failed"].sum()))
        got = self.summary_json(path, "--by", "icing.eta_final:4")
        x = d["icing.eta_final"]
        self.assertEqual(len(got["groups"]), 4)
        self.assertEqual(got["groups"][0]["low"], x.min())
        self.assertEqual(got["groups"][-1]["high"], x.max())
        self.assertEqual(sum(g["summary"]["rows"] for g in got["groups"]), len(d))
        code, text = ftcmc("summary", path, "--by", "icing.eta_final")
        self.assertEqual(code, 2, text)
        self.assertIn("give bins", text)

    def test_pooled_replicates_equal_pandas_on_the_union(self):
        a, b = self.files[0][1], self.files[1][1]
        got = self.summary_json(a, b)
        union = pd.concat([frame(a, 0, 0), frame(b, 1, 60)])
        self.assertEqual(len(got["groups"]), 1)
        self.assertEqual(got["groups"][0]["summary"]["runs"], 120)
        self.check_group(got["groups"][0]["summary"], expected_summary(union, [0.5, 0.9, 0.99]), [0.5, 0.9, 0.99])
        # The replicates stay apart by the file column.
        got = self.summary_json(a, b, "--where", "file == 1")
        self.check_group(got["groups"][0]["summary"], expected_summary(frame(b, 1, 60), [0.5, 0.9, 0.99]), [0.5, 0.9, 0.99])

    def test_pooling_refuses_another_campaign_and_the_same_seed_twice(self):
        a = self.files[0][1]
        code, text = ftcmc("summary", a, a)
        self.assertEqual(code, 2, text)
        self.assertIn("holds runs of seed 11", text)
        other = os.path.join(self.base, "other.ini")
        with open(other, "w") as f:
            f.write(CAMPAIGN.format(scenario=os.path.join(DATA, "scenarios", "paper.ini"), seed=13).replace("uniform(0, 0.5)", "uniform(0, 0.4)"))
        out = os.path.join(self.base, "other.h5")
        code, text = ftcmc("campaign", other, "--out", out, "--quiet", "--runs", "60")
        self.assertEqual(code, 0, text)
        code, text = ftcmc("summary", a, out)
        self.assertEqual(code, 2, text)
        self.assertIn("is not the campaign of", text)

    def test_runs_lists_the_discordant_runs_and_exact_values(self):
        path = self.files[0][1]
        d = frame(path)
        code, text = ftcmc("runs", path, "--discordant", "ndi_rbf_ndo,indi", "--csv")
        self.assertEqual(code, 0, text)
        got = pd.read_csv(io.StringIO(text), keep_default_na=False, float_precision="round_trip")
        wide = d.pivot(index="run", columns="variant_name", values="failed")
        runs = sorted(wide.index[wide["ndi_rbf_ndo"] != wide["indi"]])
        self.assertGreater(len(runs), 0, "no discordant run: the check would be empty")
        self.assertEqual(sorted(set(got["run"])), runs)
        self.assertEqual(len(got), 2 * len(runs))
        self.assertEqual(set(got["variant_name"]), {"ndi_rbf_ndo", "indi"})
        # Every number exactly as stored (%.17g), the reason as text.
        for _, row in got.iterrows():
            ref = d[(d["run"] == row["run"]) & (d["variant_name"] == row["variant_name"])].iloc[0]
            self.assertEqual(float(row["safety_margin"]), ref["safety_margin"])
            self.assertEqual(float(row["icing.eta_final"]), ref["icing.eta_final"])
            self.assertEqual(row["reason"], ref["reason"])
        code, text = ftcmc("runs", path, "--where", "failed and variant == \"indi\"", "--columns", "run,t_fail", "--json")
        self.assertEqual(code, 0, text)
        rows = json.loads(text)
        ref = d[d["failed"] & (d["variant_name"] == "indi")]
        self.assertEqual([r["run"] for r in rows], list(ref["run"]))
        self.assertEqual([r["t_fail"] for r in rows], list(ref["t_fail"]))

    def test_the_discordant_runs_are_summary_s_mcnemar_pairs_and_empty_selections_say_so(self):
        path = self.files[0][1]
        got = self.summary_json(path)
        pair = [p for p in got["pairs"] if (p["a"], p["b"]) == ("ndi_rbf_ndo", "indi")][0]
        code, text = ftcmc("runs", path, "--discordant", "ndi_rbf_ndo,indi", "--json")
        self.assertEqual(code, 0, text)
        self.assertEqual(len(json.loads(text)), 2 * (pair["a_fail_b_ok"] + pair["b_fail_a_ok"]))
        for args in (["--by", "variant"], ["--by", "icing.eta_final:3"], []):
            code, text = ftcmc("summary", path, "--where", "run < 0", *args)
            self.assertEqual(code, 0, text)
            self.assertIn("rows where run < 0: no row matches", text)
        code, text = ftcmc("summary", path, "--by", "1/0:4")
        self.assertEqual(code, 2, text)
        self.assertIn("no finite value", text)
        # A constant is one bin, not N - 1 empty ones.
        got = self.summary_json(path, "--by", "seed:4")
        self.assertEqual(len(got["groups"]), 1)

    def test_bad_questions_are_refused_with_the_option(self):
        path = self.files[0][1]
        for args, words in [
            (["summary", path, "--where", "no_such_key > 1"], "no column 'no_such_key'"),
            (["summary", path, "--where", "variant == \"nope\""], "\"nope\" is not a value of variant"),
            (["summary", path, "--where", "(failed"], "at character 8"),
            (["summary", path, "--quantiles", "0,50"], "--quantiles"),
            (["summary", path, "--by", "icing.eta_final:0,0.5,0.2"], "the edges must increase"),
            (["runs", path, "--discordant", "ndi"], "--discordant"),
            (["runs", path, "--columns", "run,bogus"], "no column 'bogus'"),
        ]:
            code, text = ftcmc(*args)
            self.assertEqual(code, 2, f"{args}: {text}")
            self.assertIn(words, text, args)


class Validity(unittest.TestCase):
    """Draws past the icing model's data (eta_final x kprime_scale > 0.4): warned with the fraction of
    the design beyond, recorded in the file, each row marked; a shard's rows and a merge's as one file's."""

    @classmethod
    def setUpClass(cls):
        cls.base = tempfile.mkdtemp(prefix="ftcmc-validity-")
        cls.ini = os.path.join(cls.base, "c.ini")
        with open(cls.ini, "w") as f:
            f.write(CAMPAIGN.format(scenario=os.path.join(DATA, "scenarios", "paper.ini"), seed=5).replace("runs = 60", "runs = 30"))
        cls.out = os.path.join(cls.base, "c.h5")
        code, cls.text = ftcmc("campaign", cls.ini, "--out", cls.out, "--quiet")
        assert code == 0, cls.text

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.base)

    def test_the_warned_fraction_is_a_direct_count_and_every_row_is_marked(self):
        d = frame(self.out)
        x = d["icing.eta_final"] * d["icing.kprime_scale"]
        beyond_runs = int(d[x > 0.4]["run"].nunique())
        self.assertGreater(beyond_runs, 0, "the design must reach past the range for this check")
        want = f"> 0.4 in {100 * beyond_runs / 30:.1f} % of the runs ({beyond_runs} of 30; up to {x.max():.3g})"
        self.assertIn(want, self.text)
        self.assertIn("ftcmc campaign: warning: icing severity eta_final x kprime_scale", self.text)
        with h5py.File(self.out, "r") as f:
            self.assertIn(want, f.attrs["validity"].decode() if isinstance(f.attrs["validity"], bytes) else f.attrs["validity"])
            marked = f["runs/beyond_validity"][()]
        np.testing.assert_array_equal(marked, (x > 0.4).to_numpy().astype(int))
        code, text = ftcmc("summary", self.out)
        self.assertEqual(code, 0, text)
        self.assertIn("WARNING: icing severity", text)
        got = json.loads(ftcmc("summary", self.out, "--by", "beyond_validity", "--json")[1])
        self.assertEqual([g["summary"]["runs"] for g in got["groups"]], [30 - beyond_runs, beyond_runs])

    def test_shards_mark_their_rows_as_the_whole_file_and_merge_into_it(self):
        shards = fly_shards(self.ini, self.base, 2, "--quiet")
        merged = os.path.join(self.base, "m.h5")
        code, text = ftcmc("merge", "--out", merged, *shards)
        self.assertEqual(code, 0, text)
        with h5py.File(self.out, "r") as a, h5py.File(merged, "r") as b:
            np.testing.assert_array_equal(a["runs/beyond_validity"][()], b["runs/beyond_validity"][()])
            self.assertEqual(a.attrs["validity"], b.attrs["validity"])

    def test_a_campaign_inside_the_range_has_no_warning_column_or_attribute(self):
        ini = os.path.join(self.base, "inside.ini")
        with open(ini, "w") as f:
            f.write(CAMPAIGN.format(scenario=os.path.join(DATA, "scenarios", "paper.ini"), seed=5)
                    .replace("runs = 60", "runs = 6").replace("uniform(0.5, 1.5)", "uniform(0.5, 0.8)"))
        out = os.path.join(self.base, "inside.h5")
        code, text = ftcmc("campaign", ini, "--out", out, "--quiet")
        self.assertEqual(code, 0, text)
        self.assertNotIn("warning", text)
        with h5py.File(out, "r") as f:
            self.assertNotIn("validity", f.attrs)
            self.assertNotIn("beyond_validity", f["runs"])

    def test_simulate_says_so_and_records_it(self):
        out = os.path.join(self.base, "sim.h5")
        code, text = ftcmc("simulate", "paper", "--set", "icing.eta_final=0.3", "--set", "icing.kprime_scale=1.5", "--out", out, "--quiet")
        self.assertEqual(code, 0, text)
        self.assertIn("ftcmc simulate: warning: icing severity eta_final x kprime_scale = 0.45 > 0.4", text)
        with h5py.File(out, "r") as f:
            self.assertIn("0.45 > 0.4", str(f.attrs["validity"]))


if __name__ == "__main__":
    unittest.main()

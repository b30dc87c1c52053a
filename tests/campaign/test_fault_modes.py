"""Fault modes as a dispersion (campaigns/fault_modes.ini): the mode keeps its family and clears the
others (bit for bit what writing only that family flies), a parameter of a mode not drawn is NaN in
its row and only there, every mode's rows replay bit-identical, shards merge into the unsharded
file, a drawn mode without its family is refused, summary --by labels the modes by name (and two
--by their combinations), and the file's own summary tables the rates by mode.
Run with Debian's python3 (h5py, numpy): FTCMC_CLI is the binary under test."""
import json
import os
import shutil
import sys
import tempfile
import unittest

import h5py
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from ftcmc_files import fly_shards, ftcmc  # noqa: E402

DATA = os.environ["FTCMC_DATA_DIR"]
SURFACE_FAMILIES = {
    "loe": ("loe", "loe_onset", "loe_end"),
    "bias": ("bias", "bias_deg", "bias_rate_deg_s", "bias_freq_hz", "bias_onset", "bias_end"),
    "stuck": ("stuck_onset", "stuck_end"),
    "hardover": ("hardover_deg", "hardover_onset", "hardover_end"),
}
GYRO_FAMILIES = {"bias": ("bias_deg_s", "bias_onset", "bias_end"), "drift": ("drift_deg_s2", "drift_cap_deg_s", "drift_onset", "drift_end"),
                 "noise": ("noise_multiplier", "noise_onset", "noise_end")}
ARGS = ("--runs", "40", "--set", "campaign.variants=ndi_rbf_ndo,indi", "--set", "output.histories=none", "--quiet")


def timeseries(path):
    with h5py.File(path, "r") as f:
        return {k: f["timeseries"][k][()] for k in f["timeseries"]}


class FaultModes(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.base = tempfile.mkdtemp(prefix="ftcmc-modes-")
        cls.out = os.path.join(cls.base, "fm.h5")
        code, text = ftcmc("campaign", "fault_modes", "--out", cls.out, *ARGS)
        assert code == 0, text

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.base)

    def simulate(self, name, *sets):
        out = os.path.join(self.base, name + ".h5")
        args = ["simulate", "paper", "--out", out, "--force", "--quiet"]
        for s in sets:
            args += ["--set", s]
        code, text = ftcmc(*args)
        self.assertEqual(code, 0, text)
        return timeseries(out)

    def assert_same_flight(self, a, b):
        self.assertEqual(sorted(a), sorted(b))
        for k in a:
            np.testing.assert_array_equal(a[k], b[k], err_msg=k)

    def test_a_mode_flies_exactly_its_family(self):
        # The paper's aileron has a loss of effectiveness and a constant bias.
        loe = self.simulate("loe", "faults.aileron.mode=loe")
        self.assert_same_flight(loe, self.simulate("loe_written", "faults.aileron.bias=none"))
        none = self.simulate("none", "faults.aileron.mode=none")
        self.assert_same_flight(none, self.simulate("none_written", "faults.aileron.bias=none", "faults.aileron.loe=0"))
        stuck = self.simulate("stuck", "faults.aileron.mode=stuck", "faults.aileron.stuck_onset=20")
        self.assert_same_flight(stuck, self.simulate("stuck_written", "faults.aileron.bias=none", "faults.aileron.loe=0",
                                                     "faults.aileron.stuck_onset=20"))
        # A mode is not the same flight as all the families together.
        self.assertFalse(np.array_equal(loe["phi"], self.simulate("all")["phi"]))
        drift = self.simulate("drift", "faults.gyro_q.mode=none")
        self.assert_same_flight(drift, self.simulate("drift_written", "faults.gyro_q.drift_deg_s2=0"))

    def test_parameters_of_modes_not_drawn_are_nan_and_only_there(self):
        with h5py.File(self.out, "r") as f:
            r = f["runs"]
            keys = [k for k in r if k.startswith("faults.")]
            for mode_key in [k for k in keys if k.endswith(".mode")]:
                owner = mode_key[len("faults."):-len(".mode")]
                words = [w.split(":")[1] for w in r[mode_key].attrs["enum"].decode().split(",")] if isinstance(
                    r[mode_key].attrs["enum"], bytes) else [w.split(":")[1] for w in r[mode_key].attrs["enum"].split(",")]
                mode = np.array([words[int(v)] for v in r[mode_key][()]])
                families = GYRO_FAMILIES if owner.startswith("gyro") else SURFACE_FAMILIES
                checked = 0
                for family, fields in families.items():
                    for field in fields:
                        key = f"faults.{owner}.{field}"
                        if key not in r:
                            continue
                        x = r[key][()]
                        np.testing.assert_array_equal(np.isnan(x), mode != family, err_msg=key)
                        checked += 1
                self.assertGreater(checked, 0, mode_key)
            # The weights are drawn as stratified by the LHS: 40 runs x 0.4 / 0.3 / 0.1 / 0.1 / 0.1.
            words = ["none", "loe", "bias", "stuck", "hardover"]
            first = r["variant"][()] == 0
            counts = np.bincount(r["faults.aileron.mode"][()][first].astype(int), minlength=5)
            self.assertEqual(list(counts), [16, 12, 4, 4, 4], dict(zip(words, counts)))

    def test_every_mode_replays_bit_identical(self):
        with h5py.File(self.out, "r") as f:
            mode = f["runs/faults.aileron.mode"][()]
            run = f["runs/run"][()]
            names = [v.decode() for v in f["runs/variant_name"][()]]
        seen = {}
        for i, m in enumerate(mode):
            seen.setdefault(int(m), i)
        self.assertEqual(sorted(seen), [0, 1, 2, 3, 4])
        for m, i in seen.items():
            out = os.path.join(self.base, f"replay{m}.h5")
            code, text = ftcmc("replay", self.out, "--run", str(run[i]), "--variant", names[i], "--out", out, "--force")
            self.assertEqual(code, 0, text)
            self.assertIn("bit-identical", text)

    def test_shards_merge_into_the_unsharded_file(self):
        shards = fly_shards("fault_modes", self.base, 2, *ARGS)
        merged = os.path.join(self.base, "merged.h5")
        code, text = ftcmc("merge", "--out", merged, *shards)
        self.assertEqual(code, 0, text)
        with h5py.File(self.out, "r") as a, h5py.File(merged, "r") as b:
            for k in a["runs"]:
                if k == "wall_time":
                    continue
                np.testing.assert_array_equal(a["runs"][k][()], b["runs"][k][()], err_msg=k)

    def test_summary_by_mode_names_the_modes(self):
        code, text = ftcmc("summary", self.out, "--by", "faults.aileron.mode", "--json")
        self.assertEqual(code, 0, text)
        labels = [g["label"] for g in json.loads(text)["groups"]]
        self.assertEqual(labels, [f"faults.aileron.mode = {w}" for w in ("none", "loe", "bias", "stuck", "hardover")])
        # A mode's word compares with its column in --where.
        code, text = ftcmc("summary", self.out, "--where", "faults.aileron.mode == 'stuck' or faults.rudder.mode != 'none'", "--json")
        self.assertEqual(code, 0, text)
        with h5py.File(self.out, "r") as f:
            a, r = f["runs/faults.aileron.mode"][()], f["runs/faults.rudder.mode"][()]
        want = int(((a == 3) | (r != 0)).sum())
        self.assertGreater(want, 0)
        self.assertEqual(json.loads(text)["groups"][0]["summary"]["rows"], want)

    def test_two_by_give_each_combination_of_modes_that_holds_rows(self):
        code, text = ftcmc("summary", self.out, "--by", "faults.aileron.mode", "--by", "faults.rudder.mode", "--json")
        self.assertEqual(code, 0, text)
        groups = json.loads(text)["groups"]
        with h5py.File(self.out, "r") as f:
            a, r, v, st = (f[f"runs/{k}"][()] for k in ("faults.aileron.mode", "faults.rudder.mode", "variant", "status"))
        aw, rw = ("none", "loe", "bias", "stuck", "hardover"), ("none", "loe", "stuck", "hardover")
        present = sorted({(int(x), int(y)) for x, y in zip(a, r)})
        self.assertEqual([g["label"] for g in groups],
                         [f"faults.aileron.mode = {aw[x]}, faults.rudder.mode = {rw[y]}" for x, y in present])
        for g, (x, y) in zip(groups, present):
            sel = (a == x) & (r == y)
            self.assertEqual(g["summary"]["rows"], int(sel.sum()))
            for k, vs in enumerate(g["summary"]["variants"]):
                self.assertEqual(vs["failures"], int(((st != 0) & (st != 7) & sel & (v == k)).sum()), g["label"])

    def test_the_file_s_own_summary_tables_the_rates_by_each_mode(self):
        code, text = ftcmc("summary", self.out)
        self.assertEqual(code, 0, text)
        self.assertIn("By fault mode", text)
        with h5py.File(self.out, "r") as f:
            a, v, st = (f[f"runs/{k}"][()] for k in ("faults.aileron.mode", "variant", "status"))
        block = text[text.index("by faults.aileron.mode:"):]
        block = block[:block.index("\n\n")] if "\n\n" in block else block
        for i, word in enumerate(("none", "loe", "bias", "stuck", "hardover")):
            sel = a == i
            if not sel.any():
                continue
            line = next(l for l in block.splitlines() if l.strip().startswith(f"faults.aileron.mode = {word} "))
            cells = line.split("]")[:-1]
            self.assertEqual(len(cells), 2, line)  # ndi_rbf_ndo and indi
            for k, cell in enumerate(cells):
                n = int((sel & (v == k) & (st != 7)).sum())
                want = 100 * int((sel & (v == k) & (st != 0) & (st != 7)).sum()) / n
                got = float(cell.split("%")[0].split()[-1])
                self.assertLessEqual(abs(got - want), 0.05 + 1e-9, line)  # printed to 0.1 %
        # With two or more mode keys, the combinations: a table where at most 12 hold rows, else their count.
        with h5py.File(self.out, "r") as f:
            cols = [f[f"runs/faults.{k}.mode"][()] for k in ("elevator", "aileron", "rudder", "gyro_p")]
        combos = len(set(zip(*(c.tolist() for c in cols))))
        if combos <= 12:
            self.assertIn("by combination of the modes: failure rate [95 % CI]", text)
        else:
            self.assertIn(f"by combination of the modes: not shown, {combos} combinations hold rows", text)

    def test_a_family_the_scenario_writes_counts_even_where_it_sets_a_mode(self):
        scenario = os.path.join(self.base, "loe_only.ini")
        with open(os.path.join(DATA, "scenarios", "paper.ini")) as f:
            text = f.read()
        with open(scenario, "w") as f:
            f.write(text.replace("[faults.aileron]", "[faults.aileron]\nmode = loe", 1))
        ini = os.path.join(self.base, "scenario_mode.ini")
        with open(ini, "w") as f:
            f.write(f"[campaign]\nscenario = {scenario}\nruns = 4\nseed = 1\ndesign = lhs\nvariants = ndi\n\n"
                    "[dispersions]\nfaults.aileron.mode = choice(loe: 0.5, bias: 0.5)\n\n[output]\nhistories = none\n")
        code, text = ftcmc("campaign", ini, "--out", os.path.join(self.base, "scenario_mode.h5"), "--quiet")
        self.assertEqual(code, 0, text)

    def test_a_drawn_mode_without_its_family_is_refused(self):
        ini = os.path.join(self.base, "bad.ini")
        with open(ini, "w") as f:
            f.write(f"[campaign]\nscenario = {os.path.join(DATA, 'scenarios', 'paper.ini')}\nruns = 4\nseed = 1\ndesign = mc\n"
                    "variants = ndi\n\n[dispersions]\nfaults.rudder.mode = choice(none: 0.5, stuck: 0.5)\n")
        code, text = ftcmc("campaign", ini, "--out", os.path.join(self.base, "bad.h5"), "--quiet")
        self.assertEqual(code, 2, text)
        self.assertIn("bad.ini:9: key 'dispersions.faults.rudder.mode': draws mode stuck, but faults.rudder.stuck_onset", text)
        self.assertFalse(os.path.exists(os.path.join(self.base, "bad.h5")))


if __name__ == "__main__":
    unittest.main()

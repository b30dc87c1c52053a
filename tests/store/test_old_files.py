"""Files written by an earlier build (commit 6164a06, tests/store/data/6164a06) still read as they
did: `summary` prints the same statistics, every (run, variant) replays to its row's status (in the
last bits apart: that build used libm's transcendental functions, this one its own kernels), and
the merge of its three shards holds exactly the rows and histories of the unsharded file, written in
this build's layout: the metrics added since (recovered, time_outside) NaN, not measured. Run with
Debian's python3 (h5py): FTCMC_CLI is the binary under test."""
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest

import h5py
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from ftcmc_files import MEASURED, PROVENANCE, ftcmc  # noqa: E402

OLD = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data", "6164a06")


class OldFiles(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="ftcmc-old-")
        # Copies: a reader must not need write access, and nothing may touch the fixtures.
        for name in ("smoke.h5", "shard0.h5", "shard1.h5", "shard2.h5"):
            shutil.copy(os.path.join(OLD, name), os.path.join(self.tmp, name))
            os.chmod(os.path.join(self.tmp, name), 0o444)

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def path(self, name):
        return os.path.join(self.tmp, name)

    def test_summary_prints_the_same_statistics(self):
        code, out = ftcmc("summary", self.path("smoke.h5"))
        self.assertEqual(code, 0, out)
        with open(os.path.join(OLD, "summary_smoke.txt"), encoding="utf-8") as f:
            old = f.read().splitlines()
        new = out.splitlines()
        # The heading names the file's kind and its rows since (a search file is no sample, so the
        # heading says which it is); from the rates on, every line is the old build's.
        self.assertEqual(old[0], "complete: 8 runs x 2 variants")
        self.assertEqual(new[:2], ["mc campaign", "complete: 8 runs x 2 variants, 16 rows"])
        # Then this build adds the rates by fault mode (the file disperses faults.pitot.mode).
        cut = next(i for i, line in enumerate(new) if line.startswith("By fault mode"))
        self.assertEqual(new[cut - 1], "")
        self.assertEqual(new[2:cut - 1], old[1:])
        self.assertIn("by faults.pitot.mode: failure rate [95 % CI]", new[cut:])
        # The metrics added since are columns of the old file too, NaN (not measured) in every row.
        code, out = ftcmc("summary", self.path("smoke.h5"), "--where", "isnan(recovered) and isnan(time_outside)", "--json")
        self.assertEqual(code, 0, out)
        self.assertEqual(json.loads(out)["groups"][0]["summary"]["rows"], 16)
        # ... and not measured: a sensitivity of one is refused, naming it.
        code, out = ftcmc("sensitivity", self.path("smoke.h5"), "--metric", "recovered")
        self.assertEqual(code, 2, out)
        self.assertIn("'recovered' was not measured by the ftcmc build that wrote the file", out)

    def test_every_row_replays_to_its_status_and_says_why_the_last_bits_differ(self):
        # That build used libm's transcendental functions; this one uses its own kernels (the same
        # bits at every SIMD width), so a replay differs from the row in the last bits only: the same
        # status, every number within 1e-9 relative (measured: 9.2e-12 at most), and replay says why.
        with h5py.File(self.path("smoke.h5")) as f:
            runs = f["runs/run"][()]
            variants = [v.decode() for v in f["runs/variant_name"][()]]
            self.assertNotIn("math", f.attrs)
        self.assertEqual(len(runs), 16)
        for run, variant in zip(runs, variants):
            out = self.path(f"r{run}_{variant}.h5")
            code, text = ftcmc("replay", self.path("smoke.h5"), "--run", str(run), "--variant", variant, "--out", out)
            self.assertEqual(code, 1, f"run {run} {variant}: {text}")
            self.assertIn("written with other transcendental functions (libm)", text)
            self.assertNotIn("differs: status", text)
            for line in text.splitlines():
                m = re.search(r"differs: (\S+): file (\S+), replay (\S+)$", line)
                if m:
                    a, b = float(m.group(2)), float(m.group(3))
                    self.assertLessEqual(abs(a - b), 1e-9 * max(abs(a), 1e-12), line)
            os.remove(out)

    def test_the_shards_merge_into_the_unsharded_file(self):
        merged = self.path("merged.h5")
        code, text = ftcmc("merge", "--out", merged, *(self.path(f"shard{i}.h5") for i in range(3)))
        self.assertEqual(code, 0, text)
        args = ["h5diff", "-c"]
        for p in MEASURED:
            args += ["--exclude-path", p]
        p = subprocess.run(args + [self.path("smoke.h5"), merged], capture_output=True, text=True)
        # h5diff compares the attributes too: only the provenance, the columns' descriptions
        # (long_name, reworded since: every value and unit is the same) and the layout's hash (the
        # merge writes this build's) may differ.
        for line in p.stdout.splitlines():
            if line.startswith("attribute:"):
                self.assertTrue(any(f"<{a} of" in line for a in PROVENANCE + ("long_name", "schema_hash")), line)
            elif line.startswith("dataset:") or line.startswith("group:"):
                continue
            elif "differences found" in line:
                continue
            else:
                self.fail(f"h5diff: {line}\n{p.stdout[:2000]}")
        with h5py.File(self.path("smoke.h5")) as a, h5py.File(merged) as b:
            for k in a["runs"]:
                if "/runs/" + k in MEASURED:
                    continue
                x, y = a["runs"][k][()], b["runs"][k][()]
                same = np.array_equal(x, y, equal_nan=True) if x.dtype.kind == "f" else np.array_equal(x, y)
                self.assertTrue(same, k)
                self.assertEqual(a["runs"][k].attrs.get("units"), b["runs"][k].attrs.get("units"), k)
            added = sorted(set(b["runs"]) - set(a["runs"]))
            self.assertEqual(added, ["recovered", "time_outside"])
            for k in added:
                self.assertTrue(np.isnan(b["runs"][k][()]).all(), k)
            self.assertEqual(sorted(a["timeseries"].keys()), sorted(b["timeseries"].keys()))
            for k in a["timeseries"]:
                self.assertTrue(np.array_equal(a["timeseries"][k][()], b["timeseries"][k][()], equal_nan=a["timeseries"][k].dtype.kind == "f"), k)


if __name__ == "__main__":
    unittest.main()

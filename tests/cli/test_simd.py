"""Runs in SIMD lockstep give the same files as runs flown one at a time: paper_robustness with all
its laws and every history kept, flown with --simd scalar, avx2 and avx512 (those this machine
runs) on 1 and 2 threads, compared by h5diff with only the provenance (created, command, simd) and
the measured wall time left out; a lane's row replays bit-identical; shards flown at different
widths merge into the unsharded file; falsify and rare write the same files in lanes as alone. Run with Debian's python3 (h5py): FTCMC_CLI is the binary."""
import os
import shutil
import sys
import tempfile
import unittest

import h5py

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from ftcmc_files import ftcmc, same_file  # noqa: E402

ARGS = ["--runs", "10", "--set", "output.histories=all", "--quiet"]


def attr(path, name):
    with h5py.File(path) as f:
        v = f.attrs[name]
    return v.decode() if isinstance(v, bytes) else v


def cpu_flags():
    with open("/proc/cpuinfo", encoding="utf-8") as f:
        for line in f:
            if line.startswith("flags"):
                return set(line.split(":", 1)[1].split())
    return set()


FLAGS = cpu_flags()
WIDTHS = ["scalar"] + [w for w, flag in (("avx2", "avx2"), ("avx512", "avx512f")) if flag in FLAGS]


class Simd(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="ftcmc-simd-")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def fly(self, name, *extra):
        out = os.path.join(self.tmp, name)
        code, text = ftcmc("campaign", "paper_robustness", "--out", out, *ARGS, *extra)
        self.assertEqual(code, 0, text)
        return out

    def test_every_width_and_thread_count_writes_the_same_file(self):
        print(f"widths on this machine: {WIDTHS}", file=sys.stderr)
        ref = self.fly("scalar1.h5", "--simd", "scalar", "--threads", "1")
        self.assertEqual(attr(ref, "simd"), "scalar, 1 lane")
        for w in WIDTHS:
            for threads in ("1", "2"):
                if (w, threads) == ("scalar", "1"):
                    continue
                got = self.fly(f"{w}{threads}.h5", "--simd", w, "--threads", threads)
                lanes = {"scalar": 1, "avx2": 4, "avx512": 8}[w]
                self.assertEqual(attr(got, "simd"), f"{w}, {lanes} lane{'s' if lanes > 1 else ''}")
                same_file(self, ref, got, self.tmp)
        # auto is the widest this machine runs.
        auto = attr(self.fly("auto.h5"), "simd")
        self.assertTrue(auto.startswith(WIDTHS[-1] + ","), auto)

    def test_a_lane_row_replays_bit_identical(self):
        got = self.fly("lanes.h5", "--simd", WIDTHS[-1], "--threads", "2")
        for run, variant in ((0, "ndi_rbf_ndo"), (7, "indi"), (9, "ndi")):
            code, text = ftcmc("replay", got, "--run", str(run), "--variant", variant, "--out", os.path.join(self.tmp, "r.h5"), "--force")
            self.assertEqual(code, 0, text)
            self.assertIn("bit-identical", text)

    def test_shards_flown_at_different_widths_merge_into_the_unsharded_file(self):
        ref = self.fly("whole.h5", "--simd", "scalar")
        parts = []
        for i, w in enumerate(["scalar", WIDTHS[-1]]):
            parts.append(self.fly(f"s{i}.h5", "--simd", w, "--shard", f"{i}/2"))
        merged = os.path.join(self.tmp, "merged.h5")
        code, text = ftcmc("merge", "--out", merged, *parts, "--quiet")
        self.assertEqual(code, 0, text)
        self.assertIn("scalar, 1 lane", attr(merged, "simd"))
        same_file(self, ref, merged, self.tmp)

    def test_searches_write_the_same_file_at_every_width(self):
        # falsify's start batch and local runs, rare's levels: batches of evaluations in lanes.
        for search in (("falsify", "falsify_hard", "--variant", "ndi_rbf_ndo", "--budget", "40", "--seed", "5"),
                       ("rare", "falsify_hard", "--variant", "ndi_rbf_ndo", "--method", "subset", "--samples-per-level", "40", "--max-levels", "2",
                        "--seed", "3"),
                       ("rare", "falsify_hard", "--variant", "ndi_rbf_ndo", "--method", "ce", "--samples-per-level", "40", "--max-levels", "2",
                        "--seed", "3")):
            files = []
            for w in ("scalar", WIDTHS[-1]):
                out = os.path.join(self.tmp, f"{search[0]}_{search[5]}_{w}.h5")
                code, text = ftcmc(*search, "--simd", w, "--threads", "2", "--out", out, "--quiet")
                self.assertEqual(code, 0, text)
                files.append(out)
            self.assertTrue(attr(files[1], "simd").startswith(WIDTHS[-1]))
            same_file(self, files[0], files[1], self.tmp)

    def test_an_unknown_or_missing_instruction_set_is_refused(self):
        code, text = ftcmc("campaign", "smoke", "--out", os.path.join(self.tmp, "x.h5"), "--simd", "sse9")
        self.assertEqual(code, 2, text)
        self.assertIn("--simd", text)
        self.assertFalse(os.path.exists(os.path.join(self.tmp, "x.h5")))
        if "avx512f" not in FLAGS:
            code, text = ftcmc("campaign", "smoke", "--out", os.path.join(self.tmp, "y.h5"), "--simd", "avx512")
            self.assertEqual(code, 2, text)
            self.assertIn("cannot run it", text)


if __name__ == "__main__":
    unittest.main()

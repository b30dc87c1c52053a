"""Shards and merge: shards (ragged, from --shard I/N and from Slurm's and OpenMPI's environment) merged
give the file a single process writes, by h5diff, with only the provenance attributes (created,
command, merged_from) removed first and the measured wall time left out; merge refuses what cannot be
merged and names the missing ranges. Run with Debian's python3 (h5py): FTCMC_CLI is the binary."""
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

# Four of paper_robustness's laws (the paper's, its ablation without learning, INDI with and without the
# NDO): the cost of these tests stays where it was when the campaign flew four.
LAWS = "campaign.variants=ndi,ndi_rbf_ndo,indi,indi_ndo"


class Shards(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="ftcmc-shards-")

    def tearDown(self):
        shutil.rmtree(self.dir)

    def path(self, name):
        return os.path.join(self.dir, name)

    def single(self, campaign, extra=()):
        out = self.path("single.h5")
        code, text = ftcmc("campaign", campaign, *extra, "--out", out, "--quiet")
        self.assertEqual(code, 0, text)
        return out

    def test_smoke_in_3_ragged_shards_merges_to_the_single_file(self):
        single = self.single("smoke")
        os.mkdir(self.path("shards"))
        for i in range(3):
            code, text = ftcmc("campaign", "smoke", "--shard", f"{i}/3", "--out", self.path("shards/s{shard}.h5"), "--quiet")
            self.assertEqual(code, 0, text)
        with h5py.File(self.path("shards/s1.h5")) as f:
            self.assertEqual((f.attrs["shard_index"], f.attrs["shard_count"]), (b"1", b"3"))
            self.assertEqual((f.attrs["run_begin"], f.attrs["run_end"]), (b"2", b"5"))  # floor(8/3), floor(16/3)
        code, text = ftcmc("merge", "--out", self.path("merged.h5"), self.path("shards"))
        self.assertEqual(code, 0, text)
        same_file(self, single, self.path("merged.h5"), self.dir)

    def test_paper_robustness_300_runs_through_slurm_and_openmpi_environments(self):
        extra = ("--runs", "300", "--set", "output.histories=failures,first:3", "--set", LAWS)
        single = self.single("paper_robustness", extra)
        for name, n, env_of in (
            ("slurm", 3, lambda i, n: {"SLURM_ARRAY_TASK_ID": str(5 + i), "SLURM_ARRAY_TASK_MIN": "5", "SLURM_ARRAY_TASK_MAX": str(4 + n),
                                        "SLURM_ARRAY_TASK_COUNT": str(n), "SLURM_ARRAY_JOB_ID": "77"}),
            ("openmpi", 7, lambda i, n: {"OMPI_COMM_WORLD_RANK": str(i), "OMPI_COMM_WORLD_SIZE": str(n)}),
        ):
            d = self.path(name)
            os.mkdir(d)
            for i in range(n):
                code, text = ftcmc("campaign", "paper_robustness", *extra, "--shard", "auto", "--out", os.path.join(d, "p{shard}.h5"),
                                   "--quiet", "--threads", "1", env=env_of(i, n))
                self.assertEqual(code, 0, text)
            code, text = ftcmc("merge", "--out", self.path(name + ".h5"), d, "--quiet")
            self.assertEqual(code, 0, text)
            same_file(self, single, self.path(name + ".h5"), self.dir)

    def test_a_killed_shard_resumes_and_merges_to_the_same_file(self):
        extra = ("--runs", "120", "--set", "output.histories=failures,first:3", "--set", LAWS)
        single = self.single("paper_robustness", extra)
        os.mkdir(self.path("k"))
        for i in (0, 2):
            code, text = ftcmc("campaign", "paper_robustness", *extra, "--shard", f"{i}/3", "--out", self.path("k/p{shard}.h5"), "--quiet")
            self.assertEqual(code, 0, text)
        p = subprocess.Popen([CLI, "campaign", "paper_robustness", *extra, "--shard", "1/3", "--out", self.path("k/p{shard}.h5"), "--quiet"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        journal = self.path("k/p1.h5.journal")
        t0 = time.time()
        while time.time() - t0 < 60 and not (os.path.exists(journal) and os.path.getsize(journal) > 20000):
            time.sleep(0.005)
        p.send_signal(signal.SIGKILL)
        p.wait()
        code, text = ftcmc("merge", "--out", self.path("m.h5"), self.path("k"))  # the killed shard is missing
        self.assertEqual(code, 2, text)
        self.assertIn("runs 40..79: shard 1 of 3", text)
        code, text = ftcmc("campaign", "paper_robustness", *extra, "--shard", "1/3", "--out", self.path("k/p{shard}.h5"), "--quiet", "--resume")
        self.assertEqual(code, 0, text)
        code, text = ftcmc("merge", "--out", self.path("m.h5"), self.path("k"))
        self.assertEqual(code, 0, text)
        same_file(self, single, self.path("m.h5"), self.dir)

    def test_merge_refuses_what_cannot_be_merged(self):
        s = [self.path(f"s{i}.h5") for i in range(4)]
        for i in range(4):
            code, text = ftcmc("campaign", "smoke", "--shard", f"{i}/4", "--out", s[i], "--quiet")
            self.assertEqual(code, 0, text)
        foreign = self.path("foreign.h5")
        self.assertEqual(ftcmc("campaign", "smoke", "--seed", "8", "--shard", "1/4", "--out", foreign, "--quiet")[0], 0)
        overlap = self.path("overlap.h5")
        self.assertEqual(ftcmc("campaign", "smoke", "--shard", "1/3", "--out", overlap, "--quiet")[0], 0)
        schema = self.path("schema.h5")
        shutil.copy(s[1], schema)
        with h5py.File(schema, "r+") as f:
            f.attrs.modify("schema_hash", b"0123456789abcdef")
        partial = self.path("partial.h5")
        shutil.copy(s[1], partial)
        with h5py.File(partial, "r+") as f:
            del f.attrs["complete"]  # modify() would keep the 1-byte NUL-terminated type, which holds ""
            f.attrs["complete"] = np.bytes_("0")
        journaled = self.path("journaled.h5")
        shutil.copy(s[1], journaled)
        code, text = ftcmc("campaign", "smoke", "--shard", "1/4", "--out", self.path("j.h5"), "--quiet")
        shutil.copy(s[1], journaled)
        with open(journaled + ".journal", "wb") as j, open(self._any_journal(), "rb") as src:
            j.write(src.read())
        cases = [
            ([s[0], s[2], s[3]], ["runs 2..3: shard 1 of 4", s[2]]),   # a gap: floor(8/4) .. floor(16/4) - 1
            ([s[0], s[1], s[2]], ["runs 6..7: shard 3 of 4"]),         # a gap at the end
            ([s[0], foreign, s[2], s[3]], ["another campaign", foreign]),
            ([s[0], s[1], overlap, s[2], s[3]], ["overlaps", overlap]),
            ([s[0], schema, s[2], s[3]], ["other metrics", schema]),
            ([s[0], partial, s[2], s[3]], ["incomplete", partial]),
            ([s[0], journaled, s[2], s[3]], ["journal beside it", journaled]),
            ([s[0], s[1], s[1], s[2], s[3]], ["given twice", s[1]]),
        ]
        for files, phrases in cases:
            out = self.path("m.h5")
            code, text = ftcmc("merge", "--out", out, *files)
            with self.subTest(phrases=phrases):
                self.assertEqual(code, 2, text)
                for ph in phrases:
                    self.assertIn(ph, text)
                self.assertFalse(os.path.exists(out))

    def _any_journal(self):
        """A real journal of some interrupted campaign: start one, stop it by SIGKILL once it wrote."""
        out = self.path("killed.h5")
        p = subprocess.Popen([CLI, "campaign", "paper_robustness", "--runs", "100", "--set", LAWS, "--out", out, "--quiet"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        t0 = time.time()
        while time.time() - t0 < 60 and not (os.path.exists(out + ".journal") and os.path.getsize(out + ".journal") > 5000):
            time.sleep(0.005)
        p.send_signal(signal.SIGKILL)
        p.wait()
        return out + ".journal"

    def test_shard_options(self):
        for args, env, phrase in (
            (["--shard", "auto"], {}, "found no shard index"),
            (["--shard", "3/3"], {}, "outside 0..2"),
            (["--shard", "0/9"], {}, "9 shards for 8 runs"),
            (["--shard", "auto"], {"JOB_COMPLETION_INDEX": "2"}, "use --shard auto/N"),
            (["--shard", "auto/3"], {"SLURM_ARRAY_TASK_ID": "4", "SLURM_ARRAY_TASK_MIN": "1", "SLURM_ARRAY_TASK_COUNT": "4"}, "number the array from 0"),
            (["--shard", "auto/4"], {"OMPI_COMM_WORLD_RANK": "1", "OMPI_COMM_WORLD_SIZE": "2"}, "but --shard auto/4"),
            (["--out", self.path("x{shard}.h5")], {}, "no --shard"),
        ):
            a = ["campaign", "smoke", "--quiet"] + args
            if "--out" not in a:
                a += ["--out", self.path("x.h5")]
            code, text = ftcmc(*a, env=env)
            with self.subTest(args=args, env=env):
                self.assertEqual(code, 2, text)
                self.assertIn(phrase, text)
        for env, expect in (({"JOB_COMPLETION_INDEX": "2"}, "k02"), ({"AWS_BATCH_JOB_ARRAY_INDEX": "3"}, "k03"),
                            ({"PMI_RANK": "1", "PMI_SIZE": "11"}, "k01")):
            code, text = ftcmc("campaign", "smoke", "--runs", "11", "--shard", "auto/11", "--out", self.path("k{shard}.h5"), "--quiet", env=env)
            with self.subTest(env=env):
                self.assertEqual(code, 0, text)
                self.assertTrue(os.path.exists(self.path(expect + ".h5")))


if __name__ == "__main__":
    unittest.main()

"""summary and replay on campaign files edited the way a damaged disk or a careless script would:
every one refused with exit code 2 and a message naming the file and the dataset, none crashing,
none printing numbers. Run with Debian's python3 (h5py): FTCMC_CLI is the binary under test."""
import os
import shutil
import subprocess
import tempfile
import unittest

import h5py
import numpy as np

CLI = os.environ["FTCMC_CLI"]


def ftcmc(*args, cwd=None):
    p = subprocess.run([CLI, *args], cwd=cwd, capture_output=True, text=True, errors="replace")
    return p.returncode, p.stdout + p.stderr


class HostileFiles(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.mkdtemp(prefix="ftcmc-hostile-")
        cls.base = os.path.join(cls.dir, "base.h5")
        code, text = ftcmc("campaign", "smoke", "--out", cls.base, "--quiet")
        assert code == 0, text

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.dir)

    def edited(self, name, edit):
        path = os.path.join(self.dir, name + ".h5")
        shutil.copy(self.base, path)
        with h5py.File(path, "r+") as f:
            edit(f)
        return path

    @staticmethod
    def replace(path, values, dtype=None):
        def edit(f):
            d = np.array(values, dtype=dtype or f[path].dtype)
            del f[path]
            f[path] = d
        return edit

    def test_every_edit_is_refused_with_the_dataset_named(self):
        n = len(h5py.File(self.base)["runs/run"])
        cases = {
            "variant_negative": (self.replace("runs/variant", [-5] * n), "/runs/variant"),
            "variant_huge": (self.replace("runs/variant", [10**6] * n), "/runs/variant"),
            "status_short": (self.replace("runs/status", [0] * 3), "differ in length"),
            "status_99": (self.replace("runs/status", [99] * n), "/runs/status"),
            "run_huge": (self.replace("runs/run", [10**12] * n), "/runs/run"),
            "run_fraction": (self.replace("runs/run", np.linspace(0, 1, n), "f8"), "/runs/run"),
            "run_twice": (self.replace("runs/run", [0] * n), "variant ndi twice"),
            "metric_short": (self.replace("runs/safety_margin", [0.5, 0.5]), "/runs/safety_margin"),
            "no_variants": (lambda f: f.__delitem__("summary/variants"), "not an ftcmc campaign output"),
            "format_2": (lambda f: f.attrs.modify("format_version", np.bytes_("2")), "format version"),
            "runs_attr": (lambda f: f.attrs.modify("runs", np.bytes_("1e30")), "'runs'"),
            "complete_attr": (lambda f: f.attrs.modify("complete", np.bytes_("x")), "'complete'"),
            "vlen_variants": (lambda f: (f["summary"].__delitem__("variants"),
                                         f["summary"].create_dataset("variants", data=["a", "b"], dtype=h5py.string_dtype())),
                              "fixed-length string"),
        }
        for name, (edit, phrase) in cases.items():
            path = self.edited(name, edit)
            for args in (["summary", path], ["replay", path, "--run", "1", "--out", path + ".replay.h5"]):
                code, text = ftcmc(*args)
                with self.subTest(case=name, command=args[0]):
                    self.assertEqual(code, 2, text)
                    self.assertIn(path, text)
                    if args[0] == "summary":
                        self.assertIn(phrase, text)
                    self.assertNotIn("failure_rate", text)
                    self.assertFalse(os.path.exists(path + ".replay.h5"))

    def test_edited_texts_and_inputs_are_caught_by_replay(self):
        def reseed(f):
            t = f.attrs["campaign_effective"]
            t = t.decode() if isinstance(t, bytes) else t
            f.attrs.modify("campaign_effective", np.bytes_(t.replace("seed = 7", "seed = 8")))
        code, text = ftcmc("replay", self.edited("reseeded", reseed), "--run", "1", "--out", os.path.join(self.dir, "r1.h5"))
        self.assertEqual(code, 2, text)
        self.assertIn("do not match its hash", text)

        def nudge(f):
            d = f["runs/faults.elevator.loe"][()]
            d[2] += 1e-9
            del f["runs/faults.elevator.loe"]
            f["runs/faults.elevator.loe"] = d
        code, text = ftcmc("replay", self.edited("nudged", nudge), "--run", "1", "--out", os.path.join(self.dir, "r2.h5"))
        self.assertEqual(code, 1, text)
        self.assertIn("input faults.elevator.loe: file", text)

    def test_truncated_and_foreign_files(self):
        cut = os.path.join(self.dir, "cut.h5")
        with open(self.base, "rb") as src, open(cut, "wb") as dst:
            dst.write(src.read(5000))
        junk = os.path.join(self.dir, "junk.h5")
        with open(junk, "wb") as f:
            f.write(b"\x00\x01\x02binary\xff\xfe" * 100)
        for path, phrase in ((cut, "truncated"), (junk, "not an HDF5 file")):
            code, text = ftcmc("summary", path)
            self.assertEqual(code, 2, text)
            self.assertIn(phrase, text)


if __name__ == "__main__":
    unittest.main()

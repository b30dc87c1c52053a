"""No lost result and no lying file: an output is written by one process at a time whatever the command,
an old output survives until its replacement is renamed over it, an edit in place changes the file the
user named, no temporary file outlives a signal, a file records the aircraft and k' table it flew and
readers cross-check a file's rows against the run range its hashed campaign gives. Each case is exit 2
with the file, key or variable named and nothing written or removed, or the right file. Run with
Debian's python3 (h5py): FTCMC_CLI is the binary under test."""
import fcntl
import hashlib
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
from ftcmc_files import CLI, fly_shards, ftcmc  # noqa: E402

DATA = os.environ["FTCMC_DATA_DIR"]


def keep_rows(f, keep):
    """Rewrites every /runs column of the open file with only the rows `keep` selects, its attributes kept."""
    for k in list(f["runs"].keys()):
        d = f["runs"][k][()][keep]
        attrs = dict(f["runs"][k].attrs)
        del f["runs"][k]
        f["runs"][k] = d
        for a, v in attrs.items():
            f["runs"][k].attrs[a] = v


def digest(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def dead_pid():
    p = subprocess.Popen(["true"])
    p.wait()
    return p.pid


def leftovers(folder):
    return sorted(n for n in os.listdir(folder) if ".tmp-" in n or n.endswith(".lock"))


class Outputs(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.base = tempfile.mkdtemp(prefix="ftcmc-outputs-base-")
        cls.smoke = os.path.join(cls.base, "smoke.h5")
        code, text = ftcmc("campaign", "smoke", "--out", cls.smoke, "--quiet")
        assert code == 0, text
        cls.shards = fly_shards("smoke", cls.base, 2, "--quiet")

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.base)

    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="ftcmc-outputs-")

    def tearDown(self):
        shutil.rmtree(self.dir)

    def path(self, name):
        return os.path.join(self.dir, name)

    def copy(self, src, name):
        dst = self.path(name)
        shutil.copy(src, dst)
        return dst

    def refused(self, args, *phrases, env=None):
        code, text = ftcmc(*args, env=env)
        self.assertEqual(code, 2, f"{args}: {text}")
        for p in phrases:
            self.assertIn(p, text, args)
        return text

    # ---- data lost or silently replaced ----------------------------------------------------------

    def test_merge_takes_the_output_lock_and_refuses_an_output_that_exists(self):
        out = self.path("X.h5")
        with open(out + ".lock", "w") as lock:  # another writer of X.h5 (a campaign, a merge) holds it
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
            for force in ((), ("--force",)):
                self.refused(("merge", "--out", out, *self.shards, *force), "being written by another ftcmc", "X.h5")
                self.assertFalse(os.path.exists(out))
        with open(out, "w") as f:
            f.write("not ours")
        self.refused(("merge", "--out", out, *self.shards), "output exists")
        with open(out) as f:
            self.assertEqual(f.read(), "not ours")
        code, text = ftcmc("merge", "--out", out, *self.shards, "--force", "--quiet")
        self.assertEqual(code, 0, text)
        self.assertEqual(leftovers(self.dir), [])

    def test_every_writer_of_an_output_takes_its_lock(self):
        out = self.path("Y.h5")
        with open(out + ".lock", "w") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
            for args in (("simulate", "paper"),
                         ("replay", self.smoke, "--run", "1"),
                         ("campaign", "smoke", "--runs", "2"),
                         ("falsify", "smoke", "--variant", "ndi", "--budget", "4")):
                self.refused((*args, "--out", out, "--force"), "being written by another ftcmc")
                self.assertFalse(os.path.exists(out), args)

    def test_campaign_force_keeps_the_old_output_until_the_new_one_replaces_it(self):
        out = self.path("C.h5")
        shutil.copy(self.smoke, out)
        old = digest(out)
        p = subprocess.Popen([CLI, "campaign", "paper_robustness", "--runs", "200", "--threads", "1", "--set", "campaign.variants=ndi",
                              "--out", out, "--force", "--quiet"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        t0 = time.time()
        while not (os.path.exists(out + ".journal") and os.path.getsize(out + ".journal") > 4096) and time.time() - t0 < 60:
            time.sleep(0.02)
        p.send_signal(signal.SIGKILL)
        p.wait()
        self.assertEqual(digest(out), old)  # the old complete file, whole
        code, text = ftcmc("summary", out)
        self.assertEqual(code, 0, text)
        self.assertTrue(os.path.exists(out + ".journal"))
        code, text = ftcmc("campaign", "paper_robustness", "--runs", "200", "--threads", "2", "--set", "campaign.variants=ndi",
                           "--out", out, "--resume", "--quiet")
        self.assertEqual(code, 0, text)
        with h5py.File(out) as f:
            self.assertEqual(f.attrs["runs"], b"200")
            self.assertEqual(f.attrs["complete"], b"1")

    def test_sensitivity_edits_a_link_s_target_and_refuses_hard_links(self):
        real = self.copy(self.smoke, "real.h5")
        link = self.path("link.h5")
        os.symlink(real, link)
        code, text = ftcmc("sensitivity", link, "--permutations", "99")
        self.assertEqual(code, 0, text)
        self.assertTrue(os.path.islink(link))
        with h5py.File(real) as f:
            self.assertIn("sensitivity", f)
        self.assertEqual(leftovers(self.dir), [])
        hard = self.path("hard.h5")
        os.link(real, hard)
        before = digest(real)
        self.refused(("sensitivity", hard, "--permutations", "99"), "hard links", "--no-write")
        self.assertEqual(os.stat(real).st_ino, os.stat(hard).st_ino)
        self.assertEqual(digest(real), before)

    def test_no_temporary_file_outlives_a_signal_and_stale_ones_are_removed(self):
        # A merge big enough to be caught writing: every run's history kept.
        src = self.path("big.h5")
        code, text = ftcmc("campaign", "smoke", "--runs", "60", "--set", "output.histories=all", "--set", "output.log_rate=200",
                           "--out", src, "--quiet")
        self.assertEqual(code, 0, text)
        out = self.path("M.h5")
        for sig in (signal.SIGTERM, signal.SIGINT):
            caught = False
            for _ in range(5):
                p = subprocess.Popen([CLI, "merge", "--out", out, src, "--force", "--quiet"], stdout=subprocess.DEVNULL,
                                     stderr=subprocess.DEVNULL)
                tmp = f"{out}.tmp-{p.pid}"
                t0 = time.time()
                while p.poll() is None and not os.path.exists(tmp) and time.time() - t0 < 30:
                    time.sleep(0.001)
                if p.poll() is None:
                    p.send_signal(sig)
                p.wait()
                caught = caught or p.returncode == -sig
                self.assertEqual(leftovers(self.dir), [], sig)
                if caught:
                    break
            self.assertTrue(caught, f"merge finished before {sig} five times")
        # What a kill -9 leaves (a dead process's temporary file) goes with the next write of the name.
        stale = f"{out}.tmp-{dead_pid()}"
        with open(stale, "w") as f:
            f.write("x" * 1000)
        code, text = ftcmc("merge", "--out", out, *self.shards, "--force", "--quiet")
        self.assertEqual(code, 0, text)
        self.assertFalse(os.path.exists(stale))
        for args in (("simulate", "paper"), ("replay", self.smoke, "--run", "0")):
            stale = self.path(f"R.h5.tmp-{dead_pid()}")
            open(stale, "w").close()
            code, text = ftcmc(*args, "--out", self.path("R.h5"), "--force")
            self.assertIn(code, (0, 3), text)
            self.assertFalse(os.path.exists(stale), args)

    # ---- files and messages that lie ---------------------------------------------------------------

    def test_a_file_records_the_aircraft_and_k_table_it_flew(self):
        with open(os.path.join(DATA, "aircraft", "aerosonde_mavsim.ini")) as f:
            mavsim = f.read()
        kp_src = os.path.join(DATA, "reference", "icing_kprime_twin_otter.csv")
        with open(kp_src) as f:
            kp = f.read().replace("-2.96296", "-1.5")  # another k' table: Cn_beta's factor
        kp_file = self.path("kprime_other.csv")
        with open(kp_file, "w") as f:
            f.write(kp)
        scen = self.path("paper_mavsim.ini")
        with open(os.path.join(DATA, "scenarios", "paper.ini")) as f:
            text = f.read()
        self.assertIn("file = aerosonde ", text)
        with open(scen, "w") as f:
            f.write(text.replace("file = aerosonde ", "file = aerosonde_mavsim ", 1))
        camp = self.path("c.ini")
        with open(os.path.join(DATA, "smoke.ini")) as f:
            ctext = f.read()
        with open(camp, "w") as f:
            f.write(ctext.replace("scenarios/paper.ini", scen))
        cases = (
            ("set", ("smoke", "--set", "aircraft.file=aerosonde_mavsim"), mavsim, None),
            ("scenario", (camp,), mavsim, None),
            ("kprime", ("smoke", "--set", f"aircraft.icing.kprime_file={kp_file}", "--set", "icing.eta_final=0.3"), None, kp),
        )
        for name, args, aircraft, kprime in cases:
            out = self.path(name + ".h5")
            code, text = ftcmc("campaign", *args, "--runs", "3", "--out", out, "--quiet")
            self.assertEqual(code, 0, f"{name}: {text}")
            with h5py.File(out) as f:
                if aircraft is not None:
                    self.assertEqual(f.attrs["aircraft_text"].decode(), aircraft, name)
                if kprime is not None:
                    self.assertEqual(f.attrs["kprime_text"].decode(), kprime, name)
            for run in (0, 1, 2):
                code, text = ftcmc("replay", out, "--run", str(run), "--variant", "ndi", "--out", self.path(f"{name}{run}.h5"))
                self.assertEqual(code, 0, f"{name} run {run}: {text}")
                self.assertIn("bit-identical", text)
            with h5py.File(self.path(f"{name}0.h5")) as f, h5py.File(out) as g:
                if aircraft is not None:
                    self.assertEqual(f.attrs["aircraft_file"].decode(), aircraft, name)
                self.assertNotEqual(f.attrs["scenario_text"], g.attrs["scenario_text"])  # the run's own values
        for key in ("aircraft.file=choice(aerosonde, aerosonde_mavsim)", f"aircraft.icing.kprime_file=choice({kp_file}, {kp_src})"):
            self.refused(("campaign", "smoke", "--set", "dispersions." + key, "--out", self.path("d.h5")), "cannot be dispersed: names a file")
            self.assertFalse(os.path.exists(self.path("d.h5")))
        out = self.path("sim.h5")
        code, text = ftcmc("simulate", "paper", "--set", f"aircraft.icing.kprime_file={kp_file}",
                           "--out", out, "--quiet")
        self.assertEqual(code, 0, text)
        with h5py.File(out) as f:
            self.assertEqual(f.attrs["kprime_text"].decode(), kp)
        inputs = os.path.join(DATA, "inputs", "doublet.csv")
        out = self.path("open.h5")
        code, text = ftcmc("simulate", "--trim-airspeed", "25", "--inputs", inputs, "--relative-inputs", "--duration", "1", "--out", out)
        self.assertEqual(code, 0, text)
        with h5py.File(out) as f, open(inputs) as g:
            self.assertEqual(f.attrs["inputs_text"].decode(), g.read())

    def test_launcher_variables_are_checked_before_anything_runs(self):
        tiny = ("campaign", "smoke", "--runs", "6", "--shard", "auto", "--out", self.path("o-{shard}.h5"))
        cases = [
            ({"SLURM_ARRAY_TASK_ID": "2", "SLURM_ARRAY_TASK_MIN": "4", "SLURM_ARRAY_TASK_COUNT": "3"}, "below $SLURM_ARRAY_TASK_MIN"),
            ({"SLURM_ARRAY_TASK_ID": "5", "SLURM_ARRAY_TASK_MIN": "0", "SLURM_ARRAY_TASK_STEP": "2", "SLURM_ARRAY_TASK_COUNT": "3"},
             "not on the array's step"),
            ({"SLURM_ARRAY_TASK_ID": "4", "SLURM_ARRAY_TASK_MIN": "1", "SLURM_ARRAY_TASK_MAX": "9", "SLURM_ARRAY_TASK_COUNT": "3"},
             "is not MIN..MAX:STEP"),
            ({"SLURM_ARRAY_TASK_ID": "1", "SLURM_ARRAY_TASK_MIN": "0", "SLURM_ARRAY_TASK_COUNT": "3", "OMPI_COMM_WORLD_SIZE": "4",
              "OMPI_COMM_WORLD_RANK": "1"}, "$OMPI_COMM_WORLD_SIZE"),
            ({"FTCMC_SHARD_COUNT": "3"}, "$FTCMC_SHARD_INDEX is not"),
            ({"OMPI_COMM_WORLD_RANK": "-1", "OMPI_COMM_WORLD_SIZE": "3"}, "$OMPI_COMM_WORLD_RANK"),
            ({"PMI_RANK": "3", "PMI_SIZE": "3"}, "outside 0..2"),
        ]
        for env, phrase in cases:
            for quiet in ((), ("--quiet",)):
                self.refused((*tiny, *quiet), phrase, "--shard", env=env)
                self.assertEqual(os.listdir(self.dir), [], env)

    def test_readers_cross_check_the_rows_against_the_stored_campaign(self):
        def drop_a_run(path):
            """Deletes the rows of one run without a history from every /runs dataset; complete stays 1."""
            with h5py.File(path, "r+") as f:
                runs = f["runs/run"][()]
                kept = set(f["timeseries/index_run"][()]) if "timeseries/index_run" in f else set()
                run = next(r for r in sorted(set(runs)) if r not in kept)
                keep = runs != run
                keep_rows(f, keep)

        cut = self.copy(self.smoke, "cut.h5")
        drop_a_run(cut)
        self.refused(("summary", cut), "says complete, but /runs holds 14 rows", "cut.h5")
        self.refused(("replay", cut, "--run", "1", "--out", self.path("r.h5")), "says complete")
        self.refused(("sensitivity", cut), "says complete")
        shard = self.copy(self.shards[1], "s1.h5")
        drop_a_run(shard)
        self.refused(("merge", "--out", self.path("m.h5"), self.shards[0], shard), "says complete", "s1.h5")
        self.assertEqual(sorted(os.listdir(self.dir)), ["cut.h5", "s1.h5"])
        raised = self.copy(self.shards[0], "s0.h5")
        with h5py.File(raised, "r+") as f:
            del f.attrs["run_end"]
            f.attrs["run_end"] = np.bytes_("5")
        self.refused(("merge", "--out", self.path("m.h5"), raised, self.shards[1]), "not those of shard 0 of 2")
        fewer = [self.copy(s, f"f{i}.h5") for i, s in enumerate(self.shards)]
        for p in fewer:
            with h5py.File(p, "r+") as f:
                del f.attrs["runs"]
                f.attrs["runs"] = np.bytes_("5")
        self.refused(("merge", "--out", self.path("m.h5"), *fewer), "'runs' = '5' is not the stored campaign's ('8')")
        self.refused(("summary", fewer[0]), "'runs' = '5'")
        self.assertFalse(os.path.exists(self.path("m.h5")))
        # A history row that names a run the file has no row of.
        idx = self.copy(self.smoke, "idx.h5")
        with h5py.File(idx, "r+") as f:
            d = f["timeseries/index_run"][()]
            d[0] = 1000
            del f["timeseries/index_run"]
            f["timeseries/index_run"] = d
        for args in (("summary", idx), ("replay", idx, "--run", "1", "--out", self.path("r.h5"))):
            self.refused(args, "/timeseries/index_")

    def test_search_and_saltelli_files_say_what_their_numbers_are(self):
        rare = self.path("rare.h5")
        code, text = ftcmc("rare", "falsify_hard", "--variant", "ndi_rbf_ndo", "--method", "subset", "--samples-per-level", "20",
                           "--max-levels", "2", "--set", "output.histories=none", "--out", rare, "--quiet")
        self.assertEqual(code, 0, text)
        code, text = ftcmc("summary", rare)
        self.assertEqual(code, 0, text)
        self.assertIn("subset simulation search", text)
        self.assertIn("failure probability p_f", text)
        self.assertNotIn("Clopper-Pearson", text)
        code, text = ftcmc("summary", rare, "--json")
        self.assertEqual(code, 0, text)
        j = json.loads(text)
        self.assertIsNone(j["variants"][0]["failure_rate"])
        self.assertTrue(any(line.startswith("failure probability p_f") for line in j["search_result"]))
        self.refused(("sensitivity", rare), "is the file of a search")
        self.refused(("rare", "falsify_hard", "--variant", "ndi_rbf_ndo", "--method", "subset", "--samples-per-level", "10",
                      "--out", self.path("one.h5")),
                     "--samples-per-level", "at least 2")
        salt = self.path("salt.h5")
        code, text = ftcmc("campaign", "smoke", "--set", "campaign.design=saltelli", "--runs", "4", "--out", salt, "--quiet")
        self.assertEqual(code, 0, text)
        code, text = ftcmc("summary", salt, "--json")
        self.assertEqual(code, 0, text)
        j = json.loads(text)
        self.assertEqual(j["rates_over"], "the A and B rows of the Saltelli design")
        self.assertEqual(j["variants"][0]["runs"], 8)  # 2 N of the N (d + 2) = 28 rows
        rep = self.path("report")
        code = subprocess.run(["/usr/bin/python3", os.path.join(os.path.dirname(__file__), "..", "..", "analysis", "campaign_report.py"),
                               rare, "--out", rep], capture_output=True, text=True)
        self.assertEqual(code.returncode, 0, code.stdout + code.stderr)
        with open(os.path.join(rep, "index.md")) as f:
            index = f.read()
        self.assertIn("p_f", index)
        self.assertNotIn("95 % CI", index)

    def test_partial_files_are_called_partial(self):
        out = self.path("P.h5")
        code, text = ftcmc("campaign", "smoke", "--set", "campaign.design=saltelli", "--runs", "6", "--out", out, "--quiet")
        self.assertEqual(code, 0, text)
        with h5py.File(out, "r+") as f:
            del f.attrs["complete"]
            f.attrs["complete"] = np.bytes_("0")
            keep = f["runs/run"][()] < 14  # the first two base points' rows (7 per base point)
            keep_rows(f, keep)
            for k in ("index_run", "index_variant", "length"):  # no history row is left either
                d = f["timeseries"][k][()][:0]
                del f["timeseries"][k]
                f["timeseries"][k] = d
        code, text = ftcmc("sensitivity", out, "--bootstrap", "100")
        self.assertEqual(code, 0, text)
        self.assertIn("PARTIAL file (complete = 0): 28 of 84 rows", text)
        self.assertIn("4 base points not in this partial file", text)
        with h5py.File(out) as f:
            self.assertEqual(f["sensitivity/sobol/safety_margin"].attrs["complete"], 0)

    def test_replay_refuses_a_run_the_file_does_not_hold(self):
        self.refused(("replay", self.shards[1], "--run", "1", "--out", self.path("r.h5")), "has no row for run 1", "runs 4..7")
        self.assertEqual(os.listdir(self.dir), [])

    # ---- silent acceptance and unclear messages ---------------------------------------------------

    def test_silent_acceptances_are_refused(self):
        o = self.path("o.h5")
        for value in ("ndi, ndi_rbf_ndo,", ",ndi", "ndi,,ndi_rbf"):
            self.refused(("campaign", "smoke", "--set", "campaign.variants=" + value, "--out", o), "campaign.variants")
        self.refused(("campaign", "smoke", "--set", "output.histories=failures,", "--out", o), "output.histories", "ends with a comma")
        self.refused(("simulate", "paper", "--set", "reference.roll_deg=10:5,,20:0", "--out", o), "reference.roll_deg")
        self.refused(("sensitivity", self.smoke, "--permutations", "50", "--no-write"), "--permutations", "at least 99")
        salt = self.path("salt.h5")
        code, text = ftcmc("campaign", "smoke", "--set", "campaign.design=saltelli", "--runs", "4", "--out", salt, "--quiet")
        self.assertEqual(code, 0, text)
        self.refused(("sensitivity", salt, "--bootstrap", "1", "--no-write"), "--bootstrap", "at least 100")
        code, text = ftcmc("sensitivity", self.smoke, "--permutations", "0", "--no-write", "--json")
        self.assertEqual(code, 0, text)
        for k in json.loads(text)["variants"][0]["keys"]:
            self.assertIsNone(k["p_value"])  # none computed, never p = 1
        for extra in (("--start-points", "0"), ("--local-budget", "0"), ("--start-points", "3", "--method", "crs2"),
                      ("--local-budget", "5", "--method", "random")):
            self.refused(("falsify", "smoke", "--variant", "ndi", "--budget", "8", *extra, "--out", o), extra[0])
        bad = self.copy(self.smoke, "bad.h5")
        with h5py.File(bad, "r+") as f:
            d = f["runs/variant"][()]
            d[3] = -5
            del f["runs/variant"]
            f["runs/variant"] = d
        r = subprocess.run(["/usr/bin/python3", os.path.join(os.path.dirname(__file__), "..", "..", "analysis", "campaign_report.py"),
                            bad, "--out", self.path("rep")], capture_output=True, text=True)
        self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
        self.assertIn("/runs/variant", r.stderr)
        self.assertFalse(os.path.exists(o))

    def test_messages_name_the_right_option_file_and_range(self):
        self.refused(("sensitivity", self.smoke, "--margin", "margin_nope"), "key '--margin'", "margin_attitude")
        folder = self.path("sh")
        os.mkdir(folder)
        for s in self.shards:
            shutil.copy(s, folder)
        self.refused(("merge", "--out", os.path.join(folder, "s0.h5.journal"), folder), "named like the journal")
        self.refused(("campaign", "smoke", "--out", self.path("x.h5.lock")), "named like the journal")
        self.assertEqual(sorted(os.listdir(folder)), ["s0.h5", "s1.h5"])
        # A search with only its journal left: the message says so.
        out = self.path("f.h5")
        p = subprocess.Popen([CLI, "falsify", "smoke", "--variant", "ndi", "--budget", "200", "--margin", "margin_altitude",
                              "--threads", "1", "--out", out, "--quiet"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        t0 = time.time()
        while not (os.path.exists(out + ".journal") and os.path.getsize(out + ".journal") > 2048) and time.time() - t0 < 60:
            time.sleep(0.02)
        p.send_signal(signal.SIGKILL)
        p.wait()
        self.assertFalse(os.path.exists(out))
        self.refused(("falsify", "smoke", "--variant", "ndi", "--budget", "200", "--margin", "margin_altitude", "--out", out),
                     "the journal", "of an interrupted falsify", "--resume")
        # Run ranges: both ends included, in every message.
        code, text = ftcmc("campaign", "smoke", "--shard", "1/2", "--out", self.path("q.h5"))
        self.assertEqual(code, 0, text)
        self.assertIn("runs 4..7", text)
        self.refused(("campaign", "smoke", "--shard", "0/2", "--out", self.path("q.h5"), "--resume"), "runs 4..7", "runs 0..3")
        # The RBF's kernel limit, stated as it is: paper.ini writes 7 centres, 7^2 + 1 kernels on the 2-D input.
        self.refused(("simulate", "paper", "--set", "rbf.input=command_rate", "--out", self.path("cr.h5")),
                     "paper.ini:", "key 'rbf.centres'", "at most 5 centres here")
        code, text = ftcmc("simulate", "paper", "--set", "rbf.input=command_rate", "--set", "rbf.centres=5",
                           "--out", self.path("cr.h5"), "--quiet")
        self.assertEqual(code, 0, text)
        self.refused(("simulate", "paper", "--set", "rbf.centres=32", "--out", self.path("c32.h5")), "rbf.centres", "at most 31 centres")


if __name__ == "__main__":
    unittest.main()

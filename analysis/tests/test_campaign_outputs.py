"""The campaign file as an external tool sees it (h5py), and the analysis scripts on the smoke output."""
import os
import subprocess
import sys
import tempfile
import unittest

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
CLI = os.environ.get("FTCMC_CLI", "ftcmc")


def text(v):
    return v.decode() if isinstance(v, bytes) else str(v)


class CampaignOutputs(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.out = os.path.join(cls.tmp.name, "smoke.h5")
        subprocess.run([CLI, "campaign", "smoke", "--out", cls.out, "--quiet"], check=True, capture_output=True)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_layout_reads_with_h5py(self):
        with h5py.File(self.out, "r") as f:
            self.assertEqual(text(f.attrs["format_version"]), "1")
            for a in ("ftcmc_version", "git_commit", "campaign_text", "scenario_text", "hash", "seed", "design", "created"):
                self.assertIn(a, f.attrs)
            runs = f["runs"]
            n = len(runs["run"])
            self.assertEqual(n, 8 * 2)
            for name, ds in runs.items():
                self.assertEqual(ds.shape, (n,), name)
                self.assertIn("long_name", ds.attrs, name)
            # sorted by run, then variant
            key = runs["run"][()] * 10 + runs["variant"][()]
            self.assertTrue(np.all(np.diff(key) > 0))
            enum = dict(item.split(":") for item in text(runs["status"].attrs["enum"]).split(","))
            self.assertEqual(enum["0"], "ok")
            for i in range(n):
                self.assertEqual(enum[str(runs["status"][i])], text(runs["status_name"][i]))
            self.assertEqual(text(runs["faults.elevator.loe"].attrs["units"]), "1")
            self.assertIn("enum", runs["faults.pitot.mode"].attrs)
            ts = f["timeseries"]
            rows = len(ts["index_run"])
            self.assertGreater(rows, 0)
            self.assertEqual(ts["phi"].dtype, np.float32)
            self.assertEqual(ts["phi"].shape[0], rows)
            # SZIP, HDF5's built-in filter: h5py reads it without a plug-in.
            self.assertEqual(ts["phi"].compression, "szip")
            self.assertEqual(ts["phi"].compression_opts, ("nn", 16))
            self.assertTrue(np.isfinite(ts["phi"][0, :2]).all())
            s = f["summary"]
            self.assertEqual([text(v) for v in s["variants"][()]], ["ndi", "ndi_rbf_ndo"])
            self.assertEqual(s["status_counts"].shape, (2, 8))
            self.assertEqual(text(s["status_names"][()][-1]), "invalid_input")
            self.assertTrue(np.all(s["failure_rate_ci_low"][()] <= s["failure_rate"][()]))
            self.assertTrue(np.all(s["failure_rate"][()] <= s["failure_rate_ci_high"][()]))
            self.assertEqual(s["quantiles/att_rms_phi"].shape, (2, 3))
            # the safety margin is <= 0 exactly for the runs that tripped a criterion
            st, m = runs["status"][()], runs["safety_margin"][()]
            tripped = (st >= 1) & (st <= 3)
            self.assertTrue(np.all(m[tripped] <= 0))
            self.assertTrue(np.all(m[st == 0] > 0))

    def test_campaign_report(self):
        out = os.path.join(self.tmp.name, "report")
        r = subprocess.run([sys.executable, os.path.join(HERE, "..", "campaign_report.py"), self.out, "--out", out],
                           capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        files = os.listdir(out)
        for must in ("metrics_cdf.png", "scatter.png", "estimation_errors.png", "index.md",
                     "failure_vs_faults.elevator.loe.png"):
            self.assertIn(must, files)
        with open(os.path.join(out, "index.md")) as f:
            self.assertIn("| ndi_rbf_ndo |", f.read())

    def test_a_word_choice_is_one_bin_per_category_labelled_with_its_words(self):
        sys.path.insert(0, os.path.join(HERE, ".."))
        import campaign_report  # noqa: E402

        fm = os.path.join(self.tmp.name, "fm.h5")
        subprocess.run([CLI, "campaign", "fault_modes", "--runs", "40", "--set", "campaign.variants=ndi_rbf_ndo",
                        "--set", "output.histories=none", "--out", fm, "--quiet"], check=True, capture_output=True)
        figs = {}
        save = campaign_report.ftcmc_h5.save
        campaign_report.ftcmc_h5.save = lambda fig, out, **kw: figs.__setitem__(os.path.basename(out), fig)
        try:
            self.assertEqual(campaign_report.main([fm, "--out", os.path.join(self.tmp.name, "fmr")]), 0)
        finally:
            campaign_report.ftcmc_h5.save = save
        self.addCleanup(lambda: [campaign_report.plt.close(f) for f in figs.values()])
        ax = figs["failure_vs_faults.aileron.mode.png"].axes[0]
        self.assertEqual([t.get_text() for t in ax.get_xticklabels()], ["none", "loe", "bias", "stuck", "hardover"])
        with h5py.File(fm) as f:
            mode, status = f["runs/faults.aileron.mode"][()], f["runs/status"][()]
        rates = ax.containers[0].lines[0].get_ydata()  # the errorbar's points, one per category
        flown = status != 7  # invalid_input rows were not flown: no failure, no run
        for i, got in enumerate(rates):
            n = int((flown & (mode == i)).sum())
            want = (status[flown & (mode == i)] != 0).sum() / n if n else np.nan
            np.testing.assert_equal(got, want)

    def test_replay_then_plot_run(self):
        rp = os.path.join(self.tmp.name, "run3.h5")
        r = subprocess.run([CLI, "replay", self.out, "--run", "3", "--variant", "ndi_rbf_ndo", "--out", rp],
                           capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("bit-identical", r.stdout)
        p = subprocess.run([sys.executable, os.path.join(HERE, "..", "plot_run.py"), rp, "--out",
                            os.path.join(self.tmp.name, "run3")], capture_output=True, text=True)
        self.assertEqual(p.returncode, 0, p.stderr)


if __name__ == "__main__":
    unittest.main()

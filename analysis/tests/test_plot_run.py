"""plot_run.py on real closed-loop runs: the four figures, two runs overlaid, and its error paths."""
import os
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPT = os.path.join(HERE, "..", "plot_run.py")
CLI = os.environ.get("FTCMC_CLI", "ftcmc")


class PlotRun(unittest.TestCase):
    def test_four_figures(self):
        with tempfile.TemporaryDirectory() as tmp:
            h5 = os.path.join(tmp, "run.h5")
            subprocess.run([CLI, "simulate", "paper", "--out", h5, "--quiet"], check=True, capture_output=True)
            out = os.path.join(tmp, "plots")
            r = subprocess.run([sys.executable, SCRIPT, h5, "--out", out], capture_output=True, text=True)
            self.assertEqual(r.returncode, 0, r.stderr)
            for name in ("attitude.png", "actuator_faults.png", "sensor_faults.png", "controls.png"):
                with open(os.path.join(out, name), "rb") as f:
                    self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n", name)

    def test_two_laws_overlaid_with_the_first_failure_marked(self):
        sys.path.insert(0, os.path.join(HERE, ".."))
        import plot_run  # noqa: E402

        with tempfile.TemporaryDirectory() as tmp:
            a, b = os.path.join(tmp, "a.h5"), os.path.join(tmp, "b.h5")
            subprocess.run([CLI, "simulate", "paper", "--out", a, "--quiet"], check=True, capture_output=True)
            # Flown on past a tight criterion: the history runs to 60 s, the failure at its time.
            subprocess.run([CLI, "simulate", "paper", "--set", "controller.variant=indi_ndo", "--set", "failure.attitude_error_deg=1",
                            "--set", "failure.stop=false", "--out", b, "--quiet"], check=True, capture_output=True)
            import h5py
            with h5py.File(b) as f:
                t_fail = float(f.attrs["t_fail"])
                reason = f.attrs["reason"]
                reason = reason.decode() if isinstance(reason, bytes) else reason
                self.assertAlmostEqual(f["timeseries/time"][-1], 60.0)
            self.assertTrue(reason.endswith(f"at {t_fail:.2f} s"), reason)
            figs = {}
            save = plot_run.ftcmc_h5.save
            plot_run.ftcmc_h5.save = lambda fig, out, dpi=110: figs.__setitem__(os.path.basename(out), fig)
            try:
                self.assertEqual(plot_run.main([a, b, "--out", os.path.join(tmp, "p")]), 0)
            finally:
                plot_run.ftcmc_h5.save = save
            self.addCleanup(lambda: [plot_run.plt.close(f) for f in figs.values()])
            self.assertEqual(sorted(figs), ["actuator_faults.png", "attitude.png", "controls.png", "sensor_faults.png"])
            roll = figs["attitude.png"].axes[0]
            labels = [l.get_label() for l in roll.lines]
            self.assertEqual(labels[:3], ["reference", "ndi_rbf_ndo", "indi_ndo"])
            # The dotted failure line of the second run, at its t_fail.
            marks = [l for l in roll.lines if l.get_linestyle() == ":"]
            self.assertEqual(len(marks), 1)
            self.assertAlmostEqual(marks[0].get_xdata()[0], t_fail)
            r = subprocess.run([sys.executable, SCRIPT, a, b, "--labels", "one", "--out", tmp], capture_output=True, text=True)
            self.assertEqual(r.returncode, 2)
            self.assertIn("1 labels for 2 files", r.stderr)

    def test_open_loop_file_is_rejected(self):
        with tempfile.TemporaryDirectory() as tmp:
            h5 = os.path.join(tmp, "ol.h5")
            csv = os.path.join(tmp, "in.csv")
            with open(csv, "w") as f:
                f.write("t,delta_e,delta_a,delta_r,delta_t\n0,0,0,0,0\n")
            subprocess.run([CLI, "simulate", "--trim-airspeed", "25", "--relative-inputs", "--inputs", csv,
                            "--duration", "1", "--out", h5], check=True, capture_output=True)
            r = subprocess.run([sys.executable, SCRIPT, h5, "--out", tmp], capture_output=True, text=True)
            self.assertEqual(r.returncode, 2)
            self.assertIn("not a closed-loop run", r.stderr)


if __name__ == "__main__":
    unittest.main()

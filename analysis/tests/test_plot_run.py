"""plot_run.py on a real closed-loop run: the four figures, and its error path."""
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

"""plot_timeseries.py on a real ftcmc output file, and its error path."""
import os
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPT = os.path.join(HERE, "..", "plot_timeseries.py")
CLI = os.environ.get("FTCMC_CLI", "ftcmc")
DATA = os.environ.get("FTCMC_DATA_DIR", "")


class PlotTimeseries(unittest.TestCase):
    def test_plot_from_simulation(self):
        with tempfile.TemporaryDirectory() as tmp:
            h5 = os.path.join(tmp, "run.h5")
            png = os.path.join(tmp, "run.png")
            subprocess.run([CLI, "simulate", "--trim-airspeed", "25", "--relative-inputs", "--inputs",
                            os.path.join(DATA, "inputs", "doublet.csv"), "--duration", "4", "--out", h5],
                           check=True, capture_output=True)
            r = subprocess.run([sys.executable, SCRIPT, h5, "--out", png], capture_output=True, text=True)
            self.assertEqual(r.returncode, 0, r.stderr)
            with open(png, "rb") as f:
                self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")
            self.assertGreater(os.path.getsize(png), 20000)

    def test_missing_file_is_a_clear_error(self):
        r = subprocess.run([sys.executable, SCRIPT, "/nonexistent/run.h5"], capture_output=True, text=True)
        self.assertEqual(r.returncode, 2)
        self.assertIn("plot_timeseries: error", r.stderr)


if __name__ == "__main__":
    unittest.main()

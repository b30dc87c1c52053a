"""The shared loader: units and long_name read with the data, radians shown in degrees, labels from the
file, and no analysis script that writes a unit by hand."""
import glob
import math
import os
import re
import sys
import tempfile
import unittest

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, ".."))
import ftcmc_h5  # noqa: E402


class Loader(unittest.TestCase):
    def test_units_drive_the_display(self):
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "x.h5")
            with h5py.File(path, "w") as f:
                for name, units, long_name in (("phi", "rad", "roll angle"), ("p", "rad/s", "body roll rate"),
                                               ("Va", "m/s", "airspeed"), ("eta", "1", "icing severity")):
                    d = f.create_dataset(f"timeseries/{name}", data=np.array([0.0, 0.5]))
                    d.attrs["units"] = np.bytes_(units)
                    d.attrs["long_name"] = np.bytes_(long_name)
            with h5py.File(path) as f:
                g = ftcmc_h5.read_group(f, "timeseries")
            y, unit = ftcmc_h5.shown(g["phi"])
            self.assertEqual(unit, "deg")
            self.assertAlmostEqual(y[1], 0.5 * 180 / math.pi)
            self.assertEqual(ftcmc_h5.label(g["p"]), "body roll rate [deg/s]")
            self.assertEqual(ftcmc_h5.label(g["Va"], "true airspeed"), "true airspeed [m/s]")
            self.assertEqual(ftcmc_h5.label(g["eta"]), "icing severity [-]")
            self.assertEqual(ftcmc_h5.shown(g["Va"])[0][1], 0.5)

    def test_save_writes_a_png(self):
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        with tempfile.TemporaryDirectory() as tmp:
            fig, ax = plt.subplots()
            ax.plot([0, 1], [0, 1])
            out = os.path.join(tmp, "a.png")
            ftcmc_h5.save(fig, out)
            with open(out, "rb") as f:
                self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")
            self.assertEqual(plt.get_fignums(), [])

    def test_no_script_writes_a_unit_or_a_conversion_by_hand(self):
        for path in glob.glob(os.path.join(HERE, "..", "*.py")):
            if path.endswith("ftcmc_h5.py"):
                continue
            with open(path) as f:
                src = f.read()
            self.assertIsNone(re.search(r" \[(deg|deg/s|rad|m/s|m|s|-)\]", src), path)  # a label's unit
            self.assertNotIn("180.0 / math.pi", src, path)
            self.assertNotIn("savefig", src, path)


if __name__ == "__main__":
    unittest.main()

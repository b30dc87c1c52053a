"""examples/notebook/robustness.ipynb executed end to end by nbconvert (Debian's Jupyter, the kernel
on Debian's interpreter) in a scratch folder: no cell raises, every figure is drawn, the tables are
there, so the notebook cannot rot."""
import os
import shutil
import subprocess
import sys

import nbformat

NOTEBOOK = os.path.join(os.path.dirname(__file__), os.pardir, os.pardir, "examples", "notebook", "robustness.ipynb")


def test_notebook_runs(tmp_path):
    nb_path = tmp_path / "robustness.ipynb"
    shutil.copy(NOTEBOOK, nb_path)
    env = dict(os.environ, PYDEVD_DISABLE_FILE_VALIDATION="1")
    subprocess.run([sys.executable, "-m", "nbconvert", "--to", "notebook", "--execute", "--ExecutePreprocessor.timeout=600",
                    "--output", "executed.ipynb", str(nb_path)], check=True, cwd=tmp_path, env=env, capture_output=True)
    nb = nbformat.read(str(tmp_path / "executed.ipynb"), 4)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code and all(c.execution_count for c in code)
    errors = [o for c in code for o in c.outputs if o.output_type == "error"]
    assert not errors, errors
    images = sum("image/png" in o.get("data", {}) for c in code for o in c.outputs)
    assert images == 4  # attitude, fault estimates, margins per law, the margin histogram
    text = "\n".join(o.get("text", "") + o.get("data", {}).get("text/plain", "") + o.get("data", {}).get("text/html", "")
                     for c in code for o in c.outputs)
    assert "ndi_rbf_ndo" in text and "safety margin: mean" in text
    for law in ("ndi", "ndi_rbf", "ndi_ndo", "indi", "indi_ndo"):
        assert f">{law}<" in text  # a row of the failure-rate table
    assert (tmp_path / "robustness.h5").exists()

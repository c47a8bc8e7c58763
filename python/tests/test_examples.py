"""python/examples: sweep.py runs; sweep.ipynb is valid nbformat 4 holding sweep.py's cells; analysis.py
runs (its reactions balance the self-weight, its modes ascend)."""
import json
import re
import os
import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT

EX = os.path.join(ROOT, "python", "examples")
sys.path.insert(0, EX)
import make_notebook  # noqa: E402


def test_sweep_script_runs(tmp_path):
    env = dict(os.environ, CSHELL_SWEEP_OUT=str(tmp_path), CSHELL_SWEEP_STRENGTHS="0.01,0.04",
               PYTHONPATH=os.path.join(ROOT, "python"), PYTHONDONTWRITEBYTECODE="1")
    p = subprocess.run([sys.executable, os.path.join(EX, "sweep.py")], env=env, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    table = np.loadtxt(tmp_path / "sweep.csv", delimiter=",", skiprows=1)
    assert table.shape == (2, 4)
    np.testing.assert_array_equal(table[:, 0], [0.01, 0.04])
    assert np.all(table[:, 1] > 10) and np.all(table[:, 2] > 0.01)  # stressed, risen out of plane
    assert table[1, 1] > table[0, 1]  # a stronger push, a more stressed shell
    pngs = [n for n in os.listdir(tmp_path) if n.endswith(".png")]
    assert "deployed_last.png" in pngs and len(pngs) >= 2


def test_notebook_is_the_script():
    nb = json.load(open(os.path.join(EX, "sweep.ipynb")))
    assert nb["nbformat"] == 4 and isinstance(nb["metadata"], dict)
    for cell in nb["cells"]:
        assert cell["cell_type"] in ("code", "markdown") and isinstance(cell["source"], list)
        if cell["cell_type"] == "code":
            assert cell["outputs"] == [] and "execution_count" in cell
    assert nb == make_notebook.notebook(open(os.path.join(EX, "sweep.py")).read()), \
        "sweep.ipynb is out of date: run python3 python/examples/make_notebook.py"
    assert sum(c["cell_type"] == "code" for c in nb["cells"]) == 4


def test_analysis_script_runs(tmp_path):
    env = dict(os.environ, CSHELL_ANALYSIS_OUT=str(tmp_path), CSHELL_ANALYSIS_MODES="3",
               PYTHONPATH=os.path.join(ROOT, "python"), PYTHONDONTWRITEBYTECODE="1")
    p = subprocess.run([sys.executable, os.path.join(EX, "analysis.py")], env=env, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    assert lines[0] == "supports at joints [0, 6, 42, 48]" and "stable" in lines[1]
    weight, reactions = (float(w) for w in re.findall(r"([0-9.e+-]+) N", lines[2]))
    assert weight == pytest.approx(1.69829, rel=1e-5) and reactions == pytest.approx(weight, rel=1e-6)
    hz = [float(line.split()[2]) for line in lines if line.startswith("mode ")]
    assert len(hz) == 3 and 0 < hz[0] <= hz[1] <= hz[2]
    for name in ("loaded.png", "loaded.json", "modes.png"):
        assert (tmp_path / name).stat().st_size > 0

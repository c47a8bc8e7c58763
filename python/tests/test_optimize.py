"""Design optimization: the same optimized design as `cshell optimize`; the iteration callback."""
import numpy as np
import pytest

import cshell
from conftest import example

DESIGN = example("designs", "lattice_rbf.json")
DOME = example("optimize", "dome.obj")


def test_optimize_equals_the_tool(tmp_path, tool):
    p = tool("optimize", DESIGN, "--target", DOME, "-o", tmp_path / "out", "--max-iterations", "2")
    assert p.returncode == 0, p.stderr
    seen = []
    with cshell.Design.load(DESIGN) as d:
        r = cshell.optimize(d, DOME, max_iterations=2, callback=lambda row: seen.append(row) or True)
    assert r.status == "max_iterations" and r.report["iterations"] == 2
    assert (tmp_path / "out" / "optimized.json").read_text() == r.design.text  # bitwise the same q
    h = np.genfromtxt(tmp_path / "out" / "history.csv", delimiter=",", names=True)
    np.testing.assert_allclose(r.history["objective"], h["objective"], rtol=1e-9)
    assert r.history["objective"][-1] < 0.8 * r.history["objective"][0]
    assert [row["iteration"] for row in seen] == [1, 2]
    assert abs(r.angle_deg - h["alpha_deg"][-1]) < 1e-6
    assert r.linkage.njoints == r.design.njoints


def test_callback_stops_the_run():
    with cshell.Design.load(DESIGN) as d:
        r = cshell.optimize(d, DOME, max_iterations=5, callback=lambda row: False)
        assert r.status == "stopped" and r.report["iterations"] == 1 and len(r.history) == 2
        with pytest.raises(cshell.InvalidError, match="angle"):
            cshell.optimize(d, DOME, angle=200)

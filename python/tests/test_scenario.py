"""Rod scenarios: solve equals `cshell solve`; results as arrays; errors."""
import json

import numpy as np
import pytest

import cshell
from conftest import example


def test_solve_equals_the_tool(tmp_path, tool):
    src = example("cantilever.json")
    assert tool("solve", src, "-o", tmp_path / "r.json").returncode == 0
    ref = (tmp_path / "r.json").read_text()
    with cshell.Scenario.load(src) as s:
        r = s.solve()
        assert r.to_json() + "\n" == ref  # the file ends with a newline
        r.write(str(tmp_path / "p.json"))
        assert (tmp_path / "p.json").read_text() == ref
        assert r.status == "ok" and r.stable
        rod = r.rods[0]
        raw = json.loads(ref)["rods"][0]
        assert rod.name == raw["name"]
        assert rod.points.shape == (len(rod.von_mises), 3) and rod.frames.shape == (len(rod.theta), 3, 3)
        np.testing.assert_allclose(rod.max_von_mises, max(rod.von_mises), rtol=0)
        assert rod.energy["total"] != 0 and rod.reactions
        png = r._repr_png_()
        assert png[:4] == b"\x89PNG"


def test_solve_options_reach_the_solver():
    with cshell.Scenario.load(example("buckling.json")) as s:
        r = s.solve(max_iterations=1)
        assert r.status == "not_converged" and r.rods[0].iterations == 1


def test_malformed_scenario(tmp_path):
    with pytest.raises(cshell.ParseError) as e:
        cshell.Scenario.parse('{"format": "cshell.scenario/1", "rods": 1}', "inline.json")
    assert e.value.message.startswith("inline.json") and e.value.code == -5

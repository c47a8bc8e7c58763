"""Linkage.states against `cshell states` on the same input: the same states (energies, lowest
eigenvalues, stresses to 1e-9 relative: the same library search, pushes along the path included),
the same progress lines, the state files' joints; bad options raise with the library's message."""
import json
import math

import numpy as np
import pytest

import cshell
from conftest import example


def rel(a, b):
    return abs(a - b) / max(abs(b), 1e-300)


def test_states_equal_the_tool(tool, tmp_path):
    design = example("designs", "lattice_rbf.json")
    out = tmp_path / "st"
    p = tool("states", design, "--angle", 75, "--modes", 1, "--steps", 4, "-o", out)
    assert p.returncode == 0, p.stderr
    ref = json.loads((out / "states.json").read_text())["states"]
    lines = []
    with cshell.Linkage.load(design) as lk:
        q0 = lk.state
        states = lk.states(75, steps=4, modes=1, log=lines.append)
        assert np.array_equal(lk.state, q0)  # left at its accepted state
        # without the pushes along the path (at 82.5 deg, halfway): only the two deployed states
        assert len(lk.states(75, steps=4, modes=1, path_angles=0)) == 2
    # 2.7158 J three times (the deployed shape and mirror copies), 2.7519 and 2.7642 J (the down
    # deployment's snap-through lands there since its correctors damp their shifted steps)
    assert len(states) == len(ref) == 5
    worst = 0.0
    for s, r in zip(states, ref):
        for key in ("energy", "lowest_eigenvalue", "max_von_mises"):
            worst = max(worst, rel(s[key], r[key]))
        assert s["origin"] == r["found_by"] and s["found"] == r["found"]
        with cshell.Linkage.load(str(out / r["file"])) as saved:
            assert np.abs(saved.joint_positions - s["joint_positions"]).max() <= 1e-12
    print("states: worst relative difference to the tool %.3e" % worst)
    assert worst <= 1e-9
    # the deployed states, two copies of the up state's shape continued from pushes at 82.5 deg and
    # the 2.7519 J state from the other push there
    assert sorted(s["signature"] for s in states) == ["+", "+/1+>", "-", "-/1+>", "-/1->"]
    assert abs(states[0]["energy"] - 2.715804554) < 1e-8
    # the search log is the tool's output before its two summary lines (work, states found)
    assert lines == [line[len("states: "):] for line in p.stdout.splitlines()[:-2]]
    assert len(states.runs["up"]) == 5 and states.runs["free"]["angle_deg"][-1] == pytest.approx(75, abs=1e-12)
    assert states.runs["up"]["branch"].any()  # the up run switched branch (its signature's '+')


def test_states_bad_options():
    with cshell.Linkage.load(example("designs", "curved_lattice.json")) as lk:
        with pytest.raises(cshell.InvalidError, match="states: modes: 17 is not in"):
            lk.states(70, modes=17)
        with pytest.raises(cshell.InvalidError, match="states: angle:"):
            lk.states(180)
        with pytest.raises(cshell.InvalidError, match="tolerance"):
            lk.states(70, tolerance=-1)
        with pytest.raises(cshell.InvalidError, match="states: path_angles: 9 is not in"):
            lk.states(70, path_angles=9)
        with pytest.raises(ZeroDivisionError):  # an exception in the log callback is re-raised
            lk.states(70, steps=2, modes=0, log=lambda line: 1 / 0)

"""Cable actuation (thesis §6.1): Linkage.set_cables, .cables and deploy(shorten=...) against
`cshell deploy --cables FILE --shorten F` on examples/cables (deployment.csv to 1e-9 of each
column's largest entry, deployed.json byte for byte), the forms of set_cables, the per-step
callback and its stop, the library's messages for bad cables."""
import numpy as np
import pytest

import cshell
from conftest import example

GRID = example("linkages", "curved_grid.json")
CABLES = example("cables", "curved_grid_cables.json")
CABLED = example("cables", "curved_grid_cabled.json")


def test_cable_deployment_equals_the_tool(tool, tmp_path):
    p = tool("deploy", GRID, "--cables", CABLES, "--shorten", 0.45, "--steps", 5, "-o", tmp_path / "o")
    assert p.returncode == 0, p.stderr
    csv = np.genfromtxt(tmp_path / "o" / "deployment.csv", delimiter=",", names=True, dtype=None, encoding=None)
    seen = []
    with cshell.Linkage.load(GRID) as lk:
        lk.set_cables(CABLES)
        assert lk.ncables == 2 and lk.cable_shortening == 0 and not lk.cable_tensions().any()
        dep = lk.deploy(shorten=0.45, steps=5, callback=lambda k, n, rec: seen.append((k, n, rec)) or True)
        assert dep.ok and len(csv) == len(dep.steps) == 6
        s = dep.steps
        tensions = np.stack([csv["tension_0"], csv["tension_1"]], axis=1)
        # the CSV prints 10-12 significant digits (the torque, zero at a free average angle, is
        # round-off there and left out)
        worst = max(float(np.abs(csv[c] - s[c]).max() / np.abs(csv[c]).max())
                    for c in ("angle_deg", "energy", "stretch", "bend", "max_von_mises", "shortening",
                              "shortening_force"))
        worst = max(worst, float(np.abs(tensions - s["tensions"]).max() / np.abs(tensions).max()))
        print("deploy --shorten 0.45: worst column difference %.3e" % worst)
        assert worst < 1e-9
        np.testing.assert_array_equal(csv["iterations"], s["iterations"])
        np.testing.assert_allclose(s["shortening"], np.linspace(0, 0.45, 6), rtol=0, atol=1e-15)
        assert s["angle_deg"][-1] < s["angle_deg"][0] - 40  # the cables close the grid
        assert np.all(np.diff(s["tensions"][:, 0]) > 0)
        # the callback saw every step with its cables' values, at the step's state
        assert [(k, n) for k, n, _ in seen] == [(k, 5) for k in range(5)]
        np.testing.assert_array_equal(np.array([r["tensions"] for _, _, r in seen]), s["tensions"][1:])
        np.testing.assert_array_equal(lk.cable_tensions(), s["tensions"][-1])
        np.testing.assert_allclose(lk.cable_rest_lengths(), 0.55 * np.array([c["rest_length"] for c in lk.cables]),
                                   rtol=1e-15)
        # the saved state with the shortened cables is the tool's file
        assert lk.to_json() + "\n" == (tmp_path / "o" / "deployed.json").read_text()
        # the average angle is fixed again: the deployment goes on by the angle
        assert lk.deploy(delta=-2, steps=1).ok


def test_forms_of_the_cables():
    """The file, a list of dicts and (from, to) pairs with a shared stiffness are one set of
    cables; the inline cables and "shortening" of curved_grid_cabled.json deploy by default; the
    read-back list is set_cables' input; None removes them."""
    ref = [{"from": 9, "to": 22, "stiffness": 5e4}, {"from": 3, "to": 28, "stiffness": 5e4}]
    with cshell.Linkage.load(GRID) as a, cshell.Linkage.load(GRID) as b, cshell.Linkage.load(CABLED) as c:
        a.set_cables(CABLES)
        b.set_cables(np.array([[9, 22], [3, 28]]), stiffness=5e4)
        assert a.cables == b.cables == c.cables
        assert [{k: x[k] for k in ("from", "to", "stiffness")} for x in a.cables] == ref
        da, db = a.deploy(shorten=0.2, steps=2), b.deploy(shorten=0.2, steps=2)
        np.testing.assert_array_equal(da.steps["energy"], db.steps["energy"])
        dc = c.deploy(steps=2)  # the file's deployment: shortening 0.45
        assert dc.ok and abs(dc.steps["shortening"][-1] - 0.45) < 1e-15 and abs(c.cable_shortening - 0.45) < 1e-15
        b.set_cables(a.cables)  # shortening back to 0, the given rest lengths kept
        assert b.cables == a.cables and b.cable_shortening == 0
        b.set_cables([{"from": 9, "to": {"anchor": [0, 0, 1]}}], stiffness=[100], rest_length=0.5)
        assert b.cables == [{"from": 9, "to": {"anchor": [0.0, 0.0, 1.0]}, "stiffness": 100.0, "rest_length": 0.5}]
        b.set_cables(None)
        assert b.cables == [] and b.ncables == 0
        assert b.deploy(delta=-2, steps=1).steps.dtype == cshell.STEP_DTYPE  # no cables' columns
        assert da.steps.dtype == cshell.step_dtype(2)


def test_stop_and_bad_cables():
    with cshell.Linkage.load(GRID) as lk:
        with pytest.raises(cshell.InvalidError, match="without cables"):
            lk.deploy(shorten=0.2)
        with pytest.raises(cshell.InvalidError, match="cable 1: to: joint 40 out of range"):
            lk.set_cables([(9, 22), (3, 40)], stiffness=5e4)
        assert lk.ncables == 0  # nothing set
        with pytest.raises(cshell.InvalidError, match=r"set_cables: cables\[0\]\.stiffness: must be > 0"):
            lk.set_cables([(9, 22)], stiffness=0)
        with pytest.raises(cshell.ParseError, match=r"cables\[0\]\.stiffness: required field is missing"):
            lk.set_cables([(9, 22)])
        with pytest.raises(cshell.InvalidError, match=r"cables\[0\]: expected a dict or a \(from, to\) pair"):
            lk.set_cables([9])
        with pytest.raises(cshell.InvalidError, match="a list of cables, got one dict"):
            lk.set_cables({"from": 9, "to": 22, "stiffness": 1})
        with pytest.raises(cshell.InvalidError, match="2 values for 1 cables"):
            lk.set_cables([(9, 22)], stiffness=[1, 2])
        with pytest.raises(cshell.FileError):
            lk.set_cables("nothere.json")
        lk.set_cables(CABLES)
        with pytest.raises(cshell.InvalidError, match="shortening"):
            lk.deploy(shorten=1.2)
        with pytest.raises(cshell.InvalidError, match="at most one"):
            lk.deploy(angle=60, shorten=0.2)
        dep = lk.deploy(shorten=0.45, steps=5, callback=lambda k, n, rec: k < 1)
        assert dep.stopped and dep.status == "not_converged" and "callback" in dep.message
        assert len(dep.steps) == 3 and abs(lk.cable_shortening - 0.18) < 1e-15
        assert abs(dep.steps["shortening"][-1] - 0.18) < 1e-15


def test_threaded_cable():
    # one cable threaded over corners 22 and 28 (examples/cables/curved_grid_threaded.json): .cables
    # gives its via points back, set_cables takes them, its span is the polyline's length
    with cshell.Linkage.load(GRID) as lk:
        lk.set_cables(example("cables", "curved_grid_threaded.json"))
        (c,) = lk.cables
        assert c["from"] == 9 and c["via"] == [22, 28] and c["to"] == 3
        span = lk.cable_spans()[0]
        assert abs(span - c["rest_length"]) < 1e-15 * span and abs(span - 1.3040779159785) < 1e-9
        lk.set_cables(lk.cables)
        assert lk.cables[0]["via"] == [22, 28]
        dep = lk.deploy(shorten=0.1, steps=2)
        assert dep.ok and dep.steps["tensions"][-1, 0] > 0

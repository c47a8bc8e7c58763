"""Linkage.analyze, Loads and Linkage.modes against `cshell analyze` on the shipped example: every
number of report.json (equilibrium, displacements, reactions, stress, utilization, modes, ramp)
to 1e-9 relative; loads built from arrays give the same analysis as the file; the error mapping
of bad loads; the modes' shapes."""
import json
import math

import numpy as np
import pytest

import cshell
from conftest import example

DEPLOYED = example("analysis", "lattice_rbf_deployed.json")
LOADS = example("analysis", "loads_self_weight_point.json")


def compare(got, ref, path="", worst=None):
    """Walk report.json (ref) against the Python report: equal keys, strings, booleans, integers
    and nulls; floats to their relative difference (absolute at 0; the largest returned)."""
    worst = [0.0, ""] if worst is None else worst
    if isinstance(ref, dict):
        for k, v in ref.items():
            if k not in ("format", "linkage", "loads"):
                compare(got[k], v, path + "." + k, worst)
    elif isinstance(ref, list):
        assert len(got) == len(ref), path
        for i, (a, b) in enumerate(zip(got, ref)):
            compare(a, b, "%s[%d]" % (path, i), worst)
    elif isinstance(ref, float) or (isinstance(ref, int) and isinstance(got, float)):  # %.17g writes 0.0 as 0
        r = abs(got - ref) / max(abs(ref), 1e-300) if ref else abs(got)
        if r > worst[0]:
            worst[:] = [r, path]
    else:
        assert got == ref and type(got) is type(ref), (path, got, ref)
    return worst


def test_analysis_equals_the_tool(tool, tmp_path):
    p = tool("analyze", DEPLOYED, "--load", LOADS, "-o", tmp_path / "an", "--modes", 2, "--ramp")
    assert p.returncode == 0, p.stderr
    ref = json.loads((tmp_path / "an" / "report.json").read_text())
    with cshell.Linkage.load(DEPLOYED) as lk, cshell.Loads.load(LOADS) as loads:
        a = lk.analyze(loads, modes=2, ramp=True)
        worst, where = compare(a.report, ref)
        print("analyze: worst relative difference to report.json %.3e (%s)" % (worst, where))
        assert worst <= 1e-9
        assert a.ok and a.stable and len(a.supports) == 4 and a.supports[3]["type"] == "sliding"
        assert np.abs(a.reaction_sum + a.applied_load).max() <= 1e-8 * np.abs(a.applied_load).max()
        assert a.modes.frequencies[0] == pytest.approx(21.0605, abs=1e-4)
        assert a.ramp["end"] == "stress" and a.buckling_mode.shape == (lk.nvars,)
        # left at the loaded state without the loads: the tool's loaded.json
        lk.save(tmp_path / "loaded.json")
        assert (tmp_path / "loaded.json").read_bytes() == (tmp_path / "an" / "loaded.json").read_bytes()


def test_loads_from_arrays_equal_the_file():
    with cshell.Linkage.load(DEPLOYED) as lk:
        f = cshell.Loads.load(LOADS)
        forces = np.zeros((lk.njoints, 3))
        forces[24] = (0, 0, -5)
        built = cshell.Loads.build(self_weight=True, joint_forces=forces,
                                   supports=[(0, "pinned"), (6, "pinned"), (42, "pinned"), (48, "sliding", (0, 0, 1))])
        assert '"joint": 24' in built.text and built.hold == "locked"
        np.testing.assert_array_equal(built.gravity, f.gravity)
        a = lk.analyze(f)
    with cshell.Linkage.load(DEPLOYED) as lk:
        b = lk.analyze(built)
    assert a.report == b.report  # the same loads, the same numbers bit for bit


def test_bad_loads_raise_with_the_library_message():
    with cshell.Linkage.load(DEPLOYED) as lk:
        far = cshell.Loads.parse('{"format": "cshell.loads/1", "joint_loads": [{"joint": 49, "force": [0, 0, 1]}]}',
                                 "far.json")
        with pytest.raises(cshell.InvalidError, match=r"far.json: joint_loads\[0\].joint: 49 is out of range"):
            lk.analyze(far)
        with pytest.raises(cshell.InvalidError, match=r"supports\[0\].type: 'roller' is not one of"):
            cshell.Loads.build(supports=[(0, "roller")])
        with pytest.raises(cshell.ParseError, match="format"):
            cshell.Loads.parse("{}", "empty.json")
        with pytest.raises(cshell.FileError, match="nothere.json"):
            cshell.Loads.load("nothere.json")
        with pytest.raises(cshell.InvalidError, match="metric"):
            lk.modes(2, metric="stiffness")
        with pytest.raises(cshell.InvalidError, match="expected 3"):
            cshell.Loads.build(joint_forces={0: (1, 2)})


def test_modes_shapes():
    with cshell.Linkage.load(DEPLOYED) as lk:
        m = lk.modes(3)
        u = lk.modes(3, metric="unit_mass")
        print("modes: %s; unit-mass eigenvalues %s" % (m.frequencies, u.eigenvalues))
        assert m.shapes.shape == (3, lk.nvars) and np.all(np.diff(m.eigenvalues) >= 0)
        assert np.all(m.eigenvalues > 0)  # the deployed state is stable
        np.testing.assert_array_equal(m.frequencies, np.sqrt(m.eigenvalues) / (2 * math.pi))
        fixed = np.asarray(cshell._lib.lib.cs_linkage_fixed(lk.ptr)[:lk.nvars], dtype=bool)
        assert np.all(m.shapes[:, fixed] == 0) and np.abs(m.shapes[:, ~fixed]).max() > 0
        assert lk.joint_components(m.shapes[0]).shape == (lk.njoints, 3)
        assert not np.allclose(u.eigenvalues, m.eigenvalues)  # another metric, other eigenvalues

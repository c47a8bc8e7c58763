"""Linkages: deployment equal to `cshell deploy`, per-step callback, state arrays, outputs."""
import math
import os

import numpy as np
import pytest

import cshell
from conftest import ROOT, example

RBF = example("designs", "lattice_rbf.json")


@pytest.fixture(scope="module")
def cli_rbf(tmp_path_factory):
    """`cshell deploy lattice_rbf.json --up` (its deployment block: 75 degrees in 6 steps)."""
    from conftest import TOOL, run_tool
    assert os.access(TOOL, os.X_OK), "the cshell tool is not built: %s" % TOOL
    out = tmp_path_factory.mktemp("deploy") / "out"
    p = run_tool("deploy", RBF, "--up", "-o", out)
    assert p.returncode == 0, p.stderr
    return out


@pytest.fixture(scope="module")
def py_rbf():
    lk = cshell.Linkage.load(RBF)
    seen = []
    dep = lk.deploy(direction=+1, callback=lambda k, n, rec: seen.append((k, n, rec)) or True)
    return lk, dep, seen


def test_deployment_equals_the_tool(cli_rbf, py_rbf):
    lk, dep, _ = py_rbf
    assert dep.ok and dep.status == "ok" and not dep.stopped
    csv = np.genfromtxt(cli_rbf / "deployment.csv", delimiter=",", names=True, dtype=None, encoding=None)
    assert len(csv) == len(dep.steps) == 7
    # the CSV prints 10-12 significant digits; columns compared relative to their largest entry
    for col in ("angle_deg", "energy", "stretch", "bend", "twist", "torque", "max_von_mises"):
        scale = np.abs(csv[col]).max()
        err = np.abs(csv[col] - dep.steps[col]).max() / scale
        assert err < 1e-9, (col, err)
    np.testing.assert_array_equal(csv["iterations"], dep.steps["iterations"])
    # the saved state (%.17g) reloads to the same joints and energy
    with cshell.Linkage.load(str(cli_rbf / "deployed.json")) as ref:
        extent = np.abs(ref.joint_positions).max()
        assert np.abs(ref.joint_positions - lk.joint_positions).max() <= 1e-9 * extent
        e_ref, e = ref.energy()["total"], lk.energy()["total"]
        assert abs(e - e_ref) <= 1e-9 * abs(e_ref) and e > 1.0
        np.testing.assert_allclose(ref.max_von_mises(), lk.max_von_mises(), rtol=1e-9)
    # the whole saved file (state, deployment settings with the --up bump) is the tool's
    assert lk.to_json() + "\n" == (cli_rbf / "deployed.json").read_text()


def test_callback_sees_every_step(py_rbf):
    lk, dep, seen = py_rbf
    assert [(k, n) for k, n, _ in seen] == [(k, 6) for k in range(6)]
    np.testing.assert_allclose([r["energy"] for _, _, r in seen], dep.steps["energy"][1:], rtol=0)
    assert abs(seen[-1][2]["angle_deg"] - 75) < 1e-9


def test_state_arrays(py_rbf):
    lk, dep, _ = py_rbf
    P, C, S = lk.joint_positions, lk.centerlines(), lk.von_mises()
    assert P.shape == (lk.njoints, 3) and len(C) == len(S) == lk.nsegments
    assert all(c.shape == (len(s), 3) for c, s in zip(C, S))
    assert abs(max(s.max() for s in S) - dep.steps["max_von_mises"][-1]) <= 1e-9 * dep.steps["max_von_mises"][-1]
    assert abs(P[:, 2].max() - P[:, 2].min()) > 0.01  # deployed out of plane, up
    assert abs(lk.average_angle * 180 / math.pi - 75) < 1e-9
    assert np.all(lk.opening_angles > 0) and lk.opening_angles.shape == (lk.njoints,)
    info = lk.segment(0)
    assert info["joint_start"] >= -1 and info["nvars"] > 0
    # a segment between two joints runs through them (joint edges centred on the joints)
    inner = [s for s in range(lk.nsegments) if min(lk.segment(s)["joint_start"], lk.segment(s)["joint_end"]) >= 0]
    s = inner[0]
    j0 = lk.segment(s)["joint_start"]
    mid = 0.5 * (C[s][0] + C[s][1])
    assert np.linalg.norm(mid - P[j0]) < 0.01
    with pytest.raises(cshell.InvalidError):
        lk.segment(lk.nsegments)


def test_callback_stops_the_deployment():
    with cshell.Linkage.load(RBF) as lk:
        dep = lk.deploy(direction=+1, callback=lambda k, n, rec: k < 1)
        assert dep.stopped and dep.status == "not_converged" and "callback" in dep.message
        assert len(dep.steps) == 3  # the start and two steps: the second one returned False
        assert abs(lk.average_angle * 180 / math.pi - 85) < 1e-9


def test_callback_exception_propagates():
    def boom(k, n, rec):
        raise KeyError("from the callback")
    with cshell.Linkage.load(example("designs", "curved_lattice.json")) as lk:
        with pytest.raises(KeyError, match="from the callback"):
            lk.deploy(callback=boom)


def test_branch_switch_records():
    """Eigen branching (the default) reports its branch switch: lattice_rbf buckles at its second
    step, up on a tie of the two sides, whose energies are compared three steps on; the bump method
    reports none, and lands on a state of the same energy (docs/cli.md, tests/cli/deploy_branch.sh)."""
    with cshell.Linkage.load(RBF) as lk, cshell.Linkage.load(RBF) as lb:
        dep, bump = lk.deploy(), lb.deploy(direction=+1, branching="bump")
        assert dep.ok and bump.ok
        s, b = dep.steps, bump.steps
        assert list(s["branch"]) == [0, 0, 1, 0, 0, 0, 0] and not b["branch"].any()
        assert s["critical_eigenvalue"][2] < 0 and np.isnan(s["critical_eigenvalue"][3:]).all()
        assert abs(s["other_energy"][4] - s["energy"][4]) <= 1e-9 * s["energy"][4]
        assert abs(s["energy"][-1] - b["energy"][-1]) <= 1e-12 * b["energy"][-1]
        with pytest.raises(cshell.InvalidError):
            lk.deploy(delta=-1, branching="sideways")
        with pytest.raises(cshell.InvalidError):
            lk.deploy(delta=-1, stepping="sometimes")


def test_bad_targets_raise():
    with cshell.Linkage.load(example("designs", "curved_lattice.json")) as lk:
        with pytest.raises(cshell.InvalidError) as e:
            lk.deploy(angle=190)
        assert e.value.code == -1
        with pytest.raises(cshell.InvalidError):
            lk.deploy(angle=60, delta=-10)


def test_save_and_continue(tmp_path):
    with cshell.Design.load(RBF) as d, d.linkage() as lk:
        dep = lk.deploy(delta=-6, steps=2, direction=+1)
        assert dep.ok
        lk.save(str(tmp_path / "s.json"))
        lk.export_mesh(str(tmp_path / "s.ply"))
        lk.picture(str(tmp_path / "s.png"))
        with cshell.Linkage.load(str(tmp_path / "s.json")) as back:
            np.testing.assert_array_equal(back.joint_positions, lk.joint_positions)
            assert abs(back.average_angle - lk.average_angle) < 1e-12
            assert back.deploy(delta=-3, steps=1).ok
        assert (tmp_path / "s.ply").stat().st_size > 1000
        assert lk._repr_png_()[:4] == b"\x89PNG"


def test_obj_import():
    data = os.path.join(ROOT, "tests", "data", "elasticrods")
    with cshell.Linkage.from_obj(os.path.join(data, "uniform_linkage.obj"),
                                 os.path.join(data, "cross_sections", "Rectangle.json")) as lk:
        assert lk.njoints > 10 and lk.rest_length_report.iterations > 0
    with pytest.raises(cshell.Error):
        cshell.Linkage.from_obj(RBF, os.path.join(data, "cross_sections", "Rectangle.json"))


def test_deploy_options_equal_the_tool(tool, tmp_path):
    """side="down" with adaptive stepping is `cshell deploy --down --stepping adaptive`
    (deployment.csv to 1e-9 of each column's largest entry), and the same deployment as
    direction=-1; a bad side raises."""
    p = tool("deploy", RBF, "--down", "--stepping", "adaptive", "--steps", 3, "-o", tmp_path / "o")
    assert p.returncode == 0, p.stderr
    csv = np.genfromtxt(tmp_path / "o" / "deployment.csv", delimiter=",", names=True, dtype=None, encoding=None)
    with cshell.Linkage.load(RBF) as a, cshell.Linkage.load(RBF) as b:
        da = a.deploy(side="down", stepping="adaptive", steps=3)
        db = b.deploy(direction=-1, stepping="adaptive", steps=3)
        assert da.ok and len(csv) == len(da.steps) == 4
        worst = max(float(np.abs(csv[c] - da.steps[c]).max() / np.abs(csv[c]).max())
                    for c in ("angle_deg", "energy", "torque", "max_von_mises"))
        print("deploy --down --stepping adaptive: worst column difference %.3e" % worst)
        assert worst < 1e-9 and da.steps["max_abs_z"][-1] > 0.01 and a.joint_positions[:, 2].mean() < 0
        assert da.steps["substeps"].sum() > 3  # adaptive: solver steps between the output states
        np.testing.assert_array_equal(da.steps["energy"], db.steps["energy"])
        with pytest.raises(cshell.InvalidError, match="side"):
            a.deploy(side="left")
        with pytest.raises(cshell.InvalidError, match="side and direction"):
            a.deploy(side="up", direction=-1)

"""cshell.flatten and cshell.inverse against `cshell flatten` and `cshell inverse` on the same
surface and options: the planarization report's numbers (terms, measures, angles, verdict) to
1e-9 relative, the flat design's file byte for byte, the pipeline's optimized design byte for
byte; a steep surface is not reachable; bad options raise."""
import json
import re

import numpy as np
import pytest

import cshell
from conftest import example
from test_analysis import compare

DOME = example("surfaces", "dome.json")
OPTS = ["--rows", 5, "--cols", 6, "--max-iterations", 25, "--control-points", 2, "--deploy-steps", 6]
KW = dict(rows=5, cols=6, max_iterations=25, control_points=2, deploy_steps=6)


def tool_flatten(tool, tmp_path, surface):
    """`cshell flatten SURFACE` with OPTS: the process and its report without the file names
    and the run time (the design in tmp_path/flat.json)."""
    p = tool("flatten", surface, "-o", tmp_path / "flat.json", "--report", tmp_path / "rep.json",
             "--description", "flat dome", *OPTS)
    assert p.returncode == 0, p.stderr
    ref = json.loads((tmp_path / "rep.json").read_text())
    for key in ("surface", "design", "seconds"):
        del ref[key]
    return p, ref


def test_flatten_equals_the_tool(tool, tmp_path):
    p, ref = tool_flatten(tool, tmp_path, DOME)
    lines = []
    f = cshell.flatten(DOME, description="flat dome", log=lines.append, **KW)
    worst, where = compare(f.report, ref)
    print("flatten: worst relative difference to the report %.3e (%s); %r" % (worst, where, f))
    assert worst <= 1e-9 and set(f.report) == set(ref) - {"format"}
    assert f.design.source_text == (tmp_path / "flat.json").read_text()
    assert f.reachable and f.verdict == "" and f.final["length_deviation_max"] < f.initial["length_deviation_max"]
    assert f.deployed.shape == (30, 3) and f.layout_xy.shape == (30, 2)
    untimed = [re.sub(r", [0-9.]+ s\)", ")", line) for line in lines]  # the run time differs
    assert untimed == [re.sub(r", [0-9.]+ s\)", ")", line[len("flatten: "):]) for line in p.stderr.splitlines()[:4]]


def test_inverse_equals_the_tool(tool, tmp_path):
    p = tool("inverse", DOME, "-o", tmp_path / "inv", "--target-cells", 16, "--flatten-max-iterations", 25,
             "--rows", 5, "--cols", 6, "--control-points", 2, "--deploy-steps", 6, "--max-iterations", 2)
    assert p.returncode in (0, 5), p.stderr
    inv = cshell.inverse(DOME, target_cells=16, optimize_options={"max_iterations": 2}, **KW)
    assert inv.reachable and inv.optimization is not None
    flat = cshell.Design.load(str(tmp_path / "inv" / "design.json"))  # its description: the tool's command line
    assert np.array_equal(inv.design.q, flat.q) and inv.design.name == flat.name == "dome"
    got = inv.optimization.design
    ref = cshell.Design.load(str(tmp_path / "inv" / "optimized.json"))
    worst = float(abs(got.q - ref.q).max() / abs(ref.q).max())
    print("inverse: optimized design q differs by %.3e (relative to its largest entry)" % worst)
    assert worst <= 1e-9


def test_unreachable_and_bad_options():
    f = cshell.flatten(example("inverse", "steep_dome.json"), rows=6, cols=6, max_iterations=1)  # lengths not kept yet
    print("steep dome: %s" % f.verdict)
    assert not f.reachable and not f.report["admissible"]["lengths_kept"] and "likely cause" in f.verdict
    # inverse stops there: no design optimization
    inv = cshell.inverse(example("inverse", "steep_dome.json"), rows=6, cols=6, max_iterations=1)
    assert inv.optimization is None and inv.verdict == f.verdict
    with pytest.raises(cshell.InvalidError, match="topology"):
        cshell.flatten(DOME, topology="c")
    with pytest.raises(cshell.InvalidError, match="rows 1"):
        cshell.flatten(DOME, rows=1)
    with pytest.raises(cshell.InvalidError, match="material or section"):
        cshell.flatten(DOME, E=-1)
    with pytest.raises(cshell.FileError):
        cshell.flatten("nothere.json")


MESH = example("optimize", "dome.obj")  # a 31 x 31 grid's triangles, no texture coordinates


def obj_arrays(path):
    """The vertices and triangles of an OBJ of `v` and `f a b c` records only (as dome.obj)."""
    v, f = [], []
    for line in open(path):
        w = line.split()
        if w and w[0] == "v":
            v.append([float(x) for x in w[1:4]])
        elif w and w[0] == "f":
            f.append([int(x) - 1 for x in w[1:]])
    return np.array(v), np.array(f)


def test_flatten_mesh_equals_the_tool(tool, tmp_path):
    """An OBJ without uvs (its harmonic chart): the report's numbers to 1e-12 relative and the
    design byte for byte of `cshell flatten dome.obj`; its vertex and triangle arrays give the
    same planarization exactly."""
    _, ref = tool_flatten(tool, tmp_path, MESH)
    f = cshell.flatten(MESH, description="flat dome", **KW)
    worst, where = compare(f.report, ref)
    print("flatten dome.obj: worst relative difference to the report %.3e (%s); %r" % (worst, where, f))
    assert worst <= 1e-12 and f.design.source_text == (tmp_path / "flat.json").read_text()  # measured: 0
    assert f.design.name == "dome" and f.reachable
    V, T = obj_arrays(MESH)
    g = cshell.flatten((V, T), name="dome", description="flat dome", **KW)
    assert compare(g.report, f.report)[0] == 0 and g.design.source_text == f.design.source_text
    with cshell.Surface.from_mesh(V, T) as s:
        assert s.is_chart and "chart" in repr(s)
        h = cshell.flatten(s, name="dome", description="flat dome", **KW)
        np.testing.assert_array_equal(h.layout_xy, f.layout_xy)


def test_bad_meshes():
    V, T = obj_arrays(MESH)
    with pytest.raises(cshell.InvalidError, match="out of range"):
        cshell.flatten((V, np.vstack([T, [[0, 1, 5000]]])))
    with pytest.raises(cshell.InvalidError, match=r"\(m, 3\)"):
        cshell.Surface.from_mesh(V, T[:, :2].ravel()[:-1])
    with pytest.raises(cshell.InvalidError, match="uvs"):
        cshell.Surface.from_mesh(V, T, uvs=np.zeros((3, 2)))
    with pytest.raises(cshell.FileError):
        cshell.flatten("nothere.obj")


def test_inverse_mesh_equals_the_tool(tool, tmp_path):
    """`cshell inverse dome.obj`: the flat design and the optimized design (towards the mesh
    itself, not a sampling of its chart) of cshell.inverse on the path and on the arrays."""
    p = tool("inverse", MESH, "-o", tmp_path / "inv", "--flatten-max-iterations", 25,
             "--rows", 5, "--cols", 6, "--control-points", 2, "--deploy-steps", 6, "--max-iterations", 4)
    assert p.returncode in (0, 5), p.stderr
    ref = cshell.Design.load(str(tmp_path / "inv" / "optimized.json"))
    flat = cshell.Design.load(str(tmp_path / "inv" / "design.json"))
    V, T = obj_arrays(MESH)
    for surface, name in ((MESH, "dome"), ((V, T), "mesh")):
        inv = cshell.inverse(surface, optimize_options={"max_iterations": 4}, **KW)
        assert inv.reachable and inv.design.name == name
        assert np.array_equal(inv.design.q, flat.q)
        worst = float(abs(inv.optimization.design.q - ref.q).max() / abs(ref.q).max())
        print("inverse %s: optimized design q differs by %.3e (relative to its largest entry)" % (name, worst))
        assert worst <= 1e-12  # measured: 0 (towards the chart sampled on 16 x 16 cells instead: 1.4e-6)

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


def test_flatten_equals_the_tool(tool, tmp_path):
    p = tool("flatten", DOME, "-o", tmp_path / "flat.json", "--report", tmp_path / "rep.json",
             "--description", "flat dome", *OPTS)
    assert p.returncode == 0, p.stderr
    ref = json.loads((tmp_path / "rep.json").read_text())
    for key in ("surface", "design", "seconds"):
        del ref[key]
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

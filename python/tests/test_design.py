"""Designs: arrays, round trips through cs_design_file_write_q, generation, cut files, pictures."""
import json

import numpy as np
import pytest

import cshell
from conftest import example


def test_design_arrays():
    d = cshell.Design.load(example("designs", "lattice_rbf.json"))
    raw = json.load(open(example("designs", "lattice_rbf.json")))
    assert d.name == "lattice_rbf"
    assert d.nodes.shape == (49, 2) and d.offsets.shape == (d.nsegments, 2)
    np.testing.assert_array_equal(d.nodes, np.array(raw["nodes"]))
    assert [c.tolist() for c in d.curves] == raw["curves"]
    assert d.nvars == 2 * d.nnodes + d.control_points * d.nsegments
    assert sorted(set(d.families.tolist())) == [0, 1]
    seg = d.segments
    assert seg.shape == (d.nsegments, 3)
    P = d.sample()
    assert P.shape == (d.nsegments, 8 + 1, 2)  # N = edges_per_segment points + 1
    # each sampled segment runs from its start node to its end node
    np.testing.assert_allclose(P[:, 0], d.nodes[seg[:, 1]], atol=1e-12)
    np.testing.assert_allclose(P[:, -1], d.nodes[seg[:, 2]], atol=1e-12)


def test_write_q_round_trip_is_bitwise(tmp_path):
    d = cshell.Design.load(example("designs", "lattice_rbf.json"))
    q = d.q
    q[: 2 * d.nnodes] *= 1.0 + 1e-3 * np.sin(np.arange(2 * d.nnodes))  # a new, valid q
    q[2 * d.nnodes:] += 1e-4
    out = tmp_path / "moved.json"
    d.write_q(q, str(out))
    back = cshell.Design.load(str(out))
    np.testing.assert_array_equal(back.q, q)
    assert [c.tolist() for c in back.curves] == [c.tolist() for c in d.curves]
    assert back.format_q(q) == d.format_q(q)
    assert not np.array_equal(back.q, d.q)
    with d.with_q(q) as w:
        np.testing.assert_array_equal(w.q, q)


def test_generate_writes_what_the_tool_writes(tmp_path, tool):
    args = ["rhombic", "--nx", "9", "--ny", "9", "--dx", "0.06", "--dy", "0.06", "--control-points", "2",
            "--edit", "mobius:height=0.1,rx=30,ry=15", "--deploy-angle", "70", "--deploy-steps", "6"]
    out = tmp_path / "g.json"
    assert tool("generate", *args, "-o", out).returncode == 0
    ref = out.read_text()
    d = cshell.generate("rhombic", nx=9, ny=9, dx=0.06, dy=0.06, control_points=2,
                        edits=["mobius:height=0.1,rx=30,ry=15"], deploy_angle=70, deploy_steps=6,
                        description=json.loads(ref)["description"])
    assert d.source_text == ref


def test_generate_ring_keeps_its_symmetry():
    ref = open(example("designs", "ring_copies.json")).read()
    d = cshell.generate("ring", copies=6, r_inner=0.08, r_outer=0.3, twist=120, power=1.3, control_points=2,
                        deploy_delta=-15, deploy_steps=6, name="ring_copies",
                        description=json.loads(ref)["description"])
    assert '"symmetry"' in d.source_text and d.source_text == ref


def test_bad_edits_and_options_raise():
    with pytest.raises(cshell.InvalidError, match="unknown key 'foo'"):
        cshell.generate("lattice", edits=["mobius:foo=1"])
    with pytest.raises(cshell.InvalidError, match="unknown family"):
        cshell.generate("lattic")
    assert cshell.edit_normalize("rbf:extent=0.12,strength=0.05").startswith("rbf:")


def test_cut_files_equal_the_tool_output(tmp_path, tool):
    src = example("designs", "lattice_rbf.json")
    assert tool("layout", src, "-o", tmp_path / "t.svg", "--csv", tmp_path / "t.csv").returncode == 0
    with cshell.Design.load(src) as d:
        r = d.cut(str(tmp_path / "p.svg"), csv=str(tmp_path / "p.csv"))
        d.cut(str(tmp_path / "p.dxf"), widen=1.0)
        assert len(r["beams"]) == d.ncurves
        with pytest.raises(cshell.InvalidError):
            d.cut(str(tmp_path / "p.svg"), hole_diameter=50.0)  # wider than the beam
        with pytest.raises(cshell.InvalidError):
            d.cut(str(tmp_path / "p.pdf"))
    assert (tmp_path / "p.svg").read_bytes() == (tmp_path / "t.svg").read_bytes()
    assert (tmp_path / "p.csv").read_bytes() == (tmp_path / "t.csv").read_bytes()
    assert (tmp_path / "p.dxf").stat().st_size > 1000
    assert all(b["length_mm"] > 0 and b["outline"].shape[1] == 2 for b in r["beams"])
    # a bed smaller than the layout: several sheets, NAME-1.svg ..., as the tool names them
    assert tool("layout", src, "-o", tmp_path / "s.svg", "--sheet", "500x150").returncode == 0
    with cshell.Design.load(src) as d:
        r = d.cut(str(tmp_path / "m.svg"), sheet_width=500, sheet_height=150)
        with pytest.raises(cshell.InvalidError, match="A1 .* fits the 300 x 250 mm sheet in no orientation"):
            d.cut(str(tmp_path / "n.svg"), sheet_width=300, sheet_height=250)
    assert len(r["files"]) >= 2 and r["files"][0].endswith("m-1.svg")
    assert {b["sheet"] for b in r["beams"]} == set(range(len(r["files"])))
    for k, name in enumerate(r["files"]):
        assert open(name, "rb").read() == (tmp_path / ("s-%d.svg" % (k + 1))).read_bytes()


def test_cut_closed_rings(tmp_path, tool):
    # the annulus has closed rings by default: each cut as two loops, the inner inside the outer,
    # the files byte for byte the tool's
    with cshell.generate("annulus", nangular=8, nrings=3) as d:
        path = tmp_path / "a.json"
        path.write_text(d.source_text)
        r = d.cut(str(tmp_path / "p.svg"))
    assert tool("layout", path, "-o", tmp_path / "t.svg").returncode == 0
    rings = [b for b in r["beams"] if b["inner"] is not None]
    assert len(rings) == 3 and all(b["family"] == 0 for b in rings)
    assert all(b["inner"] is None for b in r["beams"] if b["family"] == 1)
    for b in rings:
        lo, hi = b["outline"].min(axis=0), b["outline"].max(axis=0)
        assert (b["inner"].min(axis=0) > lo).all() and (b["inner"].max(axis=0) < hi).all()
    assert (tmp_path / "p.svg").read_bytes() == (tmp_path / "t.svg").read_bytes()
    with cshell.generate("annulus", nangular=8, nrings=3, seam=True) as s:
        assert all(b["inner"] is None for b in s.cut(str(tmp_path / "s.svg"))["beams"])


def test_design_picture_is_a_png():
    with cshell.Design.load(example("designs", "curved_lattice.json")) as d:
        png = d._repr_png_()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 5000

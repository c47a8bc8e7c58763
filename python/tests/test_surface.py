"""Target surfaces and CAD drawings from Python: the same bytes as `cshell surface` and `cshell
import`, derivatives that match finite differences, round trips through the file format."""
import numpy as np
import pytest

import cshell
from conftest import example


def test_shape_writes_what_the_tool_writes(tmp_path, tool):
    out = tmp_path / "dome.json"
    r = tool("surface", "dome", "--height", "0.25", "--control-points", "8", "--name", "d", "--description", "x",
             "-o", out)
    assert r.returncode == 0, r.stderr
    s = cshell.Surface.shape("dome", height=0.25, control_points=8)
    assert s.text(name="d", description="x") == out.read_text()
    assert s.fit_error > 0 and s.fit_error < 1e-3
    assert s.degree == (3, 3) and s.ncontrol == (8, 8)


def test_loaded_example_equals_its_text():
    path = example("surfaces", "saddle.json")
    s = cshell.Surface.load(path)
    again = cshell.Surface.parse(s.text())
    assert np.array_equal(again.points, s.points)
    assert all(np.array_equal(a, b) for a, b in zip(again.knots, s.knots))


@pytest.mark.parametrize("name", ["vault", "dome"])
def test_derivatives_match_central_differences(name):
    """The dict's names are the right partial derivatives (cs_surface_point's fields in order):
    the vault is rational (weights in play) and straight along v, the dome curved both ways."""
    s = cshell.Surface.load(example("surfaces", name + ".json"))
    assert (s.weights is not None) == (name == "vault")
    u, v, h = 0.37, 0.61, 1e-5
    e = s.evaluate(u, v)
    fd = {
        "Su": (s(u + h, v) - s(u - h, v)) / (2 * h),
        "Sv": (s(u, v + h) - s(u, v - h)) / (2 * h),
        "Suu": (s.evaluate(u + h, v)["Su"] - s.evaluate(u - h, v)["Su"]) / (2 * h),
        "Suv": (s.evaluate(u, v + h)["Su"] - s.evaluate(u, v - h)["Su"]) / (2 * h),
        "Svv": (s.evaluate(u, v + h)["Sv"] - s.evaluate(u, v - h)["Sv"]) / (2 * h),
    }
    for key, approx in fd.items():
        size = np.linalg.norm(e[key])
        diff = np.linalg.norm(e[key] - approx)
        print("%s %s: |S| %.3g, relative error %.2e" % (name, key, size, diff / max(size, 1e-300)))
        if name == "vault" and key in ("Suv", "Svv"):  # straight along v: both vanish
            assert size < 1e-12 and diff < 1e-8, key
        else:
            assert diff < 1e-6 * size, key
    n = s.normal(u, v)
    c = np.cross(e["Su"], e["Sv"])
    assert np.allclose(n, c / np.linalg.norm(c), atol=1e-14)


def test_vectorized_evaluation_and_mesh():
    s = cshell.Surface.shape("saddle", height=0.2)
    u = np.linspace(0, 1, 5)
    uu, vv = np.meshgrid(u, u)
    S = s(uu, vv)
    assert S.shape == (5, 5, 3)
    # the exact biquadratic saddle: z = h ((2u-1)^2 - (2v-1)^2)
    assert np.allclose(S[..., 2], 0.2 * ((2 * uu - 1) ** 2 - (2 * vv - 1) ** 2), atol=1e-14)
    vert, tri = s.mesh(4, 4)
    assert vert.shape == (25, 3) and tri.shape == (32, 3)
    assert tri.min() == 0 and tri.max() == 24
    assert np.allclose(np.sort(vert[:, 2]), np.sort(S[..., 2].ravel()), atol=1e-14)
    lo, hi = s.bbox
    assert np.all(vert >= lo - 1e-12) and np.all(vert <= hi + 1e-12)
    assert 1.0 < s.area < 1.3


def test_control_net_round_trip_and_fit(tmp_path):
    g = np.linspace(-0.5, 0.5, 5)
    X, Y = np.meshgrid(g, g)
    net = np.stack([X, Y, 0.1 * X * Y], axis=-1)
    w = np.ones((5, 5))
    w[2, 2] = 2.0
    s = cshell.Surface.from_control_net(net, degree=(2, 3), weights=w)
    assert s.degree == (2, 3) and s.ncontrol == (5, 5)
    assert np.array_equal(s.points, net) and np.array_equal(s.weights, w)
    path = tmp_path / "s.json"
    s.write(path, name="net")
    back = cshell.Surface.load(path)
    assert np.array_equal(back.points, net) and np.array_equal(back.weights, w)
    # samples of a plane are fitted exactly
    samples = np.stack([X, Y, 0.3 * X - 0.2 * Y], axis=-1)
    f = cshell.Surface.fit(samples, degree=(2, 2), ncontrol=(4, 4))
    assert f.fit_error < 1e-12
    assert abs(f(0.5, 0.5)[2]) < 1e-12


def test_bad_surfaces_raise():
    with pytest.raises(cshell.InvalidError, match="unknown shape"):
        cshell.Surface.shape("torus")
    with pytest.raises(cshell.InvalidError, match="unknown shape parameter"):
        cshell.Surface.shape("dome", radius=2)
    with pytest.raises(cshell.InvalidError, match="height"):
        cshell.Surface.shape("dome", height=0.9)
    with pytest.raises(cshell.ParseError):
        cshell.Surface.parse('{"format": "cshell.surface/1"', "bad.json")
    with pytest.raises(cshell.InvalidError, match="control net"):
        cshell.Surface.from_control_net(np.zeros((3, 3)))
    with pytest.raises(cshell.InvalidError, match="finite"):
        cshell.Surface.shape("saddle")(float("nan"), 0.5)


GRID_DXF = "0\nSECTION\n2\nENTITIES\n" + "".join(
    "0\nLINE\n10\n%g\n20\n%g\n11\n%g\n21\n%g\n" % seg for seg in
    [(0, y, 300, y) for y in (50, 150, 250)] + [(x, 0, x, 300) for x in (50, 150, 250)]) + "0\nENDSEC\n0\nEOF\n"


def test_import_writes_what_the_tool_writes(tmp_path, tool):
    dxf = tmp_path / "grid.dxf"
    dxf.write_text(GRID_DXF)
    out = tmp_path / "grid.json"
    r = tool("import", dxf, "-o", out)
    assert r.returncode == 0, r.stderr
    d = cshell.import_drawing(dxf)
    assert d.source_text == out.read_text()
    assert d.njoints == 9 and d.ncurves == 6
    t = cshell.import_drawing(text=GRID_DXF, format="dxf")
    assert t.source_text == d.source_text
    with pytest.raises(cshell.ParseError, match="not a number"):
        cshell.import_drawing(text="0\nSECTION\n2\nENTITIES\n0\nLINE\n10\nx\n", format="dxf")
    with pytest.raises(cshell.InvalidError, match="format"):
        cshell.import_drawing(text=GRID_DXF)

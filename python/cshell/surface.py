"""Target surfaces (cshell/surface.h, surface_format.h, surface_shape.h): B-spline patches S(u, v)
on [0, 1]², polynomial or rational, read from cshell.surface/1 files, made from a named shape
(as `cshell surface`), built from a control net, or fitted to a grid of samples."""
import math
from ctypes import POINTER, Structure, byref, c_bool, c_char_p, c_double, c_int, c_int64

import numpy as np

from . import _lib
from ._lib import D, E, P, lib

SHAPES = ("dome", "saddle", "vault", "bumps")


class cs_surface_def(Structure):  # surface.h
    _fields_ = [("degree", c_int * 2), ("ncontrol", c_int64 * 2), ("knots", D * 2), ("points", D),
                ("weights", D)]


class cs_surface_point(Structure):  # surface.h
    _fields_ = [(name, c_double * 3) for name in ("S", "Su", "Sv", "Suu", "Suv", "Svv")]


class cs_surface_fit_def(Structure):  # surface.h
    _fields_ = [("nsamples", c_int64 * 2), ("samples", D), ("degree", c_int * 2), ("ncontrol", c_int64 * 2)]


class cs_trimesh_def(Structure):  # trimesh.h
    _fields_ = [("nvertices", c_int64), ("vertices", D), ("ntriangles", c_int64), ("triangles", POINTER(c_int64)),
                ("uvs", D), ("drop_degenerate", c_bool)]


class cs_surface_shape_def(Structure):  # surface_shape.h
    _fields_ = [("kind", c_int), ("size", c_double), ("length", c_double), ("height", c_double),
                ("bumps", c_int64), ("bump_width", c_double), ("control_points", c_int64), ("samples", c_int64)]


_lib.MIRRORED.update({c.__name__: c for c in (cs_surface_def, cs_surface_point, cs_surface_fit_def,
                                              cs_surface_shape_def, cs_trimesh_def)})

for _name, _res, _args in [
    ("cs_surface_def_default", cs_surface_def, []),
    ("cs_surface_create", P, [POINTER(cs_surface_def), E]),
    ("cs_surface_destroy", None, [POINTER(P)]),
    ("cs_surface_degree", c_int, [P, c_int]),
    ("cs_surface_ncontrol", c_int64, [P, c_int]),
    ("cs_surface_knots", D, [P, c_int]),
    ("cs_surface_points", D, [P]),
    ("cs_surface_weights", D, [P]),
    ("cs_surface_eval", None, [P, c_double, c_double, POINTER(cs_surface_point)]),
    ("cs_surface_normal", c_bool, [P, c_double, c_double, D]),
    ("cs_surface_area", c_double, [P]),
    ("cs_surface_bbox", None, [P, D, D]),
    ("cs_surface_mesh", P, [P, c_int64, c_int64, E]),
    ("cs_surface_fit_def_default", cs_surface_fit_def, []),
    ("cs_surface_fit", P, [POINTER(cs_surface_fit_def), D, E]),
    ("cs_surface_load", P, [c_char_p, E]),
    ("cs_surface_parse", P, [c_char_p, c_char_p, E]),
    ("cs_surface_format_text", P, [P, c_char_p, c_char_p, E]),
    ("cs_surface_write", c_int, [P, c_char_p, c_char_p, c_char_p, E]),
    ("cs_surface_shape_def_default", cs_surface_shape_def, [c_int]),
    ("cs_surface_kind_from_name", c_bool, [c_char_p, POINTER(c_int)]),
    ("cs_surface_shape", P, [POINTER(cs_surface_shape_def), D, E]),
    ("cs_trimesh_nvertices", c_int64, [P]),
    ("cs_trimesh_ntriangles", c_int64, [P]),
    ("cs_trimesh_vertices", D, [P]),
    ("cs_trimesh_triangles", POINTER(c_int64), [P]),
    ("cs_trimesh_def_default", cs_trimesh_def, []),
    ("cs_trimesh_create", P, [POINTER(cs_trimesh_def), E]),
    ("cs_planarize_mesh_surface", P, [P, c_char_p, E]),
    ("cs_surface_is_chart", c_bool, [P]),
]:
    _lib._proto(_name, _res, *_args)


def _text(s):
    return None if s is None else s.encode()


class Surface(_lib.Handle):
    """A B-spline patch: .degree (p, q), .ncontrol (n_u, n_v), .knots (u and v knot arrays),
    .points (an (n_v, n_u, 3) control net, P_ij at [j, i]), .weights ((n_v, n_u) or None)."""

    def __init__(self, ptr):
        super().__init__(ptr, lib.cs_surface_destroy)

    fit_error = 0.0
    _mesh = None  # a chart's mesh: its file's path, or (vertices, triangles, uvs) arrays

    @classmethod
    def from_mesh(cls, mesh, triangles=None, uvs=None, name=None):
        """The surface of a triangle mesh (cs_planarize_mesh_surface, as `cshell flatten X.obj`):
        `mesh` an OBJ or PLY file (a path), or an (n, 3) array of vertices (m) with `triangles`
        ((m, 3) vertex indices) and optional `uvs` ((n, 2) texture coordinates). Its uv chart is
        the texture coordinates, else the mesh's harmonic chart onto the unit square (the mesh
        must be a disk). The result is a chart (.is_chart): no control points; as a target of
        optimize() and inverse() it is its own mesh, as `cshell inverse` takes it. name labels
        the messages (default: the path, else "mesh")."""
        if isinstance(mesh, (str, bytes)) or hasattr(mesh, "__fspath__"):
            if triangles is not None or uvs is not None:
                raise _lib.InvalidError(_lib.ERR_INVALID, "surface: a mesh file comes with its own triangles and uvs")
            source = ("path", mesh)
        else:
            v = _lib.as_doubles(mesh, None, "vertices")
            if v.size == 0 or v.size % 3 or triangles is None:
                raise _lib.InvalidError(_lib.ERR_INVALID, "surface: a mesh needs an (n, 3) array of vertices and "
                                                          "its (m, 3) triangles")
            t = np.ascontiguousarray(np.asarray(triangles).ravel(), dtype=np.int64).copy()
            if t.size == 0 or t.size % 3:
                raise _lib.InvalidError(_lib.ERR_INVALID, "surface: the triangles must be an (m, 3) array of indices")
            w = None if uvs is None else _lib.as_doubles(uvs, 2 * (v.size // 3), "uvs")
            source = ("arrays", v, t, w)
        label = str(mesh) if source[0] == "path" else "mesh"
        m = _mesh_create(source)
        try:
            s = cls(_lib.make(lib.cs_planarize_mesh_surface, m, _lib.cstr(name or label)))
        finally:
            _lib.destroy(lib.cs_trimesh_destroy, m)
        s._mesh = source
        return s

    @property
    def is_chart(self):
        """Whether the surface is a mesh's chart (from_mesh) rather than a B-spline patch."""
        return bool(lib.cs_surface_is_chart(self.ptr))

    def _target_mesh(self, cells):
        """The design optimization's target (a new cs_trimesh; cs_trimesh_destroy it): a chart's
        own mesh, else the patch sampled on a cells x cells uv grid (as `cshell inverse`)."""
        if self._mesh is not None:
            return _mesh_create(self._mesh)
        return _lib.make(lib.cs_surface_mesh, self.ptr, int(cells), int(cells))

    @classmethod
    def load(cls, path):
        """Read and check a cshell.surface/1 file."""
        return cls(_lib.make(lib.cs_surface_load, _lib.cstr(path)))

    @classmethod
    def parse(cls, text, source="<string>"):
        """Parse and check cshell.surface/1 text (source names it in messages)."""
        return cls(_lib.make(lib.cs_surface_parse, text.encode(), _lib.cstr(source)))

    @classmethod
    def from_control_net(cls, points, degree=(3, 3), knots=None, weights=None):
        """The patch of an (n_v, n_u, 3) control net (m), degrees (p, q), knot vectors (u, v;
        default clamped uniform on [0, 1]) and weights ((n_v, n_u), None: polynomial)."""
        net = np.ascontiguousarray(points, dtype=np.float64)
        if net.ndim != 3 or net.shape[2] != 3:
            raise _lib.InvalidError(_lib.ERR_INVALID, "surface: the control net must be an (n_v, n_u, 3) array")
        n = (net.shape[1], net.shape[0])
        if knots is None:
            knots = [_clamped_uniform(n[d], degree[d]) for d in range(2)]
        kv = [np.ascontiguousarray(k, dtype=np.float64) for k in knots]
        for d in range(2):
            if kv[d].shape != (n[d] + degree[d] + 1,):
                raise _lib.InvalidError(_lib.ERR_INVALID, "surface: knot vector %s needs %d entries" %
                                        ("uv"[d], n[d] + degree[d] + 1))
        w = None if weights is None else _lib.as_doubles(weights, n[0] * n[1], "weights")
        sd = lib.cs_surface_def_default()
        for d in range(2):
            sd.degree[d], sd.ncontrol[d], sd.knots[d] = int(degree[d]), n[d], _lib.dptr(kv[d])
        sd.points = _lib.dptr(net)
        sd.weights = None if w is None else _lib.dptr(w)
        return cls(_lib.make(lib.cs_surface_create, byref(sd)))

    @classmethod
    def shape(cls, kind, **params):
        """A named shape ("dome", "saddle", "vault", "bumps") with `cshell surface`'s parameters
        (size, length, height in m; bumps, bump_width, control_points, samples); .fit_error is the
        fitted shapes' largest deviation at their samples (m)."""
        k = c_int()
        if not lib.cs_surface_kind_from_name(kind.encode(), byref(k)):
            raise _lib.InvalidError(_lib.ERR_INVALID, "surface: unknown shape '%s' (%s)" % (kind, ", ".join(SHAPES)))
        sd = lib.cs_surface_shape_def_default(k.value)
        for key, value in params.items():
            if key not in dict(cs_surface_shape_def._fields_) or key == "kind":
                raise _lib.InvalidError(_lib.ERR_INVALID, "surface: unknown shape parameter '%s'" % key)
            setattr(sd, key, value)
        fit = c_double()
        s = cls(_lib.make(lib.cs_surface_shape, byref(sd), byref(fit)))
        s.fit_error = fit.value
        return s

    @classmethod
    def fit(cls, samples, degree=(3, 3), ncontrol=(8, 8)):
        """The least-squares patch through an (m_v, m_u, 3) grid of samples, sample [j, i] at
        (u, v) = (i/(m_u-1), j/(m_v-1)); .fit_error is the largest deviation at the samples (m)."""
        grid = np.ascontiguousarray(samples, dtype=np.float64)
        if grid.ndim != 3 or grid.shape[2] != 3:
            raise _lib.InvalidError(_lib.ERR_INVALID, "surface fit: the samples must be an (m_v, m_u, 3) array")
        fd = lib.cs_surface_fit_def_default()
        fd.nsamples[0], fd.nsamples[1], fd.samples = grid.shape[1], grid.shape[0], _lib.dptr(grid)
        for d in range(2):
            fd.degree[d], fd.ncontrol[d] = int(degree[d]), int(ncontrol[d])
        err = c_double()
        s = cls(_lib.make(lib.cs_surface_fit, byref(fd), byref(err)))
        s.fit_error = err.value
        return s

    # ---- the patch's data ----
    @property
    def degree(self):
        return tuple(lib.cs_surface_degree(self.ptr, d) for d in range(2))

    @property
    def ncontrol(self):
        return tuple(lib.cs_surface_ncontrol(self.ptr, d) for d in range(2))

    @property
    def knots(self):
        n, p = self.ncontrol, self.degree
        return [_lib.array(lib.cs_surface_knots(self.ptr, d), n[d] + p[d] + 1) for d in range(2)]

    @property
    def points(self):
        nu, nv = self.ncontrol
        return _lib.array(lib.cs_surface_points(self.ptr), 3 * nu * nv).reshape(nv, nu, 3)

    @property
    def weights(self):
        w = lib.cs_surface_weights(self.ptr)
        nu, nv = self.ncontrol
        return None if not w else _lib.array(w, nu * nv).reshape(nv, nu)

    # ---- evaluation ----
    def evaluate(self, u, v):
        """S and its first and second partial derivatives at parameters u, v (scalars or arrays of
        one shape, clamped to [0, 1]): a dict of arrays "S", "Su", "Sv", "Suu", "Suv", "Svv", each
        of shape u.shape + (3,)."""
        uu, vv = np.broadcast_arrays(np.asarray(u, dtype=np.float64), np.asarray(v, dtype=np.float64))
        out = {name: np.empty(uu.shape + (3,)) for name, _ in cs_surface_point._fields_}
        pt = cs_surface_point()
        for idx in np.ndindex(uu.shape):
            _check_parameter(uu[idx], vv[idx])
            lib.cs_surface_eval(self.ptr, float(uu[idx]), float(vv[idx]), byref(pt))
            for name in out:
                out[name][idx] = list(getattr(pt, name))
        return out

    def __call__(self, u, v):
        """S(u, v) (array of shape u.shape + (3,))."""
        return self.evaluate(u, v)["S"]

    def normal(self, u, v):
        """The unit normal Su × Sv / |Su × Sv| at (u, v) (NaN where the patch is singular)."""
        uu, vv = np.broadcast_arrays(np.asarray(u, dtype=np.float64), np.asarray(v, dtype=np.float64))
        out = np.empty(uu.shape + (3,))
        n = (c_double * 3)()
        for idx in np.ndindex(uu.shape):
            _check_parameter(uu[idx], vv[idx])
            ok = lib.cs_surface_normal(self.ptr, float(uu[idx]), float(vv[idx]), n)
            out[idx] = list(n) if ok else [math.nan] * 3
        return out

    @property
    def area(self):
        """∫∫ |Su × Sv| du dv (m²)."""
        return lib.cs_surface_area(self.ptr)

    @property
    def bbox(self):
        """(lo, hi): the bounding box of the control points, which contains the patch."""
        lo, hi = (c_double * 3)(), (c_double * 3)()
        lib.cs_surface_bbox(self.ptr, lo, hi)
        return np.array(lo[:]), np.array(hi[:])

    def mesh(self, nu=64, nv=64):
        """The patch sampled on a uniform (nu + 1) × (nv + 1) parameter grid as a triangle mesh:
        (vertices (n, 3), triangles (m, 3) int64)."""
        m = _lib.make(lib.cs_surface_mesh, self.ptr, int(nu), int(nv))
        try:
            nvert, ntri = lib.cs_trimesh_nvertices(m), lib.cs_trimesh_ntriangles(m)
            vert = _lib.array(lib.cs_trimesh_vertices(m), 3 * nvert).reshape(nvert, 3).copy()
            tri = _lib.array(lib.cs_trimesh_triangles(m), 3 * ntri, np.int64).reshape(ntri, 3).copy()
        finally:
            _lib.destroy(lib.cs_trimesh_destroy, m)
        return vert, tri

    # ---- writing ----
    def text(self, name=None, description=None):
        """The cshell.surface/1 text of the patch."""
        return _lib.take_text(_lib.make(lib.cs_surface_format_text, self.ptr, _text(name), _text(description)))

    def write(self, path, name=None, description=None):
        """Write the patch as a cshell.surface/1 file (atomically)."""
        _lib.call(lib.cs_surface_write, self.ptr, _text(name), _text(description), _lib.cstr(path))

    def __repr__(self):
        if self.is_chart:
            return "<cshell.Surface chart of a mesh>"
        p, n = self.degree, self.ncontrol
        return "<cshell.Surface degree %d x %d, %d x %d control points%s>" % (
            p[0], p[1], n[0], n[1], ", rational" if self.weights is not None else "")


def _mesh_create(source):
    """A new cs_trimesh from Surface._mesh's description (the file read as cs_trimesh_load does)."""
    if source[0] == "path":
        return _lib.make(lib.cs_trimesh_load, _lib.cstr(source[1]), None)
    _, v, t, w = source
    md = lib.cs_trimesh_def_default()
    md.nvertices, md.vertices, md.ntriangles, md.triangles = v.size // 3, _lib.dptr(v), t.size // 3, \
        t.ctypes.data_as(POINTER(c_int64))
    md.uvs = None if w is None else _lib.dptr(w)
    return _lib.make(lib.cs_trimesh_create, byref(md))


def _clamped_uniform(n, p):
    inner = n - p - 1
    return np.concatenate([np.zeros(p + 1), np.arange(1, inner + 1) / (inner + 1), np.ones(p + 1)])


def _check_parameter(u, v):
    if not (math.isfinite(u) and math.isfinite(v)):
        raise _lib.InvalidError(_lib.ERR_INVALID, "surface: the parameters (u, v) must be finite")

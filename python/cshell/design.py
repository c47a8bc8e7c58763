"""C-shell designs (cshell/design.h, design_format.h): loading, variables, sampling, writing back,
topology families and edits (design_family_def.h, design_edit.h) and cut files (fab.h)."""
import ctypes
import math
from ctypes import byref, c_char_p, c_int

import numpy as np

from . import _lib
from ._lib import lib
from .linkage import Linkage, _LinkageFile


class Design(_lib.Handle):
    """A loaded cshell.design/1 file: planar nodes, curves, control-point offsets, materials.
    Its variables q = [node xy (2 per node) | offsets (k per segment)] (cshell/design.h)."""

    def __init__(self, ptr):
        super().__init__(ptr, lib.cs_design_file_destroy)

    @classmethod
    def load(cls, path):
        """Read and validate a cshell.design/1 file."""
        return cls(_lib.make(lib.cs_design_file_load, _lib.cstr(path)))

    @classmethod
    def parse(cls, text, source="<string>"):
        """Parse and validate cshell.design/1 text (source names it in messages); the text is kept
        as .source_text."""
        d = cls(_lib.make(lib.cs_design_file_parse, text.encode(), _lib.cstr(source)))
        d.source_text = text
        return d

    source_text = None

    @property
    def _d(self):
        return lib.cs_design_file_design(self.ptr)

    # ---- sizes and topology ----
    @property
    def name(self):
        return lib.cs_design_file_name(self.ptr).decode()

    @property
    def nvars(self):
        return lib.cs_design_nvars(self._d)

    @property
    def nnodes(self):
        return lib.cs_design_nnodes(self._d)

    @property
    def ncurves(self):
        return lib.cs_design_ncurves(self._d)

    @property
    def nsegments(self):
        return lib.cs_design_nsegments(self._d)

    @property
    def njoints(self):
        return lib.cs_design_njoints(self._d)

    @property
    def control_points(self):
        """k, the control points per segment."""
        return lib.cs_design_control_points(self._d)

    @property
    def edges_per_segment(self):
        return lib.cs_design_edges_per_segment(self._d)

    @property
    def curves(self):
        """Every curve's node indices (a list of int64 arrays)."""
        d = lib.cs_design_file_def(self.ptr).contents
        return [_lib.array(d.curves[c].nodes, d.curves[c].nnodes, np.int64) for c in range(d.ncurves)]

    @property
    def families(self):
        """Family (0 = A, 1 = B) of every curve."""
        return _lib.array(lib.cs_design_file_families(self.ptr), self.ncurves, np.int32)

    @property
    def segments(self):
        """(nsegments, 3) int64: curve, start node, end node of every segment."""
        out = np.zeros((self.nsegments, 3), dtype=np.int64)
        c, a, b = ctypes.c_int64(), ctypes.c_int64(), ctypes.c_int64()
        for s in range(self.nsegments):
            lib.cs_design_segment(self._d, s, byref(c), byref(a), byref(b))
            out[s] = (c.value, a.value, b.value)
        return out

    @property
    def node_joints(self):
        """Linkage joint of every node, -1 for a free end."""
        return np.array([lib.cs_design_node_joint(self._d, i) for i in range(self.nnodes)], dtype=np.int64)

    @property
    def beam_width(self):
        return lib.cs_design_file_beam_width(self.ptr)

    @property
    def beam_thickness(self):
        return lib.cs_design_file_beam_thickness(self.ptr)

    @property
    def target_weights(self):
        return _lib.array(lib.cs_design_file_target_weights(self.ptr), self.nnodes)

    # ---- variables ----
    @property
    def q(self):
        """The design variables (copy)."""
        return _lib.array(lib.cs_design_file_q(self.ptr), self.nvars)

    @property
    def nodes(self):
        """(nnodes, 2) planar node positions (m)."""
        return self.q[:2 * self.nnodes].reshape(-1, 2)

    @property
    def offsets(self):
        """(nsegments, k) control-point offsets (m)."""
        return self.q[2 * self.nnodes:].reshape(self.nsegments, self.control_points)

    def _q(self, q):
        return self.q if q is None else _lib.as_doubles(q, self.nvars, "q")

    def sample(self, q=None):
        """The sampled rest polylines at q (default the file's): (nsegments, points, 2) (m)."""
        qq = self._q(q)
        out = np.zeros(lib.cs_design_nsamples(self._d))
        _lib.call(lib.cs_design_sample, self._d, _lib.dptr(qq), _lib.dptr(out), None)
        return out.reshape(self.nsegments, lib.cs_design_segment_npoints(self._d), 2)

    def format_q(self, q):
        """The cshell.design/1 text of this file with variables q (every other key kept)."""
        qq = _lib.as_doubles(q, self.nvars, "q")
        return _lib.take_text(_lib.make(lib.cs_design_file_format_q, self.ptr, _lib.dptr(qq)))

    def write_q(self, q, path):
        """Write the file with variables q to path atomically (cs_design_file_write_q)."""
        qq = _lib.as_doubles(q, self.nvars, "q")
        _lib.call(lib.cs_design_file_write_q, self.ptr, _lib.dptr(qq), _lib.cstr(path))

    @property
    def text(self):
        """The cshell.design/1 text of the design as it is (cs_design_file_format_q with its own q)."""
        return self.format_q(self.q)

    def save(self, path):
        """Write the design as it is (its own q) to path."""
        self.write_q(self.q, path)

    def with_q(self, q):
        """A new Design: this file with variables q."""
        return Design.parse(self.format_q(q), self.name or "<design>")

    # ---- linkage, fabrication, pictures ----
    def linkage(self, **model):
        """The flat linkage of the design (what `cshell deploy design.json` deploys); model as
        Linkage.load."""
        return Linkage(_LinkageFile(_lib.make(lib.cs_design_file_linkage, self.ptr)), **model)

    def cut(self, path, csv=None, hole_diameter=None, widen=None, square_ends=None, max_step=None,
            sheet_width=None, sheet_height=None, gap=None, joint_labels=None):
        """Write the cut files of the flat beams (SVG or DXF by path's ending, mm; one file per sheet:
        path itself for one sheet, else NAME-1.svg, NAME-2.svg, ...) and optionally the beam list
        CSV, as `cshell layout`; returns the beams (label, family, sheet, length_mm, holes, joints,
        outline, self_intersecting per beam; a closed ring's inner loop as inner, else None), the
        sheets' file names and size."""
        path = str(path)
        svg, dxf = path.endswith(".svg"), path.endswith(".dxf")
        if not (svg or dxf):
            raise _lib.InvalidError(_lib.ERR_INVALID, "%s: cannot tell the cut file format: use a .svg or "
                                                      ".dxf name" % path)
        d = lib.cs_cut_def_default()
        for name, value in (("hole_diameter", hole_diameter), ("widen", widen), ("square_ends", square_ends),
                            ("max_step", max_step), ("sheet_width", sheet_width), ("sheet_height", sheet_height),
                            ("gap", gap), ("joint_labels", joint_labels)):
            if value is not None:
                setattr(d, name, value)
        q = self.q
        fam = lib.cs_design_file_families(self.ptr)
        src = _lib.cs_cut_source(lib.cs_design_file_def(self.ptr), _lib.dptr(q), fam, self.beam_width)
        field = c_char_p()
        err = _lib.cs_error()
        st = lib.cs_cut_def_check(byref(d), src.beam_width, byref(field), byref(err))
        _lib.check(st, err)
        layout = _lib.cs_cut_layout()
        _lib.call(lib.cs_cut_build, byref(src), byref(d), byref(layout))
        try:
            n = layout.nsheets
            files = [path] if n <= 1 else ["%s-%d%s" % (path[:-4], k + 1, path[-4:]) for k in range(n)]
            write = lib.cs_cut_write_svg_sheet if svg else lib.cs_cut_write_dxf_sheet
            for k, name in enumerate(files):
                _lib.call(write, byref(layout), k, None, _lib.cstr(name))
            if csv is not None:
                _lib.call(lib.cs_cut_write_csv, byref(layout), _lib.cstr(csv))
            beams = [{"curve": b.curve, "label": b.label.decode(), "family": b.family, "sheet": b.sheet,
                      "length_mm": b.length, "holes": b.nholes, "joints": _lib.array(b.joint_id, b.njoints, np.int64),
                      "self_intersecting": b.self_intersecting,
                      "outline": _lib.array(b.outline, 2 * b.npoints).reshape(-1, 2),
                      "inner": _lib.array(b.inner, 2 * b.ninner).reshape(-1, 2) if b.closed else None}
                     for b in (layout.beams[i] for i in range(layout.nbeams))]
            return {"beams": beams, "files": files, "width_mm": layout.width, "height_mm": layout.height}
        finally:
            lib.cs_cut_free(byref(layout))

    def picture(self, path):
        """PNG of the flat linkage seen from above (cs_linkage_picture_png)."""
        with self.linkage() as lk:
            lk.picture(path, top=True, title=self.name or None, subtitle="%d nodes, %d curves, %d segments" % (
                self.nnodes, self.ncurves, self.nsegments))

    def _repr_png_(self):
        return _lib.png_bytes(self.picture)

    def __repr__(self):
        if self.closed:
            return "<cshell.Design (closed)>"
        return "<cshell.Design %r: %d nodes, %d curves, %d segments, k = %d>" % (
            self.name, self.nnodes, self.ncurves, self.nsegments, self.control_points)


# ---- Generation: topology families and edits --------------------------------------------------

def _option_text(value):
    if isinstance(value, (list, tuple, np.ndarray)):
        return ",".join(repr(float(v)) if not isinstance(v, str) else v for v in value)
    return str(value)


def _ring_rotations(fd, layout):
    """The rotation order a ring keeps through its edits (its copies about the origin, found by
    cs_design_symmetry_detect as `cshell generate` does), or 0 when the edits broke it."""
    base = lib.cs_design_def_default()
    dd = lib.cs_layout_design_def(byref(layout), byref(base))
    d = ctypes.c_void_p(lib.cs_design_create(byref(dd), None))
    if not d:
        return 0
    try:
        q = np.zeros(lib.cs_design_nvars(d))
        lib.cs_layout_q(byref(layout), _lib.dptr(q))
        span = float(np.abs(q[:2 * layout.nnodes]).max(initial=0.0))
        centre = np.zeros(2)
        s = ctypes.c_void_p(lib.cs_design_symmetry_detect(d, _lib.dptr(q), fd.ncopies, _lib.dptr(centre),
                                                          1e-9 * span, None))
        found = bool(s)
        lib.cs_design_symmetry_destroy(byref(s))
        return fd.ncopies if found else 0
    finally:
        lib.cs_design_destroy(byref(d))


def generate(family, edits=(), name=None, description=None, edges_per_segment=8, E=26e9, nu=0.28,
             density=1900.0, width=0.010, thickness=0.0015, deploy_angle=None, deploy_delta=None,
             deploy_steps=None, **options):
    """A design from a topology family ("lattice", "rhombic", "annulus", "ring") with the family's
    options as keywords (the `cshell generate` option names, dashes as underscores: nx=7,
    dx=0.08, r_inner=0.12, rhombic=True, polar_edit=[...]), then the edits in order (edit-language
    texts such as "mobius:height=0.1,rx=30" or "rbf:strength=0.05,extent=0.12"). Material in SI
    units (E, nu, density; beam width and thickness in m); deploy_* (degrees, steps) set the
    file's deployment defaults. Returns the Design read back from the library's cshell.design/1
    text (its .source_text: the bytes `cshell generate` writes for the same arguments)."""
    kind = c_int()
    _lib.call(lib.cs_family_kind_parse, family.encode(), byref(kind))
    fd = lib.cs_family_def_default(kind.value)
    layout = _lib.cs_layout()
    try:
        for key, value in options.items():
            opt = key.replace("_", "-")
            values = value if opt == "polar-edit" and isinstance(value, (list, tuple)) else [value]
            for v in values:
                if lib.cs_family_option_is_flag(opt.encode()):
                    if v is False:
                        continue
                    text = None
                else:
                    text = _option_text(v).encode()
                _lib.call(lib.cs_family_def_set, byref(fd), opt.encode(), text)
        _lib.call(lib.cs_family_def_check, byref(fd))
        _lib.call(lib.cs_family_layout, byref(fd), byref(layout))
        for spec in edits:
            e = _lib.cs_edit()
            _lib.call(lib.cs_edit_parse, spec.encode(), byref(e))
            try:
                _lib.call(lib.cs_edit_apply, byref(layout), byref(e))
            finally:
                lib.cs_edit_free(byref(e))
        w = lib.cs_design_write_def_default()
        w.name = (name or family).encode()
        w.description = None if description is None else description.encode()
        w.E, w.nu, w.density, w.width, w.height = E, nu, density, width, thickness
        w.control_points, w.edges_per_segment = layout.control_points, edges_per_segment
        w.nnodes, w.xy, w.ncurves, w.curves = layout.nnodes, layout.xy, layout.ncurves, layout.curves
        w.offsets = layout.offsets if layout.control_points > 0 else None
        w.deploy_angle_deg = math.nan if deploy_angle is None else deploy_angle
        w.deploy_delta_deg = math.nan if deploy_delta is None else deploy_delta
        w.deploy_steps = 0 if deploy_steps is None else int(deploy_steps)
        w.symmetry_rotations = _ring_rotations(fd, layout) if kind.value == 3 else 0
        text = _lib.take_text(_lib.make(lib.cs_design_file_format_text, byref(w)))
    finally:
        lib.cs_layout_free(byref(layout))
        lib.cs_family_def_free(byref(fd))
    return Design.parse(text, name or family)


def edit_normalize(spec):
    """The edit text as the library writes it back (cs_edit_parse, then cs_edit_format): checks
    an edit without a layout."""
    e = _lib.cs_edit()
    _lib.call(lib.cs_edit_parse, spec.encode(), byref(e))
    try:
        return _lib.take_text(_lib.make(lib.cs_edit_format, byref(e)))
    finally:
        lib.cs_edit_free(byref(e))


class cs_drawing_curve(ctypes.Structure):  # drawing.h
    _fields_ = [("npoints", ctypes.c_int64), ("xy", ctypes.POINTER(ctypes.c_double)), ("what", ctypes.c_char * 64)]


class cs_drawing(ctypes.Structure):  # drawing.h
    _fields_ = [("ncurves", ctypes.c_int64), ("curves", ctypes.POINTER(cs_drawing_curve))]


class cs_drawing_design(ctypes.Structure):  # drawing.h
    _fields_ = [("nnodes", ctypes.c_int64), ("ncurves", ctypes.c_int64), ("control_points", ctypes.c_int64),
                ("njoints", ctypes.c_int64), ("xy", ctypes.POINTER(ctypes.c_double)),
                ("curves", ctypes.POINTER(_lib.cs_design_curve)), ("offsets", ctypes.POINTER(ctypes.c_double)),
                ("family", ctypes.POINTER(c_int))]


_lib.MIRRORED.update({c.__name__: c for c in (cs_drawing_curve, cs_drawing, cs_drawing_design)})
for _name, _res, _args in [
    ("cs_drawing_load", c_int, [c_char_p, ctypes.POINTER(cs_drawing), _lib.E]),
    ("cs_drawing_parse_dxf", c_int, [c_char_p, c_char_p, ctypes.POINTER(cs_drawing), _lib.E]),
    ("cs_drawing_parse_svg", c_int, [c_char_p, c_char_p, ctypes.POINTER(cs_drawing), _lib.E]),
    ("cs_drawing_free", None, [ctypes.POINTER(cs_drawing)]),
    ("cs_drawing_to_design", c_int, [ctypes.POINTER(cs_drawing), ctypes.c_double, ctypes.c_int64,
                                     ctypes.POINTER(cs_drawing_design), _lib.E]),
    ("cs_drawing_design_free", None, [ctypes.POINTER(cs_drawing_design)]),
]:
    _lib._proto(_name, _res, *_args)


def import_drawing(path=None, text=None, format=None, tolerance=1e-5, control_points=2, width=0.008,
                   thickness=0.002, name="imported", E=26e9, nu=0.28, density=1900.0):
    """A design from a planar curve network drawn in CAD (as `cshell import`): a .dxf or .svg
    file at path, or DXF/SVG text with format "dxf" or "svg". Crossings within tolerance (m)
    become joints, the curves two families; control_points per segment (1..8); beams width and
    thickness in m, material in SI units. Returns the Design read back from its cshell.design/1
    text."""
    if (path is None) == (text is None):
        raise _lib.InvalidError(_lib.ERR_INVALID, "import: give a path or a text, not both")
    if not (1 <= int(control_points) <= 8) or int(control_points) != control_points:
        raise _lib.InvalidError(_lib.ERR_INVALID, "import: control_points must be an integer in 1..8")
    d, g = cs_drawing(), cs_drawing_design()
    if path is not None:
        _lib.call(lib.cs_drawing_load, _lib.cstr(path), byref(d))
    elif format in ("dxf", "svg"):
        parse = lib.cs_drawing_parse_dxf if format == "dxf" else lib.cs_drawing_parse_svg
        _lib.call(parse, text.encode(), b"<string>", byref(d))
    else:
        raise _lib.InvalidError(_lib.ERR_INVALID, "import: a text needs format='dxf' or 'svg'")
    try:
        _lib.call(lib.cs_drawing_to_design, byref(d), float(tolerance), int(control_points), byref(g))
        w = lib.cs_design_write_def_default()
        w.name = name.encode()
        w.E, w.nu, w.density, w.width, w.height = E, nu, density, width, thickness
        w.control_points = int(control_points)
        w.nnodes, w.xy, w.ncurves, w.curves, w.offsets = g.nnodes, g.xy, g.ncurves, g.curves, g.offsets
        text = _lib.take_text(_lib.make(lib.cs_design_file_format_text, byref(w)))
    finally:
        lib.cs_drawing_design_free(byref(g))
        lib.cs_drawing_free(byref(d))
    return Design.parse(text, name)

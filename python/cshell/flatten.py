"""Inverse design (cshell/flatten.h, planarize.h; docs/inverse.md): the planarization of a target
surface into a flat design (`cshell flatten`), and the whole pipeline (`cshell inverse`):
planarization, its layout as a spline design, the design optimization towards the surface."""
import math
import os
from ctypes import byref, c_int

import numpy as np

from . import _lib
from ._lib import lib
from .design import Design
from .optimize import METHODS, optimize
from .surface import Surface

DEG = math.pi / 180.0  # CS_DEG of cshell/base.h
MAX_LENGTH_DEV, MIN_ANGLE_DEG = 0.05, 10.0  # CS_FLATTEN_MAX_LENGTH_DEV, CS_FLATTEN_MIN_ANGLE_DEG (flatten.h)


def _terms_metrics(t, m):
    return {"objective": t.total, "e_len": t.len, "e_alpha": t.alpha, "e_eq": t.eq, "e_bnd": t.bnd,
            "length_deviation_max": m.length_dev_max, "length_deviation_mean": m.length_dev_mean,
            "force_max": m.force_max, "force_mean": m.force_mean, "torque": m.torque,
            "flat_angle_min_deg": m.flat_angle_min / DEG, "flat_angle_max_deg": m.flat_angle_max / DEG,
            "deployed_angle_mean_deg": m.deployed_angle_mean / DEG, "min_constraint": m.min_constraint}


class Flattening:
    """What flatten() found: .design (the flat layout as a Design, the file `cshell flatten -o`
    writes), .reachable and .verdict (the admissibility check: "" when reachable, else what failed
    and the likely cause), .status (the optimizer's: "converged", "max_iterations", "stalled", ...),
    .message, .initial and .final (objective terms and measures), .flat_angles (the design's
    opening angles: min_deg, max_deg, mean_deg, histogram, angles_deg per joint), .layout_xy (the
    flat joints, (njoints, 2) m), .deployed (the joints on the surface, (njoints, 3) m), and .report:
    the planarization report (cshell.flatten-report/1) without its file names and run time."""

    def __repr__(self):
        return "<cshell.Flattening %s, length deviation %.3g %% -> %.3g %%, %s>" % (
            self.status, 100 * self.initial["length_deviation_max"], 100 * self.final["length_deviation_max"],
            "reachable" if self.reachable else "NOT reachable")


def _surface(surface):
    """(the Surface, whether it was made here, its label: the path, else None) of flatten's and
    inverse's `surface` argument: a Surface, a (vertices, triangles) pair, an OBJ path (its chart,
    as `cshell flatten X.obj`) or a cshell.surface/1 path."""
    if isinstance(surface, Surface):
        return surface, False, None
    if isinstance(surface, (tuple, list)) and len(surface) == 2:
        return Surface.from_mesh(surface[0], surface[1]), True, None
    path = os.fspath(surface)
    path = path if isinstance(path, str) else os.fsdecode(path)
    if path.lower().endswith(".obj") and len(path) > 4:
        return Surface.from_mesh(path), True, path
    return Surface.load(path), True, path


def flatten(surface, topology="a", rows=10, cols=10, shear=None, w_len=None, w_alpha=None, w_eq=None, w_bnd=None,
            area_eps=None, method="newton-cg", max_iterations=None, time_limit=None, ftol=None, verbose=False,
            E=26e9, nu=0.28, density=1900, width=0.010, thickness=0.0015, control_points=1, edges_per_segment=10,
            deploy_steps=20, name=None, description=None, log=None):
    """Planarize `surface` as `cshell flatten` does: a Surface, a cshell.surface/1 path, an OBJ
    triangle mesh (a path, or a (vertices, triangles) pair of (n, 3) and (m, 3) arrays: its chart
    of Surface.from_mesh, the texture coordinates or the harmonic chart onto the unit square)
    (cs_flatten), on a rows x cols grid of topology "a" (uv-isolines) or "b" (diagonals), initial
    flat shear (degrees), the term weights and area_eps (None: the library's defaults), the
    optimizer (method, max_iterations, time_limit, ftol), beams of material E, nu, density and
    width x thickness (SI), the design's control_points, edges_per_segment and deploy_steps, its
    name (default: the surface file's base name, else "surface"; "mesh" for arrays) and description. log(line)
    receives the progress lines. Returns a Flattening; raises for invalid options or a surface
    that cannot be planarized (the library's message)."""
    s, own, path = _surface(surface)
    label = path if path is not None else (name or ("mesh" if own else "surface"))
    try:
        d = lib.cs_flatten_def_default()
        t = c_int()
        if not lib.cs_plan_topology_from_name(str(topology).encode(), byref(t)):
            raise _lib.InvalidError(_lib.ERR_INVALID, "flatten: topology '%s' is not 'a' or 'b'" % topology)
        d.plan.topology, d.plan.rows, d.plan.cols = t.value, int(rows), int(cols)
        for field, value in (("shear_deg", shear), ("w_len", w_len), ("w_alpha", w_alpha), ("w_eq", w_eq),
                             ("w_bnd", w_bnd), ("area_eps", area_eps)):
            if value is not None:
                setattr(d.plan, field, float(value))
        if method not in METHODS:
            raise _lib.InvalidError(_lib.ERR_INVALID, "flatten: method '%s' is not one of %s" % (method, ", ".join(METHODS)))
        d.opt.method = METHODS[method]
        if max_iterations is not None:
            d.opt.max_iterations = int(max_iterations)
        if time_limit is not None:
            d.opt.time_limit = float(time_limit)
        if ftol is not None:
            d.opt.ftol_rel = float(ftol)
        if verbose:
            d.opt.verbosity = 1
        d.young, d.poisson, d.density, d.width, d.thickness = float(E), float(nu), float(density), float(width), float(thickness)
        d.control_points, d.edges_per_segment = int(control_points), int(edges_per_segment)
        d.name = label.encode()
        exc = []

        def on_line(ctx, line):
            if log is not None and not exc:
                try:
                    log(line.decode("utf-8", "replace"))
                except BaseException as e:  # re-raised after the call
                    exc.append(e)

        tramp = _lib.cs_flatten_log(on_line)
        d.log = tramp
        r = _lib.cs_flatten_result()
        err = _lib.cs_error()
        try:
            code = lib.cs_flatten(s.ptr, byref(d), byref(r), byref(err))
            if exc:
                raise exc[0]
            if code != _lib.OK:
                raise _lib.error_from(err, code)
            out = _collect(r, d, label, name, description, deploy_steps)
        finally:
            lib.cs_flatten_result_free(byref(r))
        return out
    finally:
        if own:
            s.close()


def _stem(path):
    """A file's base name without its extension (the design's default name)."""
    base = os.path.basename(path)
    stem, dot, _ = base.rpartition(".")
    return stem if dot and stem else base


def _collect(r, d, label, name, description, deploy_steps):
    out = Flattening()
    p = r.p
    nj = lib.cs_planarize_njoints(p)
    out.status = lib.cs_opt_status_name(r.rep.status).decode()
    out.message = r.rep.message.decode("utf-8", "replace")
    out.initial, out.final = _terms_metrics(r.t0, r.m0), _terms_metrics(r.t1, r.m1)
    out.reachable = bool(r.lengths_kept and r.angles_inside)
    out.verdict = r.verdict.decode("utf-8", "replace")
    s = r.angles
    hist = _lib.array(s.hist, s.nbins, np.int64)
    out.flat_angles = {"min_deg": s.min / DEG, "max_deg": s.max / DEG, "mean_deg": s.mean / DEG,
                       "bin_width_deg": 180.0 / s.nbins, "histogram": hist.tolist(),
                       "angles_deg": _lib.array(s.angles, s.njoints) / DEG}
    out.layout_xy = _lib.array(r.layout.xy, 2 * r.layout.nnodes).reshape(-1, 2)
    xyz = np.zeros(3 * nj)
    lib.cs_planarize_deployed(p, r.x, _lib.dptr(xyz))
    out.deployed = xyz.reshape(-1, 3)
    out.report = {
        "topology": lib.cs_plan_topology_name(d.plan.topology).decode(),
        "method": lib.cs_opt_method_name(d.opt.method).decode(), "status": out.status, "message": out.message,
        "rows": d.plan.rows, "cols": d.plan.cols, "joints": nj, "curves": lib.cs_planarize_ncurves(p),
        "segments": lib.cs_planarize_nedges(p), "quadrilaterals": lib.cs_planarize_nquads(p),
        "iterations": r.rep.iterations, "evaluations": r.rep.evaluations,
        "length_scale": lib.cs_planarize_length_scale(p),
        "weights": {"len": d.plan.w_len, "alpha": d.plan.w_alpha, "eq": d.plan.w_eq, "bnd": d.plan.w_bnd,
                    "area_eps": d.plan.area_eps},
        "initial": out.initial, "final": out.final,
        "flat_angles": {k: out.flat_angles[k] for k in ("min_deg", "max_deg", "mean_deg", "bin_width_deg", "histogram")},
        "admissible": {"max_length_deviation": MAX_LENGTH_DEV, "min_angle_deg": MIN_ANGLE_DEG,
                       "lengths_kept": bool(r.lengths_kept), "angles_inside": bool(r.angles_inside),
                       "reachable": out.reachable},
        "verdict": out.verdict, "reachable": out.reachable,
    }
    # the design file of `cshell flatten` (cs_design_file_format_text of the layout)
    if name is None:
        name = _stem(label)
    w = lib.cs_design_write_def_default()
    w.name = name.encode()
    w.description = (description if description is not None else "cshell.flatten").encode()
    w.E, w.nu, w.density, w.width, w.height = d.young, d.poisson, d.density, d.width, d.thickness
    w.control_points, w.edges_per_segment = d.control_points, d.edges_per_segment
    L = r.layout
    w.nnodes, w.xy, w.ncurves, w.curves = L.nnodes, L.xy, L.ncurves, L.curves
    w.deploy_angle_deg, w.deploy_steps = r.m1.deployed_angle_mean / DEG, int(deploy_steps)
    text = _lib.take_text(_lib.make(lib.cs_design_file_format_text, byref(w)))
    out.design = Design.parse(text, name)
    return out


class InverseDesign:
    """What inverse() did: .flattening (a Flattening), .design (the flat design, its
    .design), .optimization (an Optimization towards the surface; None when the surface is not
    reachable with the grid: .reachable False, .verdict says why)."""

    def __repr__(self):
        return "<cshell.InverseDesign %s; %s>" % (self.flattening, self.optimization)


def inverse(surface, target_cells=64, optimize_options=None, **flatten_options):
    """The inverse-design pipeline of `cshell inverse` (docs/inverse.md): flatten(surface,
    **flatten_options) (surface: any form flatten takes), then, when the surface is reachable
    with the grid, optimize(the flat design, the surface sampled on target_cells x target_cells
    or a mesh itself, **optimize_options) (the design optimization's options, e.g.
    max_iterations, w_target). Returns an InverseDesign."""
    s, own, path = _surface(surface)
    try:
        if own and "name" not in flatten_options:  # flatten's default for the path or arrays
            flatten_options["name"] = "mesh" if path is None else _stem(path)
        out = InverseDesign()
        out.flattening = f = flatten(s, **flatten_options)
        out.design = f.design
        out.reachable, out.verdict = f.reachable, f.verdict
        out.optimization = None
        if f.reachable:
            out.optimization = optimize(f.design, s, target_cells=target_cells, **(optimize_options or {}))
        return out
    finally:
        if own:
            s.close()

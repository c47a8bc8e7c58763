"""Design optimization (cshell/design_optimize.h): a design adapted so that it deploys onto a target
surface or onto target joint positions at low elastic energy (thesis §3.5), as `cshell optimize`."""
import math
from ctypes import byref, c_int64

import numpy as np

from . import _lib
from ._lib import lib
from .surface import Surface

METHODS = {"newton-cg": 0, "ipopt": 1, "slsqp": 2}

# One row of the history: an accepted iterate (row 0: the start).
HISTORY_DTYPE = np.dtype([(name, "i8" if t is c_int64 else "f8") for name, t in _lib.cs_design_optimize_row._fields_])




class Optimization:
    """What optimize() did: .design (the best design, a new Design), .linkage (its deployed
    equilibrium), .angle_deg (its deployed average angle), .history (HISTORY_DTYPE rows),
    .status ("converged", "max_iterations", "stopped", ...), .message, .report (the cs_opt_report
    fields), .evaluation (the best design's objective terms)."""

    def __init__(self, **kw):
        self.__dict__.update(kw)

    def __repr__(self):
        return "<cshell.Optimization %s after %d iterations: objective %.6g -> %.6g>" % (
            self.status, self.report["iterations"], self.history["objective"][0], self.history["objective"][-1])


def optimize(design, target, angle=None, max_iterations=None, time_limit=None, ftol=None, gtol=None, xtol=None,
             method="newton-cg", w_target=None,
             w_fairness=None, w_curvature=None, boundary_weight=1.0, min_angle=True, min_angle_deg=None,
             fix_angle=False, hessian_products=False, symmetry=True, max_stress=None, direction=0, callback=None,
             target_cells=64):
    """Optimize `design` (a Design) towards `target`: a surface file (.obj, .ply), a Surface
    (sampled on a target_cells x target_cells uv grid, as `cshell inverse --target-cells`; a mesh's
    chart, Surface.from_mesh: its mesh, as `cshell inverse X.obj`) or an
    (njoints, 3) array of target joint positions (e.g. another linkage's joint_positions). The
    design deploys to `angle` degrees (default: its deployment angle, or its start plus its delta).
    Options as `cshell optimize` (docs/cli.md; None keeps the library's default): max_iterations,
    time_limit (s), ftol, gtol, xtol (stop rules), method ("newton-cg", "ipopt", "slsqp"), w_target,
    w_fairness, w_curvature, boundary_weight (the boundary joints' target weight factor),
    min_angle (the minimum flat angle constraint) and min_angle_deg, fix_angle, hessian_products
    (Newton–CG with HVPs instead of L-BFGS), symmetry (vary one copy of a symmetric design),
    max_stress (the stress limit as a fraction of the material's yield stress; 0 = off),
    direction (+1/-1: buckle up/down; 0: the design's perturbation, else towards the target).
    callback(row) runs after every iteration (row: a dict of the history row); returning False
    stops the run."""
    lk = design.linkage()
    fptr, dptr = design.ptr, lib.cs_design_file_design(design.ptr)
    nj = lk.njoints
    mesh = tgt = opt = None
    try:
        dep = lib.cs_linkage_file_deployment(lk._file.ptr)
        alpha = angle * math.pi / 180 if angle is not None else dep.angle
        if math.isnan(alpha) and not math.isnan(dep.delta):
            alpha = lk.average_angle + dep.delta
        if not (math.isfinite(alpha) and 0 < alpha < math.pi):
            raise _lib.InvalidError(_lib.ERR_INVALID, "optimize: no deployed angle in (0, 180) degrees: give angle=DEG")
        # per-joint target weights: the design's, the boundary joints scaled (as the tool does)
        w_node = design.target_weights
        weights = np.zeros(nj)
        for node in range(design.nnodes):
            j = lib.cs_design_node_joint(dptr, node)
            if j >= 0:
                weights[j] = w_node[node] * (boundary_weight if lib.cs_design_file_boundary_node(fptr, node) else 1)
        td = lib.cs_target_def_default()
        td.length_scale, td.njoints = 1.0, nj
        lo, hi = np.zeros(3), np.zeros(3)
        if isinstance(target, Surface) or isinstance(target, (str, bytes)) or hasattr(target, "__fspath__"):
            if isinstance(target, Surface):  # sampled on a cells x cells uv grid or its mesh, as `cshell inverse`
                mesh = target._target_mesh(target_cells)
            else:
                mesh = _lib.make(lib.cs_trimesh_load, _lib.cstr(target), None)
            td.mesh, td.surface_weights = mesh, _lib.dptr(weights)
            lib.cs_trimesh_bbox(mesh, _lib.dptr(lo), _lib.dptr(hi))
            target_z = 0.5 * (lo[2] + hi[2])
        else:
            positions = _lib.as_doubles(target, 3 * nj, "target positions")
            td.positions, td.position_weights = _lib.dptr(positions), _lib.dptr(weights)
            target_z = float(positions.reshape(-1, 3)[:, 2].mean())
        tgt = _lib.make(lib.cs_target_create, byref(td))

        d = lib.cs_design_optimize_def_default()
        # the side the start deployment buckles to: direction or the design's bump, else towards the target
        bump = dep.perturbation
        if direction or bump == 0:
            side = direction or (1 if target_z >= float(lk.joint_positions[:, 2].mean()) else -1)
            bump = lk._bump(side)
        d.problem.deploy.perturbation = bump
        for obj, name, value in ((d.problem, "w_target", w_target), (d.optimizer, "max_iterations", max_iterations),
                                 (d.optimizer, "time_limit", time_limit), (d.optimizer, "ftol_rel", ftol),
                                 (d.optimizer, "gtol", gtol), (d.optimizer, "xtol", xtol),
                                 (d, "w_fairness", w_fairness),
                                 (d, "w_curvature", w_curvature)):
            if value is not None:
                setattr(obj, name, value)
        d.optimizer.method = METHODS[method]
        d.min_angle = bool(min_angle)
        if min_angle_deg is not None:
            d.angle.epsilon = min_angle_deg * math.pi / 180
        d.fix_alpha, d.hessian_products = bool(fix_angle), bool(hessian_products)
        d.symmetry = lib.cs_design_file_symmetry(fptr) if symmetry else None
        if max_stress is not None:
            d.max_stress_fraction = max_stress
        d.yield_stress = lib.cs_design_file_yield_stress(fptr)
        d.stress_materials = lib.cs_linkage_file_stress(lk._file.ptr)
        state = {"exc": None}

        def on_iteration(ctx, row):
            if callback is None:
                return True
            try:
                return callback(_lib.fields(row.contents)) is not False
            except BaseException as e:  # re-raised after the run
                state["exc"] = e
                return False

        tramp = _lib.cs_design_optimize_callback(on_iteration)
        d.on_iteration = tramp
        pot = lib.cs_target_joint_potential(tgt)
        q0 = design.q
        opt = _lib.make(lib.cs_design_optimizer_create, dptr, _lib.dptr(q0), lk.ptr, alpha, byref(pot), byref(d))
        rep = _lib.cs_opt_report()
        err = _lib.cs_error()
        st = lib.cs_design_optimizer_run(opt, byref(rep), byref(err))
        if state["exc"] is not None:
            raise state["exc"]
        if st < 0 and rep.status != 6:
            raise _lib.error_from(err, st)
        ev = _lib.cs_design_opt_eval()
        _lib.call(lib.cs_design_optimizer_settle, opt, byref(ev))
        best = _lib.array(lib.cs_design_optimizer_best_q(opt), design.nvars)
        best_alpha = lib.cs_design_optimizer_best_alpha(opt)
        n = c_int64()
        rows = lib.cs_design_optimizer_history(opt, byref(n))
        history = _lib.table([_lib.fields(rows[k]) for k in range(n.value)], HISTORY_DTYPE)
        report = _lib.fields(rep, skip=("message",))
        return Optimization(design=design.with_q(best), linkage=lk, angle_deg=best_alpha * 180 / math.pi,
                            history=history, status=lib.cs_opt_status_name(rep.status).decode(),
                            message=rep.message.decode("utf-8", "replace"), report=report,
                            evaluation=_lib.fields(ev))
    finally:
        if opt:
            _lib.destroy(lib.cs_design_optimizer_destroy, opt)
        if tgt:
            _lib.destroy(lib.cs_target_destroy, tgt)
        if mesh:
            _lib.destroy(lib.cs_trimesh_destroy, mesh)

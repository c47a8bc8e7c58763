"""Structural analysis (cshell/analysis.h, linkage_loads.h, loads_format.h, linkage_modes.h): loads
and supports, the loaded equilibrium of a deployed linkage and its figures, the load ramp, modes."""
import json
import math
from ctypes import byref, c_int64

import numpy as np

from . import _lib
from ._lib import lib

SUPPORT_TYPES = ("fixed", "pinned", "sliding")
HOLDS = ("locked", "torque")
RAMP_ENDS = ("critical", "stress", "lambda_max", "steps")
METRICS = {"identity": 0, "mass": 1, "unit_mass": 2}


def _vec(v, name):
    a = np.asarray(v, dtype=np.float64).ravel()
    if a.size != 3:
        raise _lib.InvalidError(_lib.ERR_INVALID, "%s: %d entries, expected 3" % (name, a.size))
    return [float(x) for x in a]


def _rows(v, name):
    """A dict {index: vector} or an (n, 3) array (all-zero rows skipped) as [(index, [x, y, z])]."""
    if v is None:
        return []
    if isinstance(v, dict):
        return [(int(k), _vec(x, "%s[%s]" % (name, k))) for k, x in sorted(v.items())]
    a = np.asarray(v, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 3:
        raise _lib.InvalidError(_lib.ERR_INVALID, "%s: shape %s, expected (n, 3)" % (name, a.shape))
    return [(i, [float(x) for x in a[i]]) for i in range(a.shape[0]) if np.any(a[i] != 0)]


def loads_text(self_weight=None, direction=(0, 0, -1), joint_forces=None, joint_couples=None, vertex_loads=(),
               distributed_loads=(), supports=(), deployment="locked", name=None):
    """The cshell.loads/1 text of the arrays (docs/formats.md "Loads"; Loads.build's arguments)."""
    doc = {"format": "cshell.loads/1"}
    if name is not None:
        doc["name"] = str(name)
    if self_weight is not None and self_weight is not False:
        g = 9.81 if self_weight is True else float(self_weight)
        doc["self_weight"] = {"g": g, "direction": _vec(direction, "direction")}
    joints = {}
    for j, f in _rows(joint_forces, "joint_forces"):
        joints.setdefault(j, {"joint": j})["force"] = f
    for j, c in _rows(joint_couples, "joint_couples"):
        joints.setdefault(j, {"joint": j})["couple"] = c
    if joints:
        doc["joint_loads"] = [joints[j] for j in sorted(joints)]
    if vertex_loads:
        doc["vertex_loads"] = [{"segment": int(s), "vertex": int(v), "force": _vec(f, "vertex_loads")}
                               for s, v, f in vertex_loads]
    if distributed_loads:
        doc["distributed_loads"] = [dict(({"rod": int(r)} if r is not None else {}), load=_vec(w, "distributed_loads"))
                                    for r, w in distributed_loads]
    if supports:
        out = []
        for s in supports:
            item = {"joint": int(s[0]), "type": str(s[1])}
            if len(s) > 2:
                item["normal"] = _vec(s[2], "supports normal")
            out.append(item)
        doc["supports"] = out
    doc["deployment"] = deployment
    return json.dumps(doc, indent=2) + "\n"


class Loads(_lib.Handle):
    """Loads and supports of a deployed linkage (a cshell.loads/1 file, read by the library's
    strict reader: every problem raises with "<file>: <field>: ..." as `cshell analyze` prints)."""

    def __init__(self, ptr, text=None):
        super().__init__(ptr, lib.cs_loads_file_destroy)
        self.text = text  # the text parsed (None for a file)

    @classmethod
    def load(cls, path):
        """A cshell.loads/1 file."""
        return cls(_lib.make(lib.cs_loads_file_load, _lib.cstr(path)))

    @classmethod
    def parse(cls, text, source="<string>"):
        """A cshell.loads/1 text."""
        return cls(_lib.make(lib.cs_loads_file_parse, text.encode(), _lib.cstr(source)), text)

    @classmethod
    def build(cls, source="<loads>", **arrays):
        """Loads from arrays, written as a cshell.loads/1 text and read as a file:
        self_weight (True = 9.81 m/s², or g), direction (default (0, 0, -1)), joint_forces and
        joint_couples ({joint: (x, y, z)} or an (njoints, 3) array, zero rows skipped; N, N m),
        vertex_loads [(segment, vertex, force)], distributed_loads [(rod or None, load N/m)],
        supports [(joint, "fixed" | "pinned") or (joint, "sliding", normal)], deployment
        ("locked" or "torque"), name."""
        return cls.parse(loads_text(**arrays), source)

    @property
    def gravity(self):
        """The gravity vector (m/s²; g times the unit direction; zero without self-weight)."""
        return np.array(lib.cs_loads_file_loads(self.ptr).contents.gravity[:])

    @property
    def supports(self):
        """The supports: a list of dicts joint, type, normal."""
        n = c_int64()
        s = lib.cs_loads_file_supports(self.ptr, byref(n))
        return [{"joint": s[k].joint, "type": SUPPORT_TYPES[s[k].kind], "normal": np.array(s[k].normal[:])}
                for k in range(n.value)]

    @property
    def hold(self):
        """How the deployment is held: "locked" or "torque"."""
        return HOLDS[lib.cs_loads_file_hold(self.ptr)]

    def __repr__(self):
        if self.closed:
            return "<cshell.Loads (closed)>"
        return "<cshell.Loads gravity %s, %d supports, %s>" % (self.gravity.tolist(), len(self.supports), self.hold)


class Modes:
    """The lowest eigenpairs of the reduced Hessian (cs_linkage_lowest_modes): .eigenvalues,
    .frequencies (Hz, sqrt(max(λ, 0)) / 2π: with the mass metric), .shapes (k, nvars: column k of
    the library's modes, M-orthonormal, zero on fixed variables), .metric."""

    def __init__(self, values, shapes, metric):
        self.eigenvalues = values
        self.frequencies = np.sqrt(np.fmax(values, 0)) / (2 * math.pi)
        self.shapes = shapes
        self.metric = metric

    def __len__(self):
        return len(self.eigenvalues)

    def __repr__(self):
        return "<cshell.Modes %s: %s>" % (self.metric, ", ".join(
            ("%.6g Hz" % f) if self.metric == "mass" else ("%.6g" % v) for f, v in zip(self.frequencies, self.eigenvalues)))


def lowest_modes(lk_ptr, nvars, k, metric="mass", fixed=None):
    """Modes of the linkage at its accepted state (fixed: an nvars bool mask, None = the linkage's)."""
    if metric not in METRICS:
        raise _lib.InvalidError(_lib.ERR_INVALID, "modes: metric '%s' is not one of %s" % (metric, ", ".join(METRICS)))
    k = int(k)
    if k < 1:
        raise _lib.InvalidError(_lib.ERR_INVALID, "modes: k = %d is not >= 1" % k)
    d = lib.cs_linkage_modes_def_default()
    d.metric = METRICS[metric]
    mask = None
    if fixed is not None:
        mask = np.ascontiguousarray(np.asarray(fixed, dtype=np.bool_).ravel())
        if mask.size != nvars:
            raise _lib.InvalidError(_lib.ERR_INVALID, "modes: fixed: %d entries, expected %d" % (mask.size, nvars))
        d.fixed = mask.ctypes.data_as(_lib.B)
    vals, vecs = np.zeros(k), np.zeros(k * nvars)
    _lib.call(lib.cs_linkage_lowest_modes, lk_ptr, byref(d), k, _lib.dptr(vals), _lib.dptr(vecs), None)
    return Modes(vals, vecs.reshape(k, nvars), metric)


def _none_nan(x):
    return None if not math.isfinite(x) else x


class Analysis:
    """The loaded equilibrium of Linkage.analyze and its figures (cshell/analysis.h):
    .status, .stable, .iterations, .gradient_norm, .energy, .load_energy, .hold_torque (N m or None),
    .vertex_displacement, .joint_displacement (m), .supports (dicts), .reactions (nsupports, 6:
    force N, moment N m), .reaction_sum, .applied_load, .vertex_stress (Pa), .max_von_mises,
    .deployed_max_von_mises, .vertex_utilization, .rod_utilization (NaN without yield stress),
    .max_utilization (None without), .fixed (the mask), .modes (Modes or None), .ramp (dict or
    None) with .buckling_mode (nvars), and .report: the figures as `cshell analyze` writes
    report.json (without the file names)."""

    def __init__(self, res, nvars, njoints, nvm):
        n = res.newton
        self.code = n.status
        self.status = _lib.status_name(n.status)
        self.stable, self.iterations, self.gradient_norm = bool(n.stable), n.iterations, n.grad_norm
        self.energy, self.load_energy = res.energy, res.load_energy
        self.hold_torque = _none_nan(res.hold_torque)
        self.default_supports = bool(res.default_supports)
        self.vertex_displacement = _lib.array(res.vertex_displacement, nvm)
        self.joint_displacement = _lib.array(res.joint_displacement, njoints)
        self.max_displacement = res.max_displacement
        self.supports = [{"joint": res.supports[k].joint, "type": SUPPORT_TYPES[res.supports[k].kind],
                          "normal": np.array(res.supports[k].normal[:])} for k in range(res.nsupports)]
        self.reactions = _lib.array(res.reactions, 6 * res.nsupports).reshape(-1, 6)
        self.reaction_sum, self.applied_load = np.array(res.reaction_sum[:]), np.array(res.load_total[:])
        self.vertex_stress = _lib.array(res.vertex_stress, nvm)
        self.max_von_mises, self.deployed_max_von_mises = res.max_stress, res.deployed_max_stress
        self.vertex_utilization = _lib.array(res.vertex_utilization, nvm)
        self.rod_utilization = _lib.array(res.rod_utilization, res.nrods)
        self.max_utilization = _none_nan(res.max_utilization)
        self.min_yield = res.min_yield
        self.fixed = np.ctypeslib.as_array(res.fixed, shape=(nvars,)).copy()
        self.modes = None
        self.ramp = None
        self.buckling_mode = None
        self.report = {
            "equilibrium": {"status": self.status, "stable": self.stable, "iterations": self.iterations,
                            "gradient_norm": self.gradient_norm, "energy": self.energy,
                            "load_energy": self.load_energy, "hold_torque": self.hold_torque},
            "displacement": {"max": res.max_displacement, "max_segment": res.max_displacement_segment,
                             "max_vertex": res.max_displacement_vertex, "max_joint": res.max_joint_displacement,
                             "max_joint_index": res.max_joint, "joints": self.joint_displacement.tolist()},
            "supports": [{"joint": s["joint"], "type": s["type"], "force": r[:3].tolist(), "moment": r[3:].tolist()}
                         for s, r in zip(self.supports, self.reactions)],
            "balance": {"reaction_sum": self.reaction_sum.tolist(), "applied_load": self.applied_load.tolist()},
            "stress": {"max_von_mises": res.max_stress, "deployed_max_von_mises": res.deployed_max_stress,
                       "max_segment": res.max_stress_segment, "max_vertex": res.max_stress_vertex,
                       "max_rod": res.max_stress_rod},
            "utilization": {"max": self.max_utilization, "max_rod": res.max_utilization_rod,
                            "rods": [_none_nan(u) for u in self.rod_utilization]},
            "modes_hz": [],
            "ramp": None,
        }

    @property
    def ok(self):
        return self.code == _lib.OK

    def __repr__(self):
        return "<cshell.Analysis %s%s, max displacement %.6g mm, max von Mises %.6g MPa>" % (
            self.status, "" if self.stable else " (not stable)", self.max_displacement * 1e3, self.max_von_mises * 1e-6)


def analyze(linkage, loads, modes=0, ramp=False, ramp_max=None, verbose=False):
    """Linkage.analyze (its docstring): the steps of `cshell analyze`."""
    lk, fptr, lptr = linkage.ptr, linkage._file.ptr, loads.ptr
    nvars, njoints = linkage.nvars, linkage.njoints
    nvm = lib.cs_linkage_von_mises_count(lk)
    _lib.call(lib.cs_loads_file_check, lptr, lk)
    d = lib.cs_analysis_def_default()
    d.loads = lib.cs_loads_file_loads(lptr)
    n = c_int64()
    d.supports = lib.cs_loads_file_supports(lptr, byref(n))
    d.nsupports = n.value
    d.hold = lib.cs_loads_file_hold(lptr)
    d.materials = lib.cs_linkage_file_stress(fptr)
    d.yield_stress = lib.cs_linkage_file_yield_stress(fptr)
    d.newton.verbose = bool(verbose)
    res = _lib.cs_analysis_result()
    err = _lib.cs_error()
    loaded = None
    try:
        code = lib.cs_linkage_analyze(lk, byref(d), byref(res), byref(err))
        _lib.check(code, err)
        out = Analysis(res, nvars, njoints, nvm)
        loaded = _lib.make(lib.cs_linkage_snapshot_create, lk)
        if modes:
            out.modes = lowest_modes(lk, nvars, modes, "mass", out.fixed)
            out.report["modes_hz"] = out.modes.frequencies.tolist()
        if ramp:
            lib.cs_linkage_snapshot_restore(res.deployed, lk)
            _lib.call(lib.cs_linkage_set_load_factor, lk, 0.0)
            rd = lib.cs_load_ramp_def_default()
            rd.fixed = res.fixed
            rd.verbose = bool(verbose)
            if ramp_max is not None:
                rd.lambda_max = float(ramp_max)
            rd.materials = d.materials
            rd.stress_limit = res.min_yield if res.min_yield > 0 else 0
            mode = np.zeros(nvars)
            rep = _lib.cs_load_ramp_report()
            _lib.call(lib.cs_linkage_load_ramp, lk, byref(rd), _lib.dptr(mode), byref(rep))
            out.buckling_mode = mode
            out.ramp = {"end": RAMP_ENDS[rep.end], "critical_load_factor": rep.lambda_critical,
                        "stable_load_factor": rep.lambda_stable, "lowest_eigenvalue": rep.lowest_eigenvalue,
                        "max_von_mises": rep.max_stress, "steps": rep.steps,
                        "newton_iterations": rep.newton_iterations}
            out.report["ramp"] = {k: out.ramp[k] for k in ("end", "critical_load_factor", "stable_load_factor",
                                                           "lowest_eigenvalue", "max_von_mises", "steps")}
    finally:
        if loaded:  # the loaded state without the loads (`cshell analyze`'s loaded.json)
            lib.cs_linkage_snapshot_restore(loaded, lk)
            _lib.destroy(lib.cs_linkage_snapshot_destroy, loaded)
        lib.cs_linkage_set_loads(lk, None, None)
        lib.cs_analysis_result_free(byref(res))
    linkage._saved = None
    return out

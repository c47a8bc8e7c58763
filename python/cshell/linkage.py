"""Linkages (cshell/linkage.h, linkage_format.h): loading, state access, deployment, outputs."""
import ctypes
import json
import math
from ctypes import byref, c_double

import numpy as np

from . import _lib
from . import analysis as _analysis
from ._lib import lib


REST = {"flat": 0, "straight": 1}
STACKING = {"sections": 0, "none": 1}
BRANCHING = {"eigen": 0, "bump": 1}
STEPPING = {"adaptive": 0, "fixed": 1}
OUTPUTS = {"interpolated": 0, "exact": 1}
SIDES = {"up": 1, "down": -1}

# One row of a deployment table: the start state, then every converged step (deploy.h's
# cs_deploy_step; the columns of `cshell deploy`'s deployment.csv).
STEP_DTYPE = np.dtype([("angle_deg", "f8"), ("energy", "f8"), ("stretch", "f8"), ("bend", "f8"),
                       ("twist", "f8"), ("torque", "f8"), ("max_von_mises", "f8"), ("max_abs_z", "f8"),
                       ("iterations", "i4"), ("factorizations", "i8"), ("stable", "?"), ("escaped", "?"),
                       ("status", "i4"), ("seconds", "f8"), ("branch", "i4"), ("critical_eigenvalue", "f8"),
                       ("other_energy", "f8"), ("substeps", "i4"), ("retries", "i4"), ("limit_point", "?"),
                       ("energy_released", "f8"), ("lowest_eigenvalue", "f8"), ("fold_angle_deg", "f8"),
                       ("interpolated", "?")])


def _step_dict(rec):
    return {"angle_deg": rec.alpha_bar * 180 / math.pi, "energy": rec.energy, "stretch": rec.terms.stretch,
            "bend": rec.terms.bend, "twist": rec.terms.twist, "torque": rec.torque,
            "max_von_mises": rec.max_von_mises, "max_abs_z": rec.max_abs_z, "iterations": rec.iterations,
            "factorizations": rec.factorizations, "stable": rec.stable, "escaped": rec.escaped,
            "status": rec.status, "seconds": rec.seconds, "branch": rec.branch,
            "critical_eigenvalue": rec.critical_eigenvalue, "other_energy": rec.other_energy,
            "substeps": rec.substeps, "retries": rec.retries, "limit_point": rec.limit_point,
            "energy_released": rec.energy_released, "lowest_eigenvalue": rec.lowest_eigenvalue,
            "fold_angle_deg": rec.fold_angle * 180 / math.pi, "interpolated": rec.interpolated}


def step_dtype(ncables=0):
    """The rows of a deployment's table: STEP_DTYPE, then with cables their shortening,
    shortening_force (J) and tensions (N, ncables per row), as deployment.csv."""
    if ncables == 0:
        return STEP_DTYPE
    return np.dtype(STEP_DTYPE.descr + [("shortening", "f8"), ("shortening_force", "f8"),
                                        ("tensions", "f8", (int(ncables),))])


def _cable_end(e):
    """A cs_cable_end in the cshell.cables/1 form."""
    if e.kind == 0:
        return int(e.joint)
    if e.kind == 1:
        return {"segment": int(e.segment), "vertex": int(e.vertex)}
    return {"anchor": list(e.point)}


def _per_cable(value, n, name):
    if value is None:
        return [None] * n
    a = np.asarray(value, dtype=np.float64).ravel()
    if a.size == 1:
        return [float(a[0])] * n
    if a.size != n:
        raise _lib.InvalidError(_lib.ERR_INVALID, "set_cables: %s: %d values for %d cables" % (name, a.size, n))
    return [float(x) for x in a]


def _json_value(o):
    if hasattr(o, "tolist"):  # numpy scalars and arrays
        return o.tolist()
    raise TypeError("%s is not a number or a list" % type(o).__name__)


def _cables_text(cables, stiffness, rest_length):
    """The cshell.cables/1 text of set_cables' list (the library reads and checks it)."""
    if isinstance(cables, dict):
        raise _lib.InvalidError(_lib.ERR_INVALID, "set_cables: expected a list of cables, got one dict")
    rows = list(cables)
    stiff, rest = _per_cable(stiffness, len(rows), "stiffness"), _per_cable(rest_length, len(rows), "rest_length")
    out = []
    for k, c in enumerate(rows):
        if isinstance(c, dict):
            entry = dict(c)
        else:
            try:
                a, b = c
            except (TypeError, ValueError):
                raise _lib.InvalidError(_lib.ERR_INVALID, "set_cables: cables[%d]: expected a dict or a (from, to) "
                                                          "pair, got %r" % (k, c)) from None
            entry = {"from": a, "to": b}
        for key, value in (("stiffness", stiff[k]), ("rest_length", rest[k])):
            if key not in entry and value is not None:
                entry[key] = value
        out.append(entry)
    return json.dumps({"format": "cshell.cables/1", "cables": out}, default=_json_value)


class _LinkageFile(_lib.Handle):
    """A loaded cs_linkage_file (definition, materials, deployment defaults)."""

    def __init__(self, ptr):
        super().__init__(ptr, lib.cs_linkage_file_destroy)


class Deployment:
    """What Linkage.deploy did: .steps (STEP_DTYPE rows: the start state, then each converged
    step), .status ("ok", "not_posdef" for an unstable final state, "not_converged" for a failed
    or stopped step, ...), .code (the cs_status), .message, .stopped (a callback returned False)."""

    def __init__(self, steps, code, message, stopped):
        self.steps = steps
        self.code = code
        self.status = _lib.status_name(code)
        self.message = message
        self.stopped = stopped

    @property
    def ok(self):
        return self.code == _lib.OK

    def __repr__(self):
        return "<cshell.Deployment %s, %d steps, final angle %.4g deg, energy %.6g J>" % (
            self.status, len(self.steps) - 1, self.steps["angle_deg"][-1], self.steps["energy"][-1])


class States(list):
    """The stable states of Linkage.states (dicts, by energy), with .runs (the deployments' step
    tables) and .diagonal (the joints' xy diagonal, m: the length unit of amplitude and tolerance)."""
    runs = None
    diagonal = None


class Linkage(_lib.Handle):
    """A linkage built from a cshell.linkage/1 file, a design (its flat linkage) or an OBJ line
    graph, at its accepted state (the file's saved state, else the rest state)."""

    def __init__(self, file_handle, rest=None, stacking=None, rest_length_solve=None):
        self._file = file_handle
        fptr = file_handle.ptr
        if rest is not None or stacking is not None or rest_length_solve is not None:
            m = lib.cs_linkage_file_model(fptr)
            if rest is not None:
                m.rest = REST[rest]
            if stacking is not None:
                m.stacking = STACKING[stacking]
            if rest_length_solve is not None:
                m.rest_length_solve = bool(rest_length_solve)
            _lib.call(lib.cs_linkage_file_set_model, fptr, byref(m))
        self.rest_length_report = _lib.cs_rest_length_report()
        ptr = _lib.make(lib.cs_linkage_file_create_report, fptr, byref(self.rest_length_report))
        super().__init__(ptr, lib.cs_linkage_destroy)
        self._saved = None  # deployment settings written by save() after a deploy
        self._joint_vars = np.array([lib.cs_linkage_joint_var(ptr, j) for j in range(self.njoints)], dtype=np.int64)

    def close(self):
        """Free the linkage and its file's definition now."""
        super().close()
        self._file.close()

    # ---- construction ----
    @classmethod
    def load(cls, path, **model):
        """A cshell.linkage/1 or cshell.design/1 file (`cshell deploy`'s reader); model: rest
        ("flat"/"straight"), stacking ("sections"/"none"), rest_length_solve (bool)."""
        return cls(_LinkageFile(_lib.make(lib.cs_design_or_linkage_load, _lib.cstr(path))), **model)

    @classmethod
    def parse(cls, text, source="<string>", **model):
        """A cshell.linkage/1 text."""
        return cls(_LinkageFile(_lib.make(lib.cs_linkage_file_parse, text.encode(), _lib.cstr(source))), **model)

    @classmethod
    def from_obj(cls, obj_path, section_path, **model):
        """An OBJ line graph with an ElasticRods cross-section JSON file (straight rest rods and a
        rest-length solve by default, as `cshell deploy X.obj --section S.json`)."""
        return cls(_LinkageFile(_lib.make(lib.cs_linkage_file_from_obj, _lib.cstr(obj_path),
                                          _lib.cstr(section_path))), **model)

    # ---- sizes and topology ----
    @property
    def njoints(self):
        return lib.cs_linkage_njoints(self.ptr)

    @property
    def nsegments(self):
        return lib.cs_linkage_nsegments(self.ptr)

    @property
    def nrods(self):
        return lib.cs_linkage_nrods(self.ptr)

    @property
    def nvars(self):
        return lib.cs_linkage_nvars(self.ptr)

    def segment(self, seg):
        """Topology of segment seg: joint_start, joint_end (-1 = free end), rod, family, var_offset, nvars."""
        if not 0 <= seg < self.nsegments:
            raise _lib.InvalidError(_lib.ERR_INVALID, "segment %d: out of range [0, %d)" % (seg, self.nsegments))
        info = _lib.cs_linkage_segment_info()
        lib.cs_linkage_segment(self.ptr, seg, byref(info))
        return _lib.fields(info)

    @property
    def deployment_defaults(self):
        """The file's deployment settings: angle_deg, delta_deg (NaN when absent), steps, perturbation (m)."""
        d = lib.cs_linkage_file_deployment(self._file.ptr)
        return {"angle_deg": d.angle * 180 / math.pi, "delta_deg": d.delta * 180 / math.pi, "steps": d.steps,
                "perturbation": d.perturbation}

    # ---- state ----
    @property
    def state(self):
        """The accepted reduced variables q (copy; layout in cshell/linkage.h)."""
        return _lib.array(lib.cs_linkage_state(self.ptr), self.nvars)

    @property
    def joint_positions(self):
        """(njoints, 3) joint positions (m) at the accepted state."""
        return self.joint_components(self.state)

    @property
    def opening_angles(self):
        """Opening angle of every joint (rad)."""
        out = np.zeros(self.njoints)
        lib.cs_linkage_opening_angles(self.ptr, lib.cs_linkage_state(self.ptr), _lib.dptr(out))
        return out

    @property
    def average_angle(self):
        """The average opening angle ᾱ (rad) of the actuated joints."""
        return float(self.state[lib.cs_linkage_average_angle_index(self.ptr)])

    def _nvertices(self):
        return [lib.cs_rod_nvertices(lib.cs_linkage_segment_rod(self.ptr, s)) for s in range(self.nsegments)]

    def centerlines(self):
        """Every segment's rod centreline at the accepted state: a list of (nv, 3) arrays (m),
        joint edges' vertices included."""
        out = []
        for s, nv in enumerate(self._nvertices()):
            out.append(_lib.array(lib.cs_linkage_segment_state(self.ptr, s), 3 * nv).reshape(nv, 3))
        return out

    def energy(self):
        """Elastic energy at the accepted state: dict total, stretch, bend, twist (J)."""
        t = _lib.cs_rod_energy_terms()
        e = lib.cs_linkage_energy(self.ptr, lib.cs_linkage_state(self.ptr), byref(t))
        return {"total": e, "stretch": t.stretch, "bend": t.bend, "twist": t.twist}

    def torque(self):
        """τ = ∂E/∂ᾱ (N m) at the accepted state."""
        tau = c_double()
        _lib.call(lib.cs_linkage_torque, self.ptr, lib.cs_linkage_state(self.ptr), byref(tau))
        return tau.value

    def _von_mises_flat(self):
        out = np.zeros(lib.cs_linkage_von_mises_count(self.ptr))
        mx = c_double()
        _lib.call(lib.cs_linkage_von_mises, self.ptr, lib.cs_linkage_state(self.ptr),
                  lib.cs_linkage_file_stress(self._file.ptr), _lib.dptr(out), byref(mx))
        return out, mx.value

    def von_mises(self):
        """Von Mises stress (Pa) per rod vertex at the accepted state: a list of arrays, one per
        segment (the vertices of centerlines())."""
        flat, _ = self._von_mises_flat()
        return np.split(flat, np.cumsum(self._nvertices())[:-1])

    def max_von_mises(self):
        return self._von_mises_flat()[1]

    # ---- deployment ----
    def _bump(self, direction):
        """The bump of `cshell deploy --up`/`--down` (direction +1/-1): the library's
        cs_linkage_file_perturbation (the file's, else 1/1000 of its joints' xy diagonal)."""
        return lib.cs_linkage_file_perturbation(self._file.ptr, int(direction))

    def deploy(self, angle=None, delta=None, steps=None, direction=0, callback=None, verbose=False,
               branching="eigen", stepping=None, side=None, shorten=None, outputs=None):
        """Deploy from the accepted state to the average opening angle `angle` (degrees) or by
        `delta` degrees (default: the file's deployment settings) in `steps` continuation steps
        (cs_linkage_deploy), or, with shorten=F, by the cables (set_cables): every cable's rest
        length shortened to (1 - F) times its own in `steps` steps, the average angle free
        (cs_linkage_deploy_cables, thesis §6.1; `cshell deploy --shorten F`; the default when the
        file's deployment gives a "shortening" and no angle or delta is asked for). direction
        +1/-1 buckles the interior up/down (the file's perturbation with that sign, or 1/1000 of
        the joints' xy extent when it has none); 0 keeps the file's;
        side="up"/"down" is the same as direction +1/-1 (`cshell deploy --up`/`--down`).
        branching: "eigen" (critical points passed along the critical eigenvector; without a
        perturbation, the side of lower energy) or "bump" (`cshell deploy --branching`); the records'
        branch, critical_eigenvalue and other_energy report the branch switches. stepping: "adaptive"
        (solver steps of their own length) or "fixed" (one solver step per output angle; `cshell
        deploy --stepping`; None: the library's default, fixed, as the tool's); outputs:
        "interpolated" (adaptive steps pass the output angles, the states there interpolated; the
        records' interpolated says which) or "exact" (they land on each; `cshell deploy --outputs`;
        None: the library's default, interpolated); substeps, retries,
        limit_point and energy_released report them and the snap-throughs.
        callback(step, nsteps, record) runs after every step (record: a dict of the step's
        cs_deploy_step); returning False stops the deployment (status "not_converged",
        .stopped True). On a linkage with cables the records (and the steps' table, step_dtype)
        also hold the cables' shortening, shortening_force ∂E/∂s (J) and tensions (N, one per
        cable), the columns of the tool's deployment.csv. Raises cshell.Error for invalid input
        (a target outside (0, 180) degrees or a shortening outside [0, 1), no target, shorten
        without cables); warnings (an unstable final state, a failed step) are in the result.
        The average angle's entry of the mask is fixed again after a deployment by the cables
        (as in a reloaded deployed file)."""
        if sum(v is not None for v in (angle, delta, shorten)) > 1:
            raise _lib.InvalidError(_lib.ERR_INVALID, "deploy: give at most one of angle, delta and shorten")
        if branching not in BRANCHING:
            raise _lib.InvalidError(_lib.ERR_INVALID, "deploy: branching '%s' is not 'eigen' or 'bump'" % branching)
        if side is not None:
            if side not in SIDES:
                raise _lib.InvalidError(_lib.ERR_INVALID, "deploy: side '%s' is not 'up' or 'down'" % side)
            if direction and direction != SIDES[side]:
                raise _lib.InvalidError(_lib.ERR_INVALID, "deploy: give at most one of side and direction")
            direction = SIDES[side]
        if stepping is not None and stepping not in STEPPING:
            raise _lib.InvalidError(_lib.ERR_INVALID, "deploy: stepping '%s' is not 'adaptive' or 'fixed'" % stepping)
        if outputs is not None and outputs not in OUTPUTS:
            raise _lib.InvalidError(_lib.ERR_INVALID, "deploy: outputs '%s' is not 'interpolated' or 'exact'" % outputs)
        fptr, ptr = self._file.ptr, self.ptr
        dep = lib.cs_linkage_file_deployment(fptr)
        if angle is not None:
            dep.angle, dep.delta = angle * math.pi / 180, math.nan
        if delta is not None:
            dep.delta, dep.angle = delta * math.pi / 180, math.nan
        if steps is not None:
            dep.steps = int(steps)
        if direction:
            dep.perturbation = self._bump(direction)
        if shorten is None and angle is None and delta is None and lib.cs_linkage_file_shortening(fptr) > 0:
            shorten = lib.cs_linkage_file_shortening(fptr)  # the file's deployment by its cables
        if shorten is None and math.isnan(dep.angle) and math.isnan(dep.delta):
            raise _lib.InvalidError(_lib.ERR_INVALID, "deploy: missing the target angle or delta (the file has "
                                                      "no deployment angle)")
        d = lib.cs_deploy_def_default()
        d.steps, d.perturbation = dep.steps, dep.perturbation
        d.branching = BRANCHING[branching]
        if stepping is not None:
            d.stepping = STEPPING[stepping]
        if outputs is not None:
            d.outputs = OUTPUTS[outputs]
        d.newton.verbose = bool(verbose)
        if shorten is None:
            d.target_angle = self.average_angle + dep.delta if math.isnan(dep.angle) else dep.angle
            return self._drive(d, callback, lambda q, rows, err: lib.cs_linkage_deploy(ptr, q, byref(d), rows, err))
        # the cables' tension moves the linkage: its average angle is a result, free in the mask
        ib = lib.cs_linkage_average_angle_index(ptr)
        was_fixed = bool(lib.cs_linkage_fixed(ptr)[ib])
        _lib.call(lib.cs_linkage_set_fixed, ptr, ib, False)
        try:
            return self._drive(d, callback, lambda q, rows, err: lib.cs_linkage_deploy_cables(
                ptr, q, float(shorten), byref(d), rows, err))
        finally:
            _lib.call(lib.cs_linkage_set_fixed, ptr, ib, was_fixed)

    def _drive(self, d, callback, run):
        """The deployment driver of deploy(): the start record, the progress trampoline (the
        callback, the cables' values at each step's state), run(q, steps, err) (the library's
        cs_linkage_deploy or cs_linkage_deploy_cables with d), the table of the converged steps."""
        fptr, ptr = self._file.ptr, self.ptr
        K = d.steps
        nc = lib.cs_linkage_ncables(ptr)
        rows = (_lib.cs_deploy_step * (K + 1))()
        mat = lib.cs_linkage_file_stress(fptr)
        q0 = lib.cs_linkage_state(ptr)
        rows[0] = lib.cs_deploy_step_none()  # the NaN of "none" where the start state has no value
        r0 = rows[0]
        r0.status = _lib.OK
        r0.alpha_bar = self.average_angle
        r0.energy = lib.cs_linkage_energy(ptr, q0, byref(r0.terms))
        tau, vm = c_double(), c_double()
        _lib.call(lib.cs_linkage_torque, ptr, q0, byref(tau))
        _lib.call(lib.cs_linkage_von_mises, ptr, q0, mat, None, byref(vm))
        r0.torque, r0.max_von_mises = tau.value, vm.value
        cables = [self._cable_record() if nc else {}] + [{} for _ in range(K)]
        d.materials = mat
        state = {"stopped": False, "exc": None}

        def progress(ctx, step, nsteps, rec):
            try:
                if nc:  # the linkage is at the step's state (cshell/deploy.h)
                    cables[step + 1] = self._cable_record()
                if callback is None:
                    return True
                r = _step_dict(rec.contents)
                r.update(cables[step + 1])
                go = callback(step, nsteps, r)
            except BaseException as e:  # re-raised after the C call returns
                state["exc"] = e
                go = False
            if go is False or state["exc"] is not None:
                state["stopped"] = True
                return False
            return True

        tramp = _lib.cs_deploy_progress(progress)
        d.progress = tramp
        q = _lib.array(q0, self.nvars)
        err = _lib.cs_error()
        steps_out = ctypes.cast(ctypes.addressof(rows) + ctypes.sizeof(_lib.cs_deploy_step),
                                ctypes.POINTER(_lib.cs_deploy_step))
        code = run(_lib.dptr(q), steps_out, byref(err))
        if state["exc"] is not None:
            raise state["exc"]
        _lib.check(code, err)
        n = 1
        while n <= K and rows[n].status == _lib.OK:
            n += 1
        table = _lib.table([dict(_step_dict(rows[k]), **cables[k]) for k in range(n)], step_dtype(nc))
        self._saved = _lib.cs_linkage_deployment(math.nan, math.nan, K, d.perturbation)
        return Deployment(table, code, err.message.decode("utf-8", "replace"), state["stopped"])

    # ---- cables ----
    def set_cables(self, cables, stiffness=None, rest_length=None):
        """Replace the linkage's cables (cshell/linkage_cables.h, thesis §6.1), shortening 0:
        `cables` is a cshell.cables/1 file (a path, as `cshell deploy --cables`), or a list of
        cables in that file's form, each a dict {"from": END, "to": END, "stiffness": EA (N),
        "rest_length": L (m, optional)} with END a joint index, {"segment": s, "vertex": v} (a free
        rod vertex) or {"anchor": [x, y, z]} (a fixed point), or a (from, to) pair (an (n, 2)
        array of joints); stiffness and rest_length (a number or one per cable) fill what the
        entries leave out. A rest length defaults to the cable's span at the accepted state. None
        or [] removes the cables. Raises cshell.Error naming the cable and its field (the
        library's reader and cs_linkage_set_cables: a joint out of range, a vertex on a joint
        edge, a stiffness <= 0, ...); nothing is changed then."""
        if cables is None or (not isinstance(cables, (str, bytes)) and not hasattr(cables, "__fspath__")
                              and len(cables) == 0):
            _lib.call(lib.cs_linkage_set_cables, self.ptr, 0, None)
            return
        if isinstance(cables, (str, bytes)) or hasattr(cables, "__fspath__"):
            if stiffness is not None or rest_length is not None:
                raise _lib.InvalidError(_lib.ERR_INVALID, "set_cables: stiffness and rest_length go with a list "
                                                          "of cables, not a file")
            f = _lib.make(lib.cs_cables_file_load, _lib.cstr(cables))
        else:
            f = _lib.make(lib.cs_cables_file_parse, _cables_text(cables, stiffness, rest_length).encode(),
                          b"set_cables")
        try:
            _lib.call(lib.cs_cables_file_apply, f, self.ptr)
        finally:
            _lib.destroy(lib.cs_cables_file_destroy, f)

    @property
    def ncables(self):
        return lib.cs_linkage_ncables(self.ptr)

    @property
    def cables(self):
        """The cables as set (set_cables' dict form; rest_length: the given or default L,
        unshortened), a list that set_cables takes back."""
        n = self.ncables
        if n == 0:
            return []
        out = (_lib.cs_linkage_cable_def * n)()
        lib.cs_linkage_cables_get(self.ptr, n, out)
        rows = []
        for c in out:
            row = {"from": _cable_end(c.from_)}
            if c.nvia > 0:  # a threaded cable's via points (the linkage's copies, read now)
                row["via"] = [_cable_end(c.via[k]) for k in range(c.nvia)]
            row.update({"to": _cable_end(c.to), "stiffness": c.stiffness, "rest_length": c.rest_length})
            rows.append(row)
        return rows

    @property
    def cable_shortening(self):
        """The cables' shortening s: their rest lengths are (1 - s) times cables' rest_length."""
        return lib.cs_linkage_cable_shortening(self.ptr)

    def _cable_values(self, fn):
        out = np.zeros(self.ncables)
        if out.size:
            fn(self.ptr, lib.cs_linkage_state(self.ptr), _lib.dptr(out))
        return out

    def cable_tensions(self):
        """Every cable's tension at the accepted state (N; 0 when slack)."""
        return self._cable_values(lib.cs_linkage_cable_tensions)

    def cable_spans(self):
        """Every cable's span at the accepted state: between its two points, or its polyline's
        length through its via points (m)."""
        return self._cable_values(lib.cs_linkage_cable_spans)

    def cable_rest_lengths(self):
        """Every cable's current rest length (1 - s) L (m)."""
        out = np.zeros(self.ncables)
        if out.size:
            lib.cs_linkage_cable_rest_lengths(self.ptr, _lib.dptr(out))
        return out

    def _cable_record(self):
        """The cables' columns of a step record at the accepted state."""
        return {"shortening": self.cable_shortening,
                "shortening_force": lib.cs_linkage_cable_shortening_force(self.ptr, lib.cs_linkage_state(self.ptr)),
                "tensions": self.cable_tensions()}

    # ---- analysis ----
    def analyze(self, loads, modes=0, ramp=False, ramp_max=None, verbose=False):
        """The structural analysis of `cshell analyze` at the accepted (deployed) state under
        `loads` (a cshell.Loads): the loaded equilibrium (cs_linkage_analyze: the supports, or the
        pinned joint clamped; the hold), then with modes=K its K most compliant vibration modes
        (mass metric, the supports' mask, the loads' stiffness included) and with ramp=True the
        load ramp from the deployed state (load factor from 0 up to ramp_max, default 100, the
        stress limit the smallest yield stress): critical factor and buckling mode. Returns an
        Analysis; the linkage is left at the loaded equilibrium without the loads (as loaded.json).
        Raises for bad loads (an index out of range: "<file>: <field>: ...") or a failed solve; a
        solve that did not converge or an unstable equilibrium is the result's status/stable."""
        return _analysis.analyze(self, loads, modes=modes, ramp=ramp, ramp_max=ramp_max, verbose=verbose)

    def modes(self, k, metric="mass", fixed=None):
        """The k lowest eigenpairs of the reduced Hessian at the accepted state
        (cs_linkage_lowest_modes): metric "mass" (H v = ω² M v with the lumped mass: frequencies in
        Hz; needs a density), "unit_mass" (ρA = 1 kg/m: geometry only, the stability metric) or
        "identity"; fixed: an nvars bool mask (default: the linkage's, as the Newton solver's).
        Returns a Modes (.eigenvalues, .frequencies, .shapes (k, nvars))."""
        return _analysis.lowest_modes(self.ptr, self.nvars, k, metric, fixed)

    def joint_components(self, v):
        """The joint positions' part of a variable vector v (nvars): (njoints, 3), e.g. of a mode shape."""
        v = _lib.as_doubles(v, self.nvars, "v")
        return np.stack([v[self._joint_vars + c] for c in range(3)], axis=1)

    # ---- stable states ----
    def states(self, angle, steps=None, modes=4, amplitude=0.3, tolerance=1e-6, path_angles=1, continuations=8,
               log=None):
        """The distinct stable equilibria at the average opening angle `angle` (degrees), searched
        from the accepted state as `cshell states` does (cs_linkage_states, cshell/states.h):
        deployments up, down and to the lower side at every critical point in `steps` output
        states (default: the file's), then pushes along each state's `modes` softest modes by
        `amplitude` times the joints' xy diagonal, and the same pushes from the deployments' states
        at `path_angles` evenly spaced output angles, each new stable state found there continued
        to `angle` (at most `continuations` of them); states closer than `tolerance` (aligned joints,
        rms over the diagonal) are one. log(line) receives the progress lines. Returns a States
        list (by energy) of dicts: energy (J), max_von_mises (Pa), lowest_eigenvalue (1/s²),
        origin, signature (the sides '+'/'-' taken at the branch switches, then "/<mode><sign>" per
        push, then '>' and the continuation's sides for a state continued from the path), index (order of discovery, the numbers in origins), found, q, joint_positions
        (njoints, 3); .runs: the three deployments' STEP_DTYPE tables ("up", "down", "free"),
        .diagonal (m). The linkage is left at its accepted state."""
        d = lib.cs_states_def_default()
        d.angle = float(angle) * math.pi / 180
        d.steps = int(steps) if steps is not None else lib.cs_linkage_file_deployment(self._file.ptr).steps
        d.modes, d.amplitude, d.tolerance = int(modes), float(amplitude), float(tolerance)
        d.path_angles, d.continuations = int(path_angles), int(continuations)
        d.materials = lib.cs_linkage_file_stress(self._file.ptr)
        exc = []

        def on_line(ctx, line):
            if log is not None and not exc:
                try:
                    log(line.decode("utf-8", "replace"))
                except BaseException as e:  # re-raised after the search (it cannot be stopped)
                    exc.append(e)

        tramp = _lib.cs_states_log(on_line)
        d.log = tramp
        res = _lib.cs_states_result()
        _lib.call(lib.cs_linkage_states, self.ptr, byref(d), byref(res))
        try:
            out = States()
            for i in range(res.nstates):
                s = res.states[i]
                out.append({"energy": s.energy, "max_von_mises": s.max_von_mises,
                            "lowest_eigenvalue": s.lowest_eigenvalue, "origin": s.origin.decode(),
                            "signature": s.signature.decode(), "index": s.index, "found": s.found,
                            "q": _lib.array(s.q, res.nvars),
                            "joint_positions": _lib.array(s.joints, 3 * res.njoints).reshape(-1, 3)})
            out.runs = {name: _lib.table([_step_dict(res.runs[i][k]) for k in range(res.nrecords[i])], STEP_DTYPE)
                        for i, name in enumerate(("up", "down", "free"))}
            out.diagonal = res.diagonal
        finally:
            lib.cs_states_result_free(byref(res))
        if exc:
            raise exc[0]
        return out

    # ---- outputs ----
    def _deployment(self):
        return byref(self._saved) if self._saved is not None else None

    def to_json(self):
        """The cshell.linkage/1 text of the file with this state (after deploy: with the
        deployment's steps and perturbation, as `cshell deploy` writes deployed.json)."""
        return _lib.take_text(_lib.make(lib.cs_linkage_file_json, self._file.ptr, self.ptr, self._deployment()))

    def save(self, path):
        """Write to_json() to path atomically (reloadable with Linkage.load)."""
        _lib.call(lib.cs_linkage_file_write, self._file.ptr, self.ptr, self._deployment(), _lib.cstr(path))

    def export_mesh(self, path):
        """The swept cross-section solids (OBJ or PLY by the name's ending), coloured by stress."""
        flat, _ = self._von_mises_flat()
        _lib.call(lib.cs_export_linkage_mesh, _lib.cstr(path), self.ptr, None,
                  lib.cs_linkage_file_section(self._file.ptr), _lib.dptr(flat))

    def picture(self, path, top=False, title=None, subtitle=None):
        """PNG of the accepted state coloured by von Mises stress (cs_linkage_picture_png)."""
        flat, _ = self._von_mises_flat()
        d = lib.cs_linkage_picture_def_default()
        d.top = bool(top)
        d.title = None if title is None else title.encode()
        d.subtitle = None if subtitle is None else subtitle.encode()
        _lib.call(lib.cs_linkage_picture_png, _lib.cstr(path), self.ptr, _lib.dptr(flat), byref(d))

    def _repr_png_(self):
        return _lib.png_bytes(lambda p: self.picture(p, subtitle="average opening angle %.2f deg" %
                                                     (self.average_angle * 180 / math.pi)))

    def __repr__(self):
        if self.closed:
            return "<cshell.Linkage (closed)>"
        return "<cshell.Linkage %d joints, %d segments, %d rods, average angle %.4g deg>" % (
            self.njoints, self.nsegments, self.nrods, self.average_angle * 180 / math.pi)


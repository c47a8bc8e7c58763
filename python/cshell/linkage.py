"""Linkages (cshell/linkage.h, linkage_format.h): loading, state access, deployment, outputs."""
import ctypes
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
SIDES = {"up": 1, "down": -1}

# One row of a deployment table: the start state, then every converged step (deploy.h's
# cs_deploy_step; the columns of `cshell deploy`'s deployment.csv).
STEP_DTYPE = np.dtype([("angle_deg", "f8"), ("energy", "f8"), ("stretch", "f8"), ("bend", "f8"),
                       ("twist", "f8"), ("torque", "f8"), ("max_von_mises", "f8"), ("max_abs_z", "f8"),
                       ("iterations", "i4"), ("factorizations", "i8"), ("stable", "?"), ("escaped", "?"),
                       ("status", "i4"), ("seconds", "f8"), ("branch", "i4"), ("critical_eigenvalue", "f8"),
                       ("other_energy", "f8"), ("substeps", "i4"), ("retries", "i4"), ("limit_point", "?"),
                       ("energy_released", "f8"), ("lowest_eigenvalue", "f8"), ("fold_angle_deg", "f8")])


def _step_dict(rec):
    return {"angle_deg": rec.alpha_bar * 180 / math.pi, "energy": rec.energy, "stretch": rec.terms.stretch,
            "bend": rec.terms.bend, "twist": rec.terms.twist, "torque": rec.torque,
            "max_von_mises": rec.max_von_mises, "max_abs_z": rec.max_abs_z, "iterations": rec.iterations,
            "factorizations": rec.factorizations, "stable": rec.stable, "escaped": rec.escaped,
            "status": rec.status, "seconds": rec.seconds, "branch": rec.branch,
            "critical_eigenvalue": rec.critical_eigenvalue, "other_energy": rec.other_energy,
            "substeps": rec.substeps, "retries": rec.retries, "limit_point": rec.limit_point,
            "energy_released": rec.energy_released, "lowest_eigenvalue": rec.lowest_eigenvalue,
            "fold_angle_deg": rec.fold_angle * 180 / math.pi}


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
               branching="eigen", stepping=None, side=None):
        """Deploy from the accepted state to the average opening angle `angle` (degrees) or by
        `delta` degrees (default: the file's deployment settings) in `steps` continuation steps
        (cs_linkage_deploy). direction +1/-1 buckles the interior up/down (the file's perturbation
        with that sign, or 1/1000 of the joints' xy extent when it has none); 0 keeps the file's;
        side="up"/"down" is the same as direction +1/-1 (`cshell deploy --up`/`--down`).
        branching: "eigen" (critical points passed along the critical eigenvector; without a
        perturbation, the side of lower energy) or "bump" (`cshell deploy --branching`); the records'
        branch, critical_eigenvalue and other_energy report the branch switches. stepping: "adaptive"
        (solver steps of their own length, landing on each of the `steps` output angles) or "fixed"
        (one solver step per output angle; `cshell deploy --stepping`; None: the library's default,
        fixed, as the tool's); substeps, retries,
        limit_point and energy_released report them and the snap-throughs.
        callback(step, nsteps, record) runs after every step (record: a dict of the step's
        cs_deploy_step); returning False stops the deployment (status "not_converged",
        .stopped True). Raises cshell.Error for invalid input (a target outside (0, 180) degrees,
        no target); warnings (an unstable final state, a failed step) are in the result."""
        if angle is not None and delta is not None:
            raise _lib.InvalidError(_lib.ERR_INVALID, "deploy: give at most one of angle and delta")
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
        if math.isnan(dep.angle) and math.isnan(dep.delta):
            raise _lib.InvalidError(_lib.ERR_INVALID, "deploy: missing the target angle or delta (the file has "
                                                      "no deployment angle)")
        start = self.average_angle
        target = start + dep.delta if math.isnan(dep.angle) else dep.angle
        K = dep.steps
        rows = (_lib.cs_deploy_step * (K + 1))()
        mat = lib.cs_linkage_file_stress(fptr)
        q0 = lib.cs_linkage_state(ptr)
        rows[0].alpha_bar = start
        rows[0].energy = lib.cs_linkage_energy(ptr, q0, byref(rows[0].terms))
        tau, vm = c_double(), c_double()
        _lib.call(lib.cs_linkage_torque, ptr, q0, byref(tau))
        _lib.call(lib.cs_linkage_von_mises, ptr, q0, mat, None, byref(vm))
        rows[0].torque, rows[0].max_von_mises = tau.value, vm.value

        d = lib.cs_deploy_def_default()
        d.target_angle, d.steps, d.perturbation = target, K, dep.perturbation
        d.branching = BRANCHING[branching]
        if stepping is not None:
            d.stepping = STEPPING[stepping]
        d.materials = mat
        d.newton.verbose = bool(verbose)
        state = {"stopped": False, "exc": None}

        def progress(ctx, step, nsteps, rec):
            if callback is None:
                return True
            try:
                go = callback(step, nsteps, _step_dict(rec.contents))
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
        code = lib.cs_linkage_deploy(ptr, _lib.dptr(q), byref(d), steps_out, byref(err))
        if state["exc"] is not None:
            raise state["exc"]
        _lib.check(code, err)
        n = 1
        while n <= K and rows[n].status == _lib.OK:
            n += 1
        table = _lib.table([_step_dict(rows[k]) for k in range(n)], STEP_DTYPE)
        self._saved = _lib.cs_linkage_deployment(math.nan, math.nan, K, d.perturbation)
        return Deployment(table, code, err.message.decode("utf-8", "replace"), state["stopped"])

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
    def states(self, angle, steps=None, modes=4, amplitude=0.3, tolerance=1e-6, log=None):
        """The distinct stable equilibria at the average opening angle `angle` (degrees), searched
        from the accepted state as `cshell states` does (cs_linkage_states, cshell/states.h):
        deployments up, down and to the lower side at every critical point in `steps` output
        states (default: the file's), then pushes along each state's `modes` softest modes by
        `amplitude` times the joints' xy diagonal; states closer than `tolerance` (aligned joints,
        rms over the diagonal) are one. log(line) receives the progress lines. Returns a States
        list (by energy) of dicts: energy (J), max_von_mises (Pa), lowest_eigenvalue (1/s²),
        origin, signature (the sides '+'/'-' taken at the branch switches, then "/<mode><sign>" per
        push), index (order of discovery, the numbers in origins), found, q, joint_positions
        (njoints, 3); .runs: the three deployments' STEP_DTYPE tables ("up", "down", "free"),
        .diagonal (m). The linkage is left at its accepted state."""
        d = lib.cs_states_def_default()
        d.angle = float(angle) * math.pi / 180
        d.steps = int(steps) if steps is not None else lib.cs_linkage_file_deployment(self._file.ptr).steps
        d.modes, d.amplitude, d.tolerance = int(modes), float(amplitude), float(tolerance)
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


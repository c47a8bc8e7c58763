"""Rod scenarios (cshell/scenario.h, scenario_format.h): load, solve, results and pictures."""
from ctypes import byref

import numpy as np

from . import _lib
from ._lib import lib


class Scenario(_lib.Handle):
    """A loaded cshell.scenario/1 file: rods with supports and loads."""

    def __init__(self, ptr):
        super().__init__(ptr, lib.cs_scenario_destroy)

    @classmethod
    def load(cls, path):
        """Read and validate a cshell.scenario/1 file."""
        return cls(_lib.make(lib.cs_scenario_load, _lib.cstr(path)))

    @classmethod
    def parse(cls, text, source="<string>"):
        """Parse and validate cshell.scenario/1 text."""
        return cls(_lib.make(lib.cs_scenario_parse, text.encode(), _lib.cstr(source)))

    @property
    def name(self):
        return lib.cs_scenario_name(self.ptr).decode()

    @property
    def nrods(self):
        return lib.cs_scenario_rod_count(self.ptr)

    def solve(self, max_iterations=0, tolerance=0.0, verbose=False):
        """Solve every rod for its static equilibrium from its initial state (cs_scenario_solve;
        0 keeps the file's Newton settings). Non-converged or unstable rods are reported in the
        result (RodResult.status, .stable), not raised."""
        d = lib.cs_scenario_solve_def_default()
        d.max_iterations, d.tolerance, d.verbose = int(max_iterations), float(tolerance), bool(verbose)
        return Result(_lib.make(lib.cs_scenario_solve, lib.cs_scenario_definition(self.ptr), byref(d)), self)

    def __repr__(self):
        return "<cshell.Scenario %r: %d rods>" % (self.name, self.nrods) if not self.closed else \
            "<cshell.Scenario (closed)>"


class RodResult:
    """One rod's equilibrium (copied out of the result): name, status, iterations, stable,
    energy terms (J), points (nv, 3), theta (ne), frames (ne, 3, 3: t, d1, d2), von_mises (nv, Pa),
    reactions (list of dicts)."""

    def __init__(self, r):
        self.name = r.name.decode()
        self.code = r.report.status
        self.status = _lib.status_name(r.report.status)
        self.iterations = r.report.iterations
        self.stable = r.report.stable
        self.grad_norm = r.report.grad_norm
        self.energy = {"stretch": r.energy.stretch, "bend": r.energy.bend, "twist": r.energy.twist,
                       "external": r.external_energy, "total": r.total_energy}
        self.points = _lib.array(r.points, 3 * r.nv).reshape(r.nv, 3)
        self.theta = _lib.array(r.theta, r.ne)
        self.frames = _lib.array(r.frames, 9 * r.ne).reshape(r.ne, 3, 3)
        self.von_mises = _lib.array(r.von_mises, r.nv)
        self.max_von_mises = r.max_von_mises
        self.reactions = [{"is_torque": x.is_torque, "index": x.index, "value": np.array(x.value[:])}
                          for x in (r.reactions[i] for i in range(r.nreactions))]

    def __repr__(self):
        return "<cshell.RodResult %r: %s, %d iterations, energy %.6g J>" % (
            self.name, self.status, self.iterations, self.energy["total"])


class Result(_lib.Handle):
    """A solved scenario (cshell.result/1)."""

    def __init__(self, ptr, scenario):
        super().__init__(ptr, lib.cs_scenario_result_destroy)
        self._scenario = scenario  # its definition draws the picture
        self.rods = [RodResult(lib.cs_scenario_result_rod(ptr, i).contents)
                     for i in range(lib.cs_scenario_result_count(ptr))]

    @property
    def status(self):
        """Worst Newton status over the rods ("ok" when all converged)."""
        return _lib.status_name(lib.cs_scenario_result_status(self.ptr))

    @property
    def stable(self):
        return bool(lib.cs_scenario_result_stable(self.ptr))

    def to_json(self):
        """The cshell.result/1 text."""
        return _lib.take_text(_lib.make(lib.cs_scenario_result_json, self.ptr))

    def write(self, path):
        """Write the cshell.result/1 file atomically."""
        _lib.call(lib.cs_scenario_result_write, self.ptr, _lib.cstr(path))

    def picture(self, path):
        """PNG of the solved rods coloured by stress (cs_scenario_picture_png)."""
        _lib.call(lib.cs_scenario_picture_png, lib.cs_scenario_definition(self._scenario.ptr), self.ptr,
                  _lib.cstr(path), None)

    def _repr_png_(self):
        return _lib.png_bytes(self.picture)

    def __repr__(self):
        return "<cshell.Result %s: %d rods>" % (self.status, len(self.rods))


def solve(path, **options):
    """Load a scenario file and solve it (Scenario.solve options)."""
    with Scenario.load(path) as s:
        return s.solve(**options)

"""The ctypes binding of libcshell: loading, mirrored structures, prototypes and errors.

Every structure here mirrors one of include/cshell/*.h field by field; python/tests/test_abi.py
compiles a C program against the headers and compares every size and offset. Only what the
Python layer calls is declared.
"""
import ctypes
import ctypes.util
import os
import weakref
from ctypes import (CFUNCTYPE, POINTER, Structure, c_bool, c_char, c_char_p, c_double, c_int,
                    c_int64, c_size_t, c_uint, c_uint64, c_void_p)

import numpy as np

# ---- Loading -------------------------------------------------------------------------------


def _find_library():
    """CSHELL_LIBRARY, else the build tree next to this package (python/../build), else the
    system's libcshell.so.0 (`make install`)."""
    env = os.environ.get("CSHELL_LIBRARY")
    if env:
        return env
    here = os.path.dirname(os.path.abspath(__file__))
    built = os.path.join(here, "..", "..", "build", "libcshell.so.0")
    if os.path.exists(built):
        return os.path.normpath(built)
    return ctypes.util.find_library("cshell") or "libcshell.so.0"


LIBRARY_PATH = _find_library()
lib = ctypes.CDLL(LIBRARY_PATH)

# ---- Statuses and errors -------------------------------------------------------------------

OK, NOT_CONVERGED, STALLED, NOT_POSDEF = 0, 1, 2, 3
ERR_INVALID, ERR_NOMEM, ERR_NUMERIC, ERR_IO, ERR_PARSE, ERR_BACKEND = -1, -2, -3, -4, -5, -6
ERROR_MSG_LEN = 512


class Error(Exception):
    """A failed library call: .code is the cs_status, .message the library's one-line report."""

    def __init__(self, code, message):
        super().__init__(message)
        self.code = code
        self.message = message
        self.status = status_name(code)

    def __str__(self):
        return self.message


class InvalidError(Error, ValueError):
    """CS_ERR_INVALID: invalid input (a bad value, dimension or option)."""


class NoMemoryError(Error, MemoryError):
    """CS_ERR_NOMEM: allocation failed."""


class NumericError(Error, ArithmeticError):
    """CS_ERR_NUMERIC: numerical breakdown."""


class FileError(Error, OSError):
    """CS_ERR_IO: a file could not be read or written."""


class ParseError(Error, ValueError):
    """CS_ERR_PARSE: a malformed input file."""


class BackendError(Error):
    """CS_ERR_BACKEND: an external library (CHOLMOD, cairo) failed."""


class NotConvergedError(Error):
    """CS_NOT_CONVERGED where a result is required."""


class StalledError(Error):
    """CS_STALLED where a result is required."""


class NotPosdefError(Error):
    """CS_NOT_POSDEF where a result is required."""


_ERRORS = {ERR_INVALID: InvalidError, ERR_NOMEM: NoMemoryError, ERR_NUMERIC: NumericError,
           ERR_IO: FileError, ERR_PARSE: ParseError, ERR_BACKEND: BackendError,
           NOT_CONVERGED: NotConvergedError, STALLED: StalledError, NOT_POSDEF: NotPosdefError}


class cs_error(Structure):
    _fields_ = [("status", c_int), ("message", c_char * ERROR_MSG_LEN)]


def error_from(err, status=None):
    """The exception of a filled cs_error (status overrides err.status when given)."""
    code = err.status if status is None else status
    msg = err.message.decode("utf-8", "replace") or status_name(code)
    return _ERRORS.get(code, Error)(code, msg)


def check(status, err):
    """Raise for a negative status; return it otherwise (warnings are the caller's)."""
    if status < 0:
        raise error_from(err, status)
    return status


def check_ptr(ptr, err):
    """Raise when a constructor returned NULL."""
    if not ptr:
        raise error_from(err)
    return ptr


def status_name(code):
    return lib.cs_status_name(code).decode()


def cstr(s):
    return None if s is None else os.fsencode(s)


def take_text(ptr):
    """A library-allocated NUL-terminated text as str, freed with cs_free."""
    try:
        return ctypes.string_at(ptr).decode("utf-8")
    finally:
        lib.cs_free(ptr)


def array(ptr, n, dtype=np.float64):
    """A copy of n entries at ptr (a borrowed library array) as a numpy array."""
    if n == 0 or not ptr:
        return np.zeros(0, dtype=dtype)
    ct = {np.float64: c_double, np.int64: c_int64, np.int32: c_int}[dtype]
    return np.ctypeslib.as_array(ctypes.cast(ptr, POINTER(ct)), shape=(n,)).copy()


def dptr(a):
    """A float64 C-contiguous numpy array's data pointer (the caller keeps the array alive)."""
    return a.ctypes.data_as(POINTER(c_double))


def as_doubles(a, n=None, name="array"):
    """a as a C-contiguous float64 copy, checked to have n entries."""
    out = np.ascontiguousarray(np.asarray(a, dtype=np.float64).ravel()).copy()
    if n is not None and out.size != n:
        raise InvalidError(ERR_INVALID, "%s: %d entries, expected %d" % (name, out.size, n))
    return out


# ---- Mirrored structures (include/cshell/*.h) ----------------------------------------------

class cs_alloc_stats(Structure):  # base.h
    _fields_ = [("bytes", c_size_t), ("peak_bytes", c_size_t), ("blocks", c_uint64),
                ("calls", c_uint64), ("failures", c_uint64)]


class cs_rod_edge_props(Structure):  # rod.h
    _fields_ = [("EA", c_double), ("B", c_double * 3), ("GJ", c_double), ("rhoA", c_double)]


class cs_rod_energy_terms(Structure):  # rod.h
    _fields_ = [("stretch", c_double), ("bend", c_double), ("twist", c_double)]


class cs_newton_def(Structure):  # newton.h
    _fields_ = [("max_iter", c_int), ("gtol_rel", c_double), ("gtol_abs", c_double),
                ("energy_tol", c_double), ("step_tol", c_double), ("negative_curvature", c_bool),
                ("escape_hint", POINTER(c_double)), ("stop_on_indefinite", c_bool), ("armijo_c1", c_double),
                ("max_backtracks", c_int),
                ("max_expansions", c_int), ("max_dampings", c_int), ("damping_growth", c_double),
                ("shift_initial", c_double), ("shift_growth", c_double),
                ("shift_floor_min", c_double), ("max_shifts", c_int), ("verbose", c_bool),
                ("iteration", c_void_p), ("iteration_ctx", c_void_p), ("cancel", c_void_p), ("cancel_ctx", c_void_p)]


class cs_newton_report(Structure):  # newton.h
    _fields_ = [("status", c_int), ("iterations", c_int), ("energy", c_double), ("grad_norm", c_double),
                ("grad_norm0", c_double), ("stable", c_bool), ("shifted_iterations", c_int),
                ("indefinite_stop", c_bool), ("cancelled", c_bool), ("seconds_total", c_double), ("seconds_factor", c_double), ("seconds_assembly", c_double),
                ("seconds_energy", c_double), ("factorizations", c_int64)]


class cs_linkage_def(Structure):  # linkage.h (read only: the file's definition)
    _fields_ = [("njoints", c_int64), ("joint_positions", POINTER(c_double)),
                ("joint_normals", POINTER(c_double)), ("joint_offsets", POINTER(c_double)),
                ("rest", c_int), ("segment_rest_lengths", POINTER(c_double)), ("nsegments", c_int64),
                ("segments", c_void_p), ("edges_per_segment", c_int64), ("pin_joint", c_int64),
                ("average_angle", c_bool), ("nactuated", c_int64), ("actuated", POINTER(c_int64)),
                ("threads", c_int)]


class cs_linkage_segment_info(Structure):  # linkage.h
    _fields_ = [("joint_start", c_int64), ("joint_end", c_int64), ("rod", c_int64), ("family", c_int),
                ("var_offset", c_int64), ("nvars", c_int64)]


class cs_linkage_deployment(Structure):  # linkage_format.h
    _fields_ = [("angle", c_double), ("delta", c_double), ("steps", c_int), ("perturbation", c_double)]


class cs_linkage_model_def(Structure):  # linkage_format.h
    _fields_ = [("rest", c_int), ("rest_length_solve", c_bool), ("stacking", c_int)]


class cs_rest_length_report(Structure):  # linkage.h
    _fields_ = [("status", c_int), ("iterations", c_int), ("newton_iterations", c_int),
                ("energy0", c_double), ("energy", c_double), ("grad_norm0", c_double),
                ("grad_norm", c_double), ("seconds", c_double)]


class cs_deploy_step(Structure):  # deploy.h
    _fields_ = [("alpha_bar", c_double), ("energy", c_double), ("terms", cs_rod_energy_terms),
                ("torque", c_double), ("max_von_mises", c_double), ("max_abs_z", c_double),
                ("iterations", c_int), ("substeps", c_int), ("retries", c_int), ("limit_point", c_bool),
                ("energy_released", c_double), ("factorizations", c_int64), ("stable", c_bool), ("escaped", c_bool),
                ("branch", c_int), ("critical_eigenvalue", c_double), ("other_energy", c_double),
                ("lowest_eigenvalue", c_double), ("fold_angle", c_double), ("status", c_int), ("seconds", c_double), ("seconds_factor", c_double),
                ("seconds_assembly", c_double), ("interpolated", c_bool)]


cs_deploy_progress = CFUNCTYPE(c_bool, c_void_p, c_int, c_int, POINTER(cs_deploy_step))


class cs_eigen_def(Structure):  # eigen.h
    _fields_ = [("ncv", c_int), ("tol", c_double), ("max_restarts", c_int), ("shift_initial", c_double),
                ("shift_growth", c_double), ("max_shifts", c_int), ("cancel", c_void_p), ("cancel_ctx", c_void_p)]


class cs_deploy_def(Structure):  # deploy.h
    _fields_ = [("target_angle", c_double), ("delta_angle", c_double), ("steps", c_int),
                ("stepping", c_int), ("limit_tol", c_double), ("predictor", c_bool), ("curvature_weight", c_double), ("newton", cs_newton_def),
                ("final_gtol_rel", c_double), ("final_gtol_abs", c_double), ("perturbation", c_double),
                ("branching", c_int), ("branch_steps", c_int), ("branch_tie", c_double), ("eigen", cs_eigen_def),
                ("perturbation_relative", c_bool), ("materials", c_void_p), ("progress", cs_deploy_progress),
                ("progress_ctx", c_void_p), ("outputs", c_int), ("start_report", POINTER(cs_newton_report))]


class cs_linkage_picture_def(Structure):  # linkage_picture.h
    _fields_ = [("title", c_char_p), ("subtitle", c_char_p), ("scalar_label", c_char_p),
                ("scalar_unit", c_double), ("scalar_min", c_double), ("scalar_floor", c_double),
                ("top", c_bool), ("ghost", POINTER(c_double)), ("scalar_max", c_double), ("views", c_int),
                ("section", c_void_p)]


class cs_design_curve(Structure):  # design.h
    _fields_ = [("nnodes", c_int64), ("nodes", POINTER(c_int64)), ("closed", c_bool)]


class cs_design_def(Structure):  # design.h
    _fields_ = [("nnodes", c_int64), ("ncurves", c_int64), ("curves", POINTER(cs_design_curve)),
                ("control_points", c_int64), ("edges_per_segment", c_int64), ("oversample", c_int64),
                ("refine_samples", c_int64), ("refine_iterations", c_int64)]


class cs_design_write_def(Structure):  # design_format.h
    _fields_ = [("name", c_char_p), ("description", c_char_p), ("material_name", c_char_p),
                ("E", c_double), ("nu", c_double), ("density", c_double), ("section_name", c_char_p),
                ("width", c_double), ("height", c_double), ("control_points", c_int64),
                ("edges_per_segment", c_int64), ("nnodes", c_int64), ("xy", POINTER(c_double)),
                ("ncurves", c_int64), ("curves", POINTER(cs_design_curve)), ("offsets", POINTER(c_double)),
                ("nactuated", c_int64), ("actuated", POINTER(c_int64)), ("pin_node", c_int64),
                ("deploy_angle_deg", c_double), ("deploy_delta_deg", c_double), ("deploy_steps", c_int),
                ("deploy_perturbation", c_double), ("symmetry_rotations", c_int64),
                ("symmetry_centre", c_double * 2)]


class cs_family_def(Structure):  # design_family_def.h
    _fields_ = [("kind", c_int), ("nx", c_int64), ("ny", c_int64), ("dx", c_double), ("dy", c_double),
                ("rotation", c_double), ("has_origin", c_bool), ("origin", c_double * 2),
                ("nangular", c_int64), ("nrings", c_int64), ("rhombic", c_bool), ("seam_stub", c_double),
                ("closed", c_bool), ("seam", c_bool), ("npolar", c_int64), ("polar", c_void_p), ("ncopies", c_int64), ("twist", c_double),
                ("power", c_double), ("r_inner", c_double), ("r_outer", c_double),
                ("control_points", c_int64)]


class cs_layout(Structure):  # design_family.h
    _fields_ = [("nnodes", c_int64), ("xy", POINTER(c_double)), ("ncurves", c_int64),
                ("curve_start", POINTER(c_int64)), ("curve_nodes", POINTER(c_int64)), ("family", POINTER(c_int)),
                ("control_points", c_int64), ("offsets", POINTER(c_double)), ("ntris", c_int64),
                ("tris", POINTER(c_int64)), ("curves", POINTER(cs_design_curve))]


class cs_edit(Structure):  # design_edit.h: opaque here (kind, then a union of parameters)
    _fields_ = [("kind", c_int), ("_params", c_double * 15)]


class cs_cut_def(Structure):  # fab.h
    _fields_ = [("hole_diameter", c_double), ("widen", c_double), ("square_ends", c_bool),
                ("max_step", c_double), ("sheet_width", c_double), ("sheet_height", c_double), ("gap", c_double),
                ("joint_labels", c_bool)]


class cs_cut_label(Structure):  # fab.h
    _fields_ = [("text", c_char * 24), ("at", c_double * 2), ("angle_deg", c_double), ("height", c_double)]


class cs_cut_beam(Structure):  # fab.h
    _fields_ = [("curve", c_int64), ("family", c_int), ("number", c_int64), ("label", c_char * 24),
                ("sheet", c_int64), ("npoints", c_int64), ("outline", POINTER(c_double)), ("nholes", c_int64),
                ("holes", POINTER(c_double)), ("njoints", c_int64), ("joint_id", POINTER(c_int64)),
                ("joint_s", POINTER(c_double)), ("joint_flat", POINTER(c_double)), ("ncenter", c_int64),
                ("center", POINTER(c_double)), ("to_sheet", c_double * 6), ("nlabels", c_int64),
                ("labels", POINTER(cs_cut_label)), ("area", c_double), ("length", c_double),
                ("bbox", c_double * 4), ("label_at", c_double * 2), ("label_angle_deg", c_double),
                ("label_height", c_double), ("min_radius", c_double), ("max_half_width", c_double),
                ("self_intersecting", c_bool), ("near_distance", c_double), ("near_s", c_double * 2),
                ("closed", c_bool), ("ninner", c_int64), ("inner", POINTER(c_double)),
                ("thickness", c_double)]


class cs_cut_layout(Structure):  # fab.h
    _fields_ = [("nbeams", c_int64), ("beams", POINTER(cs_cut_beam)), ("hole_diameter", c_double),
                ("width", c_double), ("height", c_double), ("nsheets", c_int64), ("sheet_area", POINTER(c_double)),
                ("sheet_thickness", POINTER(c_double))]


class cs_cut_source(Structure):  # fab.h
    _fields_ = [("design", POINTER(cs_design_def)), ("q", POINTER(c_double)), ("family", POINTER(c_int)),
                ("beam_width", c_double)]


class cs_scenario_reaction(Structure):  # scenario.h
    _fields_ = [("is_torque", c_bool), ("index", c_int64), ("value", c_double * 3)]


class cs_scenario_rod_result(Structure):  # scenario.h
    _fields_ = [("name", c_char_p), ("report", cs_newton_report), ("energy", cs_rod_energy_terms),
                ("external_energy", c_double), ("total_energy", c_double), ("nv", c_int64), ("ne", c_int64),
                ("points", POINTER(c_double)), ("theta", POINTER(c_double)), ("frames", POINTER(c_double)),
                ("von_mises", POINTER(c_double)), ("max_von_mises", c_double), ("nreactions", c_int64),
                ("reactions", POINTER(cs_scenario_reaction))]


class cs_scenario_solve_def(Structure):  # scenario.h
    _fields_ = [("max_iterations", c_int), ("tolerance", c_double), ("verbose", c_bool),
                ("progress", CFUNCTYPE(None, c_void_p, POINTER(cs_scenario_rod_result))),
                ("progress_ctx", c_void_p)]


class cs_plot_series(Structure):  # plot.h
    _fields_ = [("label", c_char_p), ("count", c_int64), ("x", POINTER(c_double)), ("y", POINTER(c_double)),
                ("color", c_double * 3), ("points_only", c_bool)]


class cs_plot_def(Structure):  # plot.h
    _fields_ = [("width", c_int), ("height", c_int), ("title", c_char_p), ("xlabel", c_char_p),
                ("ylabel", c_char_p), ("log_y", c_bool)]


# The structures whose layout the ABI test checks against the C headers (name -> class).
MIRRORED = {c.__name__: c for c in (
    cs_error, cs_alloc_stats, cs_rod_edge_props, cs_rod_energy_terms, cs_newton_def, cs_newton_report,
    cs_linkage_def, cs_linkage_segment_info, cs_linkage_deployment, cs_linkage_model_def,
    cs_rest_length_report, cs_deploy_step, cs_eigen_def, cs_deploy_def, cs_linkage_picture_def, cs_design_curve,
    cs_design_def, cs_design_write_def, cs_family_def, cs_layout, cs_cut_def, cs_cut_label, cs_cut_beam, cs_cut_layout,
    cs_cut_source, cs_scenario_reaction, cs_scenario_rod_result, cs_scenario_solve_def, cs_plot_series,
    cs_plot_def)}
# Opaque stand-ins: at least as large as the C type (checked by the same test).
OPAQUE = {"cs_edit": cs_edit}

# ---- Prototypes ----------------------------------------------------------------------------

P = c_void_p
E = POINTER(cs_error)
D = POINTER(c_double)
I64 = POINTER(c_int64)


def _proto(name, restype, *argtypes):
    f = getattr(lib, name)
    f.restype = restype
    f.argtypes = list(argtypes)


for _name, _res, _args in [
    # base.h
    ("cs_status_name", c_char_p, [c_int]),
    ("cs_version", c_char_p, []),
    ("cs_free", None, [P]),
    ("cs_alloc_stats_get", cs_alloc_stats, []),
    # design_format.h, design.h
    ("cs_design_file_load", P, [c_char_p, E]),
    ("cs_design_file_parse", P, [c_char_p, c_char_p, E]),
    ("cs_design_file_destroy", None, [POINTER(P)]),
    ("cs_design_file_design", P, [P]),
    ("cs_design_file_q", D, [P]),
    ("cs_design_file_name", c_char_p, [P]),
    ("cs_design_file_families", POINTER(c_int), [P]),
    ("cs_design_file_def", POINTER(cs_design_def), [P]),
    ("cs_design_file_beam_width", c_double, [P]),
    ("cs_design_file_beam_thickness", c_double, [P]),
    ("cs_design_file_target_weights", D, [P]),
    ("cs_design_file_linkage", P, [P, E]),
    ("cs_design_file_format_q", P, [P, D, E]),
    ("cs_design_file_write_q", c_int, [P, D, c_char_p, E]),
    ("cs_design_or_linkage_load", P, [c_char_p, E]),
    ("cs_design_write_def_default", cs_design_write_def, []),
    ("cs_design_file_format_text", P, [POINTER(cs_design_write_def), E]),
    ("cs_design_nvars", c_int64, [P]),
    ("cs_design_nnodes", c_int64, [P]),
    ("cs_design_ncurves", c_int64, [P]),
    ("cs_design_nsegments", c_int64, [P]),
    ("cs_design_njoints", c_int64, [P]),
    ("cs_design_segment_npoints", c_int64, [P]),
    ("cs_design_nsamples", c_int64, [P]),
    ("cs_design_control_points", c_int64, [P]),
    ("cs_design_edges_per_segment", c_int64, [P]),
    ("cs_design_node_joint", c_int64, [P, c_int64]),
    ("cs_design_segment", None, [P, c_int64, I64, I64, I64]),
    ("cs_design_sample", c_int, [P, D, D, D, E]),
    ("cs_design_def_default", cs_design_def, []),
    ("cs_design_create", P, [POINTER(cs_design_def), E]),
    ("cs_design_destroy", None, [POINTER(P)]),
    ("cs_design_symmetry_detect", P, [P, D, c_int64, D, c_double, E]),
    ("cs_design_symmetry_destroy", None, [POINTER(P)]),
    # design_family_def.h, design_family.h, design_edit.h
    ("cs_family_kind_parse", c_int, [c_char_p, POINTER(c_int), E]),
    ("cs_family_def_default", cs_family_def, [c_int]),
    ("cs_family_def_free", None, [POINTER(cs_family_def)]),
    ("cs_family_def_set", c_int, [POINTER(cs_family_def), c_char_p, c_char_p, E]),
    ("cs_family_def_check", c_int, [POINTER(cs_family_def), E]),
    ("cs_family_option_kinds", c_uint, [c_char_p]),
    ("cs_family_option_is_flag", c_bool, [c_char_p]),
    ("cs_family_layout", c_int, [POINTER(cs_family_def), POINTER(cs_layout), E]),
    ("cs_layout_free", None, [POINTER(cs_layout)]),
    ("cs_layout_nsegments", c_int64, [POINTER(cs_layout)]),
    ("cs_layout_design_def", cs_design_def, [POINTER(cs_layout), POINTER(cs_design_def)]),
    ("cs_layout_q", None, [POINTER(cs_layout), D]),
    ("cs_edit_parse", c_int, [c_char_p, POINTER(cs_edit), E]),
    ("cs_edit_apply", c_int, [POINTER(cs_layout), POINTER(cs_edit), E]),
    ("cs_edit_free", None, [POINTER(cs_edit)]),
    ("cs_edit_format", P, [POINTER(cs_edit), E]),
    # fab.h
    ("cs_cut_def_default", cs_cut_def, []),
    ("cs_cut_def_check", c_int, [POINTER(cs_cut_def), c_double, POINTER(c_char_p), E]),
    ("cs_cut_build", c_int, [POINTER(cs_cut_source), POINTER(cs_cut_def), POINTER(cs_cut_layout), E]),
    ("cs_cut_free", None, [POINTER(cs_cut_layout)]),
    ("cs_cut_write_svg_sheet", c_int, [POINTER(cs_cut_layout), c_int64, P, c_char_p, E]),
    ("cs_cut_write_dxf_sheet", c_int, [POINTER(cs_cut_layout), c_int64, P, c_char_p, E]),
    ("cs_cut_write_csv", c_int, [POINTER(cs_cut_layout), c_char_p, E]),
    # linkage_format.h, linkage.h, deploy.h, stress.h
    ("cs_linkage_file_load", P, [c_char_p, E]),
    ("cs_linkage_file_parse", P, [c_char_p, c_char_p, E]),
    ("cs_linkage_file_from_obj", P, [c_char_p, c_char_p, E]),
    ("cs_linkage_file_destroy", None, [POINTER(P)]),
    ("cs_linkage_file_def", POINTER(cs_linkage_def), [P]),
    ("cs_linkage_file_stress", P, [P]),
    ("cs_linkage_file_section", P, [P]),
    ("cs_linkage_file_deployment", cs_linkage_deployment, [P]),
    ("cs_linkage_file_perturbation", c_double, [P, c_int]),
    ("cs_linkage_file_has_state", c_bool, [P]),
    ("cs_linkage_file_model", cs_linkage_model_def, [P]),
    ("cs_linkage_file_set_model", c_int, [P, POINTER(cs_linkage_model_def), E]),
    ("cs_linkage_file_create_report", P, [P, POINTER(cs_rest_length_report), E]),
    ("cs_linkage_file_json", P, [P, P, POINTER(cs_linkage_deployment), E]),
    ("cs_linkage_file_write", c_int, [P, P, POINTER(cs_linkage_deployment), c_char_p, E]),
    ("cs_linkage_destroy", None, [POINTER(P)]),
    ("cs_linkage_njoints", c_int64, [P]),
    ("cs_linkage_nsegments", c_int64, [P]),
    ("cs_linkage_nrods", c_int64, [P]),
    ("cs_linkage_nvars", c_int64, [P]),
    ("cs_linkage_joint_var", c_int64, [P, c_int64]),
    ("cs_linkage_segment", None, [P, c_int64, POINTER(cs_linkage_segment_info)]),
    ("cs_linkage_segment_rod", P, [P, c_int64]),
    ("cs_linkage_segment_state", D, [P, c_int64]),
    ("cs_linkage_state", D, [P]),
    ("cs_linkage_opening_angles", None, [P, D, D]),
    ("cs_linkage_average_angle_index", c_int64, [P]),
    ("cs_linkage_energy", c_double, [P, D, POINTER(cs_rod_energy_terms)]),
    ("cs_linkage_torque", c_int, [P, D, D, E]),
    ("cs_linkage_von_mises", c_int, [P, D, P, D, D, E]),
    ("cs_linkage_von_mises_count", c_int64, [P]),
    ("cs_rod_nvertices", c_int64, [P]),
    ("cs_rod_nedges", c_int64, [P]),
    ("cs_deploy_def_default", cs_deploy_def, []),
    ("cs_deploy_step_none", cs_deploy_step, []),
    ("cs_linkage_deploy", c_int, [P, D, POINTER(cs_deploy_def), POINTER(cs_deploy_step), E]),
    # linkage_picture.h, mesh_export.h, plot.h
    ("cs_linkage_picture_def_default", cs_linkage_picture_def, []),
    ("cs_linkage_picture_png", c_int, [c_char_p, P, D, POINTER(cs_linkage_picture_def), E]),
    ("cs_export_linkage_mesh", c_int, [c_char_p, P, D, P, D, E]),
    ("cs_plot_def_default", cs_plot_def, []),
    ("cs_plot_png", c_int, [c_char_p, POINTER(cs_plot_series), c_int, POINTER(cs_plot_def), E]),
    # scenario_format.h, scenario.h, scenario_picture.h
    ("cs_scenario_load", P, [c_char_p, E]),
    ("cs_scenario_parse", P, [c_char_p, c_char_p, E]),
    ("cs_scenario_destroy", None, [POINTER(P)]),
    ("cs_scenario_definition", P, [P]),
    ("cs_scenario_name", c_char_p, [P]),
    ("cs_scenario_rod_count", c_int64, [P]),
    ("cs_scenario_solve_def_default", cs_scenario_solve_def, []),
    ("cs_scenario_solve", P, [P, POINTER(cs_scenario_solve_def), E]),
    ("cs_scenario_result_destroy", None, [POINTER(P)]),
    ("cs_scenario_result_name", c_char_p, [P]),
    ("cs_scenario_result_count", c_int64, [P]),
    ("cs_scenario_result_rod", POINTER(cs_scenario_rod_result), [P, c_int64]),
    ("cs_scenario_result_status", c_int, [P]),
    ("cs_scenario_result_stable", c_bool, [P]),
    ("cs_scenario_result_json", P, [P, E]),
    ("cs_scenario_result_write", c_int, [P, c_char_p, E]),
    ("cs_scenario_picture_png", c_int, [P, P, c_char_p, P, E]),
]:
    _proto(_name, _res, *_args)


def version():
    return lib.cs_version().decode()


def alloc_stats():
    """The library's allocation counters (cs_alloc_stats_get) as a dict."""
    return fields(lib.cs_alloc_stats_get())


# ---- Owned library objects -----------------------------------------------------------------

def destroy(fn, addr):
    """fn(&p) for a cs_xxx_destroy(T **) of the object at addr."""
    p = c_void_p(addr)
    fn(ctypes.byref(p))


def fields(struct, skip=()):
    """A ctypes structure's fields as a dict."""
    return {name: getattr(struct, name) for name, _ in struct._fields_ if name not in skip}


def table(rows, dtype):
    """A numpy structured array from a list of dicts."""
    out = np.zeros(len(rows), dtype=dtype)
    for k, row in enumerate(rows):
        for name in dtype.names:
            out[k][name] = row[name]
    return out


class Handle:
    """An owned library object: freed by its cs_xxx_destroy on close(), at the end of a `with`
    block, or when garbage-collected (weakref.finalize), exactly once."""

    def __init__(self, ptr, destroy_fn):
        self._ptr = ptr
        self._finalizer = weakref.finalize(self, destroy, destroy_fn, ptr)

    @property
    def ptr(self):
        if not self._finalizer.alive:
            raise InvalidError(ERR_INVALID, "%s: used after close()" % type(self).__name__)
        return self._ptr

    @property
    def closed(self):
        return not self._finalizer.alive

    def close(self):
        """Free the C object now (later uses raise cshell.InvalidError)."""
        self._finalizer()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def call(fn, *args):
    """fn(*args, &err) raising for a negative status; returns the status."""
    err = cs_error()
    return check(fn(*args, ctypes.byref(err)), err)


def make(fn, *args):
    """fn(*args, &err) for a constructor, raising when it returns NULL."""
    err = cs_error()
    return check_ptr(fn(*args, ctypes.byref(err)), err)


def png_bytes(write):
    """Run write(path) on a temporary PNG path and return the file's bytes."""
    import tempfile
    with tempfile.TemporaryDirectory(prefix="cshell-") as d:
        path = os.path.join(d, "picture.png")
        write(path)
        with open(path, "rb") as f:
            return f.read()


# ---- Design optimization (design_optimize.h, design_opt.h, optimizer.h, target.h) -----------

class cs_target_def(Structure):  # target.h
    _fields_ = [("weight", c_double), ("length_scale", c_double), ("mesh", c_void_p), ("njoints", c_int64),
                ("positions", POINTER(c_double)), ("surface_weights", POINTER(c_double)),
                ("position_weights", POINTER(c_double))]


class cs_joint_potential(Structure):  # linkage.h
    _fields_ = [("ctx", c_void_p), ("eval", c_void_p)]


class cs_design_opt_def(Structure):  # design_opt.h
    _fields_ = [("w_target", c_double), ("attraction", c_double), ("deploy", cs_deploy_def),
                ("newton", cs_newton_def), ("nterms", c_int), ("terms", c_void_p)]


class cs_opt_def(Structure):  # optimizer.h
    _fields_ = [("method", c_int), ("max_iterations", c_int64), ("time_limit", c_double), ("ftol_rel", c_double),
                ("ftol_window", c_int), ("xtol", c_double), ("gtol", c_double), ("ctol", c_double),
                ("verbosity", c_int), ("radius0", c_double), ("radius_max", c_double), ("lbfgs_memory", c_int),
                ("cg_max_iterations", c_int), ("penalty0", c_double), ("max_failures", c_int)]


class cs_min_angle_def(Structure):  # design_terms.h
    _fields_ = [("s", c_double), ("epsilon", c_double), ("two_sided", c_bool)]


class cs_design_optimize_row(Structure):  # design_optimize.h
    _fields_ = [("iteration", c_int64), ("objective", c_double), ("energy_term", c_double),
                ("target_term", c_double), ("regularization", c_double), ("energy", c_double),
                ("constraint", c_double), ("min_angle", c_double), ("alpha", c_double), ("step", c_double),
                ("evaluations", c_int64), ("newton_iterations", c_int64), ("seconds", c_double)]


cs_design_optimize_callback = CFUNCTYPE(c_bool, c_void_p, POINTER(cs_design_optimize_row))


class cs_design_optimize_def(Structure):  # design_optimize.h
    _fields_ = [("problem", cs_design_opt_def), ("optimizer", cs_opt_def), ("w_fairness", c_double),
                ("w_curvature", c_double), ("min_angle", c_bool), ("angle", cs_min_angle_def),
                ("fix_alpha", c_bool), ("hessian_products", c_bool), ("alpha_lower", c_double),
                ("alpha_upper", c_double), ("max_stress_fraction", c_double), ("stress_exponent", c_double),
                ("yield_stress", c_double), ("stress_materials", c_void_p), ("symmetry", c_void_p),
                ("on_iteration", cs_design_optimize_callback), ("ctx", c_void_p)]


class cs_opt_report(Structure):  # optimizer.h
    _fields_ = [("status", c_int), ("message", c_char * ERROR_MSG_LEN), ("iterations", c_int64),
                ("evaluations", c_int64), ("failed_evaluations", c_int64), ("f", c_double),
                ("max_violation", c_double), ("kkt", c_double), ("feasible", c_bool), ("seconds", c_double)]


class cs_design_opt_eval(Structure):  # design_opt.h
    _fields_ = [("objective", c_double), ("energy", c_double), ("energy_term", c_double),
                ("target_term", c_double), ("regularization", c_double), ("newton_iterations", c_int),
                ("predicted", c_bool)]


MIRRORED.update({c.__name__: c for c in (
    cs_target_def, cs_joint_potential, cs_design_opt_def, cs_opt_def, cs_min_angle_def, cs_design_optimize_row,
    cs_design_optimize_def, cs_opt_report, cs_design_opt_eval)})

for _name, _res, _args in [
    ("cs_trimesh_load", P, [c_char_p, P, E]),
    ("cs_trimesh_destroy", None, [POINTER(P)]),
    ("cs_trimesh_bbox", None, [P, D, D]),
    ("cs_target_def_default", cs_target_def, []),
    ("cs_target_create", P, [POINTER(cs_target_def), E]),
    ("cs_target_destroy", None, [POINTER(P)]),
    ("cs_target_joint_potential", cs_joint_potential, [P]),
    ("cs_design_file_boundary_node", c_bool, [P, c_int64]),
    ("cs_design_file_symmetry", P, [P]),
    ("cs_design_file_yield_stress", c_double, [P]),
    ("cs_design_optimize_def_default", cs_design_optimize_def, []),
    ("cs_design_optimizer_create", P, [P, D, P, c_double, POINTER(cs_joint_potential),
                                       POINTER(cs_design_optimize_def), E]),
    ("cs_design_optimizer_destroy", None, [POINTER(P)]),
    ("cs_design_optimizer_run", c_int, [P, POINTER(cs_opt_report), E]),
    ("cs_design_optimizer_best_q", D, [P]),
    ("cs_design_optimizer_best_alpha", c_double, [P]),
    ("cs_design_optimizer_settle", c_int, [P, POINTER(cs_design_opt_eval), E]),
    ("cs_design_optimizer_history", POINTER(cs_design_optimize_row), [P, I64]),
    ("cs_opt_status_name", c_char_p, [c_int]),
]:
    _proto(_name, _res, *_args)

# ---- Stable states (states.h, align.h) -----------------------------------------------------

cs_states_log = CFUNCTYPE(None, c_void_p, c_char_p)


class cs_states_def(Structure):  # states.h
    _fields_ = [("angle", c_double), ("steps", c_int), ("modes", c_int), ("amplitude", c_double),
                ("tolerance", c_double), ("path_angles", c_int), ("continuations", c_int), ("materials", c_void_p),
                ("log", cs_states_log), ("log_ctx", c_void_p)]


class cs_stable_state(Structure):  # states.h
    _fields_ = [("snapshot", c_void_p), ("q", POINTER(c_double)), ("joints", POINTER(c_double)),
                ("energy", c_double), ("max_von_mises", c_double), ("lowest_eigenvalue", c_double),
                ("origin", c_char * 96), ("signature", c_char * 64), ("index", c_int), ("found", c_int)]


STATES_MAX, STATES_NRUNS = 32, 3


class cs_states_work(Structure):  # states.h
    _fields_ = [("iterations", c_int64), ("factorizations", c_int64), ("seconds", c_double),
                ("seconds_factor", c_double), ("seconds_assembly", c_double), ("seconds_eigen", c_double)]


class cs_states_result(Structure):  # states.h
    _fields_ = [("nstates", c_int), ("states", cs_stable_state * STATES_MAX), ("nvars", c_int64),
                ("njoints", c_int64), ("steps", c_int), ("runs", POINTER(cs_deploy_step) * STATES_NRUNS),
                ("nrecords", c_int * STATES_NRUNS), ("run_status", c_int * STATES_NRUNS), ("diagonal", c_double),
                ("work", cs_states_work)]


MIRRORED.update({c.__name__: c for c in (cs_states_def, cs_stable_state, cs_states_work, cs_states_result)})

for _name, _res, _args in [
    ("cs_states_def_default", cs_states_def, []),
    ("cs_linkage_states", c_int, [P, POINTER(cs_states_def), POINTER(cs_states_result), E]),
    ("cs_states_result_free", None, [POINTER(cs_states_result)]),
    ("cs_linkage_snapshot_restore", None, [P, P]),
    ("cs_aligned_rms", c_double, [D, D, c_int64]),
]:
    _proto(_name, _res, *_args)

# ---- Loads, analysis, modes (linkage_loads.h, loads_format.h, analysis.h, linkage_modes.h) --

class cs_linkage_support(Structure):  # linkage_loads.h
    _fields_ = [("joint", c_int64), ("kind", c_int), ("normal", c_double * 3)]


class cs_linkage_loads(Structure):  # linkage_loads.h (read only: a load file's)
    _fields_ = [("gravity", c_double * 3), ("njoint", c_int64), ("joint", c_void_p), ("nvertex", c_int64),
                ("vertex", c_void_p), ("nrod", c_int64), ("rod", c_void_p), ("nsliding", c_int64),
                ("sliding", c_void_p), ("hold_torque", c_double)]


class cs_load_ramp_def(Structure):  # linkage_loads.h
    _fields_ = [("step", c_double), ("growth", c_double), ("lambda_max", c_double), ("max_steps", c_int),
                ("rel_tol", c_double), ("stress_limit", c_double), ("materials", c_void_p),
                ("fixed", POINTER(c_bool)), ("newton", cs_newton_def), ("verbose", c_bool)]


class cs_load_ramp_report(Structure):  # linkage_loads.h
    _fields_ = [("end", c_int), ("lambda_critical", c_double), ("lambda_stable", c_double),
                ("lowest_eigenvalue", c_double), ("max_stress", c_double), ("steps", c_int),
                ("newton_iterations", c_int), ("seconds", c_double)]


class cs_analysis_def(Structure):  # analysis.h
    _fields_ = [("loads", POINTER(cs_linkage_loads)), ("nsupports", c_int64),
                ("supports", POINTER(cs_linkage_support)), ("hold", c_int), ("materials", c_void_p),
                ("yield_stress", POINTER(c_double)), ("newton", cs_newton_def)]


class cs_analysis_result(Structure):  # analysis.h
    _fields_ = [("newton", cs_newton_report), ("solved", c_bool), ("default_supports", c_bool),
                ("supports", POINTER(cs_linkage_support)), ("nsupports", c_int64), ("fixed", POINTER(c_bool)),
                ("q0", POINTER(c_double)), ("ghost", POINTER(c_double)), ("deployed", c_void_p),
                ("energy", c_double), ("load_energy", c_double), ("vertex_displacement", POINTER(c_double)),
                ("joint_displacement", POINTER(c_double)), ("max_displacement", c_double),
                ("max_displacement_segment", c_int64), ("max_displacement_vertex", c_int64),
                ("max_joint_displacement", c_double), ("max_joint", c_int64), ("reactions", POINTER(c_double)),
                ("reaction_sum", c_double * 3), ("load_total", c_double * 3), ("vertex_stress", POINTER(c_double)),
                ("max_stress", c_double), ("deployed_max_stress", c_double), ("max_stress_segment", c_int64),
                ("max_stress_vertex", c_int64), ("max_stress_rod", c_int64),
                ("vertex_utilization", POINTER(c_double)), ("rod_utilization", POINTER(c_double)),
                ("nrods", c_int64), ("max_utilization", c_double), ("max_utilization_rod", c_int64),
                ("min_yield", c_double), ("every_yield", c_bool), ("hold_torque", c_double), ("nmodes", c_int),
                ("mode_hz", POINTER(c_double)), ("has_ramp", c_bool), ("ramp", cs_load_ramp_report)]


class cs_linkage_modes_def(Structure):  # linkage_modes.h
    _fields_ = [("metric", c_int), ("fixed", POINTER(c_bool)), ("eigen", cs_eigen_def)]


MIRRORED.update({c.__name__: c for c in (
    cs_linkage_support, cs_linkage_loads, cs_load_ramp_def, cs_load_ramp_report, cs_analysis_def, cs_analysis_result,
    cs_linkage_modes_def)})

B = POINTER(c_bool)
for _name, _res, _args in [
    ("cs_loads_file_load", P, [c_char_p, E]),
    ("cs_loads_file_parse", P, [c_char_p, c_char_p, E]),
    ("cs_loads_file_destroy", None, [POINTER(P)]),
    ("cs_loads_file_loads", POINTER(cs_linkage_loads), [P]),
    ("cs_loads_file_supports", POINTER(cs_linkage_support), [P, I64]),
    ("cs_loads_file_hold", c_int, [P]),
    ("cs_loads_file_check", c_int, [P, P, E]),
    ("cs_linkage_file_yield_stress", D, [P]),
    ("cs_analysis_def_default", cs_analysis_def, []),
    ("cs_linkage_analyze", c_int, [P, POINTER(cs_analysis_def), POINTER(cs_analysis_result), E]),
    ("cs_analysis_result_free", None, [POINTER(cs_analysis_result)]),
    ("cs_linkage_set_loads", c_int, [P, POINTER(cs_linkage_loads), E]),
    ("cs_linkage_set_load_factor", c_int, [P, c_double, E]),
    ("cs_load_ramp_def_default", cs_load_ramp_def, []),
    ("cs_linkage_load_ramp", c_int, [P, POINTER(cs_load_ramp_def), D, POINTER(cs_load_ramp_report), E]),
    ("cs_linkage_modes_def_default", cs_linkage_modes_def, []),
    ("cs_linkage_lowest_modes", c_int, [P, POINTER(cs_linkage_modes_def), c_int, D, D, c_void_p, E]),
    ("cs_linkage_fixed", B, [P]),
    ("cs_linkage_snapshot_create", P, [P, E]),
    ("cs_linkage_snapshot_destroy", None, [POINTER(P)]),
]:
    _proto(_name, _res, *_args)

# ---- Kit of parts (kit.h) ------------------------------------------------------------------

class cs_kit_element(Structure):  # kit.h
    _fields_ = [("kind", c_int), ("var", c_int64), ("rod", c_int64), ("joint", c_int64), ("segment", c_int64)]


class cs_kit_rational_def(Structure):  # kit.h
    _fields_ = [("corner_stiffness", c_double), ("newton", cs_newton_def)]


class cs_kit_projection_def(Structure):  # kit.h
    _fields_ = [("nparts", c_int64 * 3), ("weight", c_double), ("length_scale", c_double), ("seed", c_uint64),
                ("max_iterations", c_int), ("fixed_parts", c_bool)]


class cs_kit_reuse(Structure):  # kit.h
    _fields_ = [("ndesigns", c_int), ("pieces", c_int64), ("pairwise", D), ("mean", c_double), ("nsubsets", c_int),
                ("subset_mean", D)]


KIT_REUSE_SUBSET_DESIGNS = 12  # kit.h CS_KIT_REUSE_SUBSET_DESIGNS

MIRRORED.update({c.__name__: c for c in (cs_kit_element, cs_kit_rational_def, cs_kit_projection_def, cs_kit_reuse)})

for _name, _res, _args in [
    ("cs_kit_kind_size", c_int, [c_int]),
    ("cs_kit_rational_def_default", cs_kit_rational_def, []),
    ("cs_kit_rational_create", P, [POINTER(cs_linkage_def), POINTER(cs_kit_rational_def), E]),
    ("cs_kit_rational_destroy", None, [POINTER(P)]),
    ("cs_kit_rational_nvars", c_int64, [P]),
    ("cs_kit_rational_q0", D, [P]),
    ("cs_kit_rational_nelements", c_int64, [P]),
    ("cs_kit_rational_elements", POINTER(cs_kit_element), [P]),
    ("cs_kit_rational_fallbacks", c_int64, [P]),
    ("cs_kit_rational_linkage", P, [P]),
    ("cs_kit_rational_set", c_int, [P, D, E]),
    ("cs_kit_rational_rest_solve", c_int, [P, POINTER(cs_newton_report), E]),
    ("cs_kit_projection_def_default", cs_kit_projection_def, []),
    ("cs_kit_projection_create", P, [c_int64, c_int64, POINTER(cs_kit_element), POINTER(cs_kit_projection_def), E]),
    ("cs_kit_projection_destroy", None, [POINTER(P)]),
    ("cs_kit_projection_solve", c_int, [P, D, D, E]),
    ("cs_kit_projection_apply", None, [P, D, D]),
    ("cs_kit_projection_parts", D, [P, c_int]),
    ("cs_kit_projection_assignment", I64, [P]),
    ("cs_kit_projection_mirrored", POINTER(c_bool), [P]),
    ("cs_kit_projection_length_scale", c_double, [P]),
    ("cs_kit_projection_history", D, [P, I64]),
    ("cs_kit_reuse_compute", c_int, [P, POINTER(cs_kit_element), c_int64, c_int, I64, I64, POINTER(cs_kit_reuse), E]),
    ("cs_kit_reuse_free", None, [POINTER(cs_kit_reuse)]),
    ("cs_linkage_stiffness_volume", c_double, [P]),
    ("cs_relative_rms", c_double, [D, D, c_int64]),
]:
    _proto(_name, _res, *_args)

# ---- Planarization and inverse design (planarize.h, flatten.h) ----------------------------

class cs_planarize_def(Structure):  # planarize.h
    _fields_ = [("topology", c_int), ("rows", c_int64), ("cols", c_int64), ("shear_deg", c_double),
                ("w_len", c_double), ("w_alpha", c_double), ("w_eq", c_double), ("w_bnd", c_double),
                ("area_eps", c_double), ("props", cs_rod_edge_props)]


class cs_planarize_terms(Structure):  # planarize.h
    _fields_ = [("len", c_double), ("alpha", c_double), ("eq", c_double), ("bnd", c_double), ("total", c_double)]


class cs_planarize_metrics(Structure):  # planarize.h
    _fields_ = [("length_dev_max", c_double), ("length_dev_mean", c_double), ("force_max", c_double),
                ("force_mean", c_double), ("torque", c_double), ("flat_angle_min", c_double),
                ("flat_angle_max", c_double), ("deployed_angle_mean", c_double), ("min_constraint", c_double)]


class cs_angle_stats(Structure):  # design_family.h
    _fields_ = [("njoints", c_int64), ("min", c_double), ("max", c_double), ("range", c_double), ("mean", c_double),
                ("nbins", c_int64), ("hist", POINTER(c_int64)), ("angles", POINTER(c_double))]


cs_flatten_log = CFUNCTYPE(None, c_void_p, c_char_p)


class cs_flatten_def(Structure):  # flatten.h
    _fields_ = [("plan", cs_planarize_def), ("opt", cs_opt_def), ("young", c_double), ("poisson", c_double),
                ("density", c_double), ("width", c_double), ("thickness", c_double), ("control_points", c_int64),
                ("edges_per_segment", c_int64), ("name", c_char_p), ("log", cs_flatten_log), ("log_ctx", c_void_p),
                ("on_iteration", c_void_p), ("iteration_ctx", c_void_p)]


class cs_flatten_result(Structure):  # flatten.h
    _fields_ = [("stage", c_int), ("p", c_void_p), ("x", POINTER(c_double)), ("t0", cs_planarize_terms),
                ("t1", cs_planarize_terms), ("m0", cs_planarize_metrics), ("m1", cs_planarize_metrics),
                ("rep", cs_opt_report), ("layout", cs_layout), ("has_layout", c_bool), ("angles", cs_angle_stats),
                ("lengths_kept", c_bool), ("angles_inside", c_bool), ("verdict", c_char * 400)]


MIRRORED.update({c.__name__: c for c in (cs_planarize_def, cs_planarize_terms, cs_planarize_metrics, cs_angle_stats,
                                          cs_flatten_def, cs_flatten_result)})

for _name, _res, _args in [
    ("cs_flatten_def_default", cs_flatten_def, []),
    ("cs_flatten", c_int, [P, POINTER(cs_flatten_def), POINTER(cs_flatten_result), E]),
    ("cs_flatten_result_free", None, [POINTER(cs_flatten_result)]),
    ("cs_plan_topology_from_name", c_bool, [c_char_p, POINTER(c_int)]),
    ("cs_plan_topology_name", c_char_p, [c_int]),
    ("cs_opt_method_name", c_char_p, [c_int]),
    ("cs_planarize_njoints", c_int64, [P]),
    ("cs_planarize_ncurves", c_int64, [P]),
    ("cs_planarize_nedges", c_int64, [P]),
    ("cs_planarize_nquads", c_int64, [P]),
    ("cs_planarize_nvars", c_int64, [P]),
    ("cs_planarize_length_scale", c_double, [P]),
    ("cs_planarize_deployed", None, [P, D, D]),
]:
    _proto(_name, _res, *_args)

# ---- Cables (linkage_cables.h, cables_format.h, deploy.h) ----------------------------------

class cs_cable_end(Structure):  # linkage_cables.h
    _fields_ = [("kind", c_int), ("joint", c_int64), ("segment", c_int64), ("vertex", c_int64),
                ("point", c_double * 3)]


class cs_linkage_cable_def(Structure):  # linkage_cables.h
    _fields_ = [("from_", cs_cable_end), ("to", cs_cable_end), ("nvia", c_int64), ("via", POINTER(cs_cable_end)),
                ("stiffness", c_double), ("rest_length", c_double)]


MIRRORED.update({c.__name__: c for c in (cs_cable_end, cs_linkage_cable_def)})
# ctypes field names that differ from the C ones (a Python keyword)
C_FIELD_NAMES = {"from_": "from"}

for _name, _res, _args in [
    ("cs_linkage_set_cables", c_int, [P, c_int64, POINTER(cs_linkage_cable_def), E]),
    ("cs_linkage_ncables", c_int64, [P]),
    ("cs_linkage_cables_get", None, [P, c_int64, POINTER(cs_linkage_cable_def)]),
    ("cs_linkage_cable_shortening", c_double, [P]),
    ("cs_linkage_cable_rest_lengths", None, [P, D]),
    ("cs_linkage_cable_spans", None, [P, D, D]),
    ("cs_linkage_cable_tensions", None, [P, D, D]),
    ("cs_linkage_cable_shortening_force", c_double, [P, D]),
    ("cs_linkage_set_fixed", c_int, [P, c_int64, c_bool, E]),
    ("cs_linkage_file_shortening", c_double, [P]),
    ("cs_linkage_deploy_cables", c_int, [P, D, c_double, POINTER(cs_deploy_def), POINTER(cs_deploy_step), E]),
    ("cs_cables_file_load", P, [c_char_p, E]),
    ("cs_cables_file_parse", P, [c_char_p, c_char_p, E]),
    ("cs_cables_file_destroy", None, [POINTER(P)]),
    ("cs_cables_file_apply", c_int, [P, P, E]),
]:
    _proto(_name, _res, *_args)

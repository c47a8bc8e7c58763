"""The kit of parts (cshell/kit.h, docs/kit.md): designs rationalized into straight elements at rigid
corners, their elements projected together onto a few parts, each design rebuilt from its parts,
assembled and deployed beside its curved original, as `cshell kit` does."""
import math
from ctypes import byref, c_double, c_int64

import numpy as np

from . import _lib
from ._lib import lib
from .design import Design
from .linkage import Linkage, _LinkageFile

KINDS = ("linear", "end", "angular")
ELEMENT_DTYPE = np.dtype([("kind", "U7"), ("var", "i8"), ("rod", "i8"), ("joint", "i8"), ("segment", "i8"),
                          ("part", "i8"), ("mirrored", "?")])


class _Rational(_lib.Handle):
    def __init__(self, ptr):
        super().__init__(ptr, lib.cs_kit_rational_destroy)


class _Projection(_lib.Handle):
    def __init__(self, ptr):
        super().__init__(ptr, lib.cs_kit_projection_destroy)


class _KitLinkage(Linkage):
    """The linkage of a rationalized design (owned by its cs_kit_rational): a Linkage over the
    design's linkage file (materials, deployment settings) that frees nothing itself."""

    def __init__(self, file_handle, ptr, owner):
        self._file = file_handle
        self._owner = owner  # keeps the rationalization (which owns ptr) alive
        _lib.Handle.__init__(self, ptr, lambda p: None)
        self._saved = None
        self.rest_length_report = None
        self._joint_vars = np.array([lib.cs_linkage_joint_var(ptr, j) for j in range(self.njoints)], dtype=np.int64)

    def close(self):
        _lib.Handle.close(self)


class KitDesign:
    """One design of a Kit: .name, .elements (ELEMENT_DTYPE: kind, var (in this design's q̃),
    rod, joint, segment, part, mirrored), .q0 (its initial q̃: the curve's tangent corners), .q
    (q̃ from the parts), .fallbacks (corners placed by the compromise), and after the kit is
    built: .rest_energy (assembly, J), .rest_status, .linkage (the design rebuilt from its parts,
    deployed as its file says: a Linkage), .curved (the curved design deployed alike),
    .deployed_energy, .deviation (rms deployed joint distance over the diagonal), .status."""

    def __repr__(self):
        return "<cshell.KitDesign %s: %d elements, deviation %.3g %%>" % (self.name, len(self.elements),
                                                                          100 * self.deviation)


class Kit:
    """What cshell.kit built: .designs (KitDesign), .parts {"linear": (M, 2) m, "end": (E, 1) m,
    "angular": (K, 1) rad}, .counts (elements per part, per kind), .length_scale (m),
    .projection_energy, .history (P after each half-step), .status of the projection, .reuse (the
    parts' reuse across the designs, thesis Fig. 5.15, cs_kit_reuse_compute: "pieces" to make,
    "pairwise_jaccard" (n, n) Jaccard indices of the designs' sets of linear and end parts,
    "mean_jaccard" over the pairs, "subset_jaccard" {k: mean index over the subsets of k designs}
    for k >= 2, None beyond 12 designs), and .report: the figures as `cshell kit` writes kit.json."""

    def close(self):
        """Free the library objects now (also at garbage collection)."""
        for d in self.designs:
            for lk in (getattr(d, "linkage", None), getattr(d, "curved", None)):
                if lk is not None:
                    lk.close()
            d._lfile.close(), d._cfile.close()
            d._rational.close()
        self._projection.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def __repr__(self):
        return "<cshell.Kit %d designs, %s parts, projection energy %.4g>" % (
            len(self.designs), "/".join(str(len(self.parts[k])) for k in KINDS), self.projection_energy)


def kit(designs, linear_parts=8, end_parts=2, angular_parts=5, seed=1, corner_stiffness=1e3,
        projection_weight=1000):
    """A kit of parts for designs (Design objects or cshell.design/1 paths), as `cshell kit`
    without its optimization stages (projection_weight: w_c, as --projection-weight; it scales
    the reported projection energy, not the parts):
    each design rationalized (cs_kit_rational_create, corner_stiffness as --corner-stiffness),
    the elements of all projected together onto linear_parts, end_parts and angular_parts parts
    (cs_kit_projection_solve, k-means++ from seed), each design rebuilt from its parts, its
    assembly equilibrium solved and deployed as its file says beside the curved design. Returns
    a Kit; raises for invalid designs (the library's message, naming the design) or options."""
    nparts = [int(linear_parts), int(end_parts), int(angular_parts)]
    for name, n in zip(("linear_parts", "end_parts", "angular_parts"), nparts):
        if n < 1:
            raise _lib.InvalidError(_lib.ERR_INVALID, "kit: %s: %d is not >= 1" % (name, n))
    if not designs:
        raise _lib.InvalidError(_lib.ERR_INVALID, "kit: no designs")
    rd = lib.cs_kit_rational_def_default()
    rd.corner_stiffness = float(corner_stiffness)
    out = Kit()
    out.designs = []
    try:
        return _build(out, designs, nparts, seed, rd, projection_weight)
    except BaseException:
        if hasattr(out, "_projection"):
            out.close()
        else:
            for d in out.designs:
                d._rational.close()
                d._lfile.close(), d._cfile.close()
        raise


def _build(out, designs, nparts, seed, rd, projection_weight):
    nv = nel = 0
    for i, src in enumerate(designs):
        own = not isinstance(src, Design)
        design = Design.load(str(src)) if own else src
        d = KitDesign()
        d.name = str(src) if own else (design.name or "design%d" % (i + 1))
        d._lfile = _LinkageFile(_lib.make(lib.cs_design_file_linkage, design.ptr))
        d._cfile = _LinkageFile(_lib.make(lib.cs_design_file_linkage, design.ptr))  # the curved one's
        if own:
            design.close()
        err = _lib.cs_error()
        ptr = lib.cs_kit_rational_create(lib.cs_linkage_file_def(d._lfile.ptr), byref(rd), byref(err))
        if not ptr:
            d._lfile.close(), d._cfile.close()
            raise _lib.error_from(err).__class__(err.status, "%s: %s" % (d.name, err.message.decode()))
        d._rational = _Rational(ptr)
        out.designs.append(d)
        d._nvars = lib.cs_kit_rational_nvars(ptr)
        d._nel = lib.cs_kit_rational_nelements(ptr)
        d._var0, d._el0 = nv, nel
        nv, nel = nv + d._nvars, nel + d._nel
        d.q0 = _lib.array(lib.cs_kit_rational_q0(ptr), d._nvars)
        d.fallbacks = lib.cs_kit_rational_fallbacks(ptr)
    qt = np.concatenate([d.q0 for d in out.designs])
    els = (_lib.cs_kit_element * max(nel, 1))()
    for d in out.designs:
        e = lib.cs_kit_rational_elements(d._rational.ptr)
        for j in range(d._nel):
            els[d._el0 + j] = e[j]
            els[d._el0 + j].var += d._var0
    pd = lib.cs_kit_projection_def_default()
    for k in range(3):
        pd.nparts[k] = nparts[k]
    pd.seed = int(seed)
    pd.weight = float(projection_weight)
    out._projection = _Projection(_lib.make(lib.cs_kit_projection_create, nv, nel, els, byref(pd)))
    pr = out._projection.ptr
    P = c_double()
    out.status = _lib.status_name(_lib.call(lib.cs_kit_projection_solve, pr, _lib.dptr(qt), byref(P)))
    out.projection_energy = P.value
    qk = np.zeros(nv)
    lib.cs_kit_projection_apply(pr, _lib.dptr(qt), _lib.dptr(qk))
    out.length_scale = lib.cs_kit_projection_length_scale(pr)
    n = c_int64()
    h = lib.cs_kit_projection_history(pr, byref(n))
    out.history = _lib.array(h, n.value)
    assign = _lib.array(lib.cs_kit_projection_assignment(pr), nel, np.int64)
    mirrored = np.ctypeslib.as_array(lib.cs_kit_projection_mirrored(pr), shape=(nel,)).copy() if nel else np.zeros(0, bool)
    out.parts, out.counts = {}, {}
    for k, name in enumerate(KINDS):
        size = lib.cs_kit_kind_size(k)
        out.parts[name] = _lib.array(lib.cs_kit_projection_parts(pr, k), size * nparts[k]).reshape(nparts[k], size)
        out.counts[name] = np.array([sum(1 for j in range(nel) if els[j].kind == k and assign[j] == p)
                                     for p in range(nparts[k])], dtype=np.int64)
    out.reuse = _reuse(pr, els, nel, out.designs)
    for d in out.designs:
        rows = []
        for j in range(d._el0, d._el0 + d._nel):
            e = els[j]
            rows.append({"kind": KINDS[e.kind], "var": e.var - d._var0, "rod": e.rod, "joint": e.joint,
                         "segment": e.segment, "part": assign[j], "mirrored": bool(mirrored[j])})
        d.elements = _lib.table(rows, ELEMENT_DTYPE)
        d.q = qk[d._var0:d._var0 + d._nvars].copy()
        _realize(d)
    out.report = _report(out, nparts)
    return out


def _reuse(pr, els, nel, designs):
    """The parts' reuse across the designs (cs_kit_reuse_compute, as kit.json's "reuse")."""
    nd = len(designs)
    el0 = (c_int64 * nd)(*[d._el0 for d in designs])
    n = (c_int64 * nd)(*[d._nel for d in designs])
    r = _lib.cs_kit_reuse()
    _lib.call(lib.cs_kit_reuse_compute, pr, els, nel, nd, el0, n, byref(r))
    try:
        subsets = _lib.array(r.subset_mean, r.nsubsets)
        return {"pieces": int(r.pieces), "pairwise_jaccard": _lib.array(r.pairwise, nd * nd).reshape(nd, nd),
                "mean_jaccard": r.mean,
                "subset_jaccard": None if nd > _lib.KIT_REUSE_SUBSET_DESIGNS else
                {k + 2: float(v) for k, v in enumerate(subsets)}}
    finally:
        lib.cs_kit_reuse_free(byref(r))


def _realize(d):
    """Rebuild d from its parts, assemble, and deploy it and its curved original as the file says."""
    rptr = d._rational.ptr
    _lib.call(lib.cs_kit_rational_set, rptr, _lib.dptr(d.q))
    rep = _lib.cs_newton_report()
    d.rest_status = _lib.status_name(_lib.call(lib.cs_kit_rational_rest_solve, rptr, byref(rep)))
    d.rest_energy = rep.energy
    d.curved = Linkage(d._cfile)
    d.curved.deploy()  # as the file says: its angle or delta, steps and perturbation
    d.linkage = _KitLinkage(d._lfile, lib.cs_kit_rational_linkage(rptr), d._rational)
    dep = d.linkage.deploy()
    d.status = d.rest_status if dep.ok else dep.status
    d.deployed_energy = d.linkage.energy()["total"]
    a, b = d.curved.joint_positions, d.linkage.joint_positions
    d.deviation = lib.cs_relative_rms(_lib.dptr(np.ascontiguousarray(a.ravel())),
                                      _lib.dptr(np.ascontiguousarray(b.ravel())), len(a))
    d.stiffness_volume = lib.cs_linkage_stiffness_volume(d.linkage.ptr)


def _report(k, nparts):
    """kit.json's figures (parts in m and degrees with their counts, the reuse, per design its elements)."""
    rep = {"length_scale": k.length_scale, "projection_energy": k.projection_energy}
    for name in KINDS:
        unit = 180 / math.pi if name == "angular" else 1.0
        rep[name + ("_parts_deg" if name == "angular" else "_parts")] = [
            {"count": int(c), "values": [float(unit * v) for v in p]} for c, p in zip(k.counts[name], k.parts[name])]
    sub = k.reuse["subset_jaccard"]
    rep["reuse"] = {"pieces": k.reuse["pieces"], "pairwise_jaccard": k.reuse["pairwise_jaccard"].tolist(),
                    "mean_jaccard": k.reuse["mean_jaccard"],
                    "subset_jaccard": None if sub is None else [{"designs": s, "mean": m} for s, m in sub.items()]}
    rep["designs"] = [{"file": d.name, "rest_energy": d.rest_energy, "deployed_energy": d.deployed_energy,
                       "deviation": d.deviation,
                       "elements": [dict([("kind", str(e["kind"])), ("rod", int(e["rod"])),
                                          ("segment" if e["kind"] == "angular" else "joint",
                                           int(e["segment"] if e["kind"] == "angular" else e["joint"])),
                                          ("part", int(e["part"])), ("mirrored", bool(e["mirrored"]))])
                                    for e in d.elements]} for d in k.designs]
    return rep

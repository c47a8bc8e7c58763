/* cshell — rotationally symmetric designs: q = Q(z) from base nodes and base offsets, and the
 * detection of the copies of a symmetric layout (include/cshell/design.h; thesis §3.5 optimizes
 * symmetric designs through their reduced variables). */
#include <math.h>
#include <string.h>

#include "cshell/design.h"

struct cs_design_symmetry {
    int64_t nnodes, noffsets, nbase_nodes, nbase_offsets, ncopies;
    int64_t *node_base, *offset_base;
    int64_t *base_node, *base_offset; /* a design node / offset of every base (its first copy) */
    double *rot;  /* 4 per node: rotation matrix of its copy (row-major) */
    double centre[2];
};

cs_design_symmetry_def cs_design_symmetry_def_default(void)
{
    cs_design_symmetry_def s;
    memset(&s, 0, sizeof s);
    s.ncopies = 1;
    return s;
}

void cs_design_symmetry_destroy(cs_design_symmetry **sp)
{
    if (!sp || !*sp) return;
    cs_design_symmetry *s = *sp;
    cs_free(s->node_base), cs_free(s->offset_base), cs_free(s->base_node), cs_free(s->base_offset);
    cs_free(s->rot), cs_free(s);
    *sp = NULL;
}

static cs_status check_def(const cs_design *d, const cs_design_symmetry_def *def, cs_error *err)
{
    int64_t nn = cs_design_nnodes(d), no = cs_design_control_points(d) * cs_design_nsegments(d);
    if (def->ncopies < 1) return cs_error_set(err, CS_ERR_INVALID, "symmetry: ncopies %lld < 1", (long long)def->ncopies);
    if (!cs_all_finite(def->centre, 2)) return cs_error_set(err, CS_ERR_INVALID, "symmetry: centre not finite");
    if (def->nbase_nodes < 1 || def->nbase_offsets < 0 || !def->node_base || !def->node_copy ||
        (no > 0 && !def->offset_base))
        return cs_error_set(err, CS_ERR_INVALID, "symmetry: missing tables or sizes");
    for (int64_t j = 0; j < nn; ++j)
        if (def->node_base[j] < 0 || def->node_base[j] >= def->nbase_nodes || def->node_copy[j] < 0 ||
            def->node_copy[j] >= def->ncopies)
            return cs_error_set(err, CS_ERR_INVALID, "symmetry: node %lld: base %lld or copy %lld out of range",
                                (long long)j, (long long)def->node_base[j], (long long)def->node_copy[j]);
    for (int64_t o = 0; o < no; ++o)
        if (def->offset_base[o] < 0 || def->offset_base[o] >= def->nbase_offsets)
            return cs_error_set(err, CS_ERR_INVALID, "symmetry: offset %lld: base %lld out of range", (long long)o,
                                (long long)def->offset_base[o]);
    return CS_OK;
}

/* The first design node / offset of every base; a base with none is an error (its variables would
 * act on nothing). */
static cs_status find_representatives(cs_design_symmetry *s, cs_error *err)
{
    for (int64_t b = 0; b < s->nbase_nodes; ++b) s->base_node[b] = -1;
    for (int64_t b = 0; b < s->nbase_offsets; ++b) s->base_offset[b] = -1;
    for (int64_t j = s->nnodes - 1; j >= 0; --j) s->base_node[s->node_base[j]] = j;
    for (int64_t o = s->noffsets - 1; o >= 0; --o) s->base_offset[s->offset_base[o]] = o;
    for (int64_t b = 0; b < s->nbase_nodes; ++b)
        if (s->base_node[b] < 0) return cs_error_set(err, CS_ERR_INVALID, "symmetry: base node %lld has no copy", (long long)b);
    for (int64_t b = 0; b < s->nbase_offsets; ++b)
        if (s->base_offset[b] < 0)
            return cs_error_set(err, CS_ERR_INVALID, "symmetry: base offset %lld has no copy", (long long)b);
    return CS_OK;
}

cs_design_symmetry *cs_design_symmetry_create(const cs_design *d, const cs_design_symmetry_def *def, cs_error *err)
{
    if (!d || !def) return cs_error_set(err, CS_ERR_INVALID, "symmetry: NULL argument"), NULL;
    if (check_def(d, def, err) != CS_OK) return NULL;
    int64_t nn = cs_design_nnodes(d), no = cs_design_control_points(d) * cs_design_nsegments(d);
    cs_design_symmetry *s = cs_calloc(1, sizeof *s);
    if (!s) return cs_error_set(err, CS_ERR_NOMEM, "symmetry: out of memory"), NULL;
    s->nnodes = nn, s->noffsets = no, s->nbase_nodes = def->nbase_nodes, s->nbase_offsets = def->nbase_offsets;
    s->ncopies = def->ncopies, s->centre[0] = def->centre[0], s->centre[1] = def->centre[1];
    s->node_base = cs_malloc(sizeof(int64_t) * (size_t)nn);
    s->offset_base = cs_malloc(sizeof(int64_t) * (size_t)(no > 0 ? no : 1));
    s->base_node = cs_malloc(sizeof(int64_t) * (size_t)def->nbase_nodes);
    s->base_offset = cs_malloc(sizeof(int64_t) * (size_t)(def->nbase_offsets > 0 ? def->nbase_offsets : 1));
    s->rot = cs_malloc(sizeof(double) * 4 * (size_t)nn);
    if (!s->node_base || !s->offset_base || !s->base_node || !s->base_offset || !s->rot) {
        cs_design_symmetry_destroy(&s);
        return cs_error_set(err, CS_ERR_NOMEM, "symmetry: out of memory"), NULL;
    }
    memcpy(s->node_base, def->node_base, sizeof(int64_t) * (size_t)nn);
    if (no > 0) memcpy(s->offset_base, def->offset_base, sizeof(int64_t) * (size_t)no);
    for (int64_t j = 0; j < nn; ++j) {
        double a = 2 * CS_PI * (double)def->node_copy[j] / (double)def->ncopies;
        double *R = s->rot + 4 * j;
        R[0] = cos(a), R[1] = -sin(a), R[2] = sin(a), R[3] = cos(a);
    }
    if (find_representatives(s, err) != CS_OK) cs_design_symmetry_destroy(&s);
    return s;
}

int64_t cs_design_symmetry_nvars(const cs_design_symmetry *s) { return 2 * s->nbase_nodes + s->nbase_offsets; }
int64_t cs_design_symmetry_ncopies(const cs_design_symmetry *s) { return s->ncopies; }
int64_t cs_design_symmetry_nbase_nodes(const cs_design_symmetry *s) { return s->nbase_nodes; }

/* c_j = R_j (z_{base j} - centre) + centre; c⊥_o = z_{base o}. */
void cs_design_symmetry_jvp(const cs_design_symmetry *s, const double *dz, double *dq)
{
    for (int64_t j = 0; j < s->nnodes; ++j) {
        const double *R = s->rot + 4 * j, *b = dz + 2 * s->node_base[j];
        dq[2 * j] = R[0] * b[0] + R[1] * b[1], dq[2 * j + 1] = R[2] * b[0] + R[3] * b[1];
    }
    for (int64_t o = 0; o < s->noffsets; ++o) dq[2 * s->nnodes + o] = dz[2 * s->nbase_nodes + s->offset_base[o]];
}

void cs_design_symmetry_expand(const cs_design_symmetry *s, const double *z, double *q)
{
    for (int64_t j = 0; j < s->nnodes; ++j) {
        const double *R = s->rot + 4 * j, *b = z + 2 * s->node_base[j];
        double x = b[0] - s->centre[0], y = b[1] - s->centre[1];
        q[2 * j] = s->centre[0] + R[0] * x + R[1] * y, q[2 * j + 1] = s->centre[1] + R[2] * x + R[3] * y;
    }
    for (int64_t o = 0; o < s->noffsets; ++o) q[2 * s->nnodes + o] = z[2 * s->nbase_nodes + s->offset_base[o]];
}

void cs_design_symmetry_vjp(const cs_design_symmetry *s, const double *gq, double *gz)
{
    memset(gz, 0, sizeof(double) * (size_t)cs_design_symmetry_nvars(s));
    for (int64_t j = 0; j < s->nnodes; ++j) {
        const double *R = s->rot + 4 * j, *g = gq + 2 * j;
        double *b = gz + 2 * s->node_base[j];
        b[0] += R[0] * g[0] + R[2] * g[1], b[1] += R[1] * g[0] + R[3] * g[1];
    }
    for (int64_t o = 0; o < s->noffsets; ++o) gz[2 * s->nbase_nodes + s->offset_base[o]] += gq[2 * s->nnodes + o];
}

/* z_b = R_jᵀ (q_j − centre) + centre at the base's first node j; offsets from their first copy. */
void cs_design_symmetry_reduce(const cs_design_symmetry *s, const double *q, double *z)
{
    for (int64_t b = 0; b < s->nbase_nodes; ++b) {
        int64_t j = s->base_node[b];
        const double *R = s->rot + 4 * j;
        double x = q[2 * j] - s->centre[0], y = q[2 * j + 1] - s->centre[1];
        z[2 * b] = s->centre[0] + R[0] * x + R[2] * y, z[2 * b + 1] = s->centre[1] + R[1] * x + R[3] * y;
    }
    for (int64_t b = 0; b < s->nbase_offsets; ++b) z[2 * s->nbase_nodes + b] = q[2 * s->nnodes + s->base_offset[b]];
}

double cs_design_symmetry_project(const cs_design_symmetry *s, const double *q, double *z, double *qs)
{
    cs_design_symmetry_reduce(s, q, z);
    cs_design_symmetry_expand(s, z, qs);
    double off = 0;
    for (int64_t i = 0; i < 2 * s->nnodes + s->noffsets; ++i) off = fmax(off, fabs(qs[i] - q[i]));
    return off;
}

/* ---------------------------------------------------------------------------------- */
/* Detection */

/* The node at p within tol, or -1 (brute force: designs have hundreds of nodes, this runs once). */
static int64_t node_at(const cs_design *d, const double *q, const double p[2], double tol)
{
    for (int64_t j = 0; j < cs_design_nnodes(d); ++j)
        if (hypot(q[2 * j] - p[0], q[2 * j + 1] - p[1]) <= tol) return j;
    return -1;
}

/* The segment from node a to node b, or -1. */
static int64_t segment_between(const cs_design *d, int64_t a, int64_t b)
{
    for (int64_t s = 0; s < cs_design_nsegments(d); ++s) {
        int64_t c, sa, sb;
        cs_design_segment(d, s, &c, &sa, &sb);
        if (sa == a && sb == b) return s;
    }
    return -1;
}

/* Orbits of the nodes: node_base / node_copy from the images of every not yet assigned node. */
static cs_status node_orbits(const cs_design *d, const double *q, int64_t n, const double centre[2], double tol,
                             int64_t *node_base, int64_t *node_copy, int64_t *nbase, cs_error *err)
{
    int64_t nn = cs_design_nnodes(d);
    for (int64_t j = 0; j < nn; ++j) node_base[j] = -1;
    *nbase = 0;
    for (int64_t j = 0; j < nn; ++j) {
        if (node_base[j] >= 0) continue;
        double x = q[2 * j] - centre[0], y = q[2 * j + 1] - centre[1];
        if (hypot(x, y) <= tol)
            return cs_error_set(err, CS_ERR_INVALID, "symmetry: node %lld lies on the rotation centre (a node that "
                                "every rotation keeps is not supported)", (long long)j);
        for (int64_t c = 0; c < n; ++c) {
            double a = 2 * CS_PI * (double)c / (double)n, p[2] = {centre[0] + cos(a) * x - sin(a) * y,
                                                                  centre[1] + sin(a) * x + cos(a) * y};
            int64_t m = c == 0 ? j : node_at(d, q, p, tol);
            if (m < 0 || node_base[m] >= 0)
                return cs_error_set(err, CS_ERR_INVALID, "symmetry: node %lld turned by %.6g deg about (%.6g, %.6g) "
                                    "%s", (long long)j, 360.0 * (double)c / (double)n, centre[0], centre[1],
                                    m < 0 ? "lands on no node" : "lands on a node of another orbit");
            node_base[m] = *nbase, node_copy[m] = c;
        }
        ++*nbase;
    }
    return CS_OK;
}

/* Orbits of the segments (the image of segment a → b runs between the images of a and b, in the same
 * direction, so that its offsets copy) and of their offsets, which must agree within tol. */
static cs_status offset_orbits(const cs_design *d, const double *q, int64_t n, const int64_t *node_base,
                               const int64_t *node_copy, double tol, int64_t *offset_base, int64_t *nbase,
                               cs_error *err)
{
    int64_t ns = cs_design_nsegments(d), k = cs_design_control_points(d), nn = cs_design_nnodes(d);
    for (int64_t o = 0; o < k * ns; ++o) offset_base[o] = -1;
    *nbase = 0;
    for (int64_t s = 0; s < ns; ++s) {
        if (offset_base[k * s] >= 0 || k == 0) continue;
        int64_t c0, a, b;
        cs_design_segment(d, s, &c0, &a, &b);
        for (int64_t c = 0; c < n; ++c) {
            int64_t ia = -1, ib = -1; /* the copies c steps on from a and b */
            for (int64_t j = 0; j < nn; ++j) {
                if (node_base[j] == node_base[a] && node_copy[j] == (node_copy[a] + c) % n) ia = j;
                if (node_base[j] == node_base[b] && node_copy[j] == (node_copy[b] + c) % n) ib = j;
            }
            int64_t t = segment_between(d, ia, ib);
            if (t < 0 || (c > 0 && t == s))
                return cs_error_set(err, CS_ERR_INVALID, "symmetry: segment %lld (nodes %lld → %lld) turned by %.6g "
                                    "deg %s", (long long)s, (long long)a, (long long)b, 360.0 * (double)c / (double)n,
                                    segment_between(d, ib, ia) >= 0 ? "runs backwards along its image (offsets "
                                    "would change sign; not supported)" : "is no segment of the design");
            for (int64_t i = 0; i < k; ++i) {
                if (fabs(q[2 * nn + k * t + i] - q[2 * nn + k * s + i]) > tol)
                    return cs_error_set(err, CS_ERR_INVALID, "symmetry: offset %lld of segment %lld differs from "
                                        "that of its copy, segment %lld", (long long)i, (long long)t, (long long)s);
                offset_base[k * t + i] = *nbase + i;
            }
        }
        *nbase += k;
    }
    return CS_OK;
}

cs_design_symmetry *cs_design_symmetry_detect(const cs_design *d, const double *q, int64_t ncopies,
                                              const double centre[2], double tol, cs_error *err)
{
    if (!d || !q || !centre) return cs_error_set(err, CS_ERR_INVALID, "symmetry: NULL argument"), NULL;
    if (ncopies < 2 || ncopies > 1000 || !cs_all_finite(centre, 2) || !(tol > 0 && isfinite(tol)))
        return cs_error_set(err, CS_ERR_INVALID, "symmetry: rotations %lld must be in [2, 1000], centre and "
                            "tolerance finite (tolerance > 0)", (long long)ncopies), NULL;
    int64_t nn = cs_design_nnodes(d), no = cs_design_control_points(d) * cs_design_nsegments(d);
    int64_t *tab = cs_malloc(sizeof(int64_t) * (size_t)(2 * nn + no + 1));
    if (!tab) return cs_error_set(err, CS_ERR_NOMEM, "symmetry: out of memory"), NULL;
    cs_design_symmetry_def def = cs_design_symmetry_def_default();
    int64_t *node_base = tab, *node_copy = tab + nn, *offset_base = tab + 2 * nn;
    def.ncopies = ncopies, def.centre[0] = centre[0], def.centre[1] = centre[1];
    def.node_base = node_base, def.node_copy = node_copy, def.offset_base = offset_base;
    cs_design_symmetry *s = NULL;
    if (node_orbits(d, q, ncopies, centre, tol, node_base, node_copy, &def.nbase_nodes, err) == CS_OK &&
        offset_orbits(d, q, ncopies, node_base, node_copy, tol, offset_base, &def.nbase_offsets, err) == CS_OK)
        s = cs_design_symmetry_create(d, &def, err);
    cs_free(tab);
    return s;
}

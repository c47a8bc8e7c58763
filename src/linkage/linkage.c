/* Linkage topology, creation and state (see include/cshell/linkage.h).
 *
 * Creation: validate the definition, group segments into rods (runs of equal rod id, chained
 * through joints), attach segment ends to joints (exactly two rods per joint), colour the rod
 * graph (rods = vertices, joints = edges) in two families by breadth-first search (thesis §2.2,
 * Fig. 2.7), resample every rest centreline into N edges with joint edges centred on the joints,
 * build the segment rods, then the joints' source frames and the initial state. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "geom/graph.h"
#include "geom/vec3.h"
#include "linkage/linkage_internal.h"
#include "rod/rod_internal.h"

cs_linkage_def cs_linkage_def_default(void)
{
    cs_linkage_def d;
    memset(&d, 0, sizeof d);
    d.edges_per_segment = 10;
    d.pin_joint = -1;
    d.threads = 1;
    return d;
}

cs_linkage_segment_def cs_linkage_segment_def_default(void)
{
    cs_linkage_segment_def s;
    memset(&s, 0, sizeof s);
    s.joint_start = s.joint_end = -1;
    return s;
}

cs_status cs_linkage_set_threads(cs_linkage *lk, int threads, cs_error *err)
{
    if (!lk) return cs_error_set(err, CS_ERR_INVALID, "linkage threads: NULL linkage");
    if (threads < 1) return cs_error_set(err, CS_ERR_INVALID, "linkage threads must be at least 1 (got %d)", threads);
    lk->threads = threads;
    return CS_OK;
}

int cs_linkage_threads(const cs_linkage *lk) { return lk->threads; }

int64_t cs_linkage_njoints(const cs_linkage *lk) { return lk->nj; }
int64_t cs_linkage_nsegments(const cs_linkage *lk) { return lk->ns; }
int64_t cs_linkage_nrods(const cs_linkage *lk) { return lk->nrods; }
int64_t cs_linkage_nvars(const cs_linkage *lk) { return lk->nvars; }
int64_t cs_linkage_joint_var(const cs_linkage *lk, int64_t joint)
{
    CS_ASSERT(lk && joint >= 0 && joint < lk->nj);
    return CS_JV_N * joint;
}

void cs_linkage_joint_positions(const cs_linkage *lk, const double *q, double *p)
{
    CS_ASSERT(lk && q && p);
    for (int64_t j = 0; j < lk->nj; ++j) memcpy(p + 3 * j, q + cs_linkage_joint_var(lk, j) + CS_LINKAGE_P, sizeof(double) * 3);
}
const double *cs_linkage_state(const cs_linkage *lk) { return lk->q; }
const bool *cs_linkage_fixed(const cs_linkage *lk) { return lk->fixed; }
const cs_rod *cs_linkage_segment_rod(const cs_linkage *lk, int64_t seg)
{
    CS_ASSERT(lk && seg >= 0 && seg < lk->ns);
    return lk->segs[seg].rod;
}
const double *cs_linkage_segment_state(const cs_linkage *lk, int64_t seg)
{
    CS_ASSERT(lk && seg >= 0 && seg < lk->ns);
    return lk->segs[seg].xa;
}

int64_t cs_linkage_average_angle_index(const cs_linkage *lk)
{
    return lk->nact > 0 ? CS_JV_N * lk->act[lk->nact - 1] + CS_JV_ALPHA : -1;
}

void cs_linkage_segment(const cs_linkage *lk, int64_t seg, cs_linkage_segment_info *info)
{
    CS_ASSERT(lk && seg >= 0 && seg < lk->ns && info);
    const csi_lk_segment *s = &lk->segs[seg];
    info->joint_start = s->joint[0], info->joint_end = s->joint[1];
    info->rod = s->rod_index;
    info->family = lk->family[s->rod_index];
    info->var_offset = s->var0, info->nvars = s->nfree;
}

cs_status cs_linkage_set_fixed(cs_linkage *lk, int64_t var, bool fixed, cs_error *err)
{
    if (!lk || var < 0 || var >= lk->nvars)
        return cs_error_set(err, CS_ERR_INVALID, "linkage variable %lld is out of range", (long long)var);
    lk->fixed[var] = fixed;
    return CS_OK;
}

/* ---------------------------------------------------------------------------------- */
/* Destruction */

static void segment_free(csi_lk_segment *s)
{
    cs_rod_destroy(&s->rod);
    cs_free(s->map), cs_free(s->ctrl), cs_free(s->x), cs_free(s->g), cs_free(s->xa);
    cs_sparse_destroy(&s->hl);
    cs_free(s->pos), cs_free(s->zidx), cs_free(s->zloc), cs_free(s->pair), cs_free(s->prow), cs_free(s->dense);
    cs_free(s->rpos), cs_free(s->scnt), cs_free(s->spos), cs_free(s->scoef);
    cs_free(s->lidx), cs_free(s->lvar), cs_free(s->wl), cs_free(s->ml);
}

void cs_linkage_destroy(cs_linkage **lk)
{
    if (!lk || !*lk) return;
    cs_linkage *l = *lk;
    if (l->segs)
        for (int64_t s = 0; s < l->ns; ++s) segment_free(&l->segs[s]);
    cs_free(l->segs), cs_free(l->joints), cs_free(l->family), cs_free(l->q), cs_free(l->qp), cs_free(l->gp), cs_free(l->finite_q);
    cs_free(l->fixed), cs_free(l->act), cs_free(l->act_of_joint), cs_free(l->attract_target);
    cs_free(l->seg_len), cs_free(l->rest_ctrl), cs_free(l->offsets), cs_free(l->pot_x);
    cs_sparse_destroy(&l->pattern);
    csi_lk_retract_destroy(&l->retract);
    csi_lk_loads_destroy(&l->loads);
    csi_lk_cables_destroy(&l->cables);
    cs_free(l);
    *lk = NULL;
}

/* ---------------------------------------------------------------------------------- */
/* Validation of the definition */

static const double *segment_point(const cs_linkage_def *def, const cs_linkage_segment_def *s, int k)
{
    int64_t j = k == 0 ? s->joint_start : s->joint_end;
    return j >= 0 ? def->joint_positions + 3 * j : (k == 0 ? s->free_start : s->free_end);
}

static double polyline_length(const double *p, int64_t m)
{
    double L = 0;
    for (int64_t k = 0; k + 1 < m; ++k) {
        double d[3];
        v3_sub(p + 3 * (k + 1), p + 3 * k, d);
        L += v3_norm(d);
    }
    return L;
}

static cs_status validate_segment(const cs_linkage_def *def, int64_t i, cs_error *err)
{
    const cs_linkage_segment_def *s = &def->segments[i];
    for (int k = 0; k < 2; ++k) {
        int64_t j = k == 0 ? s->joint_start : s->joint_end;
        if (j < -1 || j >= def->njoints)
            return cs_error_set(err, CS_ERR_INVALID, "segment %lld: joint %lld is out of range (%lld joints)",
                                (long long)i, (long long)j, (long long)def->njoints);
        if (j < 0 && !cs_all_finite(k == 0 ? s->free_start : s->free_end, 3))
            return cs_error_set(err, CS_ERR_INVALID, "segment %lld: free end point contains NaN or Inf",
                                (long long)i);
    }
    if (s->joint_start < 0 && s->joint_end < 0)
        return cs_error_set(err, CS_ERR_INVALID, "segment %lld is not attached to any joint", (long long)i);
    if (s->joint_start >= 0 && s->joint_start == s->joint_end)
        return cs_error_set(err, CS_ERR_INVALID, "segment %lld starts and ends at joint %lld", (long long)i,
                            (long long)s->joint_start);
    const double *a = segment_point(def, s, 0), *b = segment_point(def, s, 1);
    double chord[3];
    v3_sub(b, a, chord);
    double c = v3_norm(chord);
    if (!(c > 0))
        return cs_error_set(err, CS_ERR_INVALID, "segment %lld has zero length (its end points coincide)",
                            (long long)i);

    if (s->npoints != 0) {
        if (s->npoints < 2 || !s->points)
            return cs_error_set(err, CS_ERR_INVALID, "segment %lld: rest polyline needs at least 2 points",
                                (long long)i);
        if (!cs_all_finite(s->points, 3 * (size_t)s->npoints))
            return cs_error_set(err, CS_ERR_INVALID, "segment %lld: rest polyline contains NaN or Inf",
                                (long long)i);
        double L = polyline_length(s->points, s->npoints), d0[3], d1[3];
        v3_sub(s->points, a, d0);
        v3_sub(s->points + 3 * (s->npoints - 1), b, d1);
        if (!(L > 0))
            return cs_error_set(err, CS_ERR_INVALID, "segment %lld has a zero-length rest polyline", (long long)i);
        if (v3_norm(d0) > 1e-6 * L || v3_norm(d1) > 1e-6 * L)
            return cs_error_set(err, CS_ERR_INVALID,
                                "segment %lld: rest polyline does not start and end at its end points",
                                (long long)i);
        for (int64_t k = 0; k + 1 < s->npoints; ++k) {
            double d[3];
            v3_sub(s->points + 3 * (k + 1), s->points + 3 * k, d);
            if (!(v3_norm(d) > 0))
                return cs_error_set(err, CS_ERR_INVALID,
                                    "segment %lld: rest polyline has a zero-length piece at point %lld",
                                    (long long)i, (long long)k);
        }
    }
    return CS_OK;
}

static cs_status validate_def(const cs_linkage_def *def, cs_error *err)
{
    if (!def) return cs_error_set(err, CS_ERR_INVALID, "linkage definition is NULL");
    if (def->njoints < 1 || !def->joint_positions)
        return cs_error_set(err, CS_ERR_INVALID, "linkage needs at least one joint with a position");
    if (def->nsegments < 1 || !def->segments)
        return cs_error_set(err, CS_ERR_INVALID, "linkage needs at least one segment");
    if (def->threads < 0)
        return cs_error_set(err, CS_ERR_INVALID, "linkage threads must be at least 1 (got %d)", def->threads);
    if (def->edges_per_segment < 5)
        return cs_error_set(err, CS_ERR_INVALID, "edges_per_segment must be at least 5 (got %lld)",
                            (long long)def->edges_per_segment);
    if (!cs_all_finite(def->joint_positions, 3 * (size_t)def->njoints))
        return cs_error_set(err, CS_ERR_INVALID, "joint positions contain NaN or Inf");
    if (def->joint_normals) {
        if (!cs_all_finite(def->joint_normals, 3 * (size_t)def->njoints))
            return cs_error_set(err, CS_ERR_INVALID, "joint normals contain NaN or Inf");
        for (int64_t j = 0; j < def->njoints; ++j)
            if (!(v3_norm(def->joint_normals + 3 * j) > 0))
                return cs_error_set(err, CS_ERR_INVALID, "joint %lld has a zero normal", (long long)j);
    }
    if (def->joint_offsets && !cs_all_finite(def->joint_offsets, 2 * (size_t)def->njoints))
        return cs_error_set(err, CS_ERR_INVALID, "joint offsets contain NaN or Inf");
    for (int64_t i = 0; i < def->nsegments; ++i)
        if (!(def->segments[i].extent_below >= 0 && def->segments[i].extent_above >= 0) ||
            !isfinite(def->segments[i].extent_below) || !isfinite(def->segments[i].extent_above))
            return cs_error_set(err, CS_ERR_INVALID, "segment %lld: section extents must be finite and >= 0",
                                (long long)i);
    if (def->rest != CS_LINKAGE_REST_FLAT && def->rest != CS_LINKAGE_REST_STRAIGHT)
        return cs_error_set(err, CS_ERR_INVALID, "unknown rest state %d", (int)def->rest);
    if (def->segment_rest_lengths) {
        if (def->rest != CS_LINKAGE_REST_STRAIGHT)
            return cs_error_set(err, CS_ERR_INVALID, "segment rest lengths need the straight rest state");
        for (int64_t i = 0; i < def->nsegments; ++i)
            if (!(isfinite(def->segment_rest_lengths[i]) && def->segment_rest_lengths[i] > 0))
                return cs_error_set(err, CS_ERR_INVALID, "segment %lld: rest length must be finite and > 0",
                                    (long long)i);
    }
    if (def->pin_joint < -1 || def->pin_joint >= def->njoints)
        return cs_error_set(err, CS_ERR_INVALID, "pin_joint %lld is out of range", (long long)def->pin_joint);
    if (def->average_angle && def->nactuated < 0)
        return cs_error_set(err, CS_ERR_INVALID, "nactuated must not be negative");
    if (def->average_angle && def->nactuated > 0) {
        if (!def->actuated) return cs_error_set(err, CS_ERR_INVALID, "actuated joint list is NULL");
        for (int64_t k = 0; k < def->nactuated; ++k)
            if (def->actuated[k] < 0 || def->actuated[k] >= def->njoints)
                return cs_error_set(err, CS_ERR_INVALID, "actuated joint %lld is out of range",
                                    (long long)def->actuated[k]);
    }
    for (int64_t i = 0; i < def->nsegments; ++i) {
        cs_status st = validate_segment(def, i, err);
        if (st != CS_OK) return st;
    }
    return CS_OK;
}

/* ---------------------------------------------------------------------------------- */
/* Topology: rods, joint incidence, families */

static int cmp_i64(const void *a, const void *b)
{
    int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

/* Rods are maximal runs of equal rod id; each id must form one run whose segments chain. */
static cs_status build_rods(cs_linkage *lk, const cs_linkage_def *def, cs_error *err)
{
    const cs_linkage_segment_def *sd = def->segments;
    int64_t *ids = cs_malloc(sizeof(int64_t) * (size_t)lk->ns);
    if (!ids) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    int64_t nr = 0;
    for (int64_t i = 0; i < lk->ns; ++i) {
        if (i == 0 || sd[i].rod != sd[i - 1].rod) ids[nr++] = sd[i].rod;
        else if (sd[i - 1].joint_end < 0 || sd[i - 1].joint_end != sd[i].joint_start) {
            cs_free(ids);
            return cs_error_set(err, CS_ERR_INVALID,
                                "segments %lld and %lld of rod %lld do not chain through a joint "
                                "(joint_end of one must be joint_start of the next)",
                                (long long)(i - 1), (long long)i, (long long)sd[i].rod);
        }
        lk->segs[i].rod_index = nr - 1;
    }
    qsort(ids, (size_t)nr, sizeof(int64_t), cmp_i64);
    for (int64_t r = 1; r < nr; ++r)
        if (ids[r] == ids[r - 1]) {
            int64_t id = ids[r];
            cs_free(ids);
            return cs_error_set(err, CS_ERR_INVALID, "segments of rod %lld are not consecutive", (long long)id);
        }
    cs_free(ids);
    lk->nrods = nr;
    return CS_OK;
}

/* Per joint: its (at most two) rods and, per rod, its segment ends (at most one arriving
 * and one leaving). */
typedef struct joint_incidence {
    int64_t rod[2];
    int nends[2];
    int64_t seg[2][2]; /* [rod slot][end] segment */
    int kind[2][2];    /* 0: the segment leaves the joint (its start), 1: arrives (its end) */
} joint_incidence;

static cs_status build_incidence(cs_linkage *lk, const cs_linkage_def *def, joint_incidence *inc,
                                 cs_error *err)
{
    for (int64_t j = 0; j < lk->nj; ++j) inc[j].rod[0] = inc[j].rod[1] = -1, inc[j].nends[0] = inc[j].nends[1] = 0;
    for (int64_t i = 0; i < lk->ns; ++i)
        for (int k = 0; k < 2; ++k) {
            int64_t j = k == 0 ? def->segments[i].joint_start : def->segments[i].joint_end;
            if (j < 0) continue;
            int64_t r = lk->segs[i].rod_index;
            joint_incidence *c = &inc[j];
            int slot = c->rod[0] == r ? 0 : (c->rod[1] == r ? 1 : -1);
            if (slot < 0) {
                if (c->rod[0] < 0) slot = 0;
                else if (c->rod[1] < 0) slot = 1;
                else
                    return cs_error_set(err, CS_ERR_INVALID,
                                        "joint %lld is shared by three rods (%lld, %lld, %lld); "
                                        "a joint joins exactly two rods",
                                        (long long)j, (long long)c->rod[0], (long long)c->rod[1], (long long)r);
                c->rod[slot] = r;
            }
            for (int e = 0; e < c->nends[slot]; ++e)
                if (c->kind[slot][e] == k)
                    return cs_error_set(err, CS_ERR_INVALID, "rod %lld passes through joint %lld twice",
                                        (long long)r, (long long)j);
            int e = c->nends[slot]++;
            c->seg[slot][e] = i, c->kind[slot][e] = k;
        }
    for (int64_t j = 0; j < lk->nj; ++j) {
        if (inc[j].rod[0] < 0)
            return cs_error_set(err, CS_ERR_INVALID, "joint %lld is not used by any segment", (long long)j);
        if (inc[j].rod[1] < 0)
            return cs_error_set(err, CS_ERR_INVALID, "joint %lld joins only rod %lld; a joint joins exactly two rods",
                                (long long)j, (long long)inc[j].rod[0]);
    }
    return CS_OK;
}

/* Append "j" to a message buffer, keeping it terminated. */
static void append_joint(char *buf, size_t cap, size_t *len, int64_t j, bool first)
{
    if (*len >= cap - 1) return;
    int w = snprintf(buf + *len, cap - *len, "%s%lld", first ? "" : ", ", (long long)j);
    if (w > 0) *len = (*len + (size_t)w < cap) ? *len + (size_t)w : cap - 1;
}

/* Two-colour the rod graph (rods adjacent through their joints, in joint order); on a conflict,
 * report the odd cycle (the two tree paths to the common ancestor plus the closing joint). */
static cs_status colour_rods(cs_linkage *lk, const joint_incidence *inc, cs_error *err)
{
    int64_t nr = lk->nrods, nj = lk->nj;
    int64_t *adj_start = cs_calloc((size_t)nr + 1, sizeof(int64_t)), *adj = cs_malloc(sizeof(int64_t) * 2 * (size_t)nj);
    int64_t *label = cs_malloc(sizeof(int64_t) * 2 * (size_t)nj), *fill = cs_malloc(sizeof(int64_t) * (size_t)nr);
    cs_status st = CS_OK;
    if (!adj_start || !adj || !label || !fill) {
        st = cs_error_set(err, CS_ERR_NOMEM, "out of memory");
        goto done;
    }
    for (int64_t j = 0; j < nj; ++j) ++adj_start[inc[j].rod[0] + 1], ++adj_start[inc[j].rod[1] + 1];
    for (int64_t r = 0; r < nr; ++r) adj_start[r + 1] += adj_start[r];
    memcpy(fill, adj_start, sizeof(int64_t) * (size_t)nr);
    for (int64_t j = 0; j < nj; ++j)
        for (int e = 0; e < 2; ++e) {
            int64_t k = fill[inc[j].rod[e]]++;
            adj[k] = inc[j].rod[1 - e], label[k] = j;
        }
    csi_graph_conflict c;
    st = csi_graph_two_colour(nr, adj_start, adj, label, lk->family, &c);
    if (st == CS_ERR_NOMEM) {
        cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    } else if (st != CS_OK) {
        char buf[256];
        size_t len = 0;
        for (int64_t k = 0; k < c.ncycle && k < CSI_GRAPH_CYCLE_MAX; ++k)
            append_joint(buf, sizeof buf, &len, c.cycle[k], k == 0);
        st = cs_error_set(err, CS_ERR_INVALID,
                          "rod connectivity is not bipartite: rods %lld and %lld at joint %lld "
                          "are in the same family; odd cycle through joints %s",
                          (long long)c.u, (long long)c.v, (long long)c.label, buf);
    }
done:
    cs_free(adj_start), cs_free(adj), cs_free(label), cs_free(fill);
    return st;
}

/* ---------------------------------------------------------------------------------- */
/* Rest shapes and segment rods */

/* Point at arc length s along a polyline (clamped to its ends). */
static void polyline_eval(const double *p, int64_t m, double s, double out[3])
{
    for (int64_t k = 0; k + 1 < m; ++k) {
        double d[3];
        v3_sub(p + 3 * (k + 1), p + 3 * k, d);
        double l = v3_norm(d);
        if (s <= l || k + 2 == m) {
            double f = fmin(fmax(s / l, 0.0), 1.0);
            v3_axpy(p + 3 * k, f, d, out);
            return;
        }
        s -= l;
    }
    v3_copy(p, out);
}

/* Rest centreline of a segment: its polyline with the exact end points. */
typedef struct rest_curve {
    double *p;
    int64_t m;
    double L;
} rest_curve;

/* Rest joint edge shared by all segments of one rod at one joint. */
typedef struct rest_joint_edge {
    double lo[3], hi[3]; /* vertices in rod direction, centred on the joint */
} rest_joint_edge;

static cs_status rest_curves(const cs_linkage_def *def, int64_t ns, rest_curve *rc, cs_error *err)
{
    for (int64_t i = 0; i < ns; ++i) {
        const cs_linkage_segment_def *sd = &def->segments[i];
        rc[i].m = sd->npoints ? sd->npoints : 2;
        rc[i].p = cs_malloc(sizeof(double) * 3 * (size_t)rc[i].m);
        if (!rc[i].p) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
        if (sd->npoints) memcpy(rc[i].p, sd->points, sizeof(double) * 3 * (size_t)rc[i].m);
        v3_copy(segment_point(def, sd, 0), rc[i].p);
        v3_copy(segment_point(def, sd, 1), rc[i].p + 3 * (rc[i].m - 1));
        rc[i].L = polyline_length(rc[i].p, rc[i].m);
    }
    return CS_OK;
}

static void joint_normal(const cs_linkage_def *def, int64_t j, double n[3]);

/* Stacking offset of slot s at joint j as a vector, o n. */
static void joint_offset_vector(const cs_linkage *lk, const cs_linkage_def *def, int64_t j, int s, double o[3])
{
    joint_normal(def, j, o);
    v3_scale(o, lk->offsets[2 * j + s], o);
}

/* Stacking offsets: given, or rod A on top of rod B with their section faces on the joint plane. */
static void build_offsets(cs_linkage *lk, const cs_linkage_def *def, const joint_incidence *inc)
{
    for (int64_t j = 0; j < lk->nj; ++j)
        for (int s = 0; s < 2; ++s) {
            double o = 0;
            for (int e = 0; e < inc[j].nends[s]; ++e) {
                const cs_linkage_segment_def *sd = &def->segments[inc[j].seg[s][e]];
                o = fmax(o, s == 0 ? sd->extent_below : sd->extent_above);
            }
            lk->offsets[2 * j + s] = def->joint_offsets ? def->joint_offsets[2 * j + s] : (s == 0 ? o : -o);
        }
}

/* A stacking offset may not exceed half the chord of a segment at its joint. */
static cs_status check_offsets(const cs_linkage *lk, const cs_linkage_def *def, cs_error *err)
{
    for (int64_t i = 0; i < lk->ns; ++i) {
        const cs_linkage_segment_def *sd = &def->segments[i];
        double c[3];
        v3_sub(segment_point(def, sd, 1), segment_point(def, sd, 0), c);
        for (int k = 0; k < 2; ++k) {
            int64_t j = k == 0 ? sd->joint_start : sd->joint_end;
            if (j >= 0 && fmax(fabs(lk->offsets[2 * j]), fabs(lk->offsets[2 * j + 1])) > 0.5 * v3_norm(c))
                return cs_error_set(err, CS_ERR_INVALID,
                                    "joint %lld: stacking offset exceeds half the length of segment %lld", (long long)j,
                                    (long long)i);
        }
    }
    return CS_OK;
}

/* Joint edges (thesis §3.3; docs/equations.md "Rest shapes"): the two segments of a
 * rod passing through a joint share one joint edge, whose length is the smaller of their
 * natural edge lengths (arc length shared evenly, a joint edge counting half on each side:
 * L/(N-1), or L/(N-1/2) with a free end); its vertices are the points at arc length ℓ/2 on
 * either side, shifted so that the edge is centred on the joint. A rod ending at a joint
 * mirrors its inner vertex through the joint. */
static void rest_joint_edges(const cs_linkage *lk, const cs_linkage_def *def, const joint_incidence *inc,
                             const rest_curve *rc, rest_joint_edge *je)
{
    int64_t N = lk->N;
    for (int64_t j = 0; j < lk->nj; ++j)
        for (int s = 0; s < 2; ++s) {
            const joint_incidence *c = &inc[j];
            double len = INFINITY;
            for (int e = 0; e < c->nends[s]; ++e) {
                const cs_linkage_segment_def *sd = &def->segments[c->seg[s][e]];
                int free_ends = (sd->joint_start < 0) + (sd->joint_end < 0);
                len = fmin(len, rc[c->seg[s][e]].L / ((double)N - 1.0 + 0.5 * free_ends));
            }
            rest_joint_edge *x = &je[2 * j + s];
            bool lo = false, hi = false;
            for (int e = 0; e < c->nends[s]; ++e) {
                const rest_curve *r = &rc[c->seg[s][e]];
                if (c->kind[s][e] == 0) polyline_eval(r->p, r->m, 0.5 * len, x->hi), hi = true;
                else polyline_eval(r->p, r->m, r->L - 0.5 * len, x->lo), lo = true;
            }
            const double *p = def->joint_positions + 3 * j;
            double o[3];
            joint_offset_vector(lk, def, j, s, o);
            for (int k = 0; k < 3; ++k) {
                if (!lo) x->lo[k] = 2 * p[k] - x->hi[k];
                if (!hi) x->hi[k] = 2 * p[k] - x->lo[k];
                double shift = p[k] + o[k] - 0.5 * (x->lo[k] + x->hi[k]);
                x->lo[k] += shift, x->hi[k] += shift;
            }
        }
}

/* Slot of segment i's rod at joint j. */
static int rod_slot(const cs_linkage *lk, const joint_incidence *inc, int64_t j, int64_t i)
{
    return inc[j].rod[0] == lk->segs[i].rod_index ? 0 : 1;
}

/* Rest vertices of segment i: joint edges at joint ends, the free end point otherwise, and the
 * remaining arc between them shared evenly by the inner vertices. */
static void sample_segment(const cs_linkage *lk, const cs_linkage_def *def, int64_t i, const joint_incidence *inc,
                           const rest_curve *rc, const rest_joint_edge *je, double *v)
{
    int64_t N = lk->N, ia = 0, ib = N;
    const rest_curve *r = &rc[i];
    double sa = 0, sb = r->L, off[2][3];
    /* Stacking offsets at the two ends (a free end moves with its segment's joint end). */
    for (int k = 0; k < 2; ++k) {
        int64_t j = lk->segs[i].joint[k];
        if (j >= 0) joint_offset_vector(lk, def, j, rod_slot(lk, inc, j, i), off[k]);
    }
    for (int k = 0; k < 2; ++k)
        if (lk->segs[i].joint[k] < 0) v3_copy(off[1 - k], off[k]);
    for (int k = 0; k < 2; ++k) {
        int64_t j = lk->segs[i].joint[k];
        if (j < 0) {
            double *out = v + (k == 0 ? 0 : 3 * N);
            v3_add(k == 0 ? r->p : r->p + 3 * (r->m - 1), off[k], out);
            continue;
        }
        const rest_joint_edge *x = &je[2 * j + rod_slot(lk, inc, j, i)];
        double d[3];
        v3_sub(x->hi, x->lo, d);
        double len = v3_norm(d);
        int64_t e = k == 0 ? 0 : N - 1;
        v3_copy(x->lo, v + 3 * e), v3_copy(x->hi, v + 3 * (e + 1));
        if (k == 0) ia = 1, sa = 0.5 * len;
        else ib = N - 1, sb = r->L - 0.5 * len;
    }
    for (int64_t k = ia + 1; k < ib; ++k) {
        double f = (double)(k - ia) / (double)(ib - ia), o[3];
        polyline_eval(r->p, r->m, sa + f * (sb - sa), v + 3 * k);
        for (int c = 0; c < 3; ++c) o[c] = (1 - f) * off[0][c] + f * off[1][c];
        v3_add(v + 3 * k, o, v + 3 * k);
    }
}

static void joint_normal(const cs_linkage_def *def, int64_t j, double n[3])
{
    if (def->joint_normals) v3_copy(def->joint_normals + 3 * j, n), v3_normalize(n);
    else v3_set(n, 0, 0, 1);
}

/* Component of n normal to unit t, normalized; false when n is (nearly) parallel to t. */
static bool project_normal(const double n[3], const double t[3], double out[3])
{
    v3_axpy(n, -v3_dot(n, t), t, out);
    return v3_normalize(out) > 1e-6;
}

/* Create segment i's rod from its rest vertices v: halve the joint edges shared by two
 * segments of one rod (docs/equations.md "Segments"), put d2 on the joint normals (with a
 * uniform rest twist taking the first joint's normal to the second's when both ends are joints). */
static cs_status build_segment_rod(cs_linkage *lk, const cs_linkage_def *def, int64_t i,
                                   const joint_incidence *inc, const double *v, cs_error *err)
{
    const cs_linkage_segment_def *sd = &def->segments[i];
    int64_t N = lk->N, nv = N + 1;
    double *tan = cs_malloc(sizeof(double) * 3 * (size_t)N), *twist = cs_calloc((size_t)N, sizeof(double));
    cs_rod_edge_props *props = cs_malloc(sizeof *props * (size_t)N);
    cs_status st = CS_OK;
    if (!tan || !twist || !props) {
        st = cs_error_set(err, CS_ERR_NOMEM, "out of memory building segment %lld", (long long)i);
        goto done;
    }
    bool at_joint[2] = {sd->joint_start >= 0, sd->joint_end >= 0};
    for (int64_t e = 0; e < N; ++e) {
        v3_sub(v + 3 * (e + 1), v + 3 * e, tan + 3 * e);
        if (!(v3_normalize(tan + 3 * e) > 0)) {
            st = cs_error_set(err, CS_ERR_INVALID, "segment %lld: resampled edge %lld has zero length",
                              (long long)i, (long long)e);
            goto done;
        }
        props[e] = sd->edge_props ? sd->edge_props[e] : sd->props;
    }
    for (int k = 0; k < 2; ++k) {
        int64_t j = lk->segs[i].joint[k];
        if (j >= 0 && inc[j].nends[rod_slot(lk, inc, j, i)] == 2) {
            cs_rod_edge_props *p = &props[k == 0 ? 0 : N - 1];
            p->EA *= 0.5, p->rhoA *= 0.5;
        }
    }
    double d2[3], n0[3], n1[3];
    bool have_d2 = false;
    if (at_joint[0]) {
        joint_normal(def, sd->joint_start, n0);
        if (!project_normal(n0, tan, d2)) {
            st = cs_error_set(err, CS_ERR_INVALID, "segment %lld leaves joint %lld along the joint normal",
                              (long long)i, (long long)sd->joint_start);
            goto done;
        }
        have_d2 = true;
    }
    if (at_joint[1]) {
        joint_normal(def, sd->joint_end, n1);
        double target[3];
        if (!project_normal(n1, tan + 3 * (N - 1), target)) {
            st = cs_error_set(err, CS_ERR_INVALID, "segment %lld reaches joint %lld along the joint normal",
                              (long long)i, (long long)sd->joint_end);
            goto done;
        }
        if (!have_d2) {
            /* Transport the end joint's normal back to the first edge. */
            v3_copy(target, d2);
            for (int64_t e = N - 1; e > 0; --e) v3_transport(tan + 3 * e, tan + 3 * (e - 1), d2, d2);
            have_d2 = true;
        } else {
            double u[3];
            v3_copy(d2, u);
            for (int64_t e = 1; e < N; ++e) v3_transport(tan + 3 * (e - 1), tan + 3 * e, u, u);
            double phi = v3_signed_angle(u, target, tan + 3 * (N - 1));
            for (int64_t k = 0; k + 2 < nv; ++k) twist[k] = phi / (double)(N - 1);
        }
    }
    cs_rod_def rd = cs_rod_def_default();
    rd.nv = nv, rd.rest_points = v, rd.props = props, rd.rest_twist = twist;
    rd.rest_d2 = have_d2 ? d2 : NULL;
    cs_error e2;
    lk->segs[i].rod = cs_rod_create(&rd, &e2);
    if (!lk->segs[i].rod) st = cs_error_set(err, e2.status, "segment %lld: %s", (long long)i, e2.message);
done:
    cs_free(tan), cs_free(twist), cs_free(props);
    return st;
}

/* Rest shapes of all segments and their rods. */
static cs_status build_segment_rods(cs_linkage *lk, const cs_linkage_def *def, const joint_incidence *inc,
                                    cs_error *err)
{
    rest_curve *rc = cs_calloc((size_t)lk->ns, sizeof *rc);
    rest_joint_edge *je = cs_malloc(sizeof *je * 2 * (size_t)lk->nj);
    double *v = cs_malloc(sizeof(double) * 3 * (size_t)(lk->N + 1));
    cs_status st = CS_OK;
    if (!rc || !je || !v) st = cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    if (st == CS_OK) st = rest_curves(def, lk->ns, rc, err);
    if (st == CS_OK) rest_joint_edges(lk, def, inc, rc, je);
    for (int64_t i = 0; i < lk->ns && st == CS_OK; ++i) lk->seg_len[i] = rc[i].L;
    for (int64_t i = 0; i < lk->ns && st == CS_OK; ++i) {
        sample_segment(lk, def, i, inc, rc, je, v);
        st = build_segment_rod(lk, def, i, inc, v, err);
    }
    if (rc)
        for (int64_t i = 0; i < lk->ns; ++i) cs_free(rc[i].p);
    cs_free(rc), cs_free(je), cs_free(v);
    return st;
}

/* Straight rest state: the joint edge of each rod at each joint is controlled by the segment with
 * the shortest natural joint edge L/(N − 1 + ½ f) (the choice made here once, from the layout, so
 * that the map from segment lengths to rest lengths stays linear), then the rest lengths follow
 * from the given or natural segment lengths. */
static cs_status build_straight_rest(cs_linkage *lk, const cs_linkage_def *def, const joint_incidence *inc,
                                     cs_error *err)
{
    lk->rest = def->rest;
    for (int64_t j = 0; j < lk->nj; ++j)
        for (int s = 0; s < 2; ++s) {
            double best = INFINITY;
            for (int e = 0; e < inc[j].nends[s]; ++e) {
                int64_t c = inc[j].seg[s][e];
                int f = (lk->segs[c].joint[0] < 0) + (lk->segs[c].joint[1] < 0);
                double l = lk->seg_len[c] / ((double)lk->N - 1.0 + 0.5 * f);
                if (l < best) best = l, lk->rest_ctrl[2 * j + s] = c;
            }
        }
    if (def->rest != CS_LINKAGE_REST_STRAIGHT) return CS_OK;
    if (def->segment_rest_lengths)
        memcpy(lk->seg_len, def->segment_rest_lengths, sizeof(double) * (size_t)lk->ns);
    return csi_lk_set_straight_rest(lk, lk->seg_len, err);
}

/* Rod-direction tangent of a segment's rest joint edge at end k. */
static void rest_joint_tangent(const cs_rod *rod, int k, double t[3])
{
    int64_t e = k == 0 ? 0 : cs_rod_nedges(rod) - 1;
    v3_sub(rod->rest_points + 3 * (e + 1), rod->rest_points + 3 * e, t);
    v3_normalize(t);
}

/* Source frames and initial variables of every joint; orientation of every segment end.
 * t_A follows rod A's direction; rod B's tangent is flipped (σ = -1) when needed so that the
 * opening angle α from t_A to t_B about n lies in (0, π) at every joint. */
static cs_status build_joints(cs_linkage *lk, const cs_linkage_def *def, const joint_incidence *inc,
                              double *q, cs_error *err)
{
    for (int64_t j = 0; j < lk->nj; ++j) {
        const joint_incidence *c = &inc[j];
        double n[3], d[2][3], len[2];
        joint_normal(def, j, n);
        for (int s = 0; s < 2; ++s) {
            double sum[3] = {0, 0, 0};
            len[s] = 0;
            for (int e = 0; e < c->nends[s]; ++e) {
                const cs_rod *rod = lk->segs[c->seg[s][e]].rod;
                double t[3];
                rest_joint_tangent(rod, c->kind[s][e], t);
                v3_add(sum, t, sum);
                len[s] += cs_rod_rest_lengths(rod)[c->kind[s][e] == 0 ? 0 : cs_rod_nedges(rod) - 1];
            }
            len[s] /= c->nends[s];
            if (!project_normal(sum, n, d[s]))
                return cs_error_set(err, CS_ERR_INVALID, "joint %lld: rod %lld runs along the joint normal",
                                    (long long)j, (long long)c->rod[s]);
        }
        double alpha = v3_signed_angle(d[0], d[1], n), sigma_b = 1;
        if (alpha <= 0) alpha += CS_PI, sigma_b = -1;
        if (!(fabs(sin(alpha)) > 1e-9))
            return cs_error_set(err, CS_ERR_INVALID, "joint %lld: rods %lld and %lld are parallel", (long long)j,
                                (long long)c->rod[0], (long long)c->rod[1]);
        csi_joint *jt = &lk->joints[j];
        v3_copy(n, jt->src_n);
        v3_rotate(n, 0.5 * alpha, d[0], jt->src_t);
        double *v = q + CS_JV_N * j;
        v3_copy(def->joint_positions + 3 * j, v + CS_JV_P);
        v3_set(v + CS_JV_OMEGA, 0, 0, 0);
        v[CS_JV_ALPHA] = alpha, v[CS_JV_LEN] = len[0], v[CS_JV_LEN + 1] = len[1];
        for (int s = 0; s < 2; ++s)
            for (int e = 0; e < c->nends[s]; ++e) {
                csi_lk_segment *sg = &lk->segs[c->seg[s][e]];
                int k = c->kind[s][e];
                csi_joint_end *je = &sg->end[k];
                je->joint = j, je->slot = s, je->sigma = s == 0 ? 1.0 : sigma_b;
                je->edge = k == 0 ? 0 : cs_rod_nedges(sg->rod) - 1;
                je->theta_ref = 0;
                je->offset = lk->offsets[2 * j + s];
            }
    }
    return CS_OK;
}

/* Variable layout of each segment: the rod variables no joint controls, vertices then θ. */
static cs_status build_layout(cs_linkage *lk, double *q, cs_error *err)
{
    int64_t off = CS_JV_N * lk->nj;
    for (int64_t i = 0; i < lk->ns; ++i) {
        csi_lk_segment *s = &lk->segs[i];
        s->nx = cs_rod_nvars(s->rod);
        s->map = cs_malloc(sizeof(int64_t) * (size_t)s->nx);
        s->ctrl = cs_malloc((size_t)s->nx);
        s->x = cs_malloc(sizeof(double) * (size_t)s->nx);
        s->g = cs_malloc(sizeof(double) * (size_t)s->nx);
        s->xa = cs_malloc(sizeof(double) * (size_t)s->nx);
        if (!s->map || !s->ctrl || !s->x || !s->g || !s->xa)
            return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
        memset(s->ctrl, -1, (size_t)s->nx);
        for (int k = 0; k < 2; ++k) {
            if (s->joint[k] < 0) continue;
            int64_t idx[CS_JOINT_END_NX];
            csi_joint_end_indices(&s->end[k], s->rod, idx);
            for (int r = 0; r < CS_JOINT_END_NX; ++r) s->ctrl[idx[r]] = (int8_t)(CS_JOINT_END_NX * k + r);
        }
        s->var0 = off;
        for (int64_t a = 0; a < s->nx; ++a) s->map[a] = s->ctrl[a] < 0 ? off++ : -1;
        s->nfree = off - s->var0;
        cs_rod_rest_state(s->rod, s->x);
        for (int64_t a = 0; a < s->nx; ++a)
            if (s->map[a] >= 0) q[s->map[a]] = s->x[a];
    }
    lk->nvars = off;
    return CS_OK;
}

/* Actuated joints and the fixed mask. */
static cs_status build_actuation(cs_linkage *lk, const cs_linkage_def *def, cs_error *err)
{
    lk->act_of_joint = cs_malloc(sizeof(int64_t) * (size_t)lk->nj);
    lk->fixed = cs_calloc((size_t)lk->nvars, sizeof(bool));
    if (!lk->act_of_joint || !lk->fixed) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    for (int64_t j = 0; j < lk->nj; ++j) lk->act_of_joint[j] = -1;
    if (def->average_angle) {
        lk->nact = def->nactuated > 0 ? def->nactuated : lk->nj;
        lk->act = cs_malloc(sizeof(int64_t) * (size_t)lk->nact);
        if (!lk->act) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
        for (int64_t k = 0; k < lk->nact; ++k) {
            int64_t j = def->nactuated > 0 ? def->actuated[k] : k;
            if (lk->act_of_joint[j] >= 0)
                return cs_error_set(err, CS_ERR_INVALID, "joint %lld is listed twice as actuated", (long long)j);
            lk->act[k] = j, lk->act_of_joint[j] = k;
        }
        lk->fixed[cs_linkage_average_angle_index(lk)] = true;
    }
    if (def->pin_joint >= 0)
        for (int c = 0; c < 6; ++c) lk->fixed[CS_JV_N * def->pin_joint + c] = true;
    return CS_OK;
}

cs_linkage *cs_linkage_create(const cs_linkage_def *def, cs_error *err)
{
    if (validate_def(def, err) != CS_OK) return NULL;
    cs_linkage *lk = cs_calloc(1, sizeof *lk);
    if (!lk) {
        cs_error_set(err, CS_ERR_NOMEM, "out of memory creating a linkage");
        return NULL;
    }
    lk->nj = def->njoints, lk->ns = def->nsegments, lk->N = def->edges_per_segment;
    lk->threads = def->threads > 0 ? def->threads : 1;
    lk->joints = cs_calloc((size_t)lk->nj, sizeof(csi_joint));
    lk->segs = cs_calloc((size_t)lk->ns, sizeof(csi_lk_segment));
    joint_incidence *inc = cs_malloc(sizeof *inc * (size_t)lk->nj);
    double *q = NULL;
    cs_status st = CS_OK;
    if (!lk->joints || !lk->segs || !inc) {
        st = cs_error_set(err, CS_ERR_NOMEM, "out of memory creating a linkage");
        goto fail;
    }
    for (int64_t i = 0; i < lk->ns; ++i)
        lk->segs[i].joint[0] = def->segments[i].joint_start, lk->segs[i].joint[1] = def->segments[i].joint_end;
    if ((st = build_rods(lk, def, err)) != CS_OK) goto fail;
    lk->family = cs_malloc(sizeof(int) * (size_t)lk->nrods);
    if (!lk->family) {
        st = cs_error_set(err, CS_ERR_NOMEM, "out of memory");
        goto fail;
    }
    if ((st = build_incidence(lk, def, inc, err)) != CS_OK) goto fail;
    if ((st = colour_rods(lk, inc, err)) != CS_OK) goto fail;
    /* Slot A of every joint is the family-0 rod. */
    for (int64_t j = 0; j < lk->nj; ++j)
        if (lk->family[inc[j].rod[0]] != 0) {
            joint_incidence t = inc[j];
            for (int s = 0; s < 2; ++s) {
                inc[j].rod[s] = t.rod[1 - s], inc[j].nends[s] = t.nends[1 - s];
                memcpy(inc[j].seg[s], t.seg[1 - s], sizeof t.seg[0]);
                memcpy(inc[j].kind[s], t.kind[1 - s], sizeof t.kind[0]);
            }
        }
    lk->seg_len = cs_malloc(sizeof(double) * (size_t)lk->ns);
    lk->rest_ctrl = cs_malloc(sizeof(int64_t) * 2 * (size_t)lk->nj);
    lk->offsets = cs_malloc(sizeof(double) * 2 * (size_t)lk->nj);
    if (!lk->seg_len || !lk->rest_ctrl || !lk->offsets) {
        st = cs_error_set(err, CS_ERR_NOMEM, "out of memory creating a linkage");
        goto fail;
    }
    build_offsets(lk, def, inc);
    if ((st = check_offsets(lk, def, err)) != CS_OK) goto fail;
    if ((st = build_segment_rods(lk, def, inc, err)) != CS_OK) goto fail;
    /* Upper bound of the variable count, for the initial state. */
    int64_t cap = CS_JV_N * lk->nj;
    for (int64_t i = 0; i < lk->ns; ++i) cap += cs_rod_nvars(lk->segs[i].rod);
    q = cs_calloc((size_t)cap, sizeof(double));
    if (!q) {
        st = cs_error_set(err, CS_ERR_NOMEM, "out of memory");
        goto fail;
    }
    if ((st = build_joints(lk, def, inc, q, err)) != CS_OK) goto fail;
    /* After the joints: the initial joint-edge lengths are the layout's, and the straight rest map
     * needs every segment end's slot. */
    if ((st = build_straight_rest(lk, def, inc, err)) != CS_OK) goto fail;
    if ((st = build_layout(lk, q, err)) != CS_OK) goto fail;
    if ((st = build_actuation(lk, def, err)) != CS_OK) goto fail;
    lk->q = cs_malloc(sizeof(double) * (size_t)lk->nvars);
    lk->qp = cs_malloc(sizeof(double) * (size_t)lk->nvars);
    lk->gp = cs_malloc(sizeof(double) * (size_t)lk->nvars);
    lk->finite_q = cs_malloc(sizeof(double) * (size_t)lk->nvars);
    if (!lk->q || !lk->qp || !lk->gp || !lk->finite_q) {
        st = cs_error_set(err, CS_ERR_NOMEM, "out of memory");
        goto fail;
    }
    if ((st = csi_lk_build_pattern(lk, err)) != CS_OK) goto fail;
    if (!(lk->retract = csi_lk_retract_create(lk, err))) {
        st = err ? err->status : CS_ERR_NOMEM;
        goto fail;
    }
    csi_lk_from_plain(lk, q, lk->q);
    memcpy(q, lk->q, sizeof(double) * (size_t)lk->nvars);
    if ((st = cs_linkage_set_state(lk, q, err)) != CS_OK) goto fail;
    cs_free(q), cs_free(inc);
    return lk;
fail:
    cs_free(q), cs_free(inc);
    cs_linkage_destroy(&lk);
    (void)st;
    return NULL;
}

/* ---------------------------------------------------------------------------------- */
/* State */

bool csi_lk_place(const cs_linkage *lk, const double *qp, int64_t s, double *x)
{
    const csi_lk_segment *sg = &lk->segs[s];
    for (int64_t a = 0; a < sg->nx; ++a)
        if (sg->map[a] >= 0) x[a] = qp[sg->map[a]];
    for (int k = 0; k < 2; ++k) {
        if (sg->joint[k] < 0) continue;
        int64_t j = sg->joint[k];
        if (!csi_joint_end_place(&lk->joints[j], qp + CS_JV_N * j, &sg->end[k], sg->rod, x)) return false;
    }
    return true;
}

bool cs_linkage_rod_state(cs_linkage *lk, const double *q, int64_t seg, double *x)
{
    csi_lk_to_plain(lk, q, lk->qp);
    return csi_lk_place(lk, lk->qp, seg, x);
}

cs_status cs_linkage_set_state(cs_linkage *lk, double *q, cs_error *err)
{
    if (!lk || !q) return cs_error_set(err, CS_ERR_INVALID, "linkage state is NULL");
    /* the degenerate-geometry check evaluates the rod energies unless the last finite
     * cs_linkage_energy was at exactly this q (Newton accepts only such points) */
    bool check_energy = !(lk->finite_known && memcmp(lk->finite_q, q, sizeof(double) * (size_t)lk->nvars) == 0);
    if (!cs_all_finite(q, (size_t)lk->nvars))
        return cs_error_set(err, CS_ERR_INVALID, "linkage state contains NaN or Inf");
    csi_lk_to_plain(lk, q, lk->qp);
    /* Check every segment before touching any frame, so a failure leaves the linkage as it was. */
    for (int64_t s = 0; s < lk->ns; ++s)
        if (!csi_lk_place(lk, lk->qp, s, lk->segs[s].x) ||
            (check_energy && !isfinite(cs_rod_energy(lk->segs[s].rod, lk->segs[s].x, NULL))))
            return cs_error_set(err, CS_ERR_INVALID, "segment %lld: degenerate geometry (zero-length or "
                                "reversed edge, or the rod folds back)", (long long)s);
    for (int64_t j = 0; j < lk->nj; ++j) {
        csi_joint_fold(&lk->joints[j], lk->qp + CS_JV_N * j);
        v3_set(q + CS_JV_N * j + CS_JV_OMEGA, 0, 0, 0);
    }
    for (int64_t s = 0; s < lk->ns; ++s) {
        csi_lk_segment *sg = &lk->segs[s];
        cs_error e2;
        if (cs_rod_update_frames(sg->rod, sg->x, &e2) != CS_OK)
            return cs_error_set(err, e2.status, "segment %lld: %s", (long long)s, e2.message);
        memcpy(sg->xa, sg->x, sizeof(double) * (size_t)sg->nx);
        for (int k = 0; k < 2; ++k)
            if (sg->joint[k] >= 0) sg->end[k].theta_ref = sg->x[cs_rod_theta_index(sg->rod, sg->end[k].edge)];
    }
    memcpy(lk->q, q, sizeof(double) * (size_t)lk->nvars);
    return CS_OK;
}

/* Snapshot layout: q | per joint src_t, src_n | per segment xa, src_t, src_a, ref_twist, theta_ref[2]. */
int64_t csi_lk_snapshot_size(const cs_linkage *lk)
{
    int64_t n = lk->nvars + 6 * lk->nj + csi_lk_cables_snapshot_size(lk);
    for (int64_t s = 0; s < lk->ns; ++s) {
        const cs_rod *r = lk->segs[s].rod;
        n += lk->segs[s].nx + 6 * r->ne + r->ni + 2;
    }
    return n;
}

/* Copy len doubles between a linkage field and the buffer, in the direction of save. */
static void snap_copy(double *field, double *buf, int64_t *at, int64_t len, bool save)
{
    if (save) memcpy(buf + *at, field, sizeof(double) * (size_t)len);
    else memcpy(field, buf + *at, sizeof(double) * (size_t)len);
    *at += len;
}

static void snapshot(cs_linkage *lk, double *buf, bool save)
{
    int64_t at = 0;
    snap_copy(lk->q, buf, &at, lk->nvars, save);
    for (int64_t j = 0; j < lk->nj; ++j) {
        snap_copy(lk->joints[j].src_t, buf, &at, 3, save);
        snap_copy(lk->joints[j].src_n, buf, &at, 3, save);
    }
    for (int64_t s = 0; s < lk->ns; ++s) {
        csi_lk_segment *sg = &lk->segs[s];
        cs_rod *r = sg->rod;
        snap_copy(sg->xa, buf, &at, sg->nx, save);
        snap_copy(r->src_t, buf, &at, 3 * r->ne, save);
        snap_copy(r->src_a, buf, &at, 3 * r->ne, save);
        snap_copy(r->ref_twist, buf, &at, r->ni, save);
        snap_copy(&sg->end[0].theta_ref, buf, &at, 1, save);
        snap_copy(&sg->end[1].theta_ref, buf, &at, 1, save);
    }
    double *cs = csi_lk_cables_shortening_slot(lk); /* the cables' actuation (cshell/linkage_cables.h) */
    if (cs) snap_copy(cs, buf, &at, 1, save);
}

void csi_lk_snapshot_save(const cs_linkage *lk, double *buf) { snapshot((cs_linkage *)lk, buf, true); }

void csi_lk_snapshot_restore(cs_linkage *lk, const double *buf, double *q)
{
    snapshot(lk, (double *)buf, false);
    lk->finite_known = false;
    memcpy(q, lk->q, sizeof(double) * (size_t)lk->nvars);
}

/* The rotation vector ω of the rotation R (row-major 3 x 3): R = exp([ω]×). */
static void rotation_log(const double R[9], double w[3])
{
    double c = fmin(fmax(0.5 * (R[0] + R[4] + R[8] - 1.0), -1.0), 1.0), th = acos(c), s = sin(th);
    double k = th < 1e-6 ? 0.5 * (1.0 + th * th / 6.0) : 0.5 * th / s; /* th / (2 sin th) */
    v3_set(w, k * (R[7] - R[5]), k * (R[2] - R[6]), k * (R[3] - R[1]));
}

/* v = J_l(ω)⁻¹ w, the inverse left Jacobian of SO(3): R(ω + ε v) = R(ε w) R(ω) to first order. */
static void rotation_jl_inverse(const double om[3], const double w[3], double v[3])
{
    double th = v3_norm(om), a[3], b[3];
    double k = th < 1e-4 ? 1.0 / 12.0 + th * th / 720.0 : 1.0 / (th * th) - (1.0 + cos(th)) / (2.0 * th * sin(th));
    v3_cross(om, w, a);
    v3_cross(om, a, b);
    for (int i = 0; i < 3; ++i) v[i] = w[i] - 0.5 * a[i] + k * b[i];
}

void csi_lk_chart_rebase(cs_linkage *lk, const double *buf0, const double *q1, const double *dq1, double *q1c,
                         double *dq1c)
{
    int64_t n = lk->nvars, at = n;
    memcpy(q1c, q1, sizeof(double) * (size_t)n);
    memcpy(dq1c, dq1, sizeof(double) * (size_t)n);
    /* joints: R(ω) maps the old source frame (t0, n0, t0 × n0) onto the current one, and a rotation
     * rate w of the current frame is J_l(ω)⁻¹ w in ω */
    for (int64_t j = 0; j < lk->nj; ++j, at += 6) {
        const double *t0 = buf0 + at, *n0 = buf0 + at + 3, *t1 = lk->joints[j].src_t, *n1 = lk->joints[j].src_n;
        double b0[3], b1[3], R[9], *om = q1c + CS_JV_N * j + CS_JV_OMEGA;
        v3_cross(t0, n0, b0);
        v3_cross(t1, n1, b1);
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c) R[3 * r + c] = t1[r] * t0[c] + n1[r] * n0[c] + b1[r] * b0[c];
        rotation_log(R, om);
        rotation_jl_inverse(om, dq1 + CS_JV_N * j + CS_JV_OMEGA, dq1c + CS_JV_N * j + CS_JV_OMEGA);
    }
    /* free material angles: θ relative to the old source's reference director transported to the
     * edge is θ + φ, φ the angle from it to the current one about the tangent t; as t moves by
     * δt the old transport turns by −(s0 × t)·δt / (1 + s0 · t) about t (the spherical excess of
     * the triangle s0, t, t + δt; Bergou et al. 2010 §4), the current one (source t) not at all */
    csi_lk_to_plain(lk, q1, lk->qp);
    csi_lk_to_plain(lk, dq1, lk->gp);
    for (int64_t s = 0; s < lk->ns; ++s) {
        csi_lk_segment *sg = &lk->segs[s];
        const cs_rod *r = sg->rod;
        const double *src_t0 = buf0 + at + sg->nx, *src_a0 = src_t0 + 3 * r->ne;
        at += sg->nx + 6 * r->ne + r->ni + 2;
        csi_lk_push_forward(lk, sg, lk->gp, sg->g);
        for (int64_t e = 0; e < r->ne; ++e) {
            int64_t it = cs_rod_theta_index(r, e), iq = sg->map[it];
            csi_rod_frame f;
            if (iq < 0 || !csi_rod_edge_frame(r, sg->xa, e, &f)) continue;
            const double *s0 = src_t0 + 3 * e;
            double a0[3], c[3], de[3];
            v3_transport(s0, f.t, src_a0 + 3 * e, a0);
            v3_axpy(a0, -v3_dot(a0, f.t), f.t, a0);
            v3_normalize(a0);
            q1c[iq] += v3_signed_angle(a0, f.a, f.t);
            int64_t h = csi_rod_edge_head(r, e);
            for (int k = 0; k < 3; ++k) de[k] = sg->g[3 * h + k] - sg->g[3 * e + k];
            v3_cross(s0, f.t, c);
            dq1c[iq] += v3_dot(c, de) / (f.l * (1.0 + v3_dot(s0, f.t)));
        }
    }
}

struct cs_linkage_snapshot {
    int64_t size, nvars;
    double *buf;
};

cs_linkage_snapshot *cs_linkage_snapshot_create(const cs_linkage *lk, cs_error *err)
{
    cs_linkage_snapshot *s = cs_calloc(1, sizeof *s);
    if (s) s->size = csi_lk_snapshot_size(lk), s->nvars = lk->nvars, s->buf = cs_malloc(sizeof(double) * (size_t)s->size);
    if (!s || !s->buf) {
        cs_linkage_snapshot_destroy(&s);
        cs_error_set(err, CS_ERR_NOMEM, "out of memory for a linkage snapshot");
        return NULL;
    }
    csi_lk_snapshot_save(lk, s->buf);
    return s;
}

void cs_linkage_snapshot_save(cs_linkage_snapshot *snap, const cs_linkage *lk)
{
    CS_ASSERT(snap && lk && snap->size == csi_lk_snapshot_size(lk));
    csi_lk_snapshot_save(lk, snap->buf);
}

void cs_linkage_snapshot_restore(const cs_linkage_snapshot *snap, cs_linkage *lk)
{
    CS_ASSERT(snap && lk && snap->size == csi_lk_snapshot_size(lk));
    csi_lk_snapshot_restore(lk, snap->buf, lk->q);
}

const double *cs_linkage_snapshot_data(const cs_linkage_snapshot *snap, int64_t *size)
{
    CS_ASSERT(snap && size);
    *size = snap->size;
    return snap->buf;
}

cs_status cs_linkage_snapshot_set_data(cs_linkage_snapshot *snap, const double *data, int64_t size, cs_error *err)
{
    CS_ASSERT(snap);
    if (!data || size != snap->size)
        return cs_error_set(err, CS_ERR_INVALID, "linkage snapshot: %lld numbers given, this linkage saves %lld",
                            (long long)size, (long long)snap->size);
    if (!cs_all_finite(data, (size_t)size))
        return cs_error_set(err, CS_ERR_INVALID, "linkage snapshot: non-finite saved state");
    memcpy(snap->buf, data, sizeof(double) * (size_t)size);
    return CS_OK;
}

void cs_linkage_snapshot_destroy(cs_linkage_snapshot **snap)
{
    if (!snap || !*snap) return;
    cs_free((*snap)->buf);
    cs_free(*snap);
    *snap = NULL;
}

void cs_linkage_joint_offsets(const cs_linkage *lk, int64_t joint, double offsets[2])
{
    CS_ASSERT(lk && joint >= 0 && joint < lk->nj);
    offsets[0] = lk->offsets[2 * joint], offsets[1] = lk->offsets[2 * joint + 1];
}

void cs_linkage_joint_frame(const cs_linkage *lk, const double *q, int64_t joint, double t_a[3], double t_b[3],
                            double n[3])
{
    double v[CS_JV_N], t[2][3];
    memcpy(v, q + CS_JV_N * joint, sizeof v);
    int64_t i[3];
    double c[3];
    int m = csi_lk_expand(lk, CS_JV_N * joint + CS_JV_ALPHA, i, c);
    v[CS_JV_ALPHA] = 0;
    for (int r = 0; r < m; ++r) v[CS_JV_ALPHA] += c[r] * q[i[r]];
    csi_joint_frame(&lk->joints[joint], v, t, n);
    v3_copy(t[0], t_a), v3_copy(t[1], t_b);
}

void cs_linkage_opening_angles(const cs_linkage *lk, const double *q, double *alpha)
{
    for (int64_t j = 0; j < lk->nj; ++j) {
        int64_t i[3];
        double c[3];
        int m = csi_lk_expand(lk, CS_JV_N * j + CS_JV_ALPHA, i, c);
        alpha[j] = 0;
        for (int r = 0; r < m; ++r) alpha[j] += c[r] * q[i[r]];
    }
}

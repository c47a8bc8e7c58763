/* cshell — topology edits of layouts (thesis §4.6: long segments dropped, joints removed,
 * valence-1 joints pruned iteratively) and the opening-angle distribution (thesis §4.4). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "design/planar_map.h"

/* Control polyline of segment s (nodes a, b): a, the k control points, b → pts (k + 2 points). */
static void segment_polyline(const cs_layout *L, int64_t a, int64_t b, int64_t s, double *pts)
{
    const int64_t k = L->control_points;
    const double *pa = L->xy + 2 * a, *pb = L->xy + 2 * b;
    double e[2] = {pb[0] - pa[0], pb[1] - pa[1]}, len = hypot(e[0], e[1]);
    double n[2] = {len > 0 ? -e[1] / len : 0, len > 0 ? e[0] / len : 0};
    pts[0] = pa[0], pts[1] = pa[1];
    for (int64_t i = 1; i <= k; ++i) {
        double f = (double)i / (double)(k + 1), o = L->offsets[k * s + i - 1];
        pts[2 * i] = pa[0] + f * e[0] + o * n[0], pts[2 * i + 1] = pa[1] + f * e[1] + o * n[1];
    }
    pts[2 * (k + 1)] = pb[0], pts[2 * (k + 1) + 1] = pb[1];
}

/* Rebuild L keeping the segments with keep[s] (curve-major order) after pruning valence-1
 * nodes iteratively and merging nodes left inside one curve. */
static cs_status rebuild(cs_layout *L, bool *keep, cs_error *err)
{
    const int64_t nn = L->nnodes, ns = cs_layout_nsegments(L), k = L->control_points;
    int64_t *deg = cs_calloc((size_t)nn, sizeof(int64_t)), *segc = cs_malloc(sizeof(int64_t) * (size_t)(ns + 1));
    int64_t *renum = cs_malloc(sizeof(int64_t) * (size_t)nn);
    if (!deg || !segc || !renum) return cs_free(deg), cs_free(segc), cs_free(renum), cs_error_set(err, CS_ERR_NOMEM, "topology: out of memory");
#define SEG_A(s) L->curve_nodes[(s) + segc[s]]
#define SEG_B(s) L->curve_nodes[(s) + segc[s] + 1]
    for (int64_t c = 0; c < L->ncurves; ++c)
        for (int64_t s = L->curve_start[c] - c; s < L->curve_start[c + 1] - c - 1; ++s) segc[s] = c;
    for (bool changed = true; changed;) {
        changed = false;
        memset(deg, 0, sizeof(int64_t) * (size_t)nn);
        for (int64_t s = 0; s < ns; ++s)
            if (keep[s]) ++deg[SEG_A(s)], ++deg[SEG_B(s)];
        for (int64_t s = 0; s < ns; ++s)
            if (keep[s] && (deg[SEG_A(s)] == 1 || deg[SEG_B(s)] == 1)) keep[s] = false, changed = true;
    }
    memset(deg, 0, sizeof(int64_t) * (size_t)nn);
    for (int64_t s = 0; s < ns; ++s)
        if (keep[s]) ++deg[SEG_A(s)], ++deg[SEG_B(s)];
    /* a node of degree 2 inside a run of one curve is merged away (it is on no other curve) */
    cs_layout N;
    int64_t nkept = 0;
    for (int64_t s = 0; s < ns; ++s) nkept += keep[s];
    int64_t maxpts = nkept * (k + 1) + 1;
    double *poly = cs_malloc(sizeof(double) * 2 * (size_t)maxpts), *segpts = cs_malloc(sizeof(double) * 2 * (size_t)(k + 2));
    if (!poly || !segpts || !csi_layout_alloc(&N, nn, nkept, 2 * nkept, k, 0)) {
        cs_free(deg), cs_free(segc), cs_free(renum), cs_free(poly), cs_free(segpts);
        return cs_error_set(err, CS_ERR_NOMEM, "topology: out of memory");
    }
    int64_t nc = 0, p = 0, nseg = 0;
    for (int64_t c = 0; c < L->ncurves; ++c) {
        int64_t s0 = L->curve_start[c] - c, n = L->curve_start[c + 1] - c - 1 - s0, r0 = 0;
        /* a closed curve is walked from a cut: after a removed segment (what is left of it is one
         * open run), or when whole from a node on another curve (one not merged away) */
        if (csi_layout_curve_closed(L, c)) {
            bool whole = true;
            for (int64_t t = 0; t < n && whole; ++t)
                if (!keep[s0 + t]) whole = false, r0 = t;
            for (int64_t t = 0; t < n && whole; ++t)
                if (deg[SEG_A(s0 + t)] != 2) {
                    r0 = t;
                    break;
                }
        }
#define SEG_AT(t) (s0 + (r0 + (t)) % n)
        for (int64_t t = 0; t < n;) {
            if (!keep[SEG_AT(t)]) { ++t; continue; }
            N.curve_start[nc] = p, N.family[nc] = L->family[c];
            N.curve_nodes[p++] = SEG_A(SEG_AT(t));
            while (t < n && keep[SEG_AT(t)]) { /* one output segment: merge through degree-2 nodes */
                int64_t npl = 0, s = SEG_AT(t);
                for (;;) {
                    s = SEG_AT(t);
                    segment_polyline(L, SEG_A(s), SEG_B(s), s, segpts);
                    memcpy(poly + 2 * npl, segpts + (npl ? 2 : 0), sizeof(double) * 2 * (size_t)(k + (npl ? 1 : 2)));
                    npl += npl ? k + 1 : k + 2;
                    int64_t b = SEG_B(s);
                    ++t;
                    if (!(deg[b] == 2 && t < n && keep[SEG_AT(t)])) break;
                }
                N.curve_nodes[p++] = SEG_B(s);
                csi_layout_fit_offsets(npl, poly, k, N.offsets + k * nseg);
                if (npl == k + 2) memcpy(N.offsets + k * nseg, L->offsets + k * s, sizeof(double) * (size_t)k);
                ++nseg;
            }
            ++nc;
        }
#undef SEG_AT
    }
    N.curve_start[nc] = p, N.ncurves = nc;
    /* renumber the nodes still on a curve */
    for (int64_t v = 0; v < nn; ++v) renum[v] = -1;
    for (int64_t i = 0; i < p; ++i) renum[N.curve_nodes[i]] = 0;
    int64_t nv = 0;
    for (int64_t v = 0; v < nn; ++v)
        if (renum[v] == 0) {
            renum[v] = nv;
            N.xy[2 * nv] = L->xy[2 * v], N.xy[2 * nv + 1] = L->xy[2 * v + 1];
            ++nv;
        }
    for (int64_t i = 0; i < p; ++i) N.curve_nodes[i] = renum[N.curve_nodes[i]];
    N.nnodes = nv;
    csi_layout_finish(&N);
    cs_free(deg), cs_free(segc), cs_free(renum), cs_free(poly), cs_free(segpts);
#undef SEG_A
#undef SEG_B
    cs_layout_free(L);
    *L = N;
    if (nv == 0) return cs_error_set(err, CS_ERR_INVALID, "topology: the edit removed every segment");
    return CS_OK;
}

cs_status cs_layout_drop_long(cs_layout *L, double max_length, cs_error *err)
{
    if (!L || !(max_length > 0)) return cs_error_set(err, CS_ERR_INVALID, "topology: needs a layout and max_length > 0");
    int64_t ns = cs_layout_nsegments(L);
    bool *keep = cs_malloc(sizeof(bool) * (size_t)(ns + 1));
    if (!keep) return cs_error_set(err, CS_ERR_NOMEM, "topology: out of memory");
    for (int64_t c = 0; c < L->ncurves; ++c)
        for (int64_t i = L->curve_start[c]; i + 1 < L->curve_start[c + 1]; ++i) {
            const double *a = L->xy + 2 * L->curve_nodes[i], *b = L->xy + 2 * L->curve_nodes[i + 1];
            keep[i - c] = hypot(b[0] - a[0], b[1] - a[1]) <= max_length;
        }
    cs_status st = rebuild(L, keep, err);
    cs_free(keep);
    return st;
}

cs_status cs_layout_remove_nodes(cs_layout *L, int64_t n, const int64_t *nodes, cs_error *err)
{
    if (!L || (n > 0 && !nodes)) return cs_error_set(err, CS_ERR_INVALID, "topology: NULL argument");
    for (int64_t i = 0; i < n; ++i)
        if (nodes[i] < 0 || nodes[i] >= L->nnodes)
            return cs_error_set(err, CS_ERR_INVALID, "topology: node %lld out of range", (long long)nodes[i]);
    int64_t ns = cs_layout_nsegments(L);
    bool *keep = cs_malloc(sizeof(bool) * (size_t)(ns + 1)), *gone = cs_calloc((size_t)L->nnodes, sizeof(bool));
    if (!keep || !gone) return cs_free(keep), cs_free(gone), cs_error_set(err, CS_ERR_NOMEM, "topology: out of memory");
    for (int64_t i = 0; i < n; ++i) gone[nodes[i]] = true;
    for (int64_t c = 0; c < L->ncurves; ++c)
        for (int64_t i = L->curve_start[c]; i + 1 < L->curve_start[c + 1]; ++i)
            keep[i - c] = !gone[L->curve_nodes[i]] && !gone[L->curve_nodes[i + 1]];
    cs_status st = rebuild(L, keep, err);
    cs_free(keep), cs_free(gone);
    return st;
}

/* ---------------------------------------------------------------------------------- */

void cs_angle_stats_free(cs_angle_stats *s)
{
    if (!s) return;
    cs_free(s->hist), cs_free(s->angles);
    memset(s, 0, sizeof *s);
}

cs_status cs_layout_opening_angles(const cs_layout *L, const cs_design_def *opt, int64_t nbins, cs_angle_stats *out,
                                   cs_error *err)
{
    cs_error scratch; /* err may be NULL: a failed creator below reports its status in it */
    if (!err) err = &scratch;
    if (!L || !out || nbins < 1) return cs_error_set(err, CS_ERR_INVALID, "angles: needs a layout, an output and nbins >= 1");
    memset(out, 0, sizeof *out);
    cs_design_def dd = cs_layout_design_def(L, opt);
    if (!opt) dd.oversample = 8; /* fine sampling: the one-sided differences below are O(h²) */
    cs_design *d = cs_design_create(&dd, err);
    if (!d) return err ? err->status : CS_ERR_INVALID;
    int64_t nq = cs_design_nvars(d), ns = cs_design_nsamples(d), np = cs_design_segment_npoints(d);
    int64_t nj = cs_design_njoints(d);
    double *q = cs_malloc(sizeof(double) * (size_t)nq), *P = cs_malloc(sizeof(double) * (size_t)ns);
    double *tan_ = cs_calloc(4 * (size_t)L->nnodes, sizeof(double)); /* two tangents per node, first curve first */
    int *cnt = cs_calloc((size_t)L->nnodes, sizeof(int));
    out->hist = cs_calloc((size_t)nbins, sizeof(int64_t)), out->angles = cs_malloc(sizeof(double) * (size_t)(nj + 1));
    cs_status st = (!q || !P || !tan_ || !cnt || !out->hist || !out->angles) ? cs_error_set(err, CS_ERR_NOMEM, "angles: out of memory") : CS_OK;
    if (st == CS_OK) cs_layout_q(L, q), st = cs_design_sample(d, q, P, NULL, err);
    for (int64_t c = 0; c < L->ncurves && st == CS_OK; ++c) {
        int64_t n0 = L->curve_start[c], n1 = L->curve_start[c + 1];
        if (csi_layout_curve_closed(L, c)) --n1; /* its first node once (the tangent leaving it) */
        for (int64_t i = n0; i < n1; ++i) {
            int64_t v = L->curve_nodes[i];
            /* one-sided second-order difference on the sampled rest polyline */
            double t[2];
            if (i + 1 < n1) {
                const double *S = P + 2 * np * (i - c);
                for (int r = 0; r < 2; ++r) t[r] = -3 * S[r] + 4 * S[2 + r] - S[4 + r];
            } else {
                const double *S = P + 2 * np * (i - c - 1) + 2 * (np - 3);
                for (int r = 0; r < 2; ++r) t[r] = S[r] - 4 * S[2 + r] + 3 * S[4 + r];
            }
            if (cnt[v] < 2) tan_[4 * v + 2 * cnt[v]] = t[0], tan_[4 * v + 2 * cnt[v] + 1] = t[1];
            ++cnt[v];
        }
    }
    if (st == CS_OK) {
        out->njoints = nj, out->nbins = nbins, out->min = INFINITY, out->max = -INFINITY;
        int64_t j = 0;
        double sum = 0;
        for (int64_t v = 0; v < L->nnodes; ++v) {
            if (cnt[v] != 2) continue;
            const double *a = tan_ + 4 * v, *b = a + 2;
            double al = atan2(a[0] * b[1] - a[1] * b[0], a[0] * b[0] + a[1] * b[1]);
            if (al < 0) al += CS_PI;
            if (al >= CS_PI) al -= CS_PI;
            out->angles[j++] = al, sum += al;
            out->min = fmin(out->min, al), out->max = fmax(out->max, al);
            int64_t bin = (int64_t)(al / CS_PI * (double)nbins);
            out->hist[bin < 0 ? 0 : (bin >= nbins ? nbins - 1 : bin)]++;
        }
        out->range = out->max - out->min, out->mean = j ? sum / (double)j : 0;
    }
    cs_free(q), cs_free(P), cs_free(tan_), cs_free(cnt);
    cs_design_destroy(&d);
    if (st != CS_OK) cs_angle_stats_free(out);
    return st;
}

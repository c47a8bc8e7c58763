/* B-spline surface patches: checked copies of a definition, exact evaluation of S and its first
 * and second partial derivatives, area, bounding box and the sampled triangle mesh (design note
 * in cshell/surface.h). The least-squares fit is in surface_fit.c. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "geom/surface_basis.h"
#include "geom/surface_internal.h"
#include "geom/vec3.h"

/* Coordinates beyond this magnitude are refused (as for triangle meshes: squared distances of
 * points on the patch stay finite). */
#define COORD_MAX 1e150
#define WEIGHT_MIN 1e-100
#define WEIGHT_MAX 1e100

struct cs_surface {
    int p[2];
    int64_t n[2];
    double *t[2]; /* knots */
    double *P;    /* 3 n_u n_v */
    double *w;    /* n_u n_v, or NULL */
    csi_surface_chart *chart; /* a mesh chart (then no control points), or NULL */
};

cs_surface_def cs_surface_def_default(void)
{
    cs_surface_def d;
    memset(&d, 0, sizeof d);
    d.degree[0] = d.degree[1] = 3;
    return d;
}

static const char *const dir_name[2] = {"u", "v"};

static bool issue(csi_surface_issue *out, csi_surface_field field, int dir, int64_t index, int64_t i, int64_t j,
                  const char *fmt, ...) __attribute__((format(printf, 7, 8)));
static bool issue(csi_surface_issue *out, csi_surface_field field, int dir, int64_t index, int64_t i, int64_t j,
                  const char *fmt, ...)
{
    out->field = field, out->dir = dir, out->index = index, out->i = i, out->j = j;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(out->text, sizeof out->text, fmt, ap);
    va_end(ap);
    return false;
}

/* The knot vector of one direction: finite, non-decreasing, domain [t_p, t_n] = [0, 1], no value
 * more than p + 1 times and no interior value more than p times. */
static bool check_knots(const double *t, int p, int64_t n, int dir, csi_surface_issue *out)
{
    int64_t m = n + p + 1, run = 1;
    for (int64_t k = 0; k < m; ++k) {
        if (!isfinite(t[k])) return issue(out, CSI_SURFACE_KNOT, dir, k, 0, 0, "is not finite");
        if (k > 0 && t[k] < t[k - 1])
            return issue(out, CSI_SURFACE_KNOT, dir, k, 0, 0, "%.15g is below the knot before it (%.15g)", t[k], t[k - 1]);
        run = k > 0 && t[k] == t[k - 1] ? run + 1 : 1;
        bool interior = t[k] > 0 && t[k] < 1;
        if (run > p + 1 || (interior && run > p))
            return interior ? issue(out, CSI_SURFACE_KNOT, dir, k, 0, 0,
                                    "%.15g appears %lld times, more than the degree (%d) allows for an interior knot",
                                    t[k], (long long)run, p)
                            : issue(out, CSI_SURFACE_KNOT, dir, k, 0, 0, "%.15g appears %lld times, more than degree + 1 (%d)",
                                    t[k], (long long)run, p + 1);
    }
    if (t[p] != 0)
        return issue(out, CSI_SURFACE_KNOT, dir, p, 0, 0, "is %.15g, but the domain must start at 0 (knot p = %d)",
                     t[p], p);
    if (t[n] != 1)
        return issue(out, CSI_SURFACE_KNOT, dir, n, 0, 0,
                     "is %.15g, but the domain must end at 1 (knot n = %lld, the number of control points)", t[n],
                     (long long)n);
    return true;
}

bool csi_surface_check(const cs_surface_def *def, csi_surface_issue *out)
{
    out->field = CSI_SURFACE_FINE, out->text[0] = '\0';
    for (int d = 0; d < 2; ++d) {
        if (def->degree[d] < 1 || def->degree[d] > CS_SURFACE_MAX_DEGREE)
            return issue(out, CSI_SURFACE_DEGREE, d, 0, 0, 0, "%d is outside 1..%d", def->degree[d], CS_SURFACE_MAX_DEGREE);
        if (def->ncontrol[d] <= def->degree[d] || def->ncontrol[d] > CS_SURFACE_MAX_CONTROL)
            return issue(out, CSI_SURFACE_COUNT, d, 0, 0, 0, "%lld control points along %s: needs %d..%d for degree %d",
                         (long long)def->ncontrol[d], dir_name[d], def->degree[d] + 1, CS_SURFACE_MAX_CONTROL,
                         def->degree[d]);
    }
    if (def->ncontrol[0] * def->ncontrol[1] > CS_SURFACE_MAX_POINTS)
        return issue(out, CSI_SURFACE_COUNT, 1, 0, 0, 0, "%lld x %lld control points: more than %d in all",
                     (long long)def->ncontrol[0], (long long)def->ncontrol[1], CS_SURFACE_MAX_POINTS);
    for (int d = 0; d < 2; ++d) {
        if (!def->knots[d]) return issue(out, CSI_SURFACE_KNOTS, d, 0, 0, 0, "missing");
        if (!check_knots(def->knots[d], def->degree[d], def->ncontrol[d], d, out)) return false;
    }
    if (!def->points) return issue(out, CSI_SURFACE_POINT, 0, 0, 0, 0, "no control points");
    int64_t nu = def->ncontrol[0], np = nu * def->ncontrol[1];
    for (int64_t k = 0; k < np; ++k) {
        const double *x = def->points + 3 * k;
        for (int c = 0; c < 3; ++c)
            if (!(fabs(x[c]) <= COORD_MAX))
                return issue(out, CSI_SURFACE_POINT, 0, 0, k % nu, k / nu,
                             "coordinate %.15g is not finite or beyond 1e150", x[c]);
        if (def->weights && !(def->weights[k] >= WEIGHT_MIN && def->weights[k] <= WEIGHT_MAX))
            return issue(out, CSI_SURFACE_WEIGHT, 0, 0, k % nu, k / nu, "%.15g is outside [1e-100, 1e100]",
                         def->weights[k]);
    }
    return true;
}

cs_surface *cs_surface_create(const cs_surface_def *def, cs_error *err)
{
    if (!def) {
        cs_error_set(err, CS_ERR_INVALID, "surface: NULL definition");
        return NULL;
    }
    csi_surface_issue is;
    if (!csi_surface_check(def, &is)) {
        const char *d = dir_name[is.dir];
        switch (is.field) {
        case CSI_SURFACE_DEGREE: cs_error_set(err, CS_ERR_INVALID, "surface: degree_%s: %s", d, is.text); break;
        case CSI_SURFACE_COUNT:
        case CSI_SURFACE_KNOTS: cs_error_set(err, CS_ERR_INVALID, "surface: %s: %s",
                                             is.field == CSI_SURFACE_KNOTS ? (is.dir ? "knots_v" : "knots_u")
                                                                            : "control_points", is.text); break;
        case CSI_SURFACE_KNOT:
            cs_error_set(err, CS_ERR_INVALID, "surface: knots_%s[%lld]: %s", d, (long long)is.index, is.text);
            break;
        default:
            cs_error_set(err, CS_ERR_INVALID, "surface: %s (%lld, %lld): %s",
                         is.field == CSI_SURFACE_WEIGHT ? "weight" : "control point", (long long)is.i, (long long)is.j,
                         is.text);
        }
        return NULL;
    }
    cs_surface *s = cs_calloc(1, sizeof *s);
    int64_t np = def->ncontrol[0] * def->ncontrol[1];
    if (s) {
        for (int d = 0; d < 2; ++d) {
            s->p[d] = def->degree[d], s->n[d] = def->ncontrol[d];
            s->t[d] = cs_malloc(sizeof(double) * (size_t)(s->n[d] + s->p[d] + 1));
        }
        s->P = cs_malloc(sizeof(double) * 3 * (size_t)np);
        s->w = def->weights ? cs_malloc(sizeof(double) * (size_t)np) : NULL;
    }
    if (!s || !s->t[0] || !s->t[1] || !s->P || (def->weights && !s->w)) {
        cs_surface_destroy(&s);
        cs_error_set(err, CS_ERR_NOMEM, "surface: out of memory");
        return NULL;
    }
    for (int d = 0; d < 2; ++d) memcpy(s->t[d], def->knots[d], sizeof(double) * (size_t)(s->n[d] + s->p[d] + 1));
    memcpy(s->P, def->points, sizeof(double) * 3 * (size_t)np);
    if (s->w) memcpy(s->w, def->weights, sizeof(double) * (size_t)np);
    return s;
}

cs_surface *cs_surface_from_mesh(const cs_trimesh *mesh, const char *name, cs_error *err)
{
    CS_ASSERT(mesh);
    cs_surface *s = cs_calloc(1, sizeof *s);
    if (!s) {
        cs_error_set(err, CS_ERR_NOMEM, "%s: out of memory", name ? name : "surface");
        return NULL;
    }
    if (!(s->chart = csi_surface_chart_create(mesh, name ? name : "surface", err))) {
        cs_free(s);
        return NULL;
    }
    return s;
}

bool cs_surface_is_chart(const cs_surface *s)
{
    CS_ASSERT(s);
    return s->chart != NULL;
}

void cs_surface_destroy(cs_surface **s)
{
    if (!s || !*s) return;
    csi_surface_chart_destroy(&(*s)->chart);
    cs_free((*s)->t[0]);
    cs_free((*s)->t[1]);
    cs_free((*s)->P);
    cs_free((*s)->w);
    cs_free(*s);
    *s = NULL;
}

int cs_surface_degree(const cs_surface *s, int dir)
{
    CS_ASSERT(s && (dir == 0 || dir == 1));
    return s->p[dir];
}

int64_t cs_surface_ncontrol(const cs_surface *s, int dir)
{
    CS_ASSERT(s && (dir == 0 || dir == 1));
    return s->n[dir];
}

const double *cs_surface_knots(const cs_surface *s, int dir)
{
    CS_ASSERT(s && (dir == 0 || dir == 1));
    return s->t[dir];
}

const double *cs_surface_points(const cs_surface *s)
{
    CS_ASSERT(s);
    return s->P;
}

const double *cs_surface_weights(const cs_surface *s)
{
    CS_ASSERT(s);
    return s->w;
}

/* ---------------------------------------------------------------------------------- */
/* Evaluation */

/* S and its derivatives up to order `order` (0..2) at (u, v): the homogeneous sums
 * A^(a,b) = Σ N_i^(a)(u) N_j^(b)(v) w_ij (P_ij, 1) over the active control points, then the
 * quotient rule for S = A_xyz / A_w (The NURBS Book, A4.4 / eq. 4.20 for second order). */
static void evaluate(const cs_surface *s, double u, double v, int order, cs_surface_point *out)
{
    CS_ASSERT(isfinite(u) && isfinite(v));
    u = u < 0 ? 0 : (u > 1 ? 1 : u);
    v = v < 0 ? 0 : (v > 1 ? 1 : v);
    if (s->chart) {
        csi_surface_chart_eval(s->chart, u, v, out);
        return;
    }
    double Nu[3][CS_SURFACE_MAX_DEGREE + 1], Nv[3][CS_SURFACE_MAX_DEGREE + 1];
    int64_t ku = csi_bspline_span(s->t[0], s->p[0], s->n[0], u);
    int64_t kv = csi_bspline_span(s->t[1], s->p[1], s->n[1], v);
    csi_bspline_basis(s->t[0], s->p[0], ku, u, order, Nu);
    csi_bspline_basis(s->t[1], s->p[1], kv, v, order, Nv);
    /* homogeneous sums, index: 0 (0,0), 1 (1,0), 2 (0,1), 3 (2,0), 4 (1,1), 5 (0,2) */
    static const int da[6] = {0, 1, 0, 2, 1, 0}, db[6] = {0, 0, 1, 0, 1, 2};
    int nterms = order == 0 ? 1 : (order == 1 ? 3 : 6);
    double A[6][4];
    memset(A, 0, sizeof A);
    int pu = s->p[0], pv = s->p[1];
    for (int b = 0; b <= pv; ++b) {
        int64_t j = kv - pv + b;
        for (int a = 0; a <= pu; ++a) {
            int64_t i = ku - pu + a, k = j * s->n[0] + i;
            double w = s->w ? s->w[k] : 1.0;
            const double *P = s->P + 3 * k;
            for (int m = 0; m < nterms; ++m) {
                double c = Nu[da[m]][a] * Nv[db[m]][b] * w;
                A[m][0] += c * P[0], A[m][1] += c * P[1], A[m][2] += c * P[2], A[m][3] += c;
            }
        }
    }
    double W = A[0][3];
    for (int c = 0; c < 3; ++c) {
        double S = A[0][c] / W;
        out->S[c] = S;
        if (order < 1) continue;
        double Su = (A[1][c] - A[1][3] * S) / W, Sv = (A[2][c] - A[2][3] * S) / W;
        out->Su[c] = Su, out->Sv[c] = Sv;
        if (order < 2) continue;
        out->Suu[c] = (A[3][c] - 2 * A[1][3] * Su - A[3][3] * S) / W;
        out->Suv[c] = (A[4][c] - A[1][3] * Sv - A[2][3] * Su - A[4][3] * S) / W;
        out->Svv[c] = (A[5][c] - 2 * A[2][3] * Sv - A[5][3] * S) / W;
    }
}

void cs_surface_eval(const cs_surface *s, double u, double v, cs_surface_point *out)
{
    CS_ASSERT(s && out);
    evaluate(s, u, v, 2, out);
}

void cs_surface_position(const cs_surface *s, double u, double v, double x[3])
{
    CS_ASSERT(s && x);
    cs_surface_point pt;
    evaluate(s, u, v, 0, &pt);
    v3_copy(pt.S, x);
}

bool cs_surface_normal(const cs_surface *s, double u, double v, double n[3])
{
    CS_ASSERT(s && n);
    cs_surface_point pt;
    evaluate(s, u, v, 1, &pt);
    v3_cross(pt.Su, pt.Sv, n);
    double len = v3_norm(n);
    if (!(len > 0) || !isfinite(len)) {
        v3_set(n, 0, 0, 0);
        return false;
    }
    v3_scale(n, 1 / len, n);
    return true;
}

double cs_surface_area(const cs_surface *s)
{
    CS_ASSERT(s);
    if (s->chart) return csi_surface_chart_area(s->chart);
    /* 6-point Gauss–Legendre on [-1, 1] */
    static const double x[6] = {-0.9324695142031521, -0.6612093864662645, -0.2386191860831909,
                                0.2386191860831909,  0.6612093864662645,  0.9324695142031521};
    static const double w[6] = {0.1713244923791704, 0.3607615730481386, 0.4679139345726910,
                                0.4679139345726910, 0.3607615730481386, 0.1713244923791704};
    double area = 0;
    const double *tu = s->t[0], *tv = s->t[1];
    for (int64_t a = s->p[0]; a < s->n[0]; ++a) {
        if (!(tu[a + 1] > tu[a])) continue;
        for (int64_t b = s->p[1]; b < s->n[1]; ++b) {
            if (!(tv[b + 1] > tv[b])) continue;
            for (int h = 0; h < 4; ++h) { /* the cell halved in both directions */
                double u0 = tu[a] + 0.5 * (h & 1) * (tu[a + 1] - tu[a]), hu = 0.25 * (tu[a + 1] - tu[a]);
                double v0 = tv[b] + 0.5 * (h >> 1) * (tv[b + 1] - tv[b]), hv = 0.25 * (tv[b + 1] - tv[b]);
                for (int i = 0; i < 6; ++i)
                    for (int j = 0; j < 6; ++j) {
                        cs_surface_point pt;
                        evaluate(s, u0 + hu * (1 + x[i]), v0 + hv * (1 + x[j]), 1, &pt);
                        double n[3];
                        v3_cross(pt.Su, pt.Sv, n);
                        area += w[i] * w[j] * hu * hv * v3_norm(n);
                    }
            }
        }
    }
    return area;
}

void cs_surface_bbox(const cs_surface *s, double lo[3], double hi[3])
{
    CS_ASSERT(s && lo && hi);
    if (s->chart) {
        csi_surface_chart_bbox(s->chart, lo, hi);
        return;
    }
    int64_t np = s->n[0] * s->n[1];
    for (int c = 0; c < 3; ++c) lo[c] = INFINITY, hi[c] = -INFINITY;
    for (int64_t k = 0; k < np; ++k)
        for (int c = 0; c < 3; ++c) lo[c] = fmin(lo[c], s->P[3 * k + c]), hi[c] = fmax(hi[c], s->P[3 * k + c]);
}

cs_trimesh *cs_surface_mesh(const cs_surface *s, int64_t nu, int64_t nv, cs_error *err)
{
    CS_ASSERT(s);
    if (nu < 1 || nv < 1 || nu > 4096 || nv > 4096) {
        cs_error_set(err, CS_ERR_INVALID, "surface mesh: %lld x %lld cells: each count must be in 1..4096",
                     (long long)nu, (long long)nv);
        return NULL;
    }
    int64_t nverts = (nu + 1) * (nv + 1), ntris = 2 * nu * nv;
    double *x = cs_malloc(sizeof(double) * 3 * (size_t)nverts), *uv = cs_malloc(sizeof(double) * 2 * (size_t)nverts);
    int64_t *t = cs_malloc(sizeof(int64_t) * 3 * (size_t)ntris);
    cs_trimesh *m = NULL;
    if (!x || !uv || !t) {
        cs_error_set(err, CS_ERR_NOMEM, "surface mesh: out of memory");
    } else {
        for (int64_t j = 0; j <= nv; ++j)
            for (int64_t i = 0; i <= nu; ++i) {
                int64_t k = j * (nu + 1) + i;
                uv[2 * k] = (double)i / (double)nu, uv[2 * k + 1] = (double)j / (double)nv;
                cs_surface_position(s, uv[2 * k], uv[2 * k + 1], x + 3 * k);
            }
        int64_t *q = t;
        for (int64_t j = 0; j < nv; ++j)
            for (int64_t i = 0; i < nu; ++i) {
                int64_t a = j * (nu + 1) + i, b = a + 1, c = a + nu + 2, d = a + nu + 1;
                q[0] = a, q[1] = b, q[2] = c, q[3] = a, q[4] = c, q[5] = d;
                q += 6;
            }
        cs_trimesh_def def = cs_trimesh_def_default();
        def.nvertices = nverts, def.vertices = x, def.ntriangles = ntris, def.triangles = t, def.uvs = uv;
        def.drop_degenerate = true;
        m = cs_trimesh_create(&def, err);
    }
    cs_free(x);
    cs_free(uv);
    cs_free(t);
    return m;
}

/* P2 finite elements for the warping function (see warping.h). */
#include "section/warping.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cshell/sparse.h"

/* Local P2 node k sits at barycentric coordinates NODE_LAMBDA[k]: corners, then the
 * midpoints of edges (0,1), (1,2), (2,0). */
static const double NODE_LAMBDA[6][3] = {{1, 0, 0},     {0, 1, 0},     {0, 0, 1},
                                         {.5, .5, 0},   {0, .5, .5},   {.5, 0, .5}};
/* Corners joined by the edge of midpoint node 3 + e. */
static const int EDGE_CORNERS[3][2] = {{0, 1}, {1, 2}, {2, 0}};

/* Geometry of one straight triangle: corners, area and barycentric gradients. */
typedef struct p2_tri {
    const double *x[3];
    double area;
    double dl[3][2]; /* ∇λ_i */
} p2_tri;

static p2_tri tri_geometry(const csi_warping *w, int t)
{
    p2_tri g;
    const int *n = w->tri6 + 6 * t;
    for (int i = 0; i < 3; ++i) g.x[i] = w->xy + 2 * n[i];
    double a2 = csi_mesh2d_orient2d(g.x[0], g.x[1], g.x[2]);
    g.area = 0.5 * a2;
    /* ∇λ_i is the inward normal of the opposite edge divided by the height:
     * (y_j - y_k, x_k - x_j) / 2A with (i, j, k) cyclic. */
    for (int i = 0; i < 3; ++i) {
        const double *xj = g.x[(i + 1) % 3], *xk = g.x[(i + 2) % 3];
        g.dl[i][0] = (xj[1] - xk[1]) / a2;
        g.dl[i][1] = (xk[0] - xj[0]) / a2;
    }
    return g;
}

/* Values of the six P2 basis functions at barycentric point l:
 * λ_i (2 λ_i - 1) at corners and 4 λ_i λ_j at edge midpoints. */
static void p2_values(const double l[3], double N[6])
{
    for (int i = 0; i < 3; ++i) N[i] = l[i] * (2 * l[i] - 1);
    for (int e = 0; e < 3; ++e) N[3 + e] = 4 * l[EDGE_CORNERS[e][0]] * l[EDGE_CORNERS[e][1]];
}

/* Gradients of the six P2 basis functions at barycentric point l. */
static void p2_gradients(const p2_tri *g, const double l[3], double G[6][2])
{
    for (int i = 0; i < 3; ++i)
        for (int c = 0; c < 2; ++c) G[i][c] = (4 * l[i] - 1) * g->dl[i][c];
    for (int e = 0; e < 3; ++e) {
        int i = EDGE_CORNERS[e][0], j = EDGE_CORNERS[e][1];
        for (int c = 0; c < 2; ++c) G[3 + e][c] = 4 * (l[i] * g->dl[j][c] + l[j] * g->dl[i][c]);
    }
}

/* ∇ψ_h at barycentric point l of triangle t. */
static void grad_at(const csi_warping *w, int t, const p2_tri *g, const double l[3], double out[2])
{
    double G[6][2];
    p2_gradients(g, l, G);
    out[0] = out[1] = 0.0;
    for (int k = 0; k < 6; ++k) {
        double p = w->psi[w->tri6[6 * t + k]];
        out[0] += p * G[k][0];
        out[1] += p * G[k][1];
    }
}

/* The edge-midpoint rule (weights A/3 at the three edge midpoints) integrates
 * quadratics exactly on a triangle (Strang & Fix, An Analysis of the Finite Element
 * Method, Table 4.1), which covers products of P2 gradients. */
static const double *quad_point(int q) { return NODE_LAMBDA[3 + q]; }

/* Exact P2 stiffness ∫ ∇N_a · ∇N_b dA (row-major 6 x 6). */
static void p2_stiffness(const p2_tri *g, double K[36])
{
    memset(K, 0, 36 * sizeof *K);
    for (int q = 0; q < 3; ++q) {
        double G[6][2], wq = g->area / 3.0;
        p2_gradients(g, quad_point(q), G);
        for (int a = 0; a < 6; ++a)
            for (int b = 0; b < 6; ++b) K[6 * a + b] += wq * (G[a][0] * G[b][0] + G[a][1] * G[b][1]);
    }
}

int csi_warping_midpoint(const csi_warping *w, int a, int b)
{
    int64_t key = csi_mesh2d_edge_key(w->nv, a, b);
    const int64_t *hit = bsearch(&key, w->edges, (size_t)(w->nnode - w->nv), sizeof key, csi_mesh2d_cmp_key);
    return hit ? w->nv + (int)(hit - w->edges) : -1;
}

/* Number the P2 nodes: mesh vertices, then the sorted unique mesh edges. */
static cs_status number_nodes(const csi_mesh2d *m, csi_warping *w, cs_error *err)
{
    w->nv = m->nv;
    w->nt = m->nt;
    w->edges = csi_mesh2d_edge_keys(m->nv, m->nt, m->tri);
    w->tri6 = cs_malloc((size_t)(6 * m->nt + 1) * sizeof *w->tri6);
    if (!w->edges || !w->tri6) return cs_error_set(err, CS_ERR_NOMEM, "section warping: out of memory");
    int ne = 0;
    for (int i = 0; i < 3 * m->nt; ++i)
        if (ne == 0 || w->edges[i] != w->edges[ne - 1]) w->edges[ne++] = w->edges[i];
    w->nnode = m->nv + ne;
    w->xy = cs_malloc((size_t)(2 * w->nnode) * sizeof *w->xy);
    if (!w->xy) return cs_error_set(err, CS_ERR_NOMEM, "section warping: out of memory");
    memcpy(w->xy, m->xy, (size_t)(2 * m->nv) * sizeof *w->xy);
    for (int e = 0; e < ne; ++e) {
        int a = (int)(w->edges[e] / m->nv), b = (int)(w->edges[e] % m->nv);
        for (int c = 0; c < 2; ++c) w->xy[2 * (m->nv + e) + c] = 0.5 * (m->xy[2 * a + c] + m->xy[2 * b + c]);
    }
    for (int t = 0; t < m->nt; ++t) {
        const int *v = m->tri + 3 * t;
        for (int i = 0; i < 3; ++i) w->tri6[6 * t + i] = v[i];
        for (int e = 0; e < 3; ++e)
            w->tri6[6 * t + 3 + e] = csi_warping_midpoint(w, v[EDGE_CORNERS[e][0]], v[EDGE_CORNERS[e][1]]);
    }
    return CS_OK;
}

/* Assemble the global stiffness on the pattern of all element node pairs. */
static cs_sparse *assemble_stiffness(const csi_warping *w, cs_error *err)
{
    /* 21 pairs (a <= b) per element: the pattern is symmetric */
    int64_t m = 21 * (int64_t)w->nt, k = 0;
    int64_t *rows = cs_malloc((size_t)m * sizeof *rows), *cols = cs_malloc((size_t)m * sizeof *cols);
    cs_sparse *K = NULL;
    if (!rows || !cols) {
        cs_error_set(err, CS_ERR_NOMEM, "section warping: out of memory");
    } else {
        for (int t = 0; t < w->nt; ++t)
            for (int a = 0; a < 6; ++a)
                for (int b = a; b < 6; ++b, ++k) {
                    rows[k] = w->tri6[6 * t + a];
                    cols[k] = w->tri6[6 * t + b];
                }
        K = cs_sparse_create(w->nnode, m, rows, cols, err);
    }
    cs_free(rows);
    cs_free(cols);
    if (!K) return NULL;
    for (int t = 0; t < w->nt; ++t) {
        p2_tri g = tri_geometry(w, t);
        double Ke[36];
        int64_t idx[6];
        p2_stiffness(&g, Ke);
        for (int k = 0; k < 6; ++k) idx[k] = w->tri6[6 * t + k];
        cs_sparse_add_block(K, 6, idx, Ke);
    }
    return K;
}

/* Boundary load f_k = ∫_∂Ω N_k (v, -u)·n ds. On a counter-clockwise edge from a to b,
 * n ds = (dy, -dx) dt with (dx, dy) = b - a, so the integrand is N_k (v dy + u dx);
 * it is cubic along the edge and 3-point Gauss-Legendre integrates it exactly. */
static void boundary_load(const csi_mesh2d *m, const csi_warping *w, double *f)
{
    static const double gs[3] = {0.11270166537925831, 0.5, 0.88729833462074169};
    static const double gw[3] = {5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0};
    memset(f, 0, (size_t)w->nnode * sizeof *f);
    for (int k = 0; k < m->nb; ++k) {
        int a = m->bnd[k], b = m->bnd[(k + 1) % m->nb];
        int node[3] = {a, csi_warping_midpoint(w, a, b), b};
        const double *pa = m->xy + 2 * a, *pb = m->xy + 2 * b;
        double dx = pb[0] - pa[0], dy = pb[1] - pa[1];
        for (int q = 0; q < 3; ++q) {
            double s = gs[q], u = pa[0] + s * dx, v = pa[1] + s * dy;
            /* quadratic Lagrange basis on the edge at s = 0, 1/2, 1 */
            double N[3] = {(1 - s) * (1 - 2 * s), 4 * s * (1 - s), s * (2 * s - 1)};
            for (int i = 0; i < 3; ++i) f[node[i]] += gw[q] * N[i] * (v * dy + u * dx);
        }
    }
}

/* Solve K ψ = f with node 0 pinned to zero (the Neumann problem is singular only in
 * the constants, so the reduced matrix is positive definite). */
static cs_status solve_pinned(const cs_sparse *K, const double *f, double *psi, cs_error *err)
{
    int64_t n = K->n, *map = NULL;
    bool *keep = cs_malloc((size_t)n * sizeof *keep);
    double *rhs = cs_malloc((size_t)n * sizeof *rhs);
    if (!keep || !rhs) {
        cs_free(keep);
        cs_free(rhs);
        return cs_error_set(err, CS_ERR_NOMEM, "section warping: out of memory");
    }
    for (int64_t i = 0; i < n; ++i) keep[i] = i != 0;
    cs_sparse *sub = cs_sparse_submatrix(K, keep, &map, err);
    cs_cholesky_def def = cs_cholesky_def_default();
    def.ordering = 1; /* AMD only: trying METIS as well costs more than it saves on 2D meshes this size */
    cs_cholesky *chol = sub ? cs_cholesky_create(&def, err) : NULL;
    cs_status st = chol ? CS_OK : (err ? err->status : CS_ERR_NOMEM);
    if (st == CS_OK) {
        st = cs_cholesky_factor(chol, sub, 0.0, err);
        if (st == CS_NOT_POSDEF)
            st = cs_error_set(err, CS_ERR_NUMERIC, "section warping: stiffness matrix not positive definite");
    }
    if (st == CS_OK) st = cs_cholesky_solve(chol, f + 1, rhs, err);
    if (st == CS_OK) {
        psi[0] = 0.0;
        memcpy(psi + 1, rhs, (size_t)(n - 1) * sizeof *psi);
    }
    cs_cholesky_destroy(&chol);
    cs_sparse_destroy(&sub);
    cs_free(map);
    cs_free(keep);
    cs_free(rhs);
    return st;
}

/* Remove the mean of ψ: ∫ N_k dA is 0 for P2 corner functions and A/3 for midpoints. */
static void remove_mean(csi_warping *w)
{
    double integral = 0.0, area = 0.0;
    for (int t = 0; t < w->nt; ++t) {
        p2_tri g = tri_geometry(w, t);
        const int *n = w->tri6 + 6 * t;
        integral += g.area / 3.0 * (w->psi[n[3]] + w->psi[n[4]] + w->psi[n[5]]);
        area += g.area;
    }
    double mean = integral / area;
    for (int i = 0; i < w->nnode; ++i) w->psi[i] -= mean;
}

/* J = ∫ |(-v, u) + ∇ψ|² dA (thesis §2.1) and the energy form ∫ (u² + v²) - ∫ |∇ψ|²,
 * with the exact edge-midpoint rule; also the averaged nodal gradients. */
static void integrate(csi_warping *w, int *count)
{
    double J = 0.0, polar = 0.0, dirichlet = 0.0, area = 0.0;
    memset(w->grad, 0, (size_t)(2 * w->nnode) * sizeof *w->grad);
    memset(count, 0, (size_t)w->nnode * sizeof *count);
    for (int t = 0; t < w->nt; ++t) {
        p2_tri g = tri_geometry(w, t);
        area += g.area;
        for (int q = 0; q < 3; ++q) {
            const double *l = quad_point(q);
            double gp[2], x[2] = {0, 0}, wq = g.area / 3.0;
            grad_at(w, t, &g, l, gp);
            for (int i = 0; i < 3; ++i)
                for (int c = 0; c < 2; ++c) x[c] += l[i] * g.x[i][c];
            double su = gp[0] - x[1], sv = gp[1] + x[0];
            J += wq * (su * su + sv * sv);
            polar += wq * (x[0] * x[0] + x[1] * x[1]);
            dirichlet += wq * (gp[0] * gp[0] + gp[1] * gp[1]);
        }
        for (int k = 0; k < 6; ++k) {
            double gp[2];
            int node = w->tri6[6 * t + k];
            grad_at(w, t, &g, NODE_LAMBDA[k], gp);
            w->grad[2 * node] += gp[0];
            w->grad[2 * node + 1] += gp[1];
            ++count[node];
        }
    }
    for (int i = 0; i < w->nnode; ++i)
        for (int c = 0; c < 2; ++c) w->grad[2 * i + c] /= count[i];
    w->J = J;
    w->polar = polar;
    w->area = area;
    w->J_energy = polar - dirichlet;
}

/* Triangle t's bounding box in grid cells. */
static void tri_cells(const csi_warping *w, int t, int c0[2], int c1[2])
{
    const int *n = w->tri6 + 6 * t;
    int dims[2] = {w->gx, w->gy};
    for (int c = 0; c < 2; ++c) {
        double lo = INFINITY, hi = -INFINITY;
        for (int i = 0; i < 3; ++i) {
            lo = fmin(lo, w->xy[2 * n[i] + c]);
            hi = fmax(hi, w->xy[2 * n[i] + c]);
        }
        c0[c] = (int)floor((lo - w->lo[c]) / w->cell);
        c1[c] = (int)floor((hi - w->lo[c]) / w->cell);
        c0[c] = c0[c] < 0 ? 0 : c0[c];
        c1[c] = c1[c] >= dims[c] ? dims[c] - 1 : c1[c];
    }
}

/* Uniform grid of about one triangle per cell for point location: pass 0 counts the
 * triangles per cell, pass 1 fills the lists. */
static cs_status build_grid(csi_warping *w, cs_error *err)
{
    double lo[2], hi[2];
    csi_mesh2d_polygon_box(w->nv, w->xy, lo, hi);
    w->cell = sqrt((hi[0] - lo[0]) * (hi[1] - lo[1]) / w->nt);
    w->lo[0] = lo[0];
    w->lo[1] = lo[1];
    w->gx = (int)((hi[0] - lo[0]) / w->cell) + 1;
    w->gy = (int)((hi[1] - lo[1]) / w->cell) + 1;
    int cells = w->gx * w->gy;
    w->cell_start = cs_calloc((size_t)cells + 1, sizeof *w->cell_start);
    if (!w->cell_start) return cs_error_set(err, CS_ERR_NOMEM, "section warping: out of memory");
    for (int pass = 0; pass < 2; ++pass) {
        for (int t = 0; t < w->nt; ++t) {
            int c0[2], c1[2];
            tri_cells(w, t, c0, c1);
            for (int j = c0[1]; j <= c1[1]; ++j)
                for (int i = c0[0]; i <= c1[0]; ++i) {
                    int cell = j * w->gx + i;
                    if (pass == 0)
                        ++w->cell_start[cell + 1];
                    else
                        w->cell_tri[w->cell_start[cell]++] = t;
                }
        }
        if (pass == 0) {
            for (int c = 0; c < cells; ++c) w->cell_start[c + 1] += w->cell_start[c];
            w->cell_tri = cs_malloc((size_t)w->cell_start[cells] * sizeof *w->cell_tri);
            if (!w->cell_tri) return cs_error_set(err, CS_ERR_NOMEM, "section warping: out of memory");
        }
    }
    /* pass 1 advanced each start to the next cell's start: shift back */
    for (int c = cells; c > 0; --c) w->cell_start[c] = w->cell_start[c - 1];
    w->cell_start[0] = 0;
    return CS_OK;
}

double csi_warping_value(const csi_warping *w, const double p[2])
{
    int i = (int)floor((p[0] - w->lo[0]) / w->cell), j = (int)floor((p[1] - w->lo[1]) / w->cell);
    if (!(i >= 0 && i < w->gx && j >= 0 && j < w->gy)) return 0.0;
    int cell = j * w->gx + i;
    for (int k = w->cell_start[cell]; k < w->cell_start[cell + 1]; ++k) {
        int t = w->cell_tri[k];
        p2_tri g = tri_geometry(w, t);
        double l[3];
        bool inside = true;
        for (int c = 0; c < 3; ++c) {
            /* λ_c is affine with gradient ∇λ_c and vanishes on the opposite edge */
            const double *xj = g.x[(c + 1) % 3];
            l[c] = g.dl[c][0] * (p[0] - xj[0]) + g.dl[c][1] * (p[1] - xj[1]);
            inside = inside && l[c] >= -1e-12;
        }
        if (!inside) continue;
        double N[6], s = 0.0;
        p2_values(l, N);
        for (int a = 0; a < 6; ++a) s += N[a] * w->psi[w->tri6[6 * t + a]];
        return s;
    }
    return 0.0;
}

cs_status csi_warping_solve(const csi_mesh2d *m, csi_warping *w, cs_error *err)
{
    memset(w, 0, sizeof *w);
    cs_status st = number_nodes(m, w, err);
    cs_sparse *K = st == CS_OK ? assemble_stiffness(w, err) : NULL;
    if (st == CS_OK && !K) st = err ? err->status : CS_ERR_NOMEM;
    double *f = NULL;
    int *count = NULL;
    if (st == CS_OK) {
        f = cs_malloc((size_t)w->nnode * sizeof *f);
        count = cs_malloc((size_t)w->nnode * sizeof *count);
        w->psi = cs_malloc((size_t)w->nnode * sizeof *w->psi);
        w->grad = cs_malloc((size_t)(2 * w->nnode) * sizeof *w->grad);
        if (!f || !count || !w->psi || !w->grad) st = cs_error_set(err, CS_ERR_NOMEM, "section warping: out of memory");
    }
    if (st == CS_OK) {
        boundary_load(m, w, f);
        st = solve_pinned(K, f, w->psi, err);
    }
    if (st == CS_OK) {
        remove_mean(w);
        integrate(w, count);
        st = build_grid(w, err);
    }
    if (st == CS_OK && !(isfinite(w->J) && w->J > 0))
        st = cs_error_set(err, CS_ERR_NUMERIC, "section warping: torsion constant %g is not positive", w->J);
    cs_sparse_destroy(&K);
    cs_free(f);
    cs_free(count);
    if (st != CS_OK) csi_warping_free(w);
    return st;
}

void csi_warping_scale(csi_warping *w, int e)
{
    if (e == 0) return;
    for (int i = 0; i < 2 * w->nnode; ++i) {
        w->xy[i] = ldexp(w->xy[i], e);
        w->grad[i] = ldexp(w->grad[i], e);
    }
    for (int i = 0; i < w->nnode; ++i) w->psi[i] = ldexp(w->psi[i], 2 * e);
    w->J = ldexp(w->J, 4 * e), w->J_energy = ldexp(w->J_energy, 4 * e), w->polar = ldexp(w->polar, 4 * e);
    w->area = ldexp(w->area, 2 * e);
    w->lo[0] = ldexp(w->lo[0], e), w->lo[1] = ldexp(w->lo[1], e), w->cell = ldexp(w->cell, e);
}

void csi_warping_free(csi_warping *w)
{
    cs_free(w->xy);
    cs_free(w->tri6);
    cs_free(w->psi);
    cs_free(w->grad);
    cs_free(w->edges);
    cs_free(w->cell_start);
    cs_free(w->cell_tri);
    memset(w, 0, sizeof *w);
}

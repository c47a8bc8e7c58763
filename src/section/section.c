/* Beam cross-sections: exact area moments, FEM torsion constant, boundary stresses
 * (see include/cshell/section.h). */
#include "cshell/section.h"

#include <assert.h>
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "section/mesh2d.h"
#include "section/warping.h"

/* Accepted range of def->mesh_size (the largest mesh is CSI_MESH2D_POINTS_MAX points). */
#define MESH_SIZE_MIN 1e-3
#define MESH_SIZE_MAX 1.0
/* Polygon vertex limits (the self-intersection check is quadratic). */
#define POLYGON_MAX 10000
#define ELLIPSE_SEGMENTS_MIN 8
#define ELLIPSE_SEGMENTS_MAX 100000

struct cs_section {
    cs_section_props props;
    csi_mesh2d mesh;    /* corner mesh, centroidal coordinates */
    csi_warping warp;   /* P2 nodes and ψ */
    int nsample;       /* boundary samples: each boundary vertex, then its edge's midpoint */
    int *sample;       /* their P2 node indices */
    int noutline;      /* outline polygon (counter-clockwise, about the centroid) */
    double *outline;
};

cs_section_def cs_section_def_default(void)
{
    return (cs_section_def){
        .kind = CS_SECTION_RECTANGLE,
        .width = 0.01,
        .height = 0.002,
        .thickness = 0.0,
        .polygon_count = 0,
        .polygon = NULL,
        .ellipse_segments = 96,
        .mesh_size = 0.1,
    };
}

/* ---- validation -------------------------------------------------------------------- */

static cs_status check_positive(double x, const char *name, cs_error *err)
{
    if (!(x > 0)) return cs_error_set(err, CS_ERR_INVALID, "section: %s must be > 0 (got %g)", name, x);
    return CS_OK;
}

/* Two polygon edges i < j share a point they should not: non-adjacent edges must be
 * disjoint, adjacent ones must not fold back onto each other. */
static bool edges_clash(int n, const double *p, int i, int j)
{
    const double *a = p + 2 * i, *b = p + 2 * ((i + 1) % n);
    const double *c = p + 2 * j, *d = p + 2 * ((j + 1) % n);
    if (j == i + 1 || (i == 0 && j == n - 1)) {
        /* shared vertex s between the other two ends x and y: overlap when collinear
         * and pointing the same way from s */
        const double *s = j == i + 1 ? b : a, *x = j == i + 1 ? a : b, *y = j == i + 1 ? d : c;
        double cross = csi_mesh2d_orient2d(s, x, y);
        double dot = (x[0] - s[0]) * (y[0] - s[0]) + (x[1] - s[1]) * (y[1] - s[1]);
        return fabs(cross) <= 1e-12 * fabs(dot) && dot > 0;
    }
    return csi_mesh2d_segments_touch(a, b, c, d);
}

static cs_status check_polygon(const cs_section_def *def, cs_error *err)
{
    int n = def->polygon_count;
    const double *p = def->polygon;
    if (n < 3 || n > POLYGON_MAX)
        return cs_error_set(err, CS_ERR_INVALID, "section: polygon_count must be in [3, %d] (got %d)",
                            POLYGON_MAX, n);
    if (!p) return cs_error_set(err, CS_ERR_INVALID, "section: polygon is NULL");
    for (int i = 0; i < n; ++i)
        if (!cs_all_finite(p + 2 * i, 2))
            return cs_error_set(err, CS_ERR_INVALID, "section: polygon vertex %d is not finite", i);
    return CS_OK;
}

/* The shape of the polygon p (the outline at unit size, either orientation): no repeated
 * consecutive vertex, a non-zero area, no self-intersection. */
static cs_status check_polygon_shape(int n, const double *p, cs_error *err)
{
    for (int i = 0; i < n; ++i) {
        int j = (i + 1) % n;
        if (p[2 * i] == p[2 * j] && p[2 * i + 1] == p[2 * j + 1])
            return cs_error_set(err, CS_ERR_INVALID,
                                "section: polygon vertices %d and %d coincide (duplicate consecutive vertex)", i, j);
    }
    double lo[2], hi[2];
    csi_mesh2d_polygon_box(n, p, lo, hi);
    double area = csi_mesh2d_polygon_area(n, p);
    if (!(fabs(area) > 1e-12 * (hi[0] - lo[0]) * (hi[1] - lo[1])))
        return cs_error_set(err, CS_ERR_INVALID, "section: polygon has zero area");
    for (int i = 0; i < n; ++i)
        for (int j = i + 1; j < n; ++j)
            if (edges_clash(n, p, i, j))
                return cs_error_set(err, CS_ERR_INVALID,
                                    "section: polygon is self-intersecting (edges %d and %d meet)", i, j);
    return CS_OK;
}

static cs_status check_def(const cs_section_def *def, cs_error *err)
{
    if (!def) return cs_error_set(err, CS_ERR_INVALID, "section: def is NULL");
    if (def->kind < CS_SECTION_RECTANGLE || def->kind > CS_SECTION_POLYGON)
        return cs_error_set(err, CS_ERR_INVALID, "section: unknown kind %d", (int)def->kind);
    const double fields[4] = {def->width, def->height, def->thickness, def->mesh_size};
    const char *names[4] = {"width", "height", "thickness", "mesh_size"};
    for (int i = 0; i < 4; ++i)
        if (!isfinite(fields[i])) return cs_error_set(err, CS_ERR_INVALID, "section: %s is not finite", names[i]);
    if (!(def->mesh_size >= MESH_SIZE_MIN && def->mesh_size <= MESH_SIZE_MAX))
        return cs_error_set(err, CS_ERR_INVALID, "section: mesh_size must be in [%g, %g] (got %g)",
                            MESH_SIZE_MIN, MESH_SIZE_MAX, def->mesh_size);
    if (def->kind == CS_SECTION_POLYGON) return check_polygon(def, err);
    cs_status st = check_positive(def->width, "width", err);
    if (st == CS_OK) st = check_positive(def->height, "height", err);
    if (st != CS_OK) return st;
    if (def->kind == CS_SECTION_L && !(def->thickness > 0 && def->thickness < fmin(def->width, def->height)))
        return cs_error_set(err, CS_ERR_INVALID,
                            "section: thickness of an L must be in (0, min(width, height)) (got %g)", def->thickness);
    if (def->kind == CS_SECTION_ELLIPSE &&
        !(def->ellipse_segments >= ELLIPSE_SEGMENTS_MIN && def->ellipse_segments <= ELLIPSE_SEGMENTS_MAX))
        return cs_error_set(err, CS_ERR_INVALID, "section: ellipse_segments must be in [%d, %d] (got %d)",
                            ELLIPSE_SEGMENTS_MIN, ELLIPSE_SEGMENTS_MAX, def->ellipse_segments);
    return CS_OK;
}

/* ---- outline and exact properties ---------------------------------------------------- */

/* The outline as a counter-clockwise polygon in input coordinates (malloc'd). */
static double *outline(const cs_section_def *def, int *n)
{
    double w = def->width, h = def->height, t = def->thickness;
    *n = def->kind == CS_SECTION_RECTANGLE ? 4
         : def->kind == CS_SECTION_L       ? 6
         : def->kind == CS_SECTION_ELLIPSE ? def->ellipse_segments
                                           : def->polygon_count;
    double *p = cs_malloc((size_t)(2 * *n) * sizeof *p);
    if (!p) return NULL;
    if (def->kind == CS_SECTION_RECTANGLE) {
        const double r[8] = {-w / 2, -h / 2, w / 2, -h / 2, w / 2, h / 2, -w / 2, h / 2};
        memcpy(p, r, sizeof r);
    } else if (def->kind == CS_SECTION_L) {
        /* box centred on the origin, the corner of the L at (-w/2, -h/2) */
        const double x0 = -w / 2, y0 = -h / 2;
        const double r[12] = {x0, y0, x0 + w, y0, x0 + w, y0 + t, x0 + t, y0 + t, x0 + t, y0 + h, x0, y0 + h};
        memcpy(p, r, sizeof r);
    } else if (def->kind == CS_SECTION_ELLIPSE) {
        /* Vertices at equal parameter steps, scaled so the polygon has the ellipse's
         * area πab: the N-gon (a cos t_k, b sin t_k) has area (N/2) a b sin(2π/N). */
        double s = sqrt(2 * CS_PI / (*n * sin(2 * CS_PI / *n)));
        for (int k = 0; k < *n; ++k) {
            double a = 2 * CS_PI * k / *n;
            p[2 * k] = s * (w / 2) * cos(a); /* w / 2 first: no overflow near DBL_MAX */
            p[2 * k + 1] = s * (h / 2) * sin(a);
        }
    } else {
        memcpy(p, def->polygon, (size_t)(2 * *n) * sizeof *p);
        if (csi_mesh2d_polygon_area(*n, p) < 0)
            for (int i = 0, j = *n - 1; i < j; ++i, --j)
                for (int c = 0; c < 2; ++c) {
                    double tmp = p[2 * i + c];
                    p[2 * i + c] = p[2 * j + c];
                    p[2 * j + c] = tmp;
                }
    }
    return p;
}

/* Area integrals of a counter-clockwise polygon relative to origin o: m = (∫1, ∫x, ∫y,
 * ∫x², ∫xy, ∫y²) by Green's theorem, edge by edge with c_i = x_i y_{i+1} - x_{i+1} y_i
 * (C. Steger, On the Calculation of Arbitrary Moments of Polygons, TU München
 * FGBV-96-05, 1996): ∫1 = Σc/2, ∫x = Σ(x_i + x_{i+1})c/6,
 * ∫x² = Σ(x_i² + x_i x_{i+1} + x_{i+1}²)c/12, ∫xy = Σ(2x_i y_i + x_i y_{i+1} + x_{i+1} y_i
 * + 2 x_{i+1} y_{i+1})c/24. */
static void polygon_integrals(int n, const double *p, const double o[2], double m[6])
{
    memset(m, 0, 6 * sizeof *m);
    for (int i = 0; i < n; ++i) {
        int j = (i + 1) % n;
        double x0 = p[2 * i] - o[0], y0 = p[2 * i + 1] - o[1], x1 = p[2 * j] - o[0], y1 = p[2 * j + 1] - o[1];
        double c = x0 * y1 - x1 * y0;
        m[0] += c / 2;
        m[1] += (x0 + x1) * c / 6;
        m[2] += (y0 + y1) * c / 6;
        m[3] += (x0 * x0 + x0 * x1 + x1 * x1) * c / 12;
        m[4] += (2 * x0 * y0 + x0 * y1 + x1 * y0 + 2 * x1 * y1) * c / 24;
        m[5] += (y0 * y0 + y0 * y1 + y1 * y1) * c / 12;
    }
}

/* Area, centroid and central moments of a polygon: a first pass about the vertex mean
 * finds the centroid, a second pass about the centroid gives the moments without
 * the cancellation of the parallel-axis theorem. */
static void polygon_props(int n, const double *p, cs_section_props *pr)
{
    double o[2] = {0, 0}, m[6];
    for (int i = 0; i < n; ++i) {
        o[0] += p[2 * i] / n;
        o[1] += p[2 * i + 1] / n;
    }
    polygon_integrals(n, p, o, m);
    pr->centroid[0] = o[0] + m[1] / m[0];
    pr->centroid[1] = o[1] + m[2] / m[0];
    polygon_integrals(n, p, pr->centroid, m);
    pr->area = m[0];
    pr->I_uu = m[3];
    pr->I_uv = m[4];
    pr->I_vv = m[5];
    pr->max_radius = 0.0;
    for (int i = 0; i < n; ++i)
        pr->max_radius = fmax(pr->max_radius, hypot(p[2 * i] - pr->centroid[0], p[2 * i + 1] - pr->centroid[1]));
}

/* Exact properties: closed forms for the rectangle (∫u² = h w³/12) and the ellipse
 * with semi-axes a, b (A = πab, ∫u² = πa³b/4, ∫v² = πab³/4; Timoshenko & Goodier,
 * Theory of Elasticity, §105), Green's theorem for polygons and the L. */
static void exact_props(const cs_section_def *def, int n, const double *p, cs_section_props *pr)
{
    polygon_props(n, p, pr);
    double w = def->width, h = def->height, a = w / 2, b = h / 2;
    if (def->kind == CS_SECTION_RECTANGLE) {
        *pr = (cs_section_props){.area = w * h, .I_uu = h * w * w * w / 12, .I_vv = w * h * h * h / 12,
                                 .max_radius = hypot(a, b)};
    } else if (def->kind == CS_SECTION_ELLIPSE) {
        *pr = (cs_section_props){.area = CS_PI * a * b, .I_uu = CS_PI * a * a * a * b / 4,
                                 .I_vv = CS_PI * a * b * b * b / 4, .max_radius = fmax(a, b)};
    }
    pr->polar = pr->I_uu + pr->I_vv;
}

/* Element size: mesh_size times the smaller side of the bounding box (for the L, of
 * a leg, i.e. its thickness). */
static double element_size(const cs_section_def *def, int n, const double *p)
{
    if (def->kind == CS_SECTION_L) return def->mesh_size * def->thickness;
    double lo[2], hi[2];
    csi_mesh2d_polygon_box(n, p, lo, hi);
    return def->mesh_size * fmin(hi[0] - lo[0], hi[1] - lo[1]);
}

/* Boundary samples: every boundary vertex followed by the midpoint of its edge. */
static cs_status collect_samples(cs_section *s, cs_error *err)
{
    const csi_mesh2d *m = &s->mesh;
    s->sample = cs_malloc((size_t)(2 * m->nb) * sizeof *s->sample);
    if (!s->sample) return cs_error_set(err, CS_ERR_NOMEM, "section: out of memory");
    for (int k = 0; k < m->nb; ++k) {
        s->sample[2 * k] = m->bnd[k];
        s->sample[2 * k + 1] = csi_warping_midpoint(&s->warp, m->bnd[k], m->bnd[(k + 1) % m->nb]);
    }
    s->nsample = 2 * m->nb;
    return CS_OK;
}

/* Mesh the centroidal outline, solve for ψ and take J from the mesh. */
static cs_status build_fem(cs_section *s, const cs_section_def *def, int n, double *p, cs_error *err)
{
    for (int i = 0; i < n; ++i)
        for (int c = 0; c < 2; ++c) p[2 * i + c] -= s->props.centroid[c];
    double h = element_size(def, n, p);
    double points = csi_mesh2d_point_estimate(n, p, h);
    if (!(points <= CSI_MESH2D_POINTS_MAX))
        return cs_error_set(err, CS_ERR_INVALID,
                            "section: too slender to mesh: about %.3g points (max %g) for elements of "
                            "mesh_size %g times its %s",
                            points, CSI_MESH2D_POINTS_MAX, def->mesh_size,
                            def->kind == CS_SECTION_L ? "thickness" : "smaller side");
    cs_status st = csi_mesh2d_build(n, p, h, &s->mesh, err);
    if (st == CS_OK) st = csi_warping_solve(&s->mesh, &s->warp, err);
    if (st == CS_OK) st = collect_samples(s, err);
    /* J/polar is what the mesh resolves; scaling it by the exact polar moment is the
     * identity for polygons and removes the ellipse polygon's O(N^-4) size error,
     * and keeps J <= polar (J_h = polar_h - ∫|∇ψ_h|² on the mesh). */
    if (st == CS_OK) s->props.J = s->props.polar * (s->warp.J / s->warp.polar);
    return st;
}

/* A property of the unit-size section (value v, of length dimension k) scaled back by 2^(k e)
 * must be a positive normal double: a section 10^-160 m across has an area that underflows
 * and one 10^80 m across moments that overflow, and neither can be computed with. */
static cs_status check_magnitude(const char *name, double v, int k, int e, double size, cs_error *err)
{
    double scaled = ldexp(v, k * e);
    if (isnormal(scaled) && scaled > 0) return CS_OK;
    double log10v = log10(v) + k * e * 0.30102999566398120; /* log10(2) */
    bool big = log10v > 0;
    return cs_error_set(err, CS_ERR_INVALID,
                        "section: %s would be about 10^%.0f, %s the range of double precision (10^%d .. 10^%d): "
                        "the section, %.3g across, is too %s",
                        name, log10v, big ? "above" : "below", DBL_MIN_10_EXP, DBL_MAX_10_EXP, size,
                        big ? "large" : "small");
}

/* Bring the unit-size section built with exponent e back to the input's size (lengths times
 * 2^e): properties, outline, mesh and warping function; first check that every property is
 * representable there. */
static cs_status scale_back(cs_section *s, int n, double *p, int e, double size, cs_error *err)
{
    cs_section_props *pr = &s->props;
    const char *names[6] = {"the area", "the area moment I_uu", "the area moment I_vv", "the polar moment",
                            "the torsion constant J", "the largest radius"};
    const double v[6] = {pr->area, pr->I_uu, pr->I_vv, pr->polar, pr->J, pr->max_radius};
    const int dim[6] = {2, 4, 4, 4, 4, 1};
    for (int k = 0; k < 6; ++k) {
        cs_status st = check_magnitude(names[k], v[k], dim[k], e, size, err);
        if (st != CS_OK) return st;
    }
    pr->area = ldexp(pr->area, 2 * e);
    pr->centroid[0] = ldexp(pr->centroid[0], e), pr->centroid[1] = ldexp(pr->centroid[1], e);
    pr->I_uu = ldexp(pr->I_uu, 4 * e), pr->I_uv = ldexp(pr->I_uv, 4 * e), pr->I_vv = ldexp(pr->I_vv, 4 * e);
    pr->polar = ldexp(pr->polar, 4 * e), pr->J = ldexp(pr->J, 4 * e);
    pr->max_radius = ldexp(pr->max_radius, e);
    csi_mesh2d_scale(n, p, e);
    csi_mesh2d_scale(s->mesh.nv, s->mesh.xy, e);
    csi_warping_scale(&s->warp, e);
    return CS_OK;
}

cs_section *cs_section_create(const cs_section_def *def, cs_error *err)
{
    if (check_def(def, err) != CS_OK) return NULL;
    /* Everything is computed on the section scaled by a power of 2 to unit size, which
     * changes no rounding: there the moments (length^4) and the mesh predicates neither
     * overflow nor underflow, and scale_back refuses what the input's size cannot represent. */
    bool poly = def->kind == CS_SECTION_POLYGON;
    int e = poly ? csi_mesh2d_scale_exponent(def->polygon_count, def->polygon) : ilogb(fmax(def->width, def->height));
    cs_section_def unit = *def;
    unit.width = ldexp(def->width, -e), unit.height = ldexp(def->height, -e);
    unit.thickness = ldexp(def->thickness, -e);
    int n = 0;
    double *p = outline(&unit, &n);
    cs_section *s = p ? cs_calloc(1, sizeof *s) : NULL;
    if (!s) {
        cs_free(p);
        cs_error_set(err, CS_ERR_NOMEM, "section: out of memory");
        return NULL;
    }
    if (poly) csi_mesh2d_scale(n, p, -e);
    double lo[2], hi[2];
    csi_mesh2d_polygon_box(n, p, lo, hi);
    double size = ldexp(fmax(hi[0] - lo[0], hi[1] - lo[1]), e);
    cs_status st = poly ? check_polygon_shape(n, p, err) : CS_OK;
    if (st == CS_OK) {
        exact_props(&unit, n, p, &s->props);
        st = build_fem(s, &unit, n, p, err);
    }
    if (st == CS_OK) st = scale_back(s, n, p, e, size, err);
    s->outline = p, s->noutline = n; /* centroidal after build_fem; kept for cs_section_outline */
    if (st != CS_OK) cs_section_destroy(&s);
    return s;
}

void cs_section_destroy(cs_section **s)
{
    if (!s || !*s) return;
    csi_mesh2d_free(&(*s)->mesh);
    csi_warping_free(&(*s)->warp);
    cs_free((*s)->sample);
    cs_free((*s)->outline);
    cs_free(*s);
    *s = NULL;
}

/* ---- queries ------------------------------------------------------------------------- */

const cs_section_props *cs_section_properties(const cs_section *s) { return s ? &s->props : NULL; }

int cs_section_boundary_count(const cs_section *s) { return s ? s->nsample : 0; }

int cs_section_outline(const cs_section *s, const double **uv)
{
    if (uv) *uv = s ? s->outline : NULL;
    return s ? s->noutline : 0;
}

void cs_section_boundary_sample(const cs_section *s, int k, double uv[2], double grad_psi[2])
{
    assert(s && k >= 0 && k < s->nsample);
    int node = s->sample[k];
    for (int c = 0; c < 2; ++c) {
        uv[c] = s->warp.xy[2 * node + c];
        grad_psi[c] = s->warp.grad[2 * node + c];
    }
}

void cs_section_mesh_size(const cs_section *s, int *nodes, int *triangles)
{
    if (nodes) *nodes = s ? s->warp.nnode : 0;
    if (triangles) *triangles = s ? s->mesh.nt : 0;
}

int cs_section_mesh(const cs_section *s, const double **xy, const int **tri)
{
    if (xy) *xy = s ? s->mesh.xy : NULL;
    if (tri) *tri = s ? s->mesh.tri : NULL;
    return s ? s->mesh.nt : 0;
}

double cs_section_warping(const cs_section *s, const double uv[2])
{
    return s && uv ? csi_warping_value(&s->warp, uv) : 0.0;
}

/* Appendix A.3: σ_zz = E (ε - u κ1 - v κ2), torsional shear G τ (∂ψ/∂u - v, ∂ψ/∂v + u),
 * σ_v = sqrt(σ_zz² + 3 |shear|²); σ_v² is subharmonic, so its maximum is on ∂Ω. At a maximizing
 * sample, ∂σ_v/∂(ε, κ1, κ2) = E σ_zz (1, −u, −v)/σ_v and ∂σ_v/∂τ = 3 G² τ |(∂ψ/∂u − v, ∂ψ/∂v + u)|²/σ_v;
 * samples that tie exactly (a whole side of a rectangle under bending about one axis) share the
 * maximum, and their gradients are averaged (the central difference of the maximum across the kink). */
/* The maximum alone: σ_v² compared and one square root at the end (sqrt is monotone and correctly
 * rounded, so the result equals the largest σ_v of the samples bit for bit), the samples read
 * straight from the warping solution. The studio's replies and every stress report take this path. */
static double max_von_mises_value(const cs_section *s, double youngs, double shear, const cs_section_strain *strain)
{
    const double *xy = s->warp.xy, *gp = s->warp.grad;
    double e = strain->axial, k0 = strain->kappa[0], k1 = strain->kappa[1], gt = shear * strain->twist;
    double best = 0.0;
    for (int k = 0; k < s->nsample; ++k) {
        int node = s->sample[k];
        double u = xy[2 * node], v = xy[2 * node + 1];
        double szz = youngs * (e - u * k0 - v * k1), tu = gt * (gp[2 * node] - v), tv = gt * (gp[2 * node + 1] + u);
        double v2 = szz * szz + 3 * (tu * tu + tv * tv); /* the same operations as below */
        if (v2 > best) best = v2; /* a NaN sample never wins, as below */
    }
    return sqrt(best);
}

double cs_section_max_von_mises_grad(const cs_section *s, double youngs, double shear,
                                     const cs_section_strain *strain, cs_section_strain *grad)
{
    if (grad) *grad = (cs_section_strain){0, {0, 0}, 0};
    if (!s || !strain) return NAN;
    if (!grad) return max_von_mises_value(s, youngs, shear, strain);
    double best = 0.0, acc[4] = {0, 0, 0, 0};
    int ties = 0;
    for (int k = 0; k < s->nsample; ++k) {
        double uv[2], g[2];
        cs_section_boundary_sample(s, k, uv, g);
        double szz = youngs * (strain->axial - uv[0] * strain->kappa[0] - uv[1] * strain->kappa[1]);
        double wu = g[0] - uv[1], wv = g[1] + uv[0];
        double tu = shear * strain->twist * wu, tv = shear * strain->twist * wv;
        double v = sqrt(szz * szz + 3 * (tu * tu + tv * tv));
        if (!(v >= best)) continue;
        if (v > best) best = v, ties = 0, acc[0] = acc[1] = acc[2] = acc[3] = 0;
        if (!grad || !(v > 0)) continue;
        acc[0] += szz, acc[1] -= szz * uv[0], acc[2] -= szz * uv[1], acc[3] += strain->twist * (wu * wu + wv * wv);
        ++ties;
    }
    if (grad && ties > 0) { /* zero stress: the kink of |·|, gradient 0 (docs/equations.md "Stress") */
        double a = youngs / (best * ties);
        *grad = (cs_section_strain){a * acc[0], {a * acc[1], a * acc[2]}, 3 * shear * shear * acc[3] / (best * ties)};
    }
    return best;
}

double cs_section_max_von_mises(const cs_section *s, double youngs, double shear,
                                const cs_section_strain *strain)
{
    return cs_section_max_von_mises_grad(s, youngs, shear, strain, NULL);
}

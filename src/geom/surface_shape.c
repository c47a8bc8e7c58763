/* Named target surfaces (cshell/surface_shape.h): exact control nets for the saddle (a
 * biquadratic Bézier patch) and the vault (rational quadratic circular arcs, The NURBS Book
 * §7.3), least-squares fits for the dome and the bumps. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cshell/surface_shape.h"

static const char *const kind_names[] = {"dome", "saddle", "vault", "bumps"};
enum { NKINDS = sizeof kind_names / sizeof kind_names[0] };

cs_surface_shape_def cs_surface_shape_def_default(cs_surface_kind kind)
{
    cs_surface_shape_def d;
    memset(&d, 0, sizeof d);
    d.kind = kind;
    d.size = 1, d.length = 0, d.height = 0.3;
    d.bumps = 2, d.bump_width = 0.3;
    d.control_points = 12, d.samples = 64;
    return d;
}

const char *cs_surface_kind_name(cs_surface_kind kind)
{
    return (unsigned)kind < NKINDS ? kind_names[kind] : "?";
}

bool cs_surface_kind_from_name(const char *name, cs_surface_kind *out)
{
    for (int k = 0; name && k < NKINDS; ++k)
        if (strcmp(name, kind_names[k]) == 0) {
            *out = (cs_surface_kind)k;
            return true;
        }
    return false;
}

/* The closed forms of the fitted shapes at plan point (x, y). */
static double dome_z(const cs_surface_shape_def *d, double x, double y)
{
    double r = d->size / sqrt(2.0), R = (r * r + d->height * d->height) / (2 * d->height);
    return sqrt(fmax(R * R - x * x - y * y, 0)) - (R - d->height);
}

static double bumps_z(const cs_surface_shape_def *d, double x, double y)
{
    double cell = d->size / (double)d->bumps, sigma = d->bump_width * cell, z = 0;
    for (int64_t a = 0; a < d->bumps; ++a)
        for (int64_t b = 0; b < d->bumps; ++b) {
            double cx = ((double)a + 0.5) * cell - 0.5 * d->size, cy = ((double)b + 0.5) * cell - 0.5 * d->size;
            double r2 = (x - cx) * (x - cx) + (y - cy) * (y - cy);
            z += exp(-r2 / (2 * sigma * sigma));
        }
    return d->height * z;
}

static cs_surface *fitted(const cs_surface_shape_def *d, double *fit_error, cs_error *err)
{
    int64_t m = d->samples;
    double *X = cs_malloc(sizeof(double) * 3 * (size_t)(m * m));
    if (!X) {
        cs_error_set(err, CS_ERR_NOMEM, "%s: out of memory", cs_surface_kind_name(d->kind));
        return NULL;
    }
    for (int64_t j = 0; j < m; ++j)
        for (int64_t i = 0; i < m; ++i) {
            double *x = X + 3 * (j * m + i);
            x[0] = d->size * ((double)i / (double)(m - 1) - 0.5);
            x[1] = d->size * ((double)j / (double)(m - 1) - 0.5);
            x[2] = d->kind == CS_SURFACE_DOME ? dome_z(d, x[0], x[1]) : bumps_z(d, x[0], x[1]);
        }
    cs_surface_fit_def f = cs_surface_fit_def_default();
    f.nsamples[0] = f.nsamples[1] = m;
    f.samples = X;
    f.ncontrol[0] = f.ncontrol[1] = d->control_points;
    cs_surface *s = cs_surface_fit(&f, fit_error, err);
    cs_free(X);
    return s;
}

/* z = height ((2u − 1)² − (2v − 1)²): (2u − 1)² has the quadratic Bézier coefficients (1, −1, 1). */
static cs_surface *saddle(const cs_surface_shape_def *d, cs_error *err)
{
    static const double knots[6] = {0, 0, 0, 1, 1, 1}, c[3] = {1, -1, 1};
    double P[27];
    for (int j = 0; j < 3; ++j)
        for (int i = 0; i < 3; ++i) {
            double *x = P + 3 * (3 * j + i);
            x[0] = d->size * (0.5 * i - 0.5), x[1] = d->size * (0.5 * j - 0.5), x[2] = d->height * (c[i] - c[j]);
        }
    cs_surface_def s = cs_surface_def_default();
    s.degree[0] = s.degree[1] = 2, s.ncontrol[0] = s.ncontrol[1] = 3;
    s.knots[0] = s.knots[1] = knots, s.points = P;
    return cs_surface_create(&s, err);
}

/* The arc of span size and rise h: centre (0, h − R), R = (size²/4 + h²)/(2h), half opening angle
 * φ (sin φ = size / 2R); two rational quadratic segments [−φ, 0], [0, φ], each with its middle
 * control point at R / cos(φ/2) on the bisector and weight cos(φ/2) (The NURBS Book eq. 7.8). */
static cs_surface *vault(const cs_surface_shape_def *d, cs_error *err)
{
    static const double ku[8] = {0, 0, 0, 0.5, 0.5, 1, 1, 1}, kv[4] = {0, 0, 1, 1};
    double h = d->height, R = (0.25 * d->size * d->size + h * h) / (2 * h), zc = h - R;
    double phi = atan2(0.5 * d->size, R - h), len = d->length > 0 ? d->length : d->size;
    double P[30], W[10];
    for (int i = 0; i < 5; ++i) {
        double theta = phi * (0.5 * i - 1), r = (i % 2) ? R / cos(0.5 * phi) : R, w = (i % 2) ? cos(0.5 * phi) : 1;
        for (int j = 0; j < 2; ++j) {
            double *x = P + 3 * (5 * j + i);
            x[0] = r * sin(theta), x[1] = len * (j - 0.5), x[2] = zc + r * cos(theta);
            if (i % 4 == 0) x[0] = d->size * (0.25 * i - 0.5), x[2] = 0; /* the springings, exactly */
            if (i == 2) x[0] = 0, x[2] = h;                               /* the crown, exactly */
            W[5 * j + i] = w;
        }
    }
    cs_surface_def s = cs_surface_def_default();
    s.degree[0] = 2, s.degree[1] = 1, s.ncontrol[0] = 5, s.ncontrol[1] = 2;
    s.knots[0] = ku, s.knots[1] = kv, s.points = P, s.weights = W;
    return cs_surface_create(&s, err);
}

cs_surface *cs_surface_shape(const cs_surface_shape_def *def, double *fit_error, cs_error *err)
{
    if (!def || (unsigned)def->kind >= NKINDS) {
        cs_error_set(err, CS_ERR_INVALID, "surface shape: NULL definition or unknown kind");
        return NULL;
    }
    const char *name = kind_names[def->kind];
    if (fit_error) *fit_error = 0;
#define BAD(...) (cs_error_set(err, CS_ERR_INVALID, __VA_ARGS__), (cs_surface *)NULL)
    if (!(def->size > 0 && def->size <= 1e6)) return BAD("%s: size %g is outside (0, 1e6] m", name, def->size);
    if (!(def->height > 0 && def->height <= 1e6)) return BAD("%s: height %g is outside (0, 1e6] m", name, def->height);
    if (!(def->length >= 0 && def->length <= 1e6)) return BAD("%s: length %g is outside [0, 1e6] m", name, def->length);
    switch (def->kind) {
    case CS_SURFACE_DOME:
        if (def->height > def->size / sqrt(2.0) * (1 + 1e-12))
            return BAD("dome: height %g is above the half diagonal %g of the plan (a hemisphere)", def->height,
                       def->size / sqrt(2.0));
        break;
    case CS_SURFACE_VAULT:
        if (def->height > 0.5 * def->size * (1 + 1e-12))
            return BAD("vault: height %g is above half the span %g (a half circle)", def->height, 0.5 * def->size);
        break;
    case CS_SURFACE_BUMPS:
        if (def->bumps < 1 || def->bumps > 16) return BAD("bumps: bumps %lld is outside 1..16", (long long)def->bumps);
        if (!(def->bump_width > 0 && def->bump_width <= 2))
            return BAD("bumps: bump width %g is outside (0, 2]", def->bump_width);
        break;
    default: break;
    }
    if (def->kind == CS_SURFACE_DOME || def->kind == CS_SURFACE_BUMPS) {
        if (def->control_points < 4 || def->control_points > 200)
            return BAD("%s: control points %lld is outside 4..200", name, (long long)def->control_points);
        if (def->samples < def->control_points || def->samples > 2000)
            return BAD("%s: samples %lld is outside %lld..2000 (at least the control points)", name,
                       (long long)def->samples, (long long)def->control_points);
        return fitted(def, fit_error, err);
    }
#undef BAD
    return def->kind == CS_SURFACE_SADDLE ? saddle(def, err) : vault(def, err);
}

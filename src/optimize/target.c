/* The target-fitting term T of design optimization (thesis eq. 3.4; design note in
 * cshell/target.h). */
#include "cshell/target.h"

#include <math.h>
#include <string.h>

#include "geom/vec3.h"

struct cs_target {
    double weight, length_scale;
    const cs_trimesh *mesh;
    int64_t n;
    double *positions; /* 3 n, or NULL */
    double *ws, *wt;   /* n normalized weights each, or NULL without that term */
};

cs_target_def cs_target_def_default(void)
{
    return (cs_target_def){.weight = 1.0, .length_scale = 0.0, .mesh = NULL, .njoints = 0, .positions = NULL,
                           .surface_weights = NULL, .position_weights = NULL};
}

/* n weights from w (NULL: uniform), normalized to sum one, into out. */
static cs_status normalize(const double *w, int64_t n, const char *field, double *out, cs_error *err)
{
    double sum = 0;
    for (int64_t j = 0; j < n; ++j) {
        double x = w ? w[j] : 1.0;
        if (!(x >= 0) || !isfinite(x))
            return cs_error_set(err, CS_ERR_INVALID, "target: %s[%lld] = %g must be finite and non-negative", field,
                                (long long)j, x);
        sum += x;
    }
    if (!(sum > 0) || !isfinite(sum))
        return cs_error_set(err, CS_ERR_INVALID, "target: %s must have a positive finite sum (it is %g)", field, sum);
    for (int64_t j = 0; j < n; ++j) out[j] = (w ? w[j] : 1.0) / sum;
    return CS_OK;
}

static cs_status check_def(const cs_target_def *d, cs_error *err)
{
    if (!d) return cs_error_set(err, CS_ERR_INVALID, "target: the definition is NULL");
    if (!(d->weight >= 0) || !isfinite(d->weight))
        return cs_error_set(err, CS_ERR_INVALID, "target: weight = %g must be finite and non-negative", d->weight);
    if (!(d->length_scale > 0) || !isfinite(d->length_scale))
        return cs_error_set(err, CS_ERR_INVALID,
                            "target: length_scale = %g must be a positive length (the deployed bounding-box diagonal)",
                            d->length_scale);
    if (d->njoints < 1) return cs_error_set(err, CS_ERR_INVALID, "target: njoints = %lld must be positive", (long long)d->njoints);
    if (!d->mesh && !d->positions)
        return cs_error_set(err, CS_ERR_INVALID, "target: needs a mesh, target positions or both");
    if (!d->mesh && d->surface_weights)
        return cs_error_set(err, CS_ERR_INVALID, "target: surface_weights are given without a mesh");
    if (!d->positions && d->position_weights)
        return cs_error_set(err, CS_ERR_INVALID, "target: position_weights are given without target positions");
    if (d->positions)
        for (int64_t j = 0; j < d->njoints; ++j)
            for (int k = 0; k < 3; ++k)
                if (!(fabs(d->positions[3 * j + k]) <= 1e150))
                    return cs_error_set(err, CS_ERR_INVALID,
                                        "target: positions of joint %lld are not finite or beyond 1e150", (long long)j);
    if (d->length_scale > 1e150 || d->weight / (d->length_scale * d->length_scale) > 1e150)
        return cs_error_set(err, CS_ERR_INVALID, "target: weight / length_scale^2 = %g / %g^2 is out of range",
                            d->weight, d->length_scale);
    return CS_OK;
}

cs_target *cs_target_create(const cs_target_def *def, cs_error *err)
{
    if (check_def(def, err) != CS_OK) return NULL;
    size_t n = (size_t)def->njoints;
    cs_target *t = cs_calloc(1, sizeof *t);
    if (!t) goto nomem;
    *t = (cs_target){.weight = def->weight, .length_scale = def->length_scale, .mesh = def->mesh, .n = def->njoints};
    if (def->positions) {
        t->positions = cs_malloc(3 * n * sizeof *t->positions);
        t->wt = cs_malloc(n * sizeof *t->wt);
        if (!t->positions || !t->wt) goto nomem;
        memcpy(t->positions, def->positions, 3 * n * sizeof *t->positions);
        if (normalize(def->position_weights, def->njoints, "position_weights", t->wt, err) != CS_OK) goto fail;
    }
    if (def->mesh) {
        t->ws = cs_malloc(n * sizeof *t->ws);
        if (!t->ws) goto nomem;
        if (normalize(def->surface_weights, def->njoints, "surface_weights", t->ws, err) != CS_OK) goto fail;
    }
    return t;
nomem:
    cs_error_set(err, CS_ERR_NOMEM, "target: out of memory (%lld joints)", (long long)n);
fail:
    cs_target_destroy(&t);
    return NULL;
}

void cs_target_destroy(cs_target **t)
{
    if (!t || !*t) return;
    cs_free((*t)->positions), cs_free((*t)->ws), cs_free((*t)->wt);
    cs_free(*t);
    *t = NULL;
}

int64_t cs_target_njoints(const cs_target *t) { CS_ASSERT(t); return t->n; }
const double *cs_target_surface_weights(const cs_target *t) { CS_ASSERT(t); return t->ws; }
const double *cs_target_position_weights(const cs_target *t) { CS_ASSERT(t); return t->wt; }

static cs_status check_joints(const cs_target *t, const double *x, cs_error *err)
{
    for (int64_t j = 0; j < t->n; ++j)
        for (int k = 0; k < 3; ++k)
            if (!(fabs(x[3 * j + k]) <= 1e150))
                return cs_error_set(err, CS_ERR_INVALID, "target: joint %lld at (%g, %g, %g) is not finite or beyond 1e150",
                                    (long long)j, x[3 * j], x[3 * j + 1], x[3 * j + 2]);
    return CS_OK;
}

/* T, its gradient (overwritten, or added when add) and Hessian blocks (overwritten). */
static cs_status eval(const cs_target *t, const double *joints, double *value, double *grad, bool add,
                     double *hess_blocks, cs_error *err)
{
    CS_ASSERT(t && joints);
    cs_status st = check_joints(t, joints, err);
    if (st != CS_OK) return st;
    /* eq. 3.4: T = c/2 Σ (...), c = w_T / l0² */
    double c = t->weight / (t->length_scale * t->length_scale), sum = 0;
    for (int64_t j = 0; j < t->n; ++j) {
        const double *x = joints + 3 * j;
        double g[3] = {0, 0, 0}, H[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
        if (t->mesh) {
            cs_trimesh_hit hit;
            st = cs_trimesh_closest(t->mesh, x, &hit, err); /* x checked: cannot fail */
            CS_ASSERT(st == CS_OK);
            double w = t->ws[j];
            sum += w * hit.sqdist;
            for (int k = 0; k < 3; ++k) g[k] += w * (x[k] - hit.point[k]);
            for (int k = 0; k < 9; ++k) H[k] += w * hit.hessian[k];
        }
        if (t->positions) {
            double w = t->wt[j], d[3];
            v3_sub(x, t->positions + 3 * j, d);
            sum += w * v3_dot(d, d);
            for (int k = 0; k < 3; ++k) g[k] += w * d[k];
            H[0] += w, H[4] += w, H[8] += w;
        }
        if (grad)
            for (int k = 0; k < 3; ++k) grad[3 * j + k] = (add ? grad[3 * j + k] : 0) + c * g[k];
        if (hess_blocks)
            for (int k = 0; k < 9; ++k) hess_blocks[9 * j + k] = c * H[k];
    }
    if (value) *value = 0.5 * c * sum;
    return CS_OK;
}

cs_status cs_target_eval(const cs_target *t, const double *joints, double *value, double *grad, double *hess_blocks,
                         cs_error *err)
{
    return eval(t, joints, value, grad, false, hess_blocks, err);
}

static cs_status potential_eval(void *ctx, const double *joints, double *energy, double *grad, double *hess,
                                cs_error *err)
{
    return eval(ctx, joints, energy, grad, true, hess, err);
}

cs_joint_potential cs_target_joint_potential(const cs_target *t)
{
    CS_ASSERT(t);
    /* the linkage only reads through ctx; the potential's context is not const */
    return (cs_joint_potential){.ctx = (void *)t, .eval = potential_eval};
}

cs_status cs_target_deviations(const cs_target *t, const double *joints, double *dev, cs_error *err)
{
    CS_ASSERT(t && joints && dev);
    cs_status st = check_joints(t, joints, err);
    if (st != CS_OK) return st;
    for (int64_t j = 0; j < t->n; ++j) {
        const double *x = joints + 3 * j;
        if (t->mesh) {
            cs_trimesh_hit hit;
            st = cs_trimesh_closest(t->mesh, x, &hit, err);
            CS_ASSERT(st == CS_OK);
            dev[j] = sqrt(hit.sqdist);
        } else {
            double d[3];
            v3_sub(x, t->positions + 3 * j, d);
            dev[j] = v3_norm(d);
        }
    }
    return CS_OK;
}

double cs_target_length_scale(const double *points, int64_t n)
{
    if (n < 1) return 0;
    CS_ASSERT(points);
    double lo[3], hi[3], d[3];
    v3_copy(points, lo), v3_copy(points, hi);
    for (int64_t i = 1; i < n; ++i)
        for (int k = 0; k < 3; ++k) lo[k] = fmin(lo[k], points[3 * i + k]), hi[k] = fmax(hi[k], points[3 * i + k]);
    v3_sub(hi, lo, d);
    return v3_norm(d);
}

/* Projection of kit elements onto parts (thesis §5.5–5.6, eq. 5.5–5.9; cshell/kit.h design note,
 * docs/kit.md): canonical points per element, k-means++ initialization, alternating assignment and
 * part updates, and the gradient at a fixed assignment. */
#include "cshell/kit.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

struct cs_kit_projection {
    cs_kit_projection_def def;
    int64_t nvars, nel;
    cs_kit_element *el;
    int64_t count[CS_KIT_NKINDS];
    double *P[CS_KIT_NKINDS];     /* parts in canonical units (lengths / l_ρ, angles) */
    double *parts[CS_KIT_NKINDS]; /* the same in m and rad */
    int64_t *assign;
    bool *mirror;
    double *y;                    /* canonical point of every element (2 slots) */
    double lrho;                  /* 0 until set */
    bool have_parts;              /* fixed parts: given by cs_kit_projection_set_values */
    double *hist;
    int64_t nhist, cap;
    uint64_t rng;
    double *sum, *dist; /* scratch: 3 per part of the largest kind, 1 per element */
    int64_t *idx;       /* scratch: 1 per element */
};

int cs_kit_kind_size(cs_kit_kind kind) { return kind == CS_KIT_LINEAR ? 2 : 1; }

cs_kit_projection_def cs_kit_projection_def_default(void)
{
    cs_kit_projection_def d;
    d.nparts[CS_KIT_LINEAR] = 4, d.nparts[CS_KIT_END] = 2, d.nparts[CS_KIT_ANGULAR] = 3;
    d.weight = 1;
    d.length_scale = 0;
    d.seed = 1;
    d.max_iterations = 100;
    d.fixed_parts = false;
    return d;
}

/* splitmix64: a small seeded generator, so that a seed gives the same kit everywhere. */
static double next_uniform(uint64_t *s)
{
    uint64_t z = (*s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
    return (double)(z >> 11) * 0x1.0p-53;
}

cs_kit_projection *cs_kit_projection_create(int64_t nvars, int64_t nelements, const cs_kit_element *elements,
                                            const cs_kit_projection_def *def, cs_error *err)
{
    CS_ASSERT(def && (elements || nelements == 0));
    if (!(def->weight >= 0) || !isfinite(def->weight) || !(def->length_scale >= 0) || !isfinite(def->length_scale) ||
        def->max_iterations < 1 || (def->fixed_parts && !(def->length_scale > 0))) {
        cs_error_set(err, CS_ERR_INVALID, "kit projection: weight must be >= 0, length_scale >= 0 (> 0 with fixed "
                                          "parts), max_iterations >= 1");
        return NULL;
    }
    int64_t count[CS_KIT_NKINDS] = {0, 0, 0};
    for (int64_t i = 0; i < nelements; ++i) {
        const cs_kit_element *e = &elements[i];
        if ((int)e->kind < 0 || e->kind >= CS_KIT_NKINDS || e->var < 0 || e->var + cs_kit_kind_size(e->kind) > nvars) {
            cs_error_set(err, CS_ERR_INVALID, "kit projection: element %lld lies outside the %lld parameters",
                         (long long)i, (long long)nvars);
            return NULL;
        }
        count[e->kind]++;
    }
    static const char *const names[] = {"linear", "end", "angular"};
    for (int k = 0; k < CS_KIT_NKINDS; ++k)
        if (def->nparts[k] < 0 || (count[k] > 0 && def->nparts[k] < 1)) {
            cs_error_set(err, CS_ERR_INVALID, "kit projection: %lld %s elements need at least one %s part",
                         (long long)count[k], names[k], names[k]);
            return NULL;
        }
    cs_kit_projection *pr = cs_calloc(1, sizeof *pr);
    bool ok = pr != NULL;
    if (ok) {
        pr->def = *def, pr->nvars = nvars, pr->nel = nelements;
        memcpy(pr->count, count, sizeof count);
        pr->el = cs_malloc(sizeof *pr->el * (size_t)(nelements + 1));
        pr->assign = cs_calloc((size_t)(nelements + 1), sizeof(int64_t));
        pr->mirror = cs_calloc((size_t)(nelements + 1), sizeof(bool));
        pr->y = cs_calloc((size_t)(2 * nelements + 2), sizeof(double));
        pr->cap = 2 * (int64_t)def->max_iterations + 2;
        pr->hist = cs_malloc(sizeof(double) * (size_t)pr->cap);
        int64_t mmax = 0;
        for (int k = 0; k < CS_KIT_NKINDS; ++k) mmax = def->nparts[k] > mmax ? def->nparts[k] : mmax;
        pr->sum = cs_malloc(sizeof(double) * (size_t)(3 * mmax + 1));
        pr->dist = cs_malloc(sizeof(double) * (size_t)(nelements + 1));
        pr->idx = cs_malloc(sizeof(int64_t) * (size_t)(nelements + 1));
        ok = pr->el && pr->assign && pr->mirror && pr->y && pr->hist && pr->sum && pr->dist && pr->idx;
        for (int k = 0; k < CS_KIT_NKINDS && ok; ++k) {
            size_t n = (size_t)(def->nparts[k] * cs_kit_kind_size((cs_kit_kind)k) + 1);
            pr->P[k] = cs_calloc(n, sizeof(double)), pr->parts[k] = cs_calloc(n, sizeof(double));
            ok = pr->P[k] && pr->parts[k];
        }
    }
    if (!ok) {
        cs_kit_projection_destroy(&pr);
        cs_error_set(err, CS_ERR_NOMEM, "out of memory creating a kit projection");
        return NULL;
    }
    memcpy(pr->el, elements, sizeof *pr->el * (size_t)nelements);
    pr->lrho = def->length_scale;
    return pr;
}

void cs_kit_projection_destroy(cs_kit_projection **pr)
{
    if (!pr || !*pr) return;
    cs_kit_projection *p = *pr;
    for (int k = 0; k < CS_KIT_NKINDS; ++k) cs_free(p->P[k]), cs_free(p->parts[k]);
    cs_free(p->el), cs_free(p->assign), cs_free(p->mirror), cs_free(p->y), cs_free(p->hist);
    cs_free(p->sum), cs_free(p->dist), cs_free(p->idx);
    cs_free(p);
    *pr = NULL;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* Check q̃ at the elements and set l_ρ (the median element length) when not yet set. */
static cs_status check_and_scale(cs_kit_projection *pr, const double *qt, cs_error *err)
{
    int64_t nl = 0;
    for (int64_t i = 0; i < pr->nel; ++i) {
        const cs_kit_element *e = &pr->el[i];
        for (int k = 0; k < cs_kit_kind_size(e->kind); ++k) {
            double v = qt[e->var + k];
            if (!isfinite(v) || (e->kind != CS_KIT_ANGULAR && !(v > 0)))
                return cs_error_set(err, CS_ERR_INVALID, "kit projection: element %lld: parameter %d = %.17g is %s",
                                    (long long)i, k, v, isfinite(v) ? "not a positive length" : "not finite");
            if (e->kind != CS_KIT_ANGULAR) nl++;
        }
    }
    if (pr->lrho > 0) return CS_OK;
    if (nl == 0) {
        pr->lrho = 1;
        return CS_OK;
    }
    double *l = cs_malloc(sizeof(double) * (size_t)nl);
    if (!l) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    int64_t n = 0;
    for (int64_t i = 0; i < pr->nel; ++i)
        if (pr->el[i].kind != CS_KIT_ANGULAR)
            for (int k = 0; k < cs_kit_kind_size(pr->el[i].kind); ++k) l[n++] = qt[pr->el[i].var + k];
    qsort(l, (size_t)n, sizeof(double), cmp_double);
    pr->lrho = n % 2 ? l[n / 2] : 0.5 * (l[n / 2 - 1] + l[n / 2]);
    cs_free(l);
    return CS_OK;
}

/* Canonical point of element i at q̃ with its orientation: the sorted form when orient is true
 * (the better orientation for sorted parts), else the kept mirror flag. */
static void canonical(cs_kit_projection *pr, const double *qt, int64_t i, bool orient)
{
    const cs_kit_element *e = &pr->el[i];
    const double *v = qt + e->var;
    double *y = pr->y + 2 * i;
    if (e->kind == CS_KIT_ANGULAR) {
        if (orient) pr->mirror[i] = v[0] < 0;
        y[0] = pr->mirror[i] ? -v[0] : v[0];
    } else if (e->kind == CS_KIT_END) {
        pr->mirror[i] = false;
        y[0] = v[0] / pr->lrho;
    } else {
        if (orient) pr->mirror[i] = v[0] > v[1];
        int a = pr->mirror[i] ? 1 : 0;
        y[0] = v[a] / pr->lrho, y[1] = v[1 - a] / pr->lrho;
    }
}

/* ½ ‖P_c − y‖² of element i against part c. */
static double rho(const cs_kit_projection *pr, int64_t i, int64_t c)
{
    cs_kit_kind k = pr->el[i].kind;
    int d = cs_kit_kind_size(k);
    double s = 0;
    for (int a = 0; a < d; ++a) {
        double r = pr->P[k][d * c + a] - pr->y[2 * i + a];
        s += r * r;
    }
    return 0.5 * s;
}

static double energy(const cs_kit_projection *pr)
{
    double P = 0;
    for (int64_t i = 0; i < pr->nel; ++i)
        P += pr->def.weight / (double)pr->count[pr->el[i].kind] * rho(pr, i, pr->assign[i]);
    return P;
}

/* Part update (eq. 5.8): every part with elements moves to their mean; the others stay (all of them
 * with fixed parts: the kit's, thesis §5.8). */
static void update_parts(cs_kit_projection *pr)
{
    if (pr->def.fixed_parts) return;
    for (int k = 0; k < CS_KIT_NKINDS; ++k) {
        int d = cs_kit_kind_size((cs_kit_kind)k);
        int64_t m = pr->def.nparts[k];
        double *sum = pr->sum;
        memset(sum, 0, sizeof(double) * (size_t)(3 * m));
        for (int64_t i = 0; i < pr->nel; ++i) {
            if (pr->el[i].kind != (cs_kit_kind)k) continue;
            int64_t c = pr->assign[i];
            for (int a = 0; a < d; ++a) sum[3 * c + a] += pr->y[2 * i + a];
            sum[3 * c + 2] += 1;
        }
        for (int64_t c = 0; c < m; ++c)
            if (sum[3 * c + 2] > 0)
                for (int a = 0; a < d; ++a) pr->P[k][d * c + a] = sum[3 * c + a] / sum[3 * c + 2];
    }
}

/* Assignment (eq. 5.7): the nearest part, the current one kept on a tie; returns the changes. */
static int64_t assign_parts(cs_kit_projection *pr, bool first)
{
    int64_t changed = 0;
    for (int64_t i = 0; i < pr->nel; ++i) {
        int64_t m = pr->def.nparts[pr->el[i].kind], best = first ? 0 : pr->assign[i];
        double rb = rho(pr, i, best);
        for (int64_t c = 0; c < m; ++c) {
            double r = rho(pr, i, c);
            if (r < rb) rb = r, best = c;
        }
        if (first || best != pr->assign[i]) changed++;
        pr->assign[i] = best;
    }
    return changed;
}

/* k-means++ initialization per kind (thesis §5.5 "Initialization"). */
static void init_parts(cs_kit_projection *pr)
{
    pr->rng = pr->def.seed;
    double *dist = pr->dist;
    int64_t *idx = pr->idx;
    for (int k = 0; k < CS_KIT_NKINDS; ++k) {
        int d = cs_kit_kind_size((cs_kit_kind)k);
        int64_t n = 0;
        for (int64_t i = 0; i < pr->nel; ++i)
            if (pr->el[i].kind == (cs_kit_kind)k) idx[n++] = i;
        if (n == 0) continue;
        for (int64_t c = 0; c < pr->def.nparts[k]; ++c) {
            double total = 0;
            for (int64_t j = 0; j < n && c > 0; ++j) {
                double best = INFINITY;
                for (int64_t p = 0; p < c; ++p) {
                    best = fmin(best, 2 * rho(pr, idx[j], p));
                }
                dist[j] = best, total += best;
            }
            int64_t pick = 0;
            double u = next_uniform(&pr->rng);
            if (!(total > 0)) {
                pick = (int64_t)(u * (double)n);
                if (pick >= n) pick = n - 1;
            } else {
                double acc = 0, target = u * total;
                pick = -1;
                for (int64_t j = 0; j < n; ++j) {
                    acc += dist[j];
                    if (dist[j] > 0 && acc >= target) {
                        pick = j;
                        break;
                    }
                }
                for (int64_t j = n - 1; pick < 0 && j >= 0; --j)
                    if (dist[j] > 0) pick = j;
            }
            for (int a = 0; a < d; ++a) pr->P[k][d * c + a] = pr->y[2 * idx[pick] + a];
        }
    }
}

/* Parts in metres and radians from the canonical ones (fixed parts stay exactly as given). */
static void export_parts(cs_kit_projection *pr)
{
    if (pr->def.fixed_parts) return;
    for (int k = 0; k < CS_KIT_NKINDS; ++k) {
        double s = k == CS_KIT_ANGULAR ? 1.0 : pr->lrho;
        for (int64_t a = 0; a < pr->def.nparts[k] * cs_kit_kind_size((cs_kit_kind)k); ++a)
            pr->parts[k][a] = s * pr->P[k][a];
    }
}

static void record(cs_kit_projection *pr)
{
    if (pr->nhist < pr->cap) pr->hist[pr->nhist++] = energy(pr);
}

cs_status cs_kit_projection_solve(cs_kit_projection *pr, const double *qt, double *P, cs_error *err)
{
    CS_ASSERT(pr && qt && P);
    if (pr->def.fixed_parts && !pr->have_parts)
        return cs_error_set(err, CS_ERR_INVALID, "kit projection: the fixed parts have not been given");
    cs_status st = check_and_scale(pr, qt, err);
    if (st != CS_OK) return st;
    for (int64_t i = 0; i < pr->nel; ++i) canonical(pr, qt, i, true);
    if (!pr->def.fixed_parts) init_parts(pr);
    pr->nhist = 0;
    assign_parts(pr, true);
    record(pr);
    st = CS_NOT_CONVERGED;
    for (int it = 0; it < pr->def.max_iterations; ++it) {
        update_parts(pr);
        record(pr);
        if (assign_parts(pr, false) == 0) {
            st = CS_OK;
            break;
        }
        record(pr);
    }
    export_parts(pr);
    *P = energy(pr);
    if (st != CS_OK)
        cs_error_set(err, st, "kit projection: assignments still changing after %d rounds", pr->def.max_iterations);
    return st;
}

cs_status cs_kit_projection_fixed(cs_kit_projection *pr, const double *qt, double *P, double *grad, cs_error *err)
{
    CS_ASSERT(pr && qt && P);
    cs_status st = check_and_scale(pr, qt, err);
    if (st != CS_OK) return st;
    for (int64_t i = 0; i < pr->nel; ++i) canonical(pr, qt, i, false);
    update_parts(pr);
    export_parts(pr);
    *P = energy(pr);
    if (!grad) return CS_OK;
    memset(grad, 0, sizeof(double) * (size_t)pr->nvars);
    for (int64_t i = 0; i < pr->nel; ++i) {
        const cs_kit_element *e = &pr->el[i];
        int d = cs_kit_kind_size(e->kind);
        double w = pr->def.weight / (double)pr->count[e->kind];
        const double *part = pr->P[e->kind] + d * pr->assign[i];
        for (int a = 0; a < d; ++a) {
            double g = w * (pr->y[2 * i + a] - part[a]);
            if (e->kind == CS_KIT_ANGULAR) grad[e->var] += pr->mirror[i] ? -g : g;
            else grad[e->var + (pr->mirror[i] ? 1 - a : a)] += g / pr->lrho;
        }
    }
    return CS_OK;
}

cs_status cs_kit_projection_set_assignment(cs_kit_projection *pr, const double *qt, const int64_t *assign,
                                           cs_error *err)
{
    CS_ASSERT(pr && qt && assign);
    for (int64_t i = 0; i < pr->nel; ++i)
        if (assign[i] < 0 || assign[i] >= pr->def.nparts[pr->el[i].kind])
            return cs_error_set(err, CS_ERR_INVALID, "kit projection: element %lld: part %lld out of range",
                                (long long)i, (long long)assign[i]);
    cs_status st = check_and_scale(pr, qt, err);
    if (st != CS_OK) return st;
    memcpy(pr->assign, assign, sizeof(int64_t) * (size_t)pr->nel);
    for (int64_t i = 0; i < pr->nel; ++i) canonical(pr, qt, i, true);
    return CS_OK;
}

const double *cs_kit_projection_parts(const cs_kit_projection *pr, cs_kit_kind kind) { return pr->parts[kind]; }
const int64_t *cs_kit_projection_assignment(const cs_kit_projection *pr) { return pr->assign; }
const bool *cs_kit_projection_mirrored(const cs_kit_projection *pr) { return pr->mirror; }
double cs_kit_projection_length_scale(const cs_kit_projection *pr) { return pr->lrho; }

double cs_kit_projection_weight(const cs_kit_projection *pr) { return pr->def.weight; }

void cs_kit_projection_set_weight(cs_kit_projection *pr, double weight)
{
    CS_ASSERT(pr && weight >= 0 && isfinite(weight));
    pr->def.weight = weight; /* the assignment minimizes each kind's sum of ρ: independent of w_c */
}
int64_t cs_kit_projection_nparts(const cs_kit_projection *pr, cs_kit_kind kind) { return pr->def.nparts[kind]; }

const double *cs_kit_projection_history(const cs_kit_projection *pr, int64_t *n)
{
    *n = pr->nhist;
    return pr->hist;
}

/* out = q̃ with every element replaced by its part from parts (per kind, in m and rad), mirrored as
 * used. */
static void realize_with(const cs_kit_projection *pr, const double *const parts[CS_KIT_NKINDS], const double *qt,
                         double *out)
{
    if (out != qt) memcpy(out, qt, sizeof(double) * (size_t)pr->nvars);
    for (int64_t i = 0; i < pr->nel; ++i) {
        const cs_kit_element *e = &pr->el[i];
        int d = cs_kit_kind_size(e->kind);
        const double *part = parts[e->kind] + d * pr->assign[i];
        if (e->kind == CS_KIT_ANGULAR) out[e->var] = pr->mirror[i] ? -part[0] : part[0];
        else
            for (int a = 0; a < d; ++a) out[e->var + (pr->mirror[i] ? 1 - a : a)] = part[a];
    }
}

void cs_kit_projection_apply(const cs_kit_projection *pr, const double *qt, double *out)
{
    const double *parts[CS_KIT_NKINDS] = {pr->parts[0], pr->parts[1], pr->parts[2]};
    realize_with(pr, parts, qt, out);
}

int64_t cs_kit_projection_nvalues(const cs_kit_projection *pr)
{
    int64_t n = 0;
    for (int k = 0; k < CS_KIT_NKINDS; ++k) n += pr->def.nparts[k] * cs_kit_kind_size((cs_kit_kind)k);
    return n;
}

/* The parts of every kind inside one vector of cs_kit_projection_nvalues entries. */
static void split_values(const cs_kit_projection *pr, const double *v, const double *parts[CS_KIT_NKINDS])
{
    for (int k = 0; k < CS_KIT_NKINDS; ++k) {
        parts[k] = v;
        v += pr->def.nparts[k] * cs_kit_kind_size((cs_kit_kind)k);
    }
}

void cs_kit_projection_values(const cs_kit_projection *pr, double *v)
{
    for (int k = 0; k < CS_KIT_NKINDS; ++k) {
        int64_t n = pr->def.nparts[k] * cs_kit_kind_size((cs_kit_kind)k);
        memcpy(v, pr->parts[k], sizeof(double) * (size_t)n);
        v += n;
    }
}

/* A linear part stored with its longer length first (stage 2 moves the two lengths independently)
 * becomes its sorted form, used mirrored by every element that used it as it was: the same
 * elements, the parts in the form the kit file and the projection's canonical points expect. */
static void sort_linear_parts(cs_kit_projection *pr)
{
    for (int64_t c = 0; c < pr->def.nparts[CS_KIT_LINEAR]; ++c) {
        double *p = pr->parts[CS_KIT_LINEAR] + 2 * c, *P = pr->P[CS_KIT_LINEAR] + 2 * c;
        if (!(p[0] > p[1])) continue;
        double t = p[0];
        p[0] = p[1], p[1] = t, t = P[0], P[0] = P[1], P[1] = t;
        for (int64_t i = 0; i < pr->nel; ++i)
            if (pr->el[i].kind == CS_KIT_LINEAR && pr->assign[i] == c) pr->mirror[i] = !pr->mirror[i];
    }
}

cs_status cs_kit_projection_set_values(cs_kit_projection *pr, const double *v, cs_error *err)
{
    CS_ASSERT(pr && v);
    const double *parts[CS_KIT_NKINDS];
    split_values(pr, v, parts);
    for (int k = 0; k < CS_KIT_NKINDS; ++k)
        for (int64_t a = 0; a < pr->def.nparts[k] * cs_kit_kind_size((cs_kit_kind)k); ++a)
            if (!isfinite(parts[k][a]) || (k != CS_KIT_ANGULAR && !(parts[k][a] > 0)))
                return cs_error_set(err, CS_ERR_INVALID, "kit projection: part value %lld of kind %d = %.17g is %s",
                                    (long long)a, k, parts[k][a], isfinite(parts[k][a]) ? "not a positive length" : "not finite");
    if (!(pr->lrho > 0)) return cs_error_set(err, CS_ERR_INVALID, "kit projection: no length scale before a solve");
    /* fixed parts meet the elements in their sorted form, so a linear part must be sorted too */
    for (int64_t i = 0; pr->def.fixed_parts && i < pr->def.nparts[CS_KIT_LINEAR]; ++i)
        if (parts[CS_KIT_LINEAR][2 * i] > parts[CS_KIT_LINEAR][2 * i + 1])
            return cs_error_set(err, CS_ERR_INVALID, "kit projection: fixed linear part %lld is not sorted (%.17g > %.17g)",
                                (long long)i, parts[CS_KIT_LINEAR][2 * i], parts[CS_KIT_LINEAR][2 * i + 1]);
    for (int k = 0; k < CS_KIT_NKINDS; ++k) {
        double s = k == CS_KIT_ANGULAR ? 1.0 : pr->lrho;
        for (int64_t a = 0; a < pr->def.nparts[k] * cs_kit_kind_size((cs_kit_kind)k); ++a)
            pr->parts[k][a] = parts[k][a], pr->P[k][a] = parts[k][a] / s;
    }
    sort_linear_parts(pr);
    pr->have_parts = true;
    return CS_OK;
}

void cs_kit_projection_realize(const cs_kit_projection *pr, const double *v, const double *qt, double *out)
{
    const double *parts[CS_KIT_NKINDS];
    split_values(pr, v, parts);
    realize_with(pr, parts, qt, out);
}

void cs_kit_projection_realize_vjp(const cs_kit_projection *pr, const double *g, double *gv)
{
    memset(gv, 0, sizeof(double) * (size_t)cs_kit_projection_nvalues(pr));
    int64_t off[CS_KIT_NKINDS], o = 0;
    for (int k = 0; k < CS_KIT_NKINDS; ++k) off[k] = o, o += pr->def.nparts[k] * cs_kit_kind_size((cs_kit_kind)k);
    for (int64_t i = 0; i < pr->nel; ++i) {
        const cs_kit_element *e = &pr->el[i];
        int d = cs_kit_kind_size(e->kind);
        double *gp = gv + off[e->kind] + d * pr->assign[i];
        if (e->kind == CS_KIT_ANGULAR) gp[0] += pr->mirror[i] ? -g[e->var] : g[e->var];
        else
            for (int a = 0; a < d; ++a) gp[a] += g[e->var + (pr->mirror[i] ? 1 - a : a)];
    }
}

cs_status cs_kit_projection_refine(cs_kit_projection *pr, const double *qt, double *P, int64_t *changed,
                                   cs_error *err)
{
    CS_ASSERT(pr && qt && P);
    cs_status st = check_and_scale(pr, qt, err);
    if (st != CS_OK) return st;
    int64_t n = 0;
    for (int64_t i = 0; i < pr->nel; ++i) {
        bool m = pr->mirror[i];
        canonical(pr, qt, i, true);
        n += pr->mirror[i] != m;
    }
    st = CS_NOT_CONVERGED;
    for (int it = 0; it < pr->def.max_iterations; ++it) {
        update_parts(pr);
        int64_t c = assign_parts(pr, false);
        n += c;
        if (c == 0) {
            st = CS_OK;
            break;
        }
    }
    export_parts(pr);
    *P = energy(pr);
    if (changed) *changed = n;
    if (st != CS_OK)
        cs_error_set(err, st, "kit projection: assignments still changing after %d rounds", pr->def.max_iterations);
    return st;
}

bool cs_kit_projection_fixed_parts(const cs_kit_projection *pr) { return pr->def.fixed_parts; }

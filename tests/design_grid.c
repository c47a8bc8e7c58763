/* Grid designs for the design tests (see design_grid.h). */
#include "design_grid.h"

#include <math.h>
#include <stdlib.h>

#include "test_util.h"

cs_test_design_grid_def cs_test_design_grid_def_default(void)
{
    return (cs_test_design_grid_def){3, 3, 0.12, 0.15, true, 1, cs_design_def_default()};
}

void cs_test_design_grid_build(const cs_test_design_grid_def *gd, cs_test_design_grid *g)
{
    cs_test_rng rng = {gd->seed};
    const int na = gd->na, nb = gd->nb;
    const double s = 1.0, beta = 1.2, stub = 0.45;
    int64_t nj = (int64_t)na * nb, nn = nj + 2 * na + (gd->stubs_b ? 2 * nb : 0);
    g->nodes = cs_malloc(sizeof(int64_t) * (size_t)(na * (nb + 2) + nb * (na + 2)));
    g->curves = cs_malloc(sizeof *g->curves * (size_t)(na + nb));
    double u[2] = {1, 0}, w[2] = {cos(beta), sin(beta)};
    int64_t *p = g->nodes, fr = nj;
    for (int fam = 0; fam < 2; ++fam)
        for (int r = 0; r < (fam == 0 ? na : nb); ++r) {
            bool stubs = fam == 0 || gd->stubs_b;
            int64_t len = (fam == 0 ? nb : na) + (stubs ? 2 : 0);
            cs_design_curve cv = {len, p, false};
            if (stubs) *p++ = fr++;
            for (int t = 0; t < (fam == 0 ? nb : na); ++t) *p++ = fam == 0 ? (int64_t)r * nb + t : (int64_t)t * nb + r;
            if (stubs) *p++ = fr++;
            g->curves[fam == 0 ? r : na + r] = cv;
        }
    cs_design_def def = gd->options;
    def.nnodes = nn, def.ncurves = na + nb, def.curves = g->curves;
    g->N = def.edges_per_segment;
    cs_error err;
    g->d = cs_design_create(&def, &err);
    if (!g->d) fail_msg("cs_design_create: %s", err.message);
    int64_t nq = cs_design_nvars(g->d);
    g->q = cs_calloc((size_t)nq, sizeof(double));
    for (int i = 0; i < na; ++i)
        for (int j = 0; j < nb; ++j)
            for (int c = 0; c < 2; ++c)
                g->q[2 * (i * nb + j) + c] = i * s * w[c] + j * s * u[c] + gd->jitter * cs_test_uniform(&rng, -1, 1);
    /* stubs: beyond the first/last joint, along the chord to the neighbour joint */
    for (int64_t c = 0; c < (gd->stubs_b ? na + nb : na); ++c) {
        const int64_t *nd = g->curves[c].nodes;
        int64_t L = g->curves[c].nnodes;
        for (int e = 0; e < 2; ++e) {
            int64_t f = e ? nd[L - 1] : nd[0], j0 = e ? nd[L - 2] : nd[1], j1 = e ? nd[L - 3] : nd[2];
            double dx = g->q[2 * j0] - g->q[2 * j1], dy = g->q[2 * j0 + 1] - g->q[2 * j1 + 1], l = hypot(dx, dy);
            g->q[2 * f] = g->q[2 * j0] + stub * dx / l, g->q[2 * f + 1] = g->q[2 * j0 + 1] + stub * dy / l;
        }
    }
    for (int64_t i = 2 * nn; i < nq; ++i) g->q[i] = gd->offset * cs_test_uniform(&rng, -1, 1);
}

void cs_test_design_grid_free(cs_test_design_grid *g)
{
    cs_design_destroy(&g->d);
    cs_free(g->q), cs_free(g->nodes), cs_free(g->curves);
}

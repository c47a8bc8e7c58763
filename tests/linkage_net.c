/* Test nets of straight segments (see linkage_net.h). */
#include "linkage_net.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "test_util.h"

int64_t cs_test_net_joint(const cs_test_net *g, int i, int j) { return (int64_t)i * g->nb + j; }

cs_linkage *cs_test_net_linkage(const cs_test_net *g)
{
    int nj = g->na * g->nb, maxseg = g->na * g->nb * 2;
    double *pos = cs_malloc(sizeof(double) * 3 * (size_t)nj);
    cs_linkage_segment_def *segs = cs_malloc(sizeof *segs * (size_t)maxseg);
    for (int i = 0; i < g->na; ++i)
        for (int j = 0; j < g->nb; ++j) {
            double *p = pos + 3 * cs_test_net_joint(g, i, j);
            if (g->polar) {
                double r = g->r0 + i * g->s, th = j * g->beta;
                p[0] = r * cos(th), p[1] = r * sin(th);
            } else {
                p[0] = j * g->s + i * g->s * cos(g->beta), p[1] = i * g->s * sin(g->beta);
            }
            p[2] = 0;
        }
    int ns = 0, rod = 0;
    for (int fam = 0; fam < 2; ++fam) {
        int nr = fam == 0 ? g->na : g->nb, nalong = fam == 0 ? g->nb : g->na;
        for (int r = 0; r < nr; ++r, ++rod)
            for (int k = 0; k + 1 < nalong; ++k) {
                cs_linkage_segment_def sd = cs_linkage_segment_def_default();
                sd.joint_start = fam == 0 ? cs_test_net_joint(g, r, k) : cs_test_net_joint(g, k, r);
                sd.joint_end = fam == 0 ? cs_test_net_joint(g, r, k + 1) : cs_test_net_joint(g, k + 1, r);
                sd.props = g->props;
                sd.rod = rod;
                segs[ns++] = sd;
            }
    }
    cs_linkage_def def = cs_linkage_def_default();
    def.njoints = nj, def.joint_positions = pos;
    def.nsegments = ns, def.segments = segs;
    def.edges_per_segment = 6;
    def.average_angle = g->average;
    def.pin_joint = g->pin;
    cs_error err;
    cs_linkage *lk = cs_linkage_create(&def, &err);
    if (!lk) fail_msg("cs_linkage_create: %s", err.message);
    cs_free(pos), cs_free(segs);
    return lk;
}

cs_test_net cs_test_rhombic_net(void)
{
    cs_test_net g = {3, 3, false, 1.0, CS_PI / 3, 0, {1.0, {0.02, 0.0, 0.05}, 0.03, 1.0}, true, 0};
    return g;
}

cs_test_net cs_test_polar_net(void)
{
    cs_test_net g = {3, 3, true, 1.0, 0.3, 3.0, {100.0, {1.0, 0.0, 0.002}, 0.002, 1.0}, true, 0};
    return g;
}

double *cs_test_state_copy(const cs_linkage *lk)
{
    int64_t n = cs_linkage_nvars(lk);
    double *q = cs_malloc(sizeof(double) * (size_t)n);
    memcpy(q, cs_linkage_state(lk), sizeof(double) * (size_t)n);
    return q;
}

cs_linkage *cs_test_cross(double L, double EI, double EA, double rhoA, int64_t N)
{
    double p0[3] = {0, 0, 0};
    cs_rod_edge_props props = {EA, {EI, 0, EI}, EI / 1.3, rhoA};
    cs_linkage_segment_def s[4];
    const double ends[4][3] = {{-L, 0, 0}, {L, 0, 0}, {0, -L, 0}, {0, L, 0}};
    for (int k = 0; k < 4; ++k) {
        s[k] = cs_linkage_segment_def_default();
        s[k].props = props, s[k].rod = k / 2;
        s[k].joint_start = k % 2 ? 0 : -1, s[k].joint_end = k % 2 ? -1 : 0;
        memcpy(k % 2 ? s[k].free_end : s[k].free_start, ends[k], sizeof ends[k]);
    }
    cs_linkage_def def = cs_linkage_def_default();
    def.njoints = 1, def.joint_positions = p0, def.nsegments = 4, def.segments = s;
    def.edges_per_segment = N;
    cs_error err;
    cs_linkage *lk = cs_linkage_create(&def, &err);
    if (!lk) fail_msg("cs_linkage_create: %s", err.message);
    return lk;
}

bool *cs_test_clamp_joint(const cs_linkage *lk)
{
    bool *fixed = cs_calloc((size_t)cs_linkage_nvars(lk), sizeof(bool));
    for (int k = 0; k < CS_LINKAGE_LEN_A; ++k) fixed[cs_linkage_joint_var(lk, 0) + k] = true;
    return fixed;
}

void cs_test_expect_linkage_error(const cs_linkage_def *def, const char *fragment)
{
    cs_error err;
    cs_error_clear(&err);
    cs_linkage *lk = cs_linkage_create(def, &err);
    if (lk) {
        cs_linkage_destroy(&lk);
        fail_msg("expected an error containing \"%s\"", fragment);
    }
    printf("    rejected: %s\n", err.message);
    assert_int_equal(err.status, CS_ERR_INVALID);
    if (!strstr(err.message, fragment)) fail_msg("message \"%s\" lacks \"%s\"", err.message, fragment);
}

double *cs_test_net_perturbed(cs_linkage *lk, uint64_t seed)
{
    cs_test_rng rng = {seed};
    double *q = cs_test_state_copy(lk);
    for (int64_t j = 0; j < cs_linkage_njoints(lk); ++j) {
        double *v = q + cs_linkage_joint_var(lk, j);
        for (int c = 0; c < 3; ++c) v[CS_LINKAGE_P + c] += cs_test_uniform(&rng, -0.02, 0.02);
        for (int c = 0; c < 3; ++c) v[CS_LINKAGE_OMEGA + c] += cs_test_uniform(&rng, -0.1, 0.1);
    }
    for (int64_t s = 0; s < cs_linkage_nsegments(lk); ++s) {
        cs_linkage_segment_info info;
        cs_linkage_segment(lk, s, &info);
        for (int64_t k = 0; k < info.nvars; ++k) q[info.var_offset + k] += cs_test_uniform(&rng, -0.01, 0.01);
    }
    cs_error err;
    if (cs_linkage_set_state(lk, q, &err) != CS_OK) fail_msg("cs_linkage_set_state: %s", err.message);
    return q;
}

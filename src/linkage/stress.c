/* Von Mises stresses of a linkage state: cs_rod_von_mises on every segment (the one definition,
 * include/cshell/stress.h), each segment's edges with the segment's material. */
#include "cshell/stress.h"

int64_t cs_linkage_von_mises_count(const cs_linkage *lk)
{
    int64_t n = 0;
    for (int64_t s = 0; lk && s < cs_linkage_nsegments(lk); ++s) n += cs_rod_nvertices(cs_linkage_segment_rod(lk, s));
    return n;
}

cs_status cs_linkage_von_mises(cs_linkage *lk, const double *q, const cs_stress_material *materials,
                               double *per_vertex, double *max, cs_error *err)
{
    cs_error_clear(err);
    if (!lk || !q || !materials) return cs_error_set(err, CS_ERR_INVALID, "von_mises: NULL linkage, q or materials");
    if (!cs_all_finite(q, (size_t)cs_linkage_nvars(lk)))
        return cs_error_set(err, CS_ERR_INVALID, "von_mises: q contains NaN or Inf");
    int64_t ns = cs_linkage_nsegments(lk), cap_x = 0, cap_e = 0;
    for (int64_t s = 0; s < ns; ++s) {
        const cs_rod *rod = cs_linkage_segment_rod(lk, s);
        if (cs_rod_nvars(rod) > cap_x) cap_x = cs_rod_nvars(rod);
        if (cs_rod_nedges(rod) > cap_e) cap_e = cs_rod_nedges(rod);
    }
    double *x = cs_malloc(sizeof(double) * (size_t)cap_x);
    cs_stress_material *em = cs_malloc(sizeof *em * (size_t)cap_e);
    cs_status st = (x && em) ? CS_OK : cs_error_set(err, CS_ERR_NOMEM, "von_mises: out of memory");
    double worst = 0;
    int64_t out = 0;
    for (int64_t s = 0; s < ns && st == CS_OK; ++s) {
        const cs_rod *rod = cs_linkage_segment_rod(lk, s);
        if (!cs_linkage_rod_state(lk, q, s, x)) {
            st = cs_error_set(err, CS_ERR_NUMERIC, "von_mises: degenerate geometry in segment %lld", (long long)s);
            break;
        }
        for (int64_t e = 0; e < cs_rod_nedges(rod); ++e) em[e] = materials[s];
        double m = 0;
        cs_error e2;
        st = cs_rod_von_mises(rod, x, em, per_vertex ? per_vertex + out : NULL, &m, &e2);
        if (st != CS_OK) cs_error_set(err, st, "segment %lld: %s", (long long)s, e2.message);
        out += cs_rod_nvertices(rod);
        worst = m > worst ? m : worst;
    }
    cs_free(x), cs_free(em);
    if (st == CS_OK && max) *max = worst;
    return st;
}

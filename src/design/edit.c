/* Edits of the edit language applied to a layout (include/cshell/design_edit.h): each edit's
 * parameters resolved against the layout as it is now, then the map or topology edit of
 * cs_layout_apply_edits (planar_map.c, topology_edit.c). Text forms: edit_spec.c. */
#include "cshell/design_edit.h"

#include <inttypes.h>
#include <math.h>
#include <string.h>

static const char *const kind_names[] = {
    [CS_EDIT_MOBIUS] = "mobius", [CS_EDIT_HARMONIC] = "harmonic", [CS_EDIT_BFF] = "bff",
    [CS_EDIT_RBF] = "rbf",       [CS_EDIT_DROP_LONG] = "drop-long", [CS_EDIT_REMOVE_NODES] = "remove",
};

const char *cs_edit_kind_name(cs_edit_kind kind)
{
    return (unsigned)kind < sizeof kind_names / sizeof kind_names[0] ? kind_names[kind] : "unknown";
}

cs_edit cs_edit_def_default(cs_edit_kind kind)
{
    cs_edit e;
    memset(&e, 0, sizeof e);
    e.kind = kind;
    switch (kind) {
    case CS_EDIT_MOBIUS: e.mobius.radius = e.mobius.cx = e.mobius.cy = NAN; break;
    case CS_EDIT_HARMONIC: e.harmonic.weights = CS_HARMONIC_COTAN; break;
    case CS_EDIT_BFF: e.bff.mode = CS_EDIT_BFF_DISK; break;
    case CS_EDIT_RBF: e.rbf.extent = NAN; break;
    case CS_EDIT_DROP_LONG: e.drop_length = NAN; break;
    case CS_EDIT_REMOVE_NODES: break;
    }
    return e;
}

void cs_edit_free(cs_edit *e)
{
    if (!e) return;
    if (e->kind == CS_EDIT_HARMONIC) cs_free(e->harmonic.poly);
    if (e->kind == CS_EDIT_BFF) cs_free(e->bff.corners), cs_free(e->bff.angles);
    if (e->kind == CS_EDIT_REMOVE_NODES) cs_free(e->remove.nodes);
    memset(e, 0, sizeof *e);
}

/* The sphere of a Möbius edit: unset centre and radius from L's bounding box (thesis §4.5: the
 * sphere over the layout, so that rotating it bends the whole layout alike). */
static cs_mobius_def mobius_resolve(const cs_layout *L, const cs_edit_mobius *m)
{
    double lo[2], hi[2];
    cs_xy_bounds(L->nnodes, L->xy, 2, lo, hi);
    cs_mobius_def d = cs_mobius_def_default();
    d.centre[0] = isnan(m->cx) ? 0.5 * (lo[0] + hi[0]) : m->cx;
    d.centre[1] = isnan(m->cy) ? 0.5 * (lo[1] + hi[1]) : m->cy;
    d.radius = isnan(m->radius) ? 0.5 * hypot(hi[0] - lo[0], hi[1] - lo[1]) : m->radius;
    d.height = m->height;
    d.rot_x = m->rx * CS_PI / 180, d.rot_y = m->ry * CS_PI / 180;
    return d;
}

/* Corner turning angles (rad) at their nodes of value; every corner must be on L's boundary. */
static cs_status bff_corner_values(const cs_layout *L, const cs_edit_bff *b, double *value, cs_error *err)
{
    int64_t *loop = cs_malloc(sizeof(int64_t) * (size_t)L->nnodes);
    if (!loop) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    int64_t nb = cs_mesh_boundary_loop(L->nnodes, L->ntris, L->tris, loop);
    cs_status st = nb == -2 ? cs_error_set(err, CS_ERR_NOMEM, "out of memory") : CS_OK;
    for (int64_t i = 0; i < b->ncorners && st == CS_OK; ++i) {
        int64_t c = b->corners[i];
        bool on = false;
        for (int64_t j = 0; j < nb && !on; ++j) on = loop[j] == c;
        if (!on)
            st = cs_error_set(err, CS_ERR_INVALID, "key 'corners': node %" PRId64 " is not on the boundary of the layout", c);
        else value[c] = (b->angles ? b->angles[i] : 360.0 / (double)b->ncorners) * CS_PI / 180;
    }
    cs_free(loop);
    return st;
}

/* The BFF target of b on L into E (*value: the per-node array it points to, caller frees). */
static cs_status bff_resolve(const cs_layout *L, const cs_edit_bff *b, cs_layout_edit *E, double **value, cs_error *err)
{
    if (L->ntris == 0)
        return cs_error_set(err, CS_ERR_INVALID, "needs a triangulated layout (the lattice families, before any topology edit)");
    E->bff_target = b->mode == CS_EDIT_BFF_SCALE ? CS_BFF_SCALE : CS_BFF_CURVATURE;
    if (b->mode == CS_EDIT_BFF_DISK) return CS_OK;
    *value = cs_calloc((size_t)L->nnodes, sizeof(double));
    if (!*value) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    E->bff_value = *value;
    if (b->mode == CS_EDIT_BFF_CORNERS) return bff_corner_values(L, b, *value, err);
    for (int64_t v = 0; v < L->nnodes; ++v)
        (*value)[v] = b->scale + b->gradient[0] * L->xy[2 * v] + b->gradient[1] * L->xy[2 * v + 1];
    return CS_OK;
}

static cs_status remove_resolve(const cs_layout *L, const cs_edit_remove *r, cs_layout_edit *E, cs_error *err)
{
    for (int64_t i = 0; i < r->nnodes; ++i)
        if (r->nodes[i] >= L->nnodes)
            return cs_error_set(err, CS_ERR_INVALID, "key 'nodes': node %" PRId64 " does not exist (nodes 0 to %" PRId64 ")",
                                r->nodes[i], L->nnodes - 1);
    E->nremove = r->nnodes, E->remove = r->nodes;
    return CS_OK;
}

/* e resolved against L into E (*value: an array E points to, caller frees). */
static cs_status resolve(const cs_layout *L, const cs_edit *e, cs_layout_edit *E, double **value, cs_error *err)
{
    memset(E, 0, sizeof *E);
    E->kind = e->kind;
    switch (e->kind) {
    case CS_EDIT_MOBIUS: E->mobius = mobius_resolve(L, &e->mobius); return CS_OK;
    case CS_EDIT_HARMONIC:
        E->npoly = e->harmonic.npoly, E->poly = e->harmonic.poly, E->weights = e->harmonic.weights;
        return CS_OK;
    case CS_EDIT_BFF: return bff_resolve(L, &e->bff, E, value, err);
    case CS_EDIT_RBF: E->nrbf = 1, E->rbf = &e->rbf; return CS_OK;
    case CS_EDIT_DROP_LONG: E->max_length = e->drop_length; return CS_OK;
    case CS_EDIT_REMOVE_NODES: return remove_resolve(L, &e->remove, E, err);
    }
    return cs_error_set(err, CS_ERR_INVALID, "unknown edit kind %d", (int)e->kind);
}

cs_status cs_edit_apply(cs_layout *L, const cs_edit *e, cs_error *err)
{
    if (!L || !e) return cs_error_set(err, CS_ERR_INVALID, "edit: NULL argument");
    cs_status st = cs_edit_check(e, err);
    if (st != CS_OK) return st;
    cs_layout_edit E;
    double *value = NULL;
    st = resolve(L, e, &E, &value, err);
    if (st == CS_OK) st = cs_layout_apply_edits(L, 1, &E, err);
    cs_free(value);
    return st;
}

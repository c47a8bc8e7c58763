/* Triangle-mesh files: the readers' shared arrays and last step (trimesh_read.h), loading by
 * extension, and the OBJ writer (design note in cshell/trimesh_format.h). */
#include <math.h>
#include <string.h>
#include <strings.h>

#include "cshell/io.h"
#include "geom/trimesh_internal.h"
#include "io/trimesh_read.h"

cs_trimesh_read_def cs_trimesh_read_def_default(void)
{
    return (cs_trimesh_read_def){.scale = 1.0, .drop_degenerate = false};
}

cs_status csi_mesh_read_init(csi_mesh_read *r, const char *source, const cs_trimesh_read_def *opts,
                             const char *where_kind, int64_t index_base, cs_error *err)
{
    *r = (csi_mesh_read){.source = source ? source : "mesh", .opts = opts ? *opts : cs_trimesh_read_def_default(),
                         .where_kind = where_kind, .index_base = index_base, .err = err};
    if (!(r->opts.scale > 0) || !isfinite(r->opts.scale))
        return cs_error_set(err, CS_ERR_INVALID, "%s: scale = %g must be positive and finite", r->source, r->opts.scale);
    return CS_OK;
}

static bool nomem(csi_mesh_read *r)
{
    cs_error_set(r->err, CS_ERR_NOMEM, "%s: out of memory (%lld vertices, %lld triangles)", r->source, (long long)r->nv,
                 (long long)r->nt);
    return false;
}

/* Capacity for nv vertices and nt triangles exactly. */
static bool resize(csi_mesh_read *r, int64_t cap_v, int64_t cap_t, bool uv)
{
    if (cap_v > r->cap_v || (uv && !r->uv)) {
        double *v = cs_realloc(r->v, (size_t)cap_v * 3 * sizeof *v);
        if (!v) return nomem(r);
        r->v = v;
        if (uv || r->uv) {
            double *u = cs_realloc(r->uv, (size_t)cap_v * 2 * sizeof *u);
            if (!u) return nomem(r);
            r->uv = u;
        }
        if (r->origin) {
            int64_t *o = cs_realloc(r->origin, (size_t)cap_v * sizeof *o);
            if (!o) return nomem(r);
            r->origin = o;
        }
        r->cap_v = cap_v;
    }
    if (cap_t > r->cap_t) {
        int64_t *t = cs_realloc(r->t, (size_t)cap_t * 3 * sizeof *t);
        if (!t) return nomem(r);
        r->t = t;
        int64_t *w = cs_realloc(r->where, (size_t)cap_t * sizeof *w);
        if (!w) return nomem(r);
        r->where = w;
        r->cap_t = cap_t;
    }
    return true;
}

bool csi_mesh_read_reserve(csi_mesh_read *r, int64_t nv, int64_t nt, bool uv) { return resize(r, nv, nt, uv); }

/* Geometric growth: a file of n records reallocates O(log n) times. */
static int64_t grown(int64_t cap, int64_t need)
{
    int64_t c = cap ? cap : 64;
    while (c < need) c *= 2;
    return c;
}

bool csi_mesh_read_vertex(csi_mesh_read *r, const double x[3], const double *uv)
{
    CS_ASSERT(!uv || r->uv || r->nv == 0);
    if ((r->nv == r->cap_v || (uv && !r->uv)) && !resize(r, grown(r->cap_v, r->nv + 1), r->cap_t, uv != NULL))
        return false;
    memcpy(r->v + 3 * r->nv, x, 3 * sizeof *x);
    if (r->uv) {
        r->uv[2 * r->nv] = uv ? uv[0] : 0;
        r->uv[2 * r->nv + 1] = uv ? uv[1] : 0;
    }
    ++r->nv;
    return true;
}

bool csi_mesh_read_polygon(csi_mesh_read *r, const int64_t *c, int64_t n, int64_t where)
{
    if (r->nt + n - 2 > r->cap_t && !resize(r, r->cap_v, grown(r->cap_t, r->nt + n - 2), false)) return false;
    for (int64_t k = 1; k + 1 < n; ++k) {
        int64_t *t = r->t + 3 * r->nt;
        t[0] = c[0], t[1] = c[k], t[2] = c[k + 1];
        r->where[r->nt++] = where;
    }
    return true;
}

bool csi_mesh_read_scale(csi_mesh_read *r, const double x[3], double out[3], const char *place)
{
    for (int k = 0; k < 3; ++k) {
        out[k] = x[k] * r->opts.scale;
        if (!(fabs(out[k]) <= 1e150)) {
            cs_error_set(r->err, CS_ERR_PARSE, "%s: %s: vertex coordinate %g is not finite or beyond 1e150%s", r->source,
                         place, x[k], r->opts.scale == 1 ? "" : " once scaled");
            return false;
        }
    }
    return true;
}

char *csi_mesh_read_token(char **s, const char *blanks)
{
    char *q = *s + strspn(*s, blanks);
    if (!*q) return NULL;
    size_t n = strcspn(q, blanks);
    *s = q + n + (q[n] != '\0');
    q[n] = '\0';
    return q;
}

void csi_mesh_read_free(csi_mesh_read *r)
{
    cs_free(r->v), cs_free(r->uv), cs_free(r->origin), cs_free(r->t), cs_free(r->where);
    r->v = r->uv = NULL, r->origin = r->t = r->where = NULL;
    r->nv = r->nt = r->cap_v = r->cap_t = 0;
}

/* The file's number of vertex i. */
static long long file_vertex(const csi_mesh_read *r, int64_t i)
{
    return (long long)((r->origin ? r->origin[i] : i) + r->index_base);
}

cs_trimesh *csi_mesh_read_finish(csi_mesh_read *r)
{
    cs_trimesh_def def = cs_trimesh_def_default();
    def.nvertices = r->nv, def.vertices = r->v, def.ntriangles = r->nt, def.triangles = r->t, def.uvs = r->uv;
    def.drop_degenerate = r->opts.drop_degenerate;
    csi_trimesh_check_result c;
    cs_trimesh *m = NULL;
    const char *s = r->source;
    if (csi_trimesh_check(&def, &c)) m = cs_trimesh_create(&def, r->err);
    else if (c.problem == CSI_TRIMESH_EMPTY)
        cs_error_set(r->err, CS_ERR_PARSE, "%s: %s", s, r->nv == 0 ? "no vertices" : "no faces");
    else if (c.problem == CSI_TRIMESH_BAD_VERTEX || c.problem == CSI_TRIMESH_BAD_UV)
        cs_error_set(r->err, CS_ERR_PARSE, "%s: vertex %lld has a %scoordinate that is not finite or beyond 1e150", s,
                     file_vertex(r, c.index), c.problem == CSI_TRIMESH_BAD_UV ? "texture " : "");
    else if (c.problem == CSI_TRIMESH_BAD_INDEX)
        cs_error_set(r->err, CS_ERR_PARSE, "%s: %s %lld: vertex index %lld is out of range (%lld vertices)", s,
                     r->where_kind, (long long)r->where[c.index], (long long)(c.value + r->index_base), (long long)r->nv);
    else if (c.problem == CSI_TRIMESH_DEGENERATE) {
        const int64_t *t = r->t + 3 * c.index;
        cs_error_set(r->err, CS_ERR_INVALID, "%s: %s %lld: triangle (vertices %lld, %lld, %lld) has zero area", s,
                     r->where_kind, (long long)r->where[c.index], file_vertex(r, t[0]), file_vertex(r, t[1]),
                     file_vertex(r, t[2]));
    } else
        cs_error_set(r->err, CS_ERR_INVALID, "%s: all %lld triangles have zero area", s, (long long)r->nt);
    csi_mesh_read_free(r);
    return m;
}

/* ---- files ------------------------------------------------------------------------------ */

cs_trimesh *cs_trimesh_load(const char *path, const cs_trimesh_read_def *opts, cs_error *err)
{
    CS_ASSERT(path);
    const char *dot = strrchr(path, '.'), *slash = strrchr(path, '/');
    bool obj = dot && (!slash || dot > slash) && strcasecmp(dot, ".obj") == 0;
    bool ply = dot && (!slash || dot > slash) && strcasecmp(dot, ".ply") == 0;
    if (!obj && !ply) {
        cs_error_set(err, CS_ERR_INVALID, "%s: unknown mesh file extension (expected .obj or .ply)", path);
        return NULL;
    }
    size_t n = 0;
    char *data = cs_read_file(path, &n, err);
    if (!data) return NULL;
    cs_trimesh *m = NULL;
    if (ply) m = cs_trimesh_parse_ply_buffer(data, n, path, opts, err);
    else if (strlen(data) != n)
        cs_error_set(err, CS_ERR_PARSE, "%s: byte %zu is a NUL character (not an OBJ text file)", path, strlen(data) + 1);
    else m = cs_trimesh_parse_obj_text(data, path, opts, err);
    cs_free(data);
    return m;
}

cs_status cs_trimesh_write_obj(const cs_trimesh *mesh, const char *path, cs_error *err)
{
    CS_ASSERT(mesh && path);
    cs_atomic_file *f = cs_atomic_open(path, err);
    if (!f) return err ? err->status : CS_ERR_IO;
    int64_t nv = cs_trimesh_nvertices(mesh), nt = cs_trimesh_ntriangles(mesh);
    const double *v = cs_trimesh_vertices(mesh), *uv = cs_trimesh_uvs(mesh);
    const int64_t *t = cs_trimesh_triangles(mesh);
    /* a failed write makes every later one and the commit fail: one check at the end */
    cs_atomic_printf(f, err, "# cshell triangle mesh: %lld vertices, %lld triangles\n", (long long)nv, (long long)nt);
    for (int64_t i = 0; i < nv; ++i)
        cs_atomic_printf(f, err, "v %.17g %.17g %.17g\n", v[3 * i], v[3 * i + 1], v[3 * i + 2]);
    for (int64_t i = 0; uv && i < nv; ++i) cs_atomic_printf(f, err, "vt %.17g %.17g\n", uv[2 * i], uv[2 * i + 1]);
    for (int64_t i = 0; i < nt; ++i) {
        long long a = t[3 * i] + 1, b = t[3 * i + 1] + 1, c = t[3 * i + 2] + 1;
        if (uv) cs_atomic_printf(f, err, "f %lld/%lld %lld/%lld %lld/%lld\n", a, a, b, b, c, c);
        else cs_atomic_printf(f, err, "f %lld %lld %lld\n", a, b, c);
    }
    return cs_atomic_commit(&f, err);
}

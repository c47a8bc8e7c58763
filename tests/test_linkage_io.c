/* Linkage I/O: OBJ line-graph import of the shipped ElasticRods linkages (counts, bipartite
 * families, cs_linkage_create), small hand-made graphs (free ends, corners, bent rods),
 * malformed OBJ errors with line numbers, the ElasticRods cross-section JSON, swept-solid
 * OBJ / PLY export (counts, closed consistently oriented manifold, volume, header, stress), the
 * beams of the deployed-state CAD exports, and the linkage picture's colour bar and tubes. */
#include "test_util.h"
#include "test_alloc.h"

#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cairo/cairo.h>

#include "cshell/deployed_export.h"
#include "cshell/linkage_picture.h"
#include "cshell/io.h"
#include "cshell/linkage.h"
#include "cshell/linkage_obj.h"
#include "cshell/mesh_export.h"
#include "cshell/section_json.h"
#include "cshell/section.h"
#include "cshell/stress.h"

#define DATA "tests/data/elasticrods/"

static cs_linkage_obj_def test_opts(void)
{
    cs_linkage_obj_def o = cs_linkage_obj_def_default();
    o.props = (cs_rod_edge_props){1.0, {1e-2, 0.0, 2e-2}, 1e-2, 0.0};
    return o;
}

static char tmpdir[64];

static const char *tmp_path(const char *name)
{
    static char buf[160];
    if (!tmpdir[0]) {
        strcpy(tmpdir, "/tmp/cs_linkage_io_XXXXXX");
        assert_non_null(mkdtemp(tmpdir));
    }
    snprintf(buf, sizeof buf, "%s/%s", tmpdir, name);
    return buf;
}

/* ---- OBJ import ------------------------------------------------------------------------ */

typedef struct shipped {
    const char *file;
    int64_t joints, segments; /* README table */
    double scale;
} shipped;

static void linkage_io_imports_shipped_linkages(void **state)
{
    (void)state;
    const shipped cases[] = {
        {"nonuniform_linkage.obj", 97, 170, 1.0},
        {"uniform_linkage.obj", 101, 180, 1.0},
        {"AsymmOverhanging2BumpsArchitecturalScale.obj", 237, 440, 0.001},
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; ++c) {
        char path[256];
        snprintf(path, sizeof path, DATA "%s", cases[c].file);
        cs_linkage_obj_def o = test_opts();
        o.scale = cases[c].scale;
        cs_linkage_obj obj;
        cs_error err = {0};
        cs_status st = cs_linkage_def_from_obj(path, &o, &obj, &err);
        if (st != CS_OK) fail_msg("%s: %s", cases[c].file, err.message);
        printf("    %-46s %lld v, %lld l -> %lld joints, %lld segments, %lld rods, %lld free ends\n",
               cases[c].file, (long long)obj.nvertices, (long long)obj.nlines, (long long)obj.def.njoints,
               (long long)obj.def.nsegments, (long long)obj.nrods, (long long)obj.nfree_ends);
        assert_int_equal(obj.def.njoints, cases[c].joints);
        assert_int_equal(obj.def.nsegments, cases[c].segments);
        /* every vertex of valence >= 2 is a joint, the others free ends */
        assert_int_equal(obj.nvertices - obj.def.njoints, obj.nfree_ends);
        for (int64_t j = 0; j < obj.def.njoints; ++j) assert_int_equal(obj.vertex_joint[obj.joint_vertex[j]], j);
        cs_linkage *lk = cs_linkage_create(&obj.def, &err);
        if (!lk) fail_msg("%s: cs_linkage_create: %s", cases[c].file, err.message);
        assert_int_equal(cs_linkage_njoints(lk), cases[c].joints);
        assert_int_equal(cs_linkage_nsegments(lk), cases[c].segments);
        assert_int_equal(cs_linkage_nrods(lk), obj.nrods);
        int64_t fam[2] = {0, 0}, last_rod = -1;
        for (int64_t s = 0; s < cs_linkage_nsegments(lk); ++s) {
            cs_linkage_segment_info info;
            cs_linkage_segment(lk, s, &info);
            if (info.rod != last_rod) ++fam[info.family], last_rod = info.rod;
        }
        printf("    %-46s families: %lld + %lld rods\n", "", (long long)fam[0], (long long)fam[1]);
        assert_true(fam[0] > 0 && fam[1] > 0);
        assert_int_equal(fam[0] + fam[1], obj.nrods);
        cs_linkage_destroy(&lk);
        cs_linkage_obj_free(&obj);
        assert_null(obj.segments);
    }
}

/* A 2 x 2 rhombic grid: A rods along x at y = 0, 1; B rods along (1, 1) through x = 0, 1;
 * stubs reach past the joints (free ends), comments, blank lines and other records. */
static const char *grid_obj =
    "# two by two\n"
    "o grid\n"
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 2 1 0\n"       /* joints 1..4 */
    "v -0.5 0 0\nv 1.5 0 0\nv 0.5 1 0\nv 2.5 1 0\n" /* A stubs 5..8 */
    "v -0.4 -0.4 0\nv 0.6 -0.4 0\nv 1.4 1.4 0\nv 2.4 1.4 0\n" /* B stubs 9..12 */
    "\n"
    "vn 0 0 1\n"
    "l 5 1 2 6\n" /* polyline: A rod 0 */
    "l 7 3\r\nl 3 4\nl 4 8\n"
    "l 9 1\nl 1 3\nl 3 11\n"
    "l 10 2\nl 2 4\nl 4 12  # B rod 1\n";

static void linkage_io_obj_grid_topology(void **state)
{
    (void)state;
    cs_linkage_obj_def o = test_opts();
    cs_linkage_obj obj;
    cs_error err = {0};
    assert_int_equal(cs_linkage_def_from_obj_text(grid_obj, "grid", &o, &obj, &err), CS_OK);
    assert_int_equal(obj.nvertices, 12);
    assert_int_equal(obj.nlines, 12);
    assert_int_equal(obj.def.njoints, 4);
    assert_int_equal(obj.nrods, 4);
    assert_int_equal(obj.def.nsegments, 12);
    assert_int_equal(obj.nfree_ends, 8);
    for (int v = 0; v < 4; ++v) assert_int_equal(obj.vertex_joint[v], v);
    for (int v = 4; v < 12; ++v) assert_int_equal(obj.vertex_joint[v], -1);
    /* the first rod: stub from (-0.5, 0) to joint 0, joint 0 to joint 1, joint 1 to the stub */
    const cs_linkage_segment_def *s = obj.def.segments;
    assert_int_equal(s[0].joint_start, -1);
    assert_int_equal(s[0].joint_end, 0);
    assert_true(s[0].free_start[0] == -0.5 && s[0].free_start[1] == 0);
    assert_int_equal(s[1].joint_start, 0);
    assert_int_equal(s[1].joint_end, 1);
    assert_int_equal(s[2].joint_end, -1);
    for (int k = 0; k < 3; ++k) assert_int_equal(s[k].rod, 0);
    cs_linkage *lk = cs_linkage_create(&obj.def, &err);
    if (!lk) fail_msg("%s", err.message);
    assert_int_equal(cs_linkage_nrods(lk), 4);
    cs_linkage_destroy(&lk);
    cs_linkage_obj_free(&obj);
}

/* Corners (valence 2) join two rod ends; with continue_angle_deg a nearly straight valence-2
 * vertex becomes an interior point of one rod's rest polyline instead. A triangle-free
 * "kite": A rod 1-2-3 bent by 10° at 2, B rods 4-1 and 4-3 meeting A at its ends (corners). */
static const char *kite_obj = "v 0 0 0\nv 1 0.0874886635 0\nv 2 0 0\nv 1 -1 0\n"
                              "l 1 2\nl 2 3\nl 4 1\nl 4 3\nv 1 -2 0\nl 4 5\n";

static void linkage_io_obj_corners_and_bent_rods(void **state)
{
    (void)state;
    cs_linkage_obj_def o = test_opts();
    cs_linkage_obj obj;
    cs_error err = {0};
    /* default: vertex 2 is a corner of two rods: joints 1, 2, 3, 4 */
    assert_int_equal(cs_linkage_def_from_obj_text(kite_obj, "kite", &o, &obj, &err), CS_OK);
    assert_int_equal(obj.def.njoints, 4);
    assert_int_equal(obj.def.nsegments, 5);
    cs_linkage_obj_free(&obj);
    /* 150°: the 170° vertex 2 continues rod 1-2-3; joints 1, 3, 4 (valence 3 at 4) */
    o.continue_angle_deg = 150;
    assert_int_equal(cs_linkage_def_from_obj_text(kite_obj, "kite", &o, &obj, &err), CS_OK);
    assert_int_equal(obj.def.njoints, 3);
    assert_int_equal(obj.def.nsegments, 4);
    assert_int_equal(obj.vertex_joint[1], -1);
    const cs_linkage_segment_def *bent = NULL;
    for (int64_t s = 0; s < obj.def.nsegments; ++s)
        if (obj.def.segments[s].npoints) bent = &obj.def.segments[s];
    assert_non_null(bent);
    assert_int_equal(bent->npoints, 3);
    assert_true(bent->points[4] == 0.0874886635);
    assert_int_equal(obj.nfree_ends, 1);
    /* at valence-3 vertex 4, 4-5 continues one of 4-1, 4-3 (135° each, the first wins) and the
     * other ends there: three rods meeting pairwise at 1, 3, 4 are not bipartite, which
     * cs_linkage_create reports */
    assert_null(cs_linkage_create(&obj.def, &err));
    printf("    kite at 150 degrees: %s\n", err.message);
    assert_non_null(strstr(err.message, "not bipartite"));
    cs_linkage_obj_free(&obj);
}

typedef struct bad_obj {
    const char *text, *message;
} bad_obj;

static void linkage_io_obj_malformed_inputs(void **state)
{
    (void)state;
    const bad_obj cases[] = {
        {"v 0 0 0\nv 1 0 x\nl 1 2\n", "bad:2: malformed vertex"},
        {"v 0 0\n", "bad:1: malformed vertex"},
        {"v 0 0 0\nv 1 0 nan\n", "bad:2: malformed vertex"},
        {"v 0 0 0\nv 1 0 0\n\nl 1 3\n", "bad:4: vertex index 3 is out of range (2 vertices)"},
        {"v 0 0 0\nv 1 0 0\nl 1 0\n", "bad:3: malformed line: '0'"},
        {"v 0 0 0\nv 1 0 0\nl 1 2.5\n", "bad:3: malformed line: '2.5'"},
        {"v 0 0 0\nv 1 0 0\nl 1\n", "bad:3: malformed line: expected 'l i j'"},
        {"v 0 0 0\nv 0 0 0\nl 1 2\n", "bad:3: zero-length line between vertices 1 and 2"},
        {"v 0 0 0\nl 1 1\n", "bad:2: zero-length line"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2\nl 1 3\n# again\nl 2 1\n",
         "bad:7: duplicate line between vertices 2 and 1 (first at line 4)"},
        {"v 0 0 0\nv 1 0 0\n", "bad: no 'l' records"},
        /* relative (negative) indices: messages quote them as written */
        {"v 0 0 0\nv 1 0 0\nv 2 0 0\nl 1 -110\n", "bad:4: vertex index -110 is out of range (3 vertices before this line)"},
        {"v 0 0 0\nv 1 0 0\nl -1 2\n", "bad:3: zero-length line between vertices -1 (vertex 2) and 2"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2\nl 1 3\nl -3 -2\n",
         "bad:6: duplicate line between vertices -3 (vertex 1) and -2 (vertex 2) (first at line 4)"},
        {"v 0 0 0\nv 1 0 0\nv -1 0 0\nv 0 1 0\nv 0 -1 0\nv 1 1 0\nl 1 2\nl 1 3\nl 1 4\nl 1 5\nl 1 6\n",
         "bad:1: vertex 1 has 5 lines"},
        {"v 0 0 0\nv 1 0 0\nl 1 2\n", "bad: no joints"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 5 5 0\nv 6 5 0\nl 1 2\nl 1 3\nl 4 5\n",
         "bad:4: the rod from vertex 4 to vertex 5 meets no other rod"},
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; ++c) {
        cs_linkage_obj_def o = test_opts();
        cs_linkage_obj obj;
        cs_error err = {0};
        cs_status st = cs_linkage_def_from_obj_text(cases[c].text, "bad", &o, &obj, &err);
        printf("    %s\n", err.message);
        assert_true(st < 0);
        if (!strstr(err.message, cases[c].message))
            fail_msg("case %zu: expected \"%s\" in \"%s\"", c, cases[c].message, err.message);
        assert_null(obj.segments);
    }
    /* a missing file and bad options */
    cs_linkage_obj_def o = test_opts();
    cs_linkage_obj obj;
    cs_error err = {0};
    assert_int_equal(cs_linkage_def_from_obj(DATA "missing.obj", &o, &obj, &err), CS_ERR_IO);
    o.scale = 0;
    assert_int_equal(cs_linkage_def_from_obj_text(grid_obj, "grid", &o, &obj, &err), CS_ERR_INVALID);
    o = cs_linkage_obj_def_default(); /* props not set */
    assert_int_equal(cs_linkage_def_from_obj_text(grid_obj, "grid", &o, &obj, &err), CS_ERR_INVALID);
    assert_non_null(strstr(err.message, "edge properties"));
}

/* ---- cross-section JSON ---------------------------------------------------------------- */

static void linkage_io_section_json_files(void **state)
{
    (void)state;
    cs_section_json sj;
    cs_error err = {0};
    assert_int_equal(cs_section_json_load(DATA "cross_sections/Rectangle.json", &sj, &err), CS_OK);
    assert_int_equal(sj.section.kind, CS_SECTION_RECTANGLE);
    assert_true(sj.section.width == 0.02 && sj.section.height == 0.002);
    assert_true(sj.young == 20000 && sj.poisson == 0.3);
    cs_section *s = cs_section_create(&sj.section, &err);
    assert_non_null(s);
    const double *uv;
    assert_int_equal(cs_section_outline(s, &uv), 4);
    double area = 0;
    for (int k = 0; k < 4; ++k) area += 0.5 * (uv[2 * k] * uv[2 * ((k + 1) % 4) + 1] - uv[2 * ((k + 1) % 4)] * uv[2 * k + 1]);
    assert_true(fabs(area - 0.02 * 0.002) < 1e-15);
    cs_section_destroy(&s);
    assert_int_equal(cs_section_json_load(DATA "cross_sections/Rectangle_12x8.json", &sj, &err), CS_OK);
    assert_true(sj.section.width == 12 && sj.section.height == 8);

    const bad_obj cases[] = {
        {"{\"type\": \"Rectangle\", \"young\": 1, \"poisson\": 0.3, \"params\": [1, 2], \"colour\": 1}", "colour"},
        {"{\"type\": \"Ellipse\", \"young\": 1, \"poisson\": 0.3, \"params\": [1, 2]}", "unsupported cross-section type"},
        {"{\"type\": \"Rectangle\", \"young\": -1, \"poisson\": 0.3, \"params\": [1, 2]}", "young"},
        {"{\"type\": \"Rectangle\", \"young\": 1, \"poisson\": 0.5, \"params\": [1, 2]}", "poisson"},
        {"{\"type\": \"Rectangle\", \"young\": 1, \"poisson\": 0.3, \"params\": [1]}", "params"},
        {"{\"type\": \"Rectangle\", \"young\": 1, \"poisson\": 0.3, \"params\": [1, 0]}", "params"},
        {"{\"type\": \"Rectangle\", \"young\": 1, \"poisson\": 0.3}", "params"},
        {"{\"type\": 3, \"young\": 1, \"poisson\": 0.3, \"params\": [1, 2]}", "type"},
        {"{\"type\": \"Rectangle\",", "sec"},
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; ++c) {
        cs_status st = cs_section_json_parse(cases[c].text, "sec", &sj, &err);
        printf("    %s\n", err.message);
        assert_true(st < 0);
        if (!strstr(err.message, cases[c].message))
            fail_msg("case %zu: expected \"%s\" in \"%s\"", c, cases[c].message, err.message);
    }
}

/* ---- swept-solid export ---------------------------------------------------------------- */

/* Two polylines: a straight one along x (length 2, 3 vertices) and a bent one (5 vertices)
 * with frames from a planar rod; a 4-vertex rectangle outline, given clockwise. */
typedef struct test_scene {
    double p0[9], a0[6], b0[6], p1[15], a1[12], b1[12], v0[3], v1[5], outline[8];
    cs_export_polyline pl[2];
    cs_export_rods sc;
} test_scene;

static void make_scene(test_scene *t, bool values)
{
    memset(t, 0, sizeof *t);
    for (int i = 0; i < 3; ++i) t->p0[3 * i] = i, t->v0[i] = i;
    for (int e = 0; e < 2; ++e) t->a0[3 * e + 1] = 1, t->b0[3 * e + 2] = 1;
    for (int i = 0; i < 5; ++i) {
        double th = 0.3 * i;
        t->p1[3 * i] = 3 * sin(th), t->p1[3 * i + 1] = 5 + 3 * (1 - cos(th)), t->v1[i] = 10 + i;
    }
    for (int e = 0; e < 4; ++e) {
        double d[3] = {t->p1[3 * e + 3] - t->p1[3 * e], t->p1[3 * e + 4] - t->p1[3 * e + 1], 0};
        double l = hypot(d[0], d[1]);
        /* d1 in plane (z × t), d2 = +z: t = d1 × d2 */
        t->a1[3 * e] = -d[1] / l, t->a1[3 * e + 1] = d[0] / l, t->b1[3 * e + 2] = 1;
        /* and flip d1 on this polyline so t = -(d1 × d2): the exporter must re-orient */
        t->a1[3 * e] *= -1, t->a1[3 * e + 1] *= -1;
    }
    const double o[8] = {-0.1, -0.05, -0.1, 0.05, 0.1, 0.05, 0.1, -0.05}; /* clockwise */
    memcpy(t->outline, o, sizeof o);
    t->pl[0] = (cs_export_polyline){3, t->p0, t->a0, t->b0, values ? t->v0 : NULL};
    t->pl[1] = (cs_export_polyline){5, t->p1, t->a1, t->b1, values ? t->v1 : NULL};
    t->sc = (cs_export_rods){.npolylines = 2, .polylines = t->pl, .outline_count = 4, .outline = t->outline};
}

typedef struct mesh {
    int64_t nv, nf;
    double *v;
    int64_t *fstart, *fv; /* CSR faces */
    double *scalar;
} mesh;

static void mesh_free(mesh *m) { cs_free(m->v), cs_free(m->fstart), cs_free(m->fv), cs_free(m->scalar), memset(m, 0, sizeof *m); }

/* Read back an OBJ (v, f) or an ASCII PLY written by the exporter. */
static void read_mesh(const char *path, bool ply, mesh *m)
{
    memset(m, 0, sizeof *m);
    char *text = cs_read_file(path, NULL, NULL);
    assert_non_null(text);
    size_t cap = 1 << 20;
    m->v = cs_malloc(cap * sizeof(double)), m->fv = cs_malloc(cap * sizeof(int64_t)), m->fstart = cs_malloc(cap * sizeof(int64_t));
    m->scalar = cs_malloc(cap * sizeof(double));
    m->fstart[0] = 0;
    int64_t want_v = -1, want_f = -1, nfv = 0;
    bool has_scalar = false, in_header = ply;
    if (ply) assert_true(strncmp(text, "ply\nformat ascii 1.0\n", 21) == 0);
    else assert_true(strncmp(text, "# cshell", 8) == 0);
    for (char *line = strtok(text, "\n"); line; line = strtok(NULL, "\n")) {
        if (in_header) {
            long long n;
            if (sscanf(line, "element vertex %lld", &n) == 1) want_v = n;
            if (sscanf(line, "element face %lld", &n) == 1) want_f = n;
            if (strcmp(line, "property float stress") == 0) has_scalar = true;
            if (strcmp(line, "end_header") == 0) in_header = false;
            continue;
        }
        char *s = line, *end;
        if (!ply && line[0] == '#') continue;
        bool is_v = ply ? m->nv < want_v : line[0] == 'v';
        if (!ply) s += 1;
        if (is_v) {
            for (int c = 0; c < 3; ++c) m->v[3 * m->nv + c] = strtod(s, &end), s = end;
            if (has_scalar) {
                m->scalar[m->nv] = strtod(s, &end), s = end;
                for (int c = 0; c < 3; ++c) {
                    long col = strtol(s, &end, 10);
                    assert_true(end != s && col >= 0 && col <= 255);
                    s = end;
                }
            }
            ++m->nv;
        } else {
            long n = ply ? strtol(s, &end, 10) : 0;
            if (ply) s = end;
            for (;;) {
                long long k = strtoll(s, &end, 10);
                if (end == s) break;
                m->fv[nfv++] = ply ? k : k - 1, s = end;
                if (ply && --n == 0) break;
            }
            m->fstart[++m->nf] = nfv;
        }
    }
    if (ply) {
        assert_int_equal(m->nv, want_v);
        assert_int_equal(m->nf, want_f);
        assert_true(has_scalar || m->scalar);
    }
    cs_free(text);
}

static int cmp_pair(const void *a, const void *b)
{
    const int64_t *x = a, *y = b;
    if (x[0] != y[0]) return (x[0] > y[0]) - (x[0] < y[0]);
    return (x[1] > y[1]) - (x[1] < y[1]);
}

/* Closed, consistently oriented 2-manifold: every directed edge once, and its reverse once. */
static void assert_closed_manifold(const mesh *m)
{
    int64_t ne = m->fstart[m->nf], *d = cs_malloc((size_t)(2 * ne) * sizeof(int64_t));
    for (int64_t f = 0; f < m->nf; ++f)
        for (int64_t k = m->fstart[f]; k < m->fstart[f + 1]; ++k) {
            int64_t n = k + 1 < m->fstart[f + 1] ? k + 1 : m->fstart[f];
            assert_true(m->fv[k] >= 0 && m->fv[k] < m->nv);
            d[2 * k] = m->fv[k], d[2 * k + 1] = m->fv[n];
        }
    qsort(d, (size_t)ne, 2 * sizeof(int64_t), cmp_pair);
    for (int64_t i = 0; i < ne; ++i) {
        if (i > 0) assert_false(d[2 * i] == d[2 * i - 2] && d[2 * i + 1] == d[2 * i - 1]);
        int64_t key[2] = {d[2 * i + 1], d[2 * i]};
        assert_non_null(bsearch(key, d, (size_t)ne, 2 * sizeof(int64_t), cmp_pair));
    }
    cs_free(d);
}

/* Volume by the divergence theorem (fan triangulation of each face). */
static double mesh_volume(const mesh *m)
{
    double vol = 0;
    for (int64_t f = 0; f < m->nf; ++f) {
        const double *a = m->v + 3 * m->fv[m->fstart[f]];
        for (int64_t k = m->fstart[f] + 1; k + 1 < m->fstart[f + 1]; ++k) {
            const double *b = m->v + 3 * m->fv[k], *c = m->v + 3 * m->fv[k + 1];
            vol += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
                    a[2] * (b[0] * c[1] - b[1] * c[0])) / 6;
        }
    }
    return vol;
}

static void linkage_io_mesh_obj_is_closed_manifold(void **state)
{
    (void)state;
    test_scene t;
    make_scene(&t, false);
    int64_t nv, nf;
    cs_export_rods_counts(&t.sc, &nv, &nf);
    assert_int_equal(nv, (3 + 5) * 4);
    assert_int_equal(nf, (2 + 4) * 4 + 4);
    cs_error err = {0};
    const char *path = tmp_path("rods.obj");
    assert_int_equal(cs_export_rods_mesh(path, &t.sc, &err), CS_OK);
    mesh m;
    read_mesh(path, false, &m);
    assert_int_equal(m.nv, nv);
    assert_int_equal(m.nf, nf);
    assert_closed_manifold(&m);
    /* outward orientation: positive volume, about area x length (straight tube exactly 0.02 x 2) */
    double vol = mesh_volume(&m), expect = 0.02 * (2 + 3 * 1.2);
    printf("    volume %.6g (centreline estimate %.6g)\n", vol, expect);
    assert_true(vol > 0 && fabs(vol - expect) < 0.02 * expect);
    mesh_free(&m);
    /* straight tube alone */
    t.sc.npolylines = 1;
    assert_int_equal(cs_export_rods_mesh(path, &t.sc, &err), CS_OK);
    read_mesh(path, false, &m);
    CS_CHECK_REL("straight tube volume", fabs(mesh_volume(&m) - 0.04) / 0.04, 1e-12);
    mesh_free(&m);
    /* errors */
    assert_int_equal(cs_export_rods_mesh(tmp_path("rods.stl"), &t.sc, &err), CS_ERR_INVALID);
    t.sc.outline_count = 2;
    assert_int_equal(cs_export_rods_mesh(path, &t.sc, &err), CS_ERR_INVALID);
    t.sc.outline_count = 4, t.p0[4] = NAN;
    assert_int_equal(cs_export_rods_mesh(path, &t.sc, &err), CS_ERR_INVALID);
    assert_true(cs_export_rods_mesh(tmp_path("no/such/dir.obj"), &t.sc, &err) < 0);
}

static void linkage_io_mesh_ply_has_stress(void **state)
{
    (void)state;
    test_scene t;
    make_scene(&t, true);
    cs_error err = {0};
    const char *path = tmp_path("rods.ply");
    assert_int_equal(cs_export_rods_mesh(path, &t.sc, &err), CS_OK);
    mesh m;
    read_mesh(path, true, &m);
    assert_int_equal(m.nv, 32);
    assert_int_equal(m.nf, 28);
    assert_closed_manifold(&m);
    assert_true(mesh_volume(&m) > 0);
    /* ring vertices carry their centreline vertex's value */
    for (int64_t i = 0; i < 3; ++i)
        for (int k = 0; k < 4; ++k) assert_true(fabs(m.scalar[4 * i + k] - t.v0[i]) < 1e-6);
    for (int64_t i = 0; i < 5; ++i)
        for (int k = 0; k < 4; ++k) assert_true(fabs(m.scalar[12 + 4 * i + k] - t.v1[i]) < 1e-6);
    mesh_free(&m);
    /* values on one polyline only is an error */
    t.pl[1].values = NULL;
    assert_int_equal(cs_export_rods_mesh(path, &t.sc, &err), CS_ERR_INVALID);
}

/* The shipped uniform_linkage.obj as a linkage with the given edges per segment (obj: its import,
 * freed by the caller). */
static cs_linkage *uniform_linkage(int64_t edges, cs_linkage_obj *obj)
{
    cs_linkage_obj_def o = test_opts();
    o.edges_per_segment = edges;
    cs_error err = {0};
    assert_int_equal(cs_linkage_def_from_obj(DATA "uniform_linkage.obj", &o, obj, &err), CS_OK);
    cs_linkage *lk = cs_linkage_create(&obj->def, &err);
    if (!lk) fail_msg("%s", err.message);
    return lk;
}

static void linkage_io_linkage_mesh_export(void **state)
{
    (void)state;
    cs_linkage_obj obj;
    cs_linkage *lk = uniform_linkage(5, &obj);
    cs_error err = {0};
    cs_section_def sd = cs_section_def_default();
    sd.width = 0.02, sd.height = 0.004;
    cs_section *sec = cs_section_create(&sd, &err);
    assert_non_null(sec);
    int64_t ns = cs_linkage_nsegments(lk), total = 0;
    for (int64_t s = 0; s < ns; ++s) total += cs_rod_nvertices(cs_linkage_segment_rod(lk, s));
    double *vals = cs_malloc((size_t)total * sizeof(double));
    for (int64_t i = 0; i < total; ++i) vals[i] = (double)i / (double)total;
    const char *path = tmp_path("linkage.ply");
    assert_int_equal(cs_export_linkage_mesh(path, lk, NULL, sec, vals, &err), CS_OK);
    mesh m;
    read_mesh(path, true, &m);
    assert_int_equal(m.nv, 4 * total);
    assert_int_equal(m.nf, 4 * (total - ns) + 2 * ns);
    assert_closed_manifold(&m);
    mesh_free(&m);
    const char *pobj = tmp_path("linkage.obj");
    assert_int_equal(cs_export_linkage_mesh(pobj, lk, NULL, sec, NULL, &err), CS_OK);
    read_mesh(pobj, false, &m);
    assert_int_equal(m.nv, 4 * total);
    mesh_free(&m);
    cs_free(vals);
    cs_section_destroy(&sec);
    cs_linkage_destroy(&lk);
    cs_linkage_obj_free(&obj);
}

/* The beams of a deployed-state export: one per rod, named A1.. and B1.. per family in rod order
 * (family A first), each the chain of its segments with the shared joint edge kept once and split
 * at its midpoint (one point fewer per inner joint than the segments' vertices), consecutive points
 * no farther apart than a rod edge, the larger stress at the shared ends; then all four files. */
static void linkage_io_deployed_beams_join_segments(void **state)
{
    (void)state;
    cs_linkage_obj obj;
    cs_linkage *lk = uniform_linkage(6, &obj);
    cs_error err = {0};
    cs_section_def sd = cs_section_def_default();
    sd.width = 0.02, sd.height = 0.004;
    cs_section *sec = cs_section_create(&sd, &err);
    assert_non_null(sec);
    int64_t ns = cs_linkage_nsegments(lk), nr = cs_linkage_nrods(lk), total = cs_linkage_von_mises_count(lk);
    double *vals = cs_malloc((size_t)total * sizeof(double));
    for (int64_t i = 0; i < total; ++i) vals[i] = 1 + (double)(i % 7);
    cs_deployed d;
    assert_int_equal(cs_deployed_from_linkage(lk, sec, vals, &d, &err), CS_OK);
    assert_int_equal(d.nbeams, nr);
    assert_int_equal(d.njoints, cs_linkage_njoints(lk));
    assert_true(d.value_min == 0 && d.value_max == 7);
    int64_t want[64] = {0}, segs[64] = {0}, number[2] = {0, 0};
    assert_true(nr <= 64);
    for (int64_t s = 0; s < ns; ++s) {
        cs_linkage_segment_info info;
        cs_linkage_segment(lk, s, &info);
        want[info.rod] += cs_rod_nvertices(cs_linkage_segment_rod(lk, s)), ++segs[info.rod];
    }
    double hmax = 0;
    for (int64_t s = 0; s < ns; ++s) {
        const cs_rod *rod = cs_linkage_segment_rod(lk, s);
        const double *x = cs_linkage_segment_state(lk, s);
        for (int64_t e = 0; e < cs_rod_nedges(rod); ++e) {
            double dx = x[3 * e + 3] - x[3 * e], dy = x[3 * e + 4] - x[3 * e + 1], dz = x[3 * e + 5] - x[3 * e + 2];
            hmax = fmax(hmax, sqrt(dx * dx + dy * dy + dz * dz));
        }
    }
    int last_family = 0;
    for (int64_t b = 0; b < d.nbeams; ++b) {
        const cs_deployed_beam *bm = &d.beams[b];
        char name[24];
        snprintf(name, sizeof name, "%c%lld", bm->family ? 'B' : 'A', (long long)++number[bm->family]);
        assert_string_equal(bm->name, name);
        assert_true(bm->family >= last_family); /* A before B */
        last_family = bm->family;
        assert_int_equal(bm->count, want[bm->rod] - (segs[bm->rod] - 1)); /* -2 + 1 per shared joint edge */
        for (int64_t j = 0; j + 1 < bm->count; ++j) {
            const double *p = bm->points + 3 * j, *q = p + 3;
            double h = sqrt((q[0] - p[0]) * (q[0] - p[0]) + (q[1] - p[1]) * (q[1] - p[1]) + (q[2] - p[2]) * (q[2] - p[2]));
            assert_true(h > 0 && h <= hmax * (1 + 1e-12));
            double n1 = bm->d1[3 * j] * bm->d1[3 * j] + bm->d1[3 * j + 1] * bm->d1[3 * j + 1] + bm->d1[3 * j + 2] * bm->d1[3 * j + 2];
            assert_true(fabs(n1 - 1) < 1e-12);
        }
        for (int64_t j = 0; j < bm->count; ++j) assert_true(bm->values[j] >= 1 && bm->values[j] <= 7);
    }
    assert_true(number[0] > 0 && number[1] > 0);
    const char *names[4] = {"deployed.obj", "deployed.dxf", "deployed.glb", "joints.csv"};
    char paths[4][512];
    for (int k = 0; k < 4; ++k) snprintf(paths[k], sizeof paths[k], "%s", tmp_path(names[k]));
    assert_int_equal(cs_deployed_export(lk, sec, vals, paths[0], paths[1], paths[2], paths[3], &err), CS_OK);
    /* OBJ: the groups in beam order, then the centrelines, then the joints */
    char *text = cs_read_file(paths[0], NULL, NULL);
    assert_non_null(text);
    int64_t groups = 0, lines = 0, points = 0;
    for (char *line = strtok(text, "\n"); line; line = strtok(NULL, "\n")) {
        if (line[0] == 'g' && groups < d.nbeams) assert_string_equal(line + 2, d.beams[groups].name);
        groups += line[0] == 'g', lines += line[0] == 'l';
        if (line[0] == 'p')
            for (char *t = line + 1; *t; ++t) points += t[0] == ' ' && t[1] != 0;
    }
    cs_free(text);
    assert_int_equal(groups, 2 * d.nbeams + 1);
    assert_int_equal(lines, d.nbeams);
    assert_int_equal(points, d.njoints);
    /* joints.csv: a header and one row per joint */
    text = cs_read_file(paths[3], NULL, NULL);
    int64_t rows = 0;
    for (char *t = text; *t; ++t) rows += *t == '\n';
    cs_free(text);
    assert_int_equal(rows, d.njoints + 1);
    /* GLB: the header's magic, version and length */
    size_t size = 0;
    unsigned char *glb = (unsigned char *)cs_read_file(paths[2], &size, NULL);
    assert_non_null(glb);
    assert_true(size > 28 && memcmp(glb, "glTF", 4) == 0 && glb[4] == 2);
    assert_int_equal((size_t)glb[8] | (size_t)glb[9] << 8 | (size_t)glb[10] << 16 | (size_t)glb[11] << 24, size);
    cs_free(glb);
    for (int k = 0; k < 4; ++k) unlink(paths[k]);
    cs_deployed_free(&d);
    cs_deployed_free(&d); /* safe on a zeroed one */
    cs_free(vals);
    cs_section_destroy(&sec);
    cs_linkage_destroy(&lk);
    cs_linkage_obj_free(&obj);
}

/* A pixel of a colour, not grey or white: its channels spread by more than 60. */
static bool saturated(uint32_t p)
{
    int r = (p >> 16) & 255, g = (p >> 8) & 255, b = p & 255;
    int hi = r > g ? (r > b ? r : b) : (g > b ? g : b), lo = r < g ? (r < b ? r : b) : (g < b ? g : b);
    return hi - lo > 60;
}

/* Saturated pixels (a colour, not grey or white) of a PNG in columns [x0, x1), and among them the
 * red ones (the colour map's top). */
static void count_colours(const char *path, int x0, int x1, long *coloured, long *red)
{
    cairo_surface_t *png = cairo_image_surface_create_from_png(path);
    assert_int_equal(cairo_surface_status(png), CAIRO_STATUS_SUCCESS);
    int w = cairo_image_surface_get_width(png), h = cairo_image_surface_get_height(png);
    *coloured = *red = 0;
    for (int y = 0; y < h; ++y) {
        const uint32_t *row = (const uint32_t *)(cairo_image_surface_get_data(png) + (size_t)y * cairo_image_surface_get_stride(png));
        for (int x = x0; x < x1 && x < w; ++x) {
            int r = (row[x] >> 16) & 255, g = (row[x] >> 8) & 255, b = row[x] & 255;
            *coloured += saturated(row[x]);
            *red += r > 150 && g < 90 && b < 90;
        }
    }
    cairo_surface_destroy(png);
}

/* The longest vertical run of saturated pixels in columns [x0, x1): a colour bar is one of some
 * 500 px; beams cross a column in short runs. */
static int longest_run(const char *path, int x0, int x1)
{
    cairo_surface_t *png = cairo_image_surface_create_from_png(path);
    assert_int_equal(cairo_surface_status(png), CAIRO_STATUS_SUCCESS);
    int h = cairo_image_surface_get_height(png), best = 0;
    for (int x = x0; x < x1; ++x)
        for (int y = 0, run = 0; y < h; ++y) {
            uint32_t p = ((const uint32_t *)(cairo_image_surface_get_data(png) + (size_t)y * cairo_image_surface_get_stride(png)))[x];
            run = saturated(p) ? run + 1 : 0;
            best = run > best ? run : best;
        }
    cairo_surface_destroy(png);
    return best;
}

/* The linkage picture's colour bar: none for a state without stress (all zero: no 0 .. 0.001 MPa
 * bar of round-off), one for a stressed state; a fixed top (the yield stress) keeps values at a
 * quarter of it out of the red end of the map that the data range would give them; with a section
 * the beams are tubes and the picture shows its extents, in one view or three. */
static void linkage_io_picture_colour_bar_is_meaningful(void **state)
{
    (void)state;
    cs_linkage_obj obj;
    cs_linkage *lk = uniform_linkage(5, &obj);
    cs_error err = {0};
    int64_t n = cs_linkage_von_mises_count(lk);
    double *vals = cs_calloc((size_t)n, sizeof(double));
    const char *path = tmp_path("picture.png");
    cs_linkage_picture_def d = cs_linkage_picture_def_default();
    d.title = "picture";
    long bar, red, plot_red;
    /* the bar: 22 px wide at 1060 px (right of the plot area, 1200 - 40 - 130 = 1030 px) */
    assert_int_equal(cs_linkage_picture_png(path, lk, vals, &d, &err), CS_OK);
    int run = longest_run(path, 1055, 1090);
    printf("    all zero: longest coloured run where the bar would be: %d px\n", run);
    assert_true(run < 100);
    for (int64_t k = 0; k < n; ++k) vals[k] = 1e6 * (double)k / (double)n;
    assert_int_equal(cs_linkage_picture_png(path, lk, vals, &d, &err), CS_OK);
    run = longest_run(path, 1055, 1090);
    count_colours(path, 0, 1030, &bar, &plot_red);
    printf("    0 .. 1 MPa: a colour bar of %d px, %ld red pixels in the plot\n", run, plot_red);
    assert_true(run > 400 && plot_red > 100);
    d.scalar_max = 4e6; /* e.g. the yield stress */
    assert_int_equal(cs_linkage_picture_png(path, lk, vals, &d, &err), CS_OK);
    long fixed_red;
    count_colours(path, 0, 1030, &bar, &fixed_red);
    printf("    top fixed at 4 MPa: %ld red pixels in the plot\n", fixed_red);
    assert_int_equal(fixed_red, 0);
    /* tubes of the section's width, one view and three */
    cs_section_def sd = cs_section_def_default();
    sd.width = 0.1, sd.height = 0.004;
    cs_section *sec = cs_section_create(&sd, &err);
    assert_non_null(sec);
    d.section = sec, d.scalar_max = 0;
    long line_px, tube_px, sheet_px;
    count_colours(path, 0, 1030, &line_px, &red);
    assert_int_equal(cs_linkage_picture_png(path, lk, vals, &d, &err), CS_OK);
    count_colours(path, 0, 1030, &tube_px, &red);
    d.views = 3;
    assert_int_equal(cs_linkage_picture_png(path, lk, vals, &d, &err), CS_OK);
    count_colours(path, 0, 1030, &sheet_px, &red);
    printf("    coloured plot pixels: lines %ld, tubes %ld, three views %ld\n", line_px, tube_px, sheet_px);
    assert_true(tube_px > 2 * line_px && sheet_px > line_px / 4);
    unlink(path);
    cs_section_destroy(&sec);
    cs_free(vals);
    cs_linkage_destroy(&lk);
    cs_linkage_obj_free(&obj);
}

/* A polyline record of 10^5 indices (a rod of 10^5 vertices crossed by a short one) reads in
 * a few dozen allocations: the arrays grow geometrically, not by one record at a time (which
 * reallocated per index and was quadratic under ASan). */
static void linkage_io_obj_long_polyline_grows_geometrically(void **state)
{
    (void)state;
    enum { N = 100000 };
    size_t cap = (size_t)N * 24 + 4096, used = 0;
    char *text = malloc(cap);
    assert_non_null(text);
    for (int i = 0; i < N; ++i) used += (size_t)snprintf(text + used, cap - used, "v %d 0 0\n", i);
    used += (size_t)snprintf(text + used, cap - used, "v 500 -1 0\nv 500 1 0\nl");
    for (int i = 1; i <= N; ++i) used += (size_t)snprintf(text + used, cap - used, " %d", i);
    snprintf(text + used, cap - used, "\nl %d 501 %d\n", N + 1, N + 2);
    cs_linkage_obj_def o = test_opts();
    o.continue_angle_deg = 179; /* the straight rod continues through its valence-2 vertices */
    cs_linkage_obj obj;
    cs_error err = {0};
    test_alloc_install();
    test_alloc_fail_at(0);
    double t0 = cs_clock_seconds();
    cs_status st = cs_linkage_def_from_obj_text(text, "long", &o, &obj, &err);
    double t = cs_clock_seconds() - t0;
    long calls = test_alloc_calls();
    test_alloc_uninstall();
    printf("    10^5-index l record: %s, %ld allocation calls, %.3f s\n", cs_status_name(st), calls, t);
    if (st != CS_OK) fail_msg("%s", err.message);
    assert_int_equal(obj.nlines, N + 1);
    assert_int_equal(obj.def.njoints, 1);
    assert_true(calls < 200); /* per-record growth made over 10^5 */
    cs_linkage_obj_free(&obj);
    free(text);
}

static int cleanup(void **state)
{
    (void)state;
    const char *names[] = {"rods.obj", "rods.ply", "linkage.ply", "linkage.obj"};
    if (tmpdir[0]) {
        for (size_t i = 0; i < sizeof names / sizeof names[0]; ++i) unlink(tmp_path(names[i]));
        rmdir(tmpdir);
    }
    return 0;
}

int test_linkage_io_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(linkage_io_imports_shipped_linkages),
        cmocka_unit_test(linkage_io_obj_grid_topology),
        cmocka_unit_test(linkage_io_obj_corners_and_bent_rods),
        cmocka_unit_test(linkage_io_obj_malformed_inputs),
        cmocka_unit_test(linkage_io_obj_long_polyline_grows_geometrically),
        cmocka_unit_test(linkage_io_section_json_files),
        cmocka_unit_test(linkage_io_mesh_obj_is_closed_manifold),
        cmocka_unit_test(linkage_io_mesh_ply_has_stress),
        cmocka_unit_test(linkage_io_linkage_mesh_export),
        cmocka_unit_test(linkage_io_deployed_beams_join_segments),
        cmocka_unit_test(linkage_io_picture_colour_bar_is_meaningful),
    };
    return cmocka_run_group_tests_name("linkage_io", tests, NULL, cleanup);
}

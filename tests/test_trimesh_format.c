/* Tests of the mesh files: OBJ written and read back exactly; the OBJ and PLY flavours (index
 * forms, polygons, seams, ascii and both binary byte orders, value types, skipped properties and
 * elements); every error with its message; bounded memory on absurd PLY counts; allocation
 * failures. */
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cshell/io.h"
#include "cshell/trimesh_format.h"
#include "mesh_gen.h"
#include "test_alloc.h"

static cs_trimesh *parse_obj(const char *text)
{
    cs_error err;
    cs_error_clear(&err);
    cs_trimesh *m = cs_trimesh_parse_obj_text(text, "surface.obj", NULL, &err);
    if (!m) fail_msg("parse: %s", err.message);
    return m;
}

static void expect_obj_error(const char *text, cs_status status, const char *message)
{
    cs_error err;
    cs_error_clear(&err);
    cs_trimesh *m = cs_trimesh_parse_obj_text(text, "surface.obj", NULL, &err);
    assert_null(m);
    printf("    refused: %s\n", err.message);
    assert_int_equal(err.status, status);
    assert_string_equal(err.message, message);
}

/* Two meshes hold the same doubles and indices. */
static void assert_same_mesh(const cs_trimesh *a, const cs_trimesh *b)
{
    assert_int_equal(cs_trimesh_nvertices(a), cs_trimesh_nvertices(b));
    assert_int_equal(cs_trimesh_ntriangles(a), cs_trimesh_ntriangles(b));
    size_t nv = (size_t)cs_trimesh_nvertices(a), nt = (size_t)cs_trimesh_ntriangles(a);
    assert_memory_equal(cs_trimesh_vertices(a), cs_trimesh_vertices(b), 3 * nv * sizeof(double));
    assert_memory_equal(cs_trimesh_triangles(a), cs_trimesh_triangles(b), 3 * nt * sizeof(int64_t));
    assert_true((cs_trimesh_uvs(a) == NULL) == (cs_trimesh_uvs(b) == NULL));
    if (cs_trimesh_uvs(a)) assert_memory_equal(cs_trimesh_uvs(a), cs_trimesh_uvs(b), 2 * nv * sizeof(double));
}

/* Temporary file names (in /tmp, with the process id). */
static const char *tmp_path(const char *name)
{
    static char path[256];
    snprintf(path, sizeof path, "/tmp/cshell_test_trimesh_%d_%s", (int)getpid(), name);
    return path;
}

/* Written OBJ files read back to the same doubles (%.17g), with and without uvs. */
static void trimesh_obj_round_trip(void **state)
{
    (void)state;
    cs_test_rng rng = {7};
    test_mesh g = test_mesh_heightfield(9, 7, 1.3, 0.7, 0.3, 0.01, &rng), fan = test_mesh_fan(40, 0.01);
    test_mesh *cases[] = {&g, &fan};
    for (int k = 0; k < 2; ++k) {
        cs_trimesh *a = test_mesh_create(cases[k]);
        const char *path = tmp_path(k ? "fan.OBJ" : "field.obj");
        cs_error err;
        assert_int_equal(cs_trimesh_write_obj(a, path, &err), CS_OK);
        cs_trimesh *b = cs_trimesh_load(path, NULL, &err);
        if (!b) fail_msg("%s", err.message);
        assert_same_mesh(a, b);
        printf("    %s: %lld vertices, %lld triangles%s, read back exactly\n", path, (long long)cs_trimesh_nvertices(b),
               (long long)cs_trimesh_ntriangles(b), cs_trimesh_uvs(b) ? " with uvs" : "");
        cs_trimesh_destroy(&a), cs_trimesh_destroy(&b);
        unlink(path);
        test_mesh_free(cases[k]);
    }
}

/* Index forms, negative indices, polygon fans, ignored records, CRLF and tabs, w and vertex
 * colours, the scale. */
static void trimesh_obj_flavours(void **state)
{
    (void)state;
    const char *text = "# a unit square and a pentagon\r\n"
                       "mtllib x.mtl\no square\ng part\ns 1\nusemtl red\n"
                       "v 0 0 0\nv 1 0 0 1\nv\t1 1 0\nv 0 1 0 0.5 0.5 0.5\n"
                       "vn 0 0 1\nvp 0.5\n"
                       "f 1 2 3 4   # a quad: two triangles\n"
                       "v 2 0 0\nv 3 0 0\nv 3 1 0\nv 2.5 1.5 0\nv 2 1 0\n"
                       "f -5//1 -4//1 -3//1 -2//1 -1//1\n"
                       "l 1 2\n";
    /* `l` refused; the rest without it */
    expect_obj_error(text, CS_ERR_PARSE,
                     "surface.obj: line 20: 'l' records (polylines) are not supported: this reader reads surfaces (faces 'f')");
    char buf[1024];
    snprintf(buf, sizeof buf, "%.*s", (int)(strstr(text, "l 1 2") - text), text);
    cs_trimesh *m = parse_obj(buf);
    assert_int_equal(cs_trimesh_nvertices(m), 9);
    assert_int_equal(cs_trimesh_ntriangles(m), 2 + 3);
    assert_null(cs_trimesh_uvs(m));
    const int64_t expect[] = {0, 1, 2, 0, 2, 3, 4, 5, 6, 4, 6, 7, 4, 7, 8};
    assert_memory_equal(cs_trimesh_triangles(m), expect, sizeof expect);
    assert_true(fabs(cs_trimesh_area(m) - (1 + 1.25)) < 1e-15);
    cs_trimesh_destroy(&m);

    /* texture coordinates: v/vt and v/vt/vn; vertex 2 used with two different ones (a seam)
     * is copied; the same values under another index are not a seam */
    const char *uv = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
                     "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.5\nvt 1 1 0\n"
                     "f 1/1 2/2 3/3\nf 1/1/1 3/5/1 4/4/1\nf 2/2 3/6 1/1\n";
    m = parse_obj(uv);
    assert_int_equal(cs_trimesh_nvertices(m), 5);
    const double *u = cs_trimesh_uvs(m);
    assert_non_null(u);
    const int64_t *t = cs_trimesh_triangles(m);
    assert_int_equal(t[4], 4);                                    /* the copy of vertex 3 (1-based) */
    assert_true(u[2 * 4] == 0.5 && u[2 * 4 + 1] == 0);            /* with vt 5 = (0.5, 0) */
    assert_true(t[7] == 2 && u[2 * 2] == 1 && u[2 * 2 + 1] == 1); /* vt 6 = vt 3: no copy */
    assert_true(memcmp(cs_trimesh_vertices(m) + 3 * 4, cs_trimesh_vertices(m) + 3 * 2, 3 * sizeof(double)) == 0);
    cs_trimesh_destroy(&m);

    /* the scale (millimetres) */
    cs_trimesh_read_def o = cs_trimesh_read_def_default();
    o.scale = 0.001;
    cs_error err;
    m = cs_trimesh_parse_obj_text("v 0 0 0\nv 1000 0 0\nv 0 2000 0\nf 1 2 3\n", "mm.obj", &o, &err);
    assert_non_null(m);
    assert_true(fabs(cs_trimesh_area(m) - 1) < 1e-15);
    cs_trimesh_destroy(&m);
    o.scale = -1;
    assert_null(cs_trimesh_parse_obj_text("v 0 0 0\n", "mm.obj", &o, &err));
    assert_string_equal(err.message, "mm.obj: scale = -1 must be positive and finite");
}

/* Every OBJ error: one line naming the file and line. */
static void trimesh_obj_errors(void **state)
{
    (void)state;
    /* each text after the three vertices of a triangle (or alone) */
    static const struct {
        bool after_triangle;
        const char *text;
        cs_status status;
        const char *message;
    } cases[] = {
        {true, "f 1 2 57\n", CS_ERR_PARSE,
         "surface.obj: line 4: face index 57 is out of range (3 vertices)"},
        {true, "f 1 2 0\n", CS_ERR_PARSE,
         "surface.obj: line 4: face index 0 is invalid (OBJ indices start at 1)"},
        {true, "f 1 2 -4\n", CS_ERR_PARSE,
         "surface.obj: line 4: face index -4 refers to no vertex (3 vertices so far)"},
        {true, "f 1 2\n", CS_ERR_PARSE,
         "surface.obj: line 4: a face needs at least 3 corners (it has 2)"},
        {true, "f 1 2 x\n", CS_ERR_PARSE,
         "surface.obj: line 4: malformed face corner 'x': expected v, v/vt, v//vn or v/vt/vn with integer indices"},
        {true, "f 1 2 3/\n", CS_ERR_PARSE,
         "surface.obj: line 4: malformed face corner '3/': expected v, v/vt, v//vn or v/vt/vn with integer indices"},
        {true, "f 1 2 3/1/\n", CS_ERR_PARSE,
         "surface.obj: line 4: malformed face corner '3/1/': expected v, v/vt, v//vn or v/vt/vn with integer indices"},
        {true, "f 1 2 3.5\n", CS_ERR_PARSE,
         "surface.obj: line 4: malformed face corner '3.5': expected v, v/vt, v//vn or v/vt/vn with integer indices"},
        {true, "vt 0 0\nf 1/1 2/1 3\n", CS_ERR_PARSE,
         "surface.obj: line 5: face mixes corners with and without texture coordinates"},
        {true, "vt 0 0\nf 1/1 2/1 3/2\n", CS_ERR_PARSE,
         "surface.obj: line 5: texture coordinate index 2 is out of range (1 texture coordinates)"},
        {true, "vt 0 0\nf 1/1 2/1 3/0\n", CS_ERR_PARSE,
         "surface.obj: line 5: texture coordinate index 0 is invalid (OBJ indices start at 1)"},
        {true, "vt 0 0\nf 1/1 2/1 3/-2\n", CS_ERR_PARSE,
         "surface.obj: line 5: texture coordinate index -2 refers to none (1 texture coordinates so far)"},
        {true, "vt 0 0\nf 1 2 3\nf 1/1 2/1 3/1\n", CS_ERR_PARSE,
         "surface.obj: line 5: face without texture coordinates, while the face at line 6 has them"},
        {true, "vt\n", CS_ERR_PARSE,
         "surface.obj: line 4: malformed texture coordinate: expected 'vt u [v [w]]' with finite numbers"},
        {false, "v 0 0\n", CS_ERR_PARSE,
         "surface.obj: line 1: malformed vertex: expected 'v x y z' with finite numbers (then an optional w or r g b)"},
        {false, "v 0 0 nan\n", CS_ERR_PARSE,
         "surface.obj: line 1: malformed vertex: expected 'v x y z' with finite numbers (then an optional w or r g b)"},
        {false, "v 0 0 1 2 3\n", CS_ERR_PARSE,
         "surface.obj: line 1: malformed vertex: expected 'v x y z' with finite numbers (then an optional w or r g b)"},
        {false, "\n\nv 0 0 1e200\n", CS_ERR_PARSE,
         "surface.obj: line 3: vertex coordinate 1e+200 is not finite or beyond 1e150"},
        {true, "p 1\n", CS_ERR_PARSE,
         "surface.obj: line 4: 'p' records (points) are not supported: this reader reads surfaces (faces 'f')"},
        {true, "curv 0 1 1 2\n", CS_ERR_PARSE,
         "surface.obj: line 4: free-form geometry ('curv') is not supported: only polygonal faces"},
        {true, "vertex 1 2 3\n", CS_ERR_PARSE,
         "surface.obj: line 4: unknown record 'vertex'"},
        {true, "", CS_ERR_PARSE,
         "surface.obj: no faces"},
        {false, "# nothing\n", CS_ERR_PARSE,
         "surface.obj: no vertices"},
        {false, "", CS_ERR_PARSE, /* once undefined behaviour (found by fuzzing) */
         "surface.obj: no vertices"},
        {true, "v 2 0 0\nf 1 2 4\n", CS_ERR_INVALID,
         "surface.obj: line 5: triangle (vertices 1, 2, 4) has zero area"},
        {true, "f 1 2 3 1 2\n", CS_ERR_INVALID,
         "surface.obj: line 4: triangle (vertices 1, 3, 1) has zero area"},
    };
    const char *tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; ++k) {
        char t[512];
        snprintf(t, sizeof t, "%s%s", cases[k].after_triangle ? tri : "", cases[k].text);
        expect_obj_error(t, cases[k].status, cases[k].message);
    }
    /* dropped instead */
    cs_trimesh_read_def o = cs_trimesh_read_def_default();
    o.drop_degenerate = true;
    cs_error err;
    cs_trimesh *m = cs_trimesh_parse_obj_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nf 1 2 3\nf 1 2 4\n", "d.obj", &o, &err);
    assert_non_null(m);
    assert_int_equal(cs_trimesh_ntriangles(m), 1);
    assert_int_equal(cs_trimesh_ndropped(m), 1);
    cs_trimesh_destroy(&m);
    assert_null(cs_trimesh_parse_obj_text("v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n", "d.obj", &o, &err));
    assert_string_equal(err.message, "d.obj: all 1 triangles have zero area");
}

/* ---- PLY --------------------------------------------------------------------------------- */

/* A growing byte buffer. */
typedef struct bytes {
    uint8_t *p;
    size_t n, cap;
} bytes;

static void put(bytes *b, const void *data, size_t n)
{
    if (b->n + n > b->cap) {
        b->cap = 2 * (b->n + n) + 64;
        b->p = cs_realloc(b->p, b->cap);
        assert_non_null(b->p);
    }
    memcpy(b->p + b->n, data, n);
    b->n += n;
}

static void putf(bytes *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void putf(bytes *b, const char *fmt, ...)
{
    char s[512];
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(s, sizeof s, fmt, ap);
    va_end(ap);
    put(b, s, (size_t)n);
}

/* One value of a PLY type in the file's byte order (or as text). */
static void put_value(bytes *b, int format, const char *type, double v)
{
    if (format == 0) {
        if (strcmp(type, "float") == 0 || strcmp(type, "double") == 0) putf(b, "%.17g ", v);
        else putf(b, "%lld ", (long long)v);
        return;
    }
    uint8_t raw[8];
    size_t n;
    if (strcmp(type, "float") == 0) {
        float f = (float)v;
        memcpy(raw, &f, n = 4);
    } else if (strcmp(type, "double") == 0) memcpy(raw, &v, n = 8);
    else if (strcmp(type, "uchar") == 0) raw[0] = (uint8_t)v, n = 1;
    else if (strcmp(type, "short") == 0) {
        int16_t i = (int16_t)v;
        memcpy(raw, &i, n = 2);
    } else if (strcmp(type, "int") == 0) {
        int32_t i = (int32_t)v;
        memcpy(raw, &i, n = 4);
    } else {
        uint32_t i = (uint32_t)v;
        memcpy(raw, &i, n = 4);
    }
    if (format == 2)
        for (size_t i = 0; i < n / 2; ++i) {
            uint8_t s = raw[i];
            raw[i] = raw[n - 1 - i], raw[n - 1 - i] = s;
        }
    put(b, raw, n);
}

typedef struct ply_style {
    int format;                         /* 0 ascii, 1 little, 2 big endian */
    const char *coord, *count, *index;  /* value types */
    const char *u, *v;                  /* texture coordinate names, or NULL */
    bool extras;                        /* normals and a colour per vertex, a flag per face, an edge element */
    bool quads;                         /* the grid's faces as quads */
} ply_style;

/* The PLY file of a height-field grid (nx × ny cells) in the given style. */
static bytes grid_ply(int nx, int ny, const ply_style *s, int64_t *nt)
{
    static const char *const formats[] = {"ascii", "binary_little_endian", "binary_big_endian"};
    bytes b = {0};
    int64_t nv = (int64_t)(nx + 1) * (ny + 1), nf = (int64_t)nx * ny * (s->quads ? 1 : 2);
    putf(&b, "ply\nformat %s 1.0\ncomment made by the tests\n", formats[s->format]);
    if (s->extras) putf(&b, "element edge 2\nproperty int vertex1\nproperty int vertex2\n");
    putf(&b, "element vertex %lld\nproperty %s x\n", (long long)nv, s->coord);
    if (s->extras) putf(&b, "property float nx\nproperty float ny\nproperty float nz\nproperty uchar red\n");
    putf(&b, "property %s y\nproperty %s z\n", s->coord, s->coord);
    if (s->u) putf(&b, "property float %s\nproperty float %s\n", s->u, s->v);
    putf(&b, "element face %lld\n", (long long)nf);
    if (s->extras) putf(&b, "property uchar flags\n");
    putf(&b, "property list %s %s vertex_indices\n", s->count, s->index);
    if (s->extras) putf(&b, "property list uchar float texcoord\n");
    putf(&b, "end_header\n");
    if (s->extras)
        for (int e = 0; e < 2; ++e) {
            put_value(&b, s->format, "int", e), put_value(&b, s->format, "int", e + 1);
            if (s->format == 0) putf(&b, "\n");
        }
    for (int j = 0; j <= ny; ++j)
        for (int i = 0; i <= nx; ++i) {
            /* integer types hold eighths (read with scale 1/8) */
            double f = strcmp(s->coord, "float") == 0 || strcmp(s->coord, "double") == 0 ? 1 : 8;
            double x = f * 0.25 * i, y = f * 0.5 * j, z = f * 0.125 * ((i * 7 + j * 3) % 5);
            put_value(&b, s->format, s->coord, x);
            if (s->extras)
                for (int k = 0; k < 4; ++k) put_value(&b, s->format, k < 3 ? "float" : "uchar", k);
            put_value(&b, s->format, s->coord, y), put_value(&b, s->format, s->coord, z);
            if (s->u) put_value(&b, s->format, "float", 0.125 * i), put_value(&b, s->format, "float", 0.25 * j);
            if (s->format == 0) putf(&b, "\n");
        }
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
            int64_t a = (int64_t)j * (nx + 1) + i, c[4] = {a, a + 1, a + nx + 2, a + nx + 1};
            for (int h = 0; h < (s->quads ? 1 : 2); ++h) {
                if (s->extras) put_value(&b, s->format, "uchar", 1);
                int n = s->quads ? 4 : 3;
                put_value(&b, s->format, s->count, n);
                for (int k = 0; k < n; ++k) put_value(&b, s->format, s->index, (double)(s->quads ? c[k] : c[k == 0 ? 0 : k + h]));
                if (s->extras) put_value(&b, s->format, "uchar", 2), put_value(&b, s->format, "float", 0.5),
                    put_value(&b, s->format, "float", 0.5);
                if (s->format == 0) putf(&b, "\n");
            }
        }
    *nt = (int64_t)nx * ny * 2;
    return b;
}

/* The same grid in every format, value type and layout gives the same mesh (coordinates are
 * multiples of 1/8, exact in float), with its uvs when given. */
static void trimesh_ply_flavours(void **state)
{
    (void)state;
    const ply_style styles[] = {
        {0, "float", "uchar", "int", NULL, NULL, false, false},       {1, "float", "uchar", "int", "u", "v", false, false},
        {2, "double", "int", "uint", "s", "t", true, false},          {1, "double", "uint", "uint", NULL, NULL, true, true},
        {2, "float", "uchar", "int", "texture_u", "texture_v", false, true},
        {0, "double", "int", "uint", "s", "t", true, true},           {1, "short", "uchar", "short", NULL, NULL, false, false},
    };
    cs_trimesh *first = NULL;
    for (size_t k = 0; k < sizeof styles / sizeof styles[0]; ++k) {
        int64_t nt;
        bytes b = grid_ply(6, 4, &styles[k], &nt);
        cs_error err;
        cs_trimesh_read_def o = cs_trimesh_read_def_default();
        if (strcmp(styles[k].coord, "short") == 0) o.scale = 0.125;
        cs_trimesh *m = cs_trimesh_parse_ply_buffer(b.p, b.n, "grid.ply", &o, &err);
        if (!m) fail_msg("style %zu: %s", k, err.message);
        assert_int_equal(cs_trimesh_ntriangles(m), nt);
        assert_int_equal(cs_trimesh_nvertices(m), 35);
        assert_true((cs_trimesh_uvs(m) != NULL) == (styles[k].u != NULL));
        if (cs_trimesh_uvs(m)) assert_true(cs_trimesh_uvs(m)[2 * 8] == 0.125 && cs_trimesh_uvs(m)[2 * 8 + 1] == 0.25);
        if (!first) first = m;
        else {
            assert_memory_equal(cs_trimesh_vertices(first), cs_trimesh_vertices(m), 35 * 3 * sizeof(double));
            assert_true(fabs(cs_trimesh_area(first) - cs_trimesh_area(m)) < 1e-14);
            cs_trimesh_destroy(&m);
        }
        printf("    style %zu: %zu bytes, %lld triangles\n", k, b.n, (long long)nt);
        /* also through a file */
        if (k == 2) {
            const char *path = tmp_path("grid.PLY");
            assert_int_equal(cs_write_file_atomic(path, b.p, b.n, &err), CS_OK);
            cs_trimesh *f = cs_trimesh_load(path, NULL, &err);
            assert_non_null(f);
            assert_int_equal(cs_trimesh_ntriangles(f), nt);
            cs_trimesh_destroy(&f);
            unlink(path);
        }
        cs_free(b.p);
    }
    cs_trimesh_destroy(&first);
}

static void expect_ply_error(const char *text, cs_status status, const char *message)
{
    cs_error err;
    cs_error_clear(&err);
    cs_trimesh *m = cs_trimesh_parse_ply_buffer(text, strlen(text), "s.ply", NULL, &err);
    assert_null(m);
    printf("    refused: %s\n", err.message);
    assert_int_equal(err.status, status);
    assert_string_equal(err.message, message);
}

#define PLY_HEAD "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
#define PLY_FACE "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
#define PLY_VERTS "0 0 0\n1 0 0\n0 1 0\n"

/* Every PLY error: the header's line, the ascii line, the binary element. */
static void trimesh_ply_errors(void **state)
{
    (void)state;
    expect_ply_error("plx\n", CS_ERR_PARSE, "s.ply: not a PLY file (it does not start with a line 'ply')");
    expect_ply_error("ply\nformat ascii 1.0\n", CS_ERR_PARSE, "s.ply: the header has no line 'end_header'");
    expect_ply_error("ply\nend_header\n", CS_ERR_PARSE, "s.ply: the header has no format line");
    expect_ply_error("ply\nformat ascii 2.0\nend_header\n", CS_ERR_PARSE,
                     "s.ply: line 2: unsupported format (expected ascii, binary_little_endian or binary_big_endian 1.0)");
    expect_ply_error("ply\nformat ascii 1.0\nformat ascii 1.0\nend_header\n", CS_ERR_PARSE, "s.ply: line 3: a second format line");
    expect_ply_error("ply\nelement vertex 1\nformat ascii 1.0\nend_header\n", CS_ERR_PARSE,
                     "s.ply: line 2: element before the format line");
    expect_ply_error("ply\nformat ascii 1.0\nproperty float x\nend_header\n", CS_ERR_PARSE,
                     "s.ply: line 3: property before any element");
    expect_ply_error("ply\nformat ascii 1.0\nelement vertex -1\nend_header\n", CS_ERR_PARSE,
                     "s.ply: line 3: malformed element: expected 'element NAME COUNT'");
    expect_ply_error("ply\nformat ascii 1.0\nelement vertex 0\nelement vertex 0\nend_header\n", CS_ERR_PARSE,
                     "s.ply: line 4: element defined twice: 'vertex'");
    expect_ply_error("ply\nformat ascii 1.0\nelement vertex 1\nproperty real x\nend_header\n", CS_ERR_PARSE,
                     "s.ply: line 4: unknown property type 'real'");
    expect_ply_error("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float x\nend_header\n", CS_ERR_PARSE,
                     "s.ply: line 5: property defined twice: 'x'");
    expect_ply_error("ply\nformat ascii 1.0\nelement vertex 1\nproperty float s\nproperty float u\nend_header\n",
                     CS_ERR_PARSE, "s.ply: line 5: two vertex properties give the same coordinate: 'u'");
    expect_ply_error("ply\nformat ascii 1.0\nelement vertex 1\nproperty list uchar float x\nend_header\n", CS_ERR_PARSE,
                     "s.ply: line 4: vertex property must not be a list: 'x'");
    expect_ply_error("ply\nformat ascii 1.0\nelement face 1\nproperty list float int vertex_indices\nend_header\n",
                     CS_ERR_PARSE,
                     "s.ply: line 4: malformed list property: expected 'property list COUNT_TYPE TYPE NAME' with an integer count type");
    expect_ply_error("ply\nformat ascii 1.0\nelement face 1\nproperty list uchar float vertex_indices\nend_header\n",
                     CS_ERR_PARSE, "s.ply: line 4: face property must be a list of integers: 'vertex_indices'");
    expect_ply_error("ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int vertex_indices\n"
                     "property list uchar int vertex_index\nend_header\n",
                     CS_ERR_PARSE, "s.ply: line 5: two face index lists: 'vertex_index'");
    expect_ply_error("ply\nformat ascii 1.0\nelement vertex 1\nproperty float\nend_header\n", CS_ERR_PARSE,
                     "s.ply: line 4: malformed property: expected 'property TYPE NAME'");
    expect_ply_error("ply\nformat ascii 1.0\nvertices 3\nend_header\n", CS_ERR_PARSE,
                     "s.ply: line 3: unknown header line 'vertices'");
    expect_ply_error("ply\nformat ascii 1.0\nelement vertex 1\nend_header\n", CS_ERR_PARSE,
                     "s.ply: line 3: element 'vertex' has no properties");
    expect_ply_error("ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n3 0 1 2\n",
                     CS_ERR_PARSE, "s.ply: no 'vertex' element");
    expect_ply_error(PLY_HEAD "end_header\n" PLY_VERTS, CS_ERR_PARSE, "s.ply: no 'face' element (not a surface)");
    expect_ply_error("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                     "element face 0\nproperty list uchar int vertex_indices\nend_header\n0 0\n",
                     CS_ERR_PARSE, "s.ply: line 3: element 'vertex' needs properties x, y and z");
    expect_ply_error(PLY_HEAD "property float u\n" PLY_FACE PLY_VERTS "3 0 1 2\n", CS_ERR_PARSE,
                     "s.ply: line 3: element 'vertex' has only one texture coordinate (needs u v or s t)");
    expect_ply_error(PLY_HEAD "element face 1\nproperty list uchar int vertex_list\nend_header\n" PLY_VERTS "3 0 1 2\n",
                     CS_ERR_PARSE, "s.ply: line 7: element 'face' needs the list 'vertex_indices'");
    /* absurd counts: refused from the header, against the data's size */
    expect_ply_error("ply\nformat ascii 1.0\nelement vertex 1000000000000\nproperty float x\nproperty float y\n"
                     "property float z\n" PLY_FACE "0 0 0\n",
                     CS_ERR_PARSE, "s.ply: line 3: 1000000000000 'vertex' elements do not fit in the 6 bytes of data after the header");
    /* ascii records */
    expect_ply_error(PLY_HEAD PLY_FACE "0 0 0\n1 0\n0 1 0\n3 0 1 2\n", CS_ERR_PARSE, "s.ply: line 11: malformed or missing value");
    expect_ply_error(PLY_HEAD PLY_FACE "0 0 0\n1 0 0 4\n0 1 0\n3 0 1 2\n", CS_ERR_PARSE,
                     "s.ply: line 11: more values than the element's properties");
    expect_ply_error(PLY_HEAD PLY_FACE PLY_VERTS "3 0 1 x\n", CS_ERR_PARSE, "s.ply: line 13: malformed or missing list item");
    expect_ply_error(PLY_HEAD PLY_FACE PLY_VERTS "256 0 1 2\n", CS_ERR_PARSE, "s.ply: line 13: malformed or missing list count");
    expect_ply_error(PLY_HEAD PLY_FACE PLY_VERTS "9 0 1 2\n", CS_ERR_PARSE, "s.ply: line 13: list count beyond the end of the data");
    expect_ply_error(PLY_HEAD PLY_FACE PLY_VERTS "2 0 1\n", CS_ERR_PARSE, "s.ply: line 13: a face needs at least 3 corners (it has 2)");
    expect_ply_error(PLY_HEAD PLY_FACE PLY_VERTS "3 0 1 7\n", CS_ERR_PARSE,
                     "s.ply: line 13: vertex index 7 is out of range (3 vertices)");
    expect_ply_error(PLY_HEAD PLY_FACE PLY_VERTS "3 0 1 -1\n", CS_ERR_PARSE,
                     "s.ply: line 13: vertex index -1 is out of range (3 vertices)");
    expect_ply_error(PLY_HEAD PLY_FACE PLY_VERTS "3 0 1 1\n", CS_ERR_INVALID,
                     "s.ply: line 13: triangle (vertices 0, 1, 1) has zero area");
    expect_ply_error(PLY_HEAD PLY_FACE PLY_VERTS "3 0 1 2\n7\n", CS_ERR_PARSE, "s.ply: line 14: data after the last element");
    expect_ply_error(PLY_HEAD PLY_FACE PLY_VERTS, CS_ERR_PARSE,
                     "s.ply: line 7: 1 'face' elements do not fit in the 18 bytes of data after the header");
    expect_ply_error(PLY_HEAD PLY_FACE "0    0    0\n1    0    0\n0    1    0\n", CS_ERR_PARSE,
                     "s.ply: the data ends before face 0 of 1");
    expect_ply_error(PLY_HEAD PLY_FACE "0 0 nan\n1 0 0\n0 1 0\n3 0 1 2\n", CS_ERR_PARSE, "s.ply: line 10: malformed or missing value");
    expect_ply_error(PLY_HEAD PLY_FACE "0 0 1e200\n1 0 0\n0 1 0\n3 0 1 2\n", CS_ERR_PARSE,
                     "s.ply: line 10: vertex coordinate 1e+200 is not finite or beyond 1e150");
    /* blank lines and CRLF are fine */
    cs_error err;
    const char *ok = "ply\r\nformat ascii 1.0\r\nelement vertex 3\r\nproperty float x\r\nproperty float y\r\nproperty float z\r\n"
                     "element face 1\r\nproperty list uchar int vertex_index\r\nend_header\r\n0 0 0\r\n\r\n1 0 0\r\n0 1 0\r\n3 0 1 2\r\n\r\n";
    cs_trimesh *m = cs_trimesh_parse_ply_buffer(ok, strlen(ok), "s.ply", NULL, &err);
    if (!m) fail_msg("%s", err.message);
    cs_trimesh_destroy(&m);

    /* binary: places are elements */
    int64_t nt;
    ply_style s = {1, "float", "uchar", "int", "u", "v", false, false};
    bytes b = grid_ply(2, 1, &s, &nt);
    size_t full = b.n;
    for (size_t cut = full - 1; cut > full - 40; cut -= 13) {
        m = cs_trimesh_parse_ply_buffer(b.p, cut, "b.ply", NULL, &err);
        assert_null(m);
        printf("    refused: %s\n", err.message);
    }
    m = cs_trimesh_parse_ply_buffer(b.p, full - 1, "b.ply", NULL, &err);
    assert_string_equal(err.message, "b.ply: face 3: unexpected end of the data");
    put(&b, "\n", 1);
    m = cs_trimesh_parse_ply_buffer(b.p, b.n, "b.ply", NULL, &err);
    assert_null(m);
    assert_string_equal(err.message, "b.ply: 1 bytes of data after the last element");
    /* an index out of range in the last face (its last 4 bytes), a NaN coordinate */
    int32_t big = 99;
    memcpy(b.p + full - 4, &big, 4);
    m = cs_trimesh_parse_ply_buffer(b.p, full, "b.ply", NULL, &err);
    assert_null(m);
    assert_string_equal(err.message, "b.ply: face 3: vertex index 99 is out of range (6 vertices)");
    const char *end = strstr((const char *)b.p, "end_header\n") + 11;
    float nan = NAN;
    memcpy((uint8_t *)end + 4, &nan, 4); /* y of vertex 0 */
    m = cs_trimesh_parse_ply_buffer(b.p, full, "b.ply", NULL, &err);
    assert_null(m);
    assert_string_equal(err.message, "b.ply: vertex 0: vertex coordinate nan is not finite or beyond 1e150");
    memcpy((uint8_t *)end + 4, &big, 4);
    memcpy((uint8_t *)end + 12, &nan, 4); /* u of vertex 0 */
    m = cs_trimesh_parse_ply_buffer(b.p, full, "b.ply", NULL, &err);
    assert_null(m);
    assert_string_equal(err.message, "b.ply: vertex 0 has a texture coordinate that is not finite or beyond 1e150");
    cs_free(b.p);
}

/* Loading dispatches on the extension; unreadable files, unknown extensions and NUL bytes in an
 * OBJ text are refused. */
static void trimesh_load_dispatch(void **state)
{
    (void)state;
    cs_error err;
    assert_null(cs_trimesh_load("surface.stl", NULL, &err));
    assert_int_equal(err.status, CS_ERR_INVALID);
    assert_string_equal(err.message, "surface.stl: unknown mesh file extension (expected .obj or .ply)");
    assert_null(cs_trimesh_load("dir.obj/surface", NULL, &err));
    assert_int_equal(err.status, CS_ERR_INVALID);
    assert_null(cs_trimesh_load("/nonexistent/surface.obj", NULL, &err));
    assert_int_equal(err.status, CS_ERR_IO);
    printf("    refused: %s\n", err.message);
    const char *path = tmp_path("nul.obj");
    const char text[] = "v 0 0 0\nv 1 0 0\n\0v 0 1 0\nf 1 2 3\n";
    assert_int_equal(cs_write_file_atomic(path, text, sizeof text - 1, &err), CS_OK);
    assert_null(cs_trimesh_load(path, NULL, &err));
    printf("    refused: %s\n", err.message);
    assert_non_null(strstr(err.message, ": byte 17 is a NUL character (not an OBJ text file)"));
    unlink(path);
    /* the fuzzers' seeds are valid meshes (run from the repository root) */
    const char *seeds[] = {"fuzz/corpus/trimesh_obj/square_pentagon.obj", "fuzz/corpus/trimesh_obj/tetrahedron.obj",
                           "fuzz/corpus/trimesh_ply/pyramid_ascii.ply", "fuzz/corpus/trimesh_ply/pyramid_le.ply",
                           "fuzz/corpus/trimesh_ply/pyramid_be.ply"};
    const int64_t triangles[] = {6, 4, 5, 5, 5};
    for (int k = 0; k < 5; ++k) {
        cs_trimesh *m = cs_trimesh_load(seeds[k], NULL, &err);
        if (!m) fail_msg("%s", err.message);
        assert_int_equal(cs_trimesh_ntriangles(m), triangles[k]);
        cs_trimesh_destroy(&m);
    }
}

/* An allocator that records the largest request. */
static size_t largest;
static void *largest_alloc(void *ctx, size_t n)
{
    (void)ctx;
    if (n > largest) largest = n;
    return malloc(n);
}
static void *largest_realloc(void *ctx, void *p, size_t n)
{
    (void)ctx;
    if (n > largest) largest = n;
    return realloc(p, n);
}
static void largest_free(void *ctx, void *p)
{
    (void)ctx;
    free(p);
}

/* A short file cannot make the reader allocate more than a small multiple of its size; every
 * allocation of both readers may fail, with CS_ERR_NOMEM and nothing leaked. */
static void trimesh_readers_bounded_and_survive_allocation_failures(void **state)
{
    (void)state;
    const char *absurd = "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\n"
                         "property float y\nproperty float z\nelement face 4000000000\nproperty list uint uint vertex_indices\n"
                         "end_header\n";
    cs_error err;
    cs_set_allocator(&(cs_allocator){.alloc = largest_alloc, .realloc = largest_realloc, .free = largest_free});
    largest = 0;
    assert_null(cs_trimesh_parse_ply_buffer(absurd, strlen(absurd), "a.ply", NULL, &err));
    cs_set_allocator(NULL);
    printf("    refused: %s (largest allocation %zu bytes)\n", err.message, largest);
    assert_true(largest <= 2 * strlen(absurd));
    /* a face claiming 2^32 - 1 corners in a binary file */
    bytes b = {0};
    putf(&b, "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
             "element face 1\nproperty list uint uint vertex_indices\nend_header\n");
    for (int k = 0; k < 9; ++k) put_value(&b, 1, "float", k == 3 || k == 7);
    put_value(&b, 1, "uint", 4294967295.0);
    for (int k = 0; k < 3; ++k) put_value(&b, 1, "uint", k);
    assert_null(cs_trimesh_parse_ply_buffer(b.p, b.n, "a.ply", NULL, &err));
    assert_string_equal(err.message, "a.ply: face 0: list count beyond the end of the data");
    cs_free(b.p);

    int64_t nt;
    cs_alloc_stats s0;
    ply_style st = {2, "double", "int", "uint", "s", "t", true, true};
    bytes p = grid_ply(3, 2, &st, &nt);
    const char *obj = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.5 0.5\n"
                      "f 1/1 2/2 3/3 4/4\nf 1/5 3/3 4/4\n";
    for (int which = 0; which < 2; ++which) {
        s0 = cs_alloc_stats_get();
        test_alloc_install();
        test_alloc_fail_at(0);
        cs_trimesh *m = which ? cs_trimesh_parse_ply_buffer(p.p, p.n, "p.ply", NULL, &err)
                              : cs_trimesh_parse_obj_text(obj, "o.obj", NULL, &err);
        long n = test_alloc_calls();
        assert_non_null(m);
        cs_trimesh_destroy(&m);
        for (long k = 1; k <= n; ++k) {
            test_alloc_fail_at(k);
            m = which ? cs_trimesh_parse_ply_buffer(p.p, p.n, "p.ply", NULL, &err)
                      : cs_trimesh_parse_obj_text(obj, "o.obj", NULL, &err);
            if (m) fail_msg("allocation %ld of %ld failed, but the reader succeeded", k, n);
            assert_int_equal(err.status, CS_ERR_NOMEM);
            assert_int_equal(cs_alloc_stats_get().blocks, s0.blocks);
        }
        test_alloc_uninstall();
        printf("    %s reader: %ld allocations, each failure reported\n", which ? "PLY" : "OBJ", n);
    }
    cs_free(p.p);
}

int test_trimesh_format_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(trimesh_obj_round_trip),
        cmocka_unit_test(trimesh_obj_flavours),
        cmocka_unit_test(trimesh_obj_errors),
        cmocka_unit_test(trimesh_ply_flavours),
        cmocka_unit_test(trimesh_ply_errors),
        cmocka_unit_test(trimesh_load_dispatch),
        cmocka_unit_test(trimesh_readers_bounded_and_survive_allocation_failures),
    };
    return cmocka_run_group_tests_name("trimesh_format", tests, NULL, NULL);
}

/* cshell fuzz harnesses: one per reader (fuzz/fuzz_<reader>.c), each a function
 * csi_fuzz_<reader>(data, size) that feeds the bytes to the reader and checks what a
 * reader promises on any input: it returns (never crashes, leaks or trips a sanitizer)
 * and a failure comes with an error status and a one-line message.
 *
 * Design note: the same functions serve two programs. Linked with fuzz/entry.c
 * built with -DCS_FUZZ_MAIN=<reader> and libFuzzer (`make fuzz`, clang with ASan + UBSan),
 * a harness becomes the fuzzer of that reader (LLVMFuzzerTestOneInput). Built without it, the harness files are
 * linked into the unit tests, which replay every input kept in fuzz/regressions/<reader>/
 * through them (`make test`), so each defect found stays checked without a fuzzer. */
#ifndef CS_FUZZ_H
#define CS_FUZZ_H

#include <stddef.h>
#include <stdint.h>

#include "cshell/base.h"

/* cshell.scenario/1 text. */
int csi_fuzz_scenario(const uint8_t *data, size_t size);
/* cshell.linkage/1 text. */
int csi_fuzz_linkage(const uint8_t *data, size_t size);
/* cshell.design/1 text. */
int csi_fuzz_design(const uint8_t *data, size_t size);
/* OBJ line graph text (with a fixed ElasticRods cross-section). */
int csi_fuzz_obj(const uint8_t *data, size_t size);
/* ElasticRods cross-section JSON text (with a fixed OBJ line graph). */
int csi_fuzz_section_json(const uint8_t *data, size_t size);
/* The section mesher and cs_section_create on polygons decoded from the bytes. */
int csi_fuzz_mesh2d(const uint8_t *data, size_t size);
/* OBJ surface text into a triangle mesh, then closest-point queries on it. */
int csi_fuzz_trimesh_obj(const uint8_t *data, size_t size);
/* PLY data (any format) into a triangle mesh, then closest-point queries on it. */
int csi_fuzz_trimesh_ply(const uint8_t *data, size_t size);
/* DXF / SVG drawing text into curves, then the curve network of a design (fuzz/fuzz_drawing.c). */
int csi_fuzz_drawing_dxf(const uint8_t *data, size_t size);
int csi_fuzz_drawing_svg(const uint8_t *data, size_t size);
/* cshell.loads/1 text, then checked against and set on a small linkage. */
int csi_fuzz_loads(const uint8_t *data, size_t size);
/* cshell.surface/1 text, then evaluation, sampling and writing back of the patch. */
int csi_fuzz_surface(const uint8_t *data, size_t size);
/* cshell.kit/1 text, then its parts fixed in a projection of one element per kind. */
int csi_fuzz_kit(const uint8_t *data, size_t size);

/* The bytes as a NUL-terminated text (cs_malloc'd; an embedded NUL ends it early, as it
 * would for a file read by the tool). Aborts when out of memory. */
char *csi_fuzz_text(const uint8_t *data, size_t size);
/* What every reader promises: st is CS_OK, or an error status with a non-empty message
 * in err; otherwise print what was seen and abort (a finding). */
void csi_fuzz_check(const char *reader, cs_status st, const cs_error *err);
/* What a mesh read promises (a cs_trimesh; may be NULL: nothing to check): queries at its
 * triangles' corners find them at distance 0, queries around and far from it return finite
 * points on a triangle with barycentric coordinates summing to one; otherwise abort. */
struct cs_trimesh;
void csi_fuzz_check_mesh(const char *reader, const struct cs_trimesh *mesh);

#endif

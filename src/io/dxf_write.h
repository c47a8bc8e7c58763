/* DXF R12 (ASCII) entities written through the atomic writer (cshell/io.h), shared by the cut
 * files (fab/write.c) and the deployed-state export (render/deployed_export.c): the header with
 * its units and extents, the layer table, POLYLINE entities (2D, or 3D with the 3D-polyline flags)
 * and POINTs. Errors stick in the atomic file (cs_atomic_printf): the caller checks at commit. */
#ifndef CS_IO_DXF_WRITE_H
#define CS_IO_DXF_WRITE_H

#include <stdbool.h>
#include <stdint.h>

#include "cshell/base.h"
#include "cshell/io.h"

/* The comment (group 999), the HEADER (R12, $INSUNITS units, extents), the linetype table and the
 * start of the layer table of nlayers layers (the caller writes them with csi_dxf_layer). */
void csi_dxf_begin(cs_atomic_file *af, cs_error *err, const char *comment, int units, const double extmin[3],
                   const double extmax[3], int nlayers);
/* One layer with its AutoCAD colour index. */
void csi_dxf_layer(cs_atomic_file *af, cs_error *err, const char *name, int colour);
/* End the tables and start the ENTITIES section. */
void csi_dxf_entities(cs_atomic_file *af, cs_error *err);
/* A POLYLINE on layer through n points: dim 2 (xy pairs, z 0) or 3 (xyz triples, a 3D polyline). */
void csi_dxf_polyline(cs_atomic_file *af, cs_error *err, const char *layer, const double *pts, int64_t n, int dim,
                      bool closed);
/* A TEXT entity on layer: its baseline starting at xy, height h (live text: for notes, not labels). */
void csi_dxf_text(cs_atomic_file *af, cs_error *err, const char *layer, const double xy[2], double h, const char *text);
/* A POINT on layer. */
void csi_dxf_point(cs_atomic_file *af, cs_error *err, const char *layer, const double p[3]);
/* End the ENTITIES section and the file. */
void csi_dxf_end(cs_atomic_file *af, cs_error *err);

#endif

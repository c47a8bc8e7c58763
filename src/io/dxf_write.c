/* DXF R12 entities (see src/io/dxf_write.h). Group codes: AutoCAD R12 DXF reference. Coordinates
 * are written with %.4f, a tenth of a micrometre in millimetres. */
#include "io/dxf_write.h"

void csi_dxf_begin(cs_atomic_file *af, cs_error *err, const char *comment, int units, const double extmin[3],
                   const double extmax[3], int nlayers)
{
    cs_atomic_printf(af, err,
                     "999\n%s\n"
                     "0\nSECTION\n2\nHEADER\n9\n$ACADVER\n1\nAC1009\n9\n$INSUNITS\n70\n%d\n"
                     "9\n$EXTMIN\n10\n%.4f\n20\n%.4f\n30\n%.4f\n9\n$EXTMAX\n10\n%.4f\n20\n%.4f\n30\n%.4f\n0\nENDSEC\n"
                     "0\nSECTION\n2\nTABLES\n"
                     "0\nTABLE\n2\nLTYPE\n70\n1\n0\nLTYPE\n2\nCONTINUOUS\n70\n0\n3\nSolid line\n72\n65\n73\n0\n40\n0.0\n"
                     "0\nENDTAB\n0\nTABLE\n2\nLAYER\n70\n%d\n",
                     comment, units, extmin[0], extmin[1], extmin[2], extmax[0], extmax[1], extmax[2], nlayers);
}

void csi_dxf_layer(cs_atomic_file *af, cs_error *err, const char *name, int colour)
{
    cs_atomic_printf(af, err, "0\nLAYER\n2\n%s\n70\n0\n62\n%d\n6\nCONTINUOUS\n", name, colour);
}

void csi_dxf_entities(cs_atomic_file *af, cs_error *err)
{
    cs_atomic_printf(af, err, "0\nENDTAB\n0\nENDSEC\n0\nSECTION\n2\nENTITIES\n");
}

void csi_dxf_polyline(cs_atomic_file *af, cs_error *err, const char *layer, const double *pts, int64_t n, int dim,
                      bool closed)
{
    /* flags 70: 1 closed, 8 a 3D polyline (whose vertices carry 32) */
    int flags = (closed ? 1 : 0) | (dim == 3 ? 8 : 0);
    cs_atomic_printf(af, err, "0\nPOLYLINE\n8\n%s\n66\n1\n10\n0.0\n20\n0.0\n30\n0.0\n70\n%d\n", layer, flags);
    for (int64_t i = 0; i < n; ++i) {
        const double *p = pts + dim * i;
        if (dim == 3)
            cs_atomic_printf(af, err, "0\nVERTEX\n8\n%s\n10\n%.4f\n20\n%.4f\n30\n%.4f\n70\n32\n", layer, p[0], p[1],
                             p[2]);
        else
            cs_atomic_printf(af, err, "0\nVERTEX\n8\n%s\n10\n%.4f\n20\n%.4f\n30\n0.0\n", layer, p[0], p[1]);
    }
    cs_atomic_printf(af, err, "0\nSEQEND\n8\n%s\n", layer);
}

void csi_dxf_text(cs_atomic_file *af, cs_error *err, const char *layer, const double xy[2], double h, const char *text)
{
    cs_atomic_printf(af, err, "0\nTEXT\n8\n%s\n10\n%.4f\n20\n%.4f\n30\n0.0\n40\n%.4f\n1\n%s\n", layer, xy[0], xy[1], h,
                     text);
}

void csi_dxf_point(cs_atomic_file *af, cs_error *err, const char *layer, const double p[3])
{
    cs_atomic_printf(af, err, "0\nPOINT\n8\n%s\n10\n%.4f\n20\n%.4f\n30\n%.4f\n", layer, p[0], p[1], p[2]);
}

void csi_dxf_end(cs_atomic_file *af, cs_error *err) { cs_atomic_printf(af, err, "0\nENDSEC\n0\nEOF\n"); }

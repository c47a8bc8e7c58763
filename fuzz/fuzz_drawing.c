/* Fuzz harnesses of the drawing import (see fuzz/fuzz.h): the bytes are DXF or SVG text, read as
 * curves and turned into a design's curve network (crossings, families, offsets). */
#include "cshell/drawing.h"
#include "fuzz.h"

static int fuzz_drawing(const uint8_t *data, size_t size, bool svg)
{
    char *text = csi_fuzz_text(data, size);
    cs_error err;
    cs_error_clear(&err);
    cs_drawing d;
    cs_status st = svg ? cs_drawing_parse_svg(text, "fuzz.svg", &d, &err) : cs_drawing_parse_dxf(text, "fuzz.dxf", &d, &err);
    csi_fuzz_check(svg ? "drawing_svg" : "drawing_dxf", st, &err);
    if (st == CS_OK) {
        cs_drawing_design g;
        cs_error_clear(&err);
        st = cs_drawing_to_design(&d, 1e-5, 2, &g, &err);
        csi_fuzz_check(svg ? "drawing_svg" : "drawing_dxf", st, &err);
        if (st == CS_OK) cs_drawing_design_free(&g);
        cs_drawing_free(&d);
    }
    cs_free(text);
    return 0;
}

int csi_fuzz_drawing_dxf(const uint8_t *data, size_t size) { return fuzz_drawing(data, size, false); }
int csi_fuzz_drawing_svg(const uint8_t *data, size_t size) { return fuzz_drawing(data, size, true); }

/* The engraving font of the DXF cut files: single strokes on a 4 x 6 grid (x right, y up, cap
 * height 6), advance 5, for digits, capitals and '-' (docs/formats.md "Engraving font"). Each
 * glyph is a list of strokes separated by spaces, each stroke a run of grid points written as two
 * digits (x then y). */
#include <math.h>
#include <string.h>

#include "fab_internal.h"

static const char *const tx_digits[10] = {
    "010516364541301001 0145", "152620 1030", "05163645440040", "05163645443323 334241301001", "30360242",
    "460604344341301001", "453616050110304142331302", "064610", "33444536160504133342413010010213",
    "011030414536160504133344",
};
static const char *const tx_letters[26] = {
    "002640 1333", "00063645443303 3342413000", "4536160501103041", "00062644422000", "40000646 0333",
    "000646 0333", "45361605011030414323", "0006 4046 0343", "1030 2026 1636", "1646 3631201001",
    "0006 4602 1340", "060040", "0006224640", "00064046", "010516364541301001", "00063645443303",
    "010516364541301001 2240", "00063645443303 2340", "453616050413334241301001", "0646 2620", "060110304146",
    "062046", "0610233046", "0046 0640", "062346 2320", "06460040",
};

static const char *tx_glyph(char c)
{
    if (c >= '0' && c <= '9') return tx_digits[c - '0'];
    if (c >= 'A' && c <= 'Z') return tx_letters[c - 'A'];
    if (c == '-') return "1333";
    return NULL;
}

double csi_fab_stroke_width(const char *text, double h)
{
    size_t n = strlen(text);
    return n ? (5.0 * (double)n - 1) * h / 6 : 0;
}

bool csi_fab_stroke_text(const cs_cut_label *lb, bool (*emit)(void *ctx, const double *xy, int n), void *ctx)
{
    double u = lb->height / 6, a = lb->angle_deg * CS_PI / 180, c = cos(a), s = sin(a);
    double x0 = -0.5 * csi_fab_stroke_width(lb->text, lb->height), y0 = -3 * u;
    double xy[2 * 16];
    for (size_t k = 0; lb->text[k]; ++k) {
        const char *g = tx_glyph(lb->text[k]);
        double gx = x0 + 5 * u * (double)k;
        for (; g && *g;) {
            int n = 0;
            while (g[0] >= '0' && g[0] <= '9' && g[1] >= '0' && g[1] <= '9' && n < 16) {
                double x = gx + u * (g[0] - '0'), y = y0 + u * (g[1] - '0');
                xy[2 * n] = lb->at[0] + c * x - s * y, xy[2 * n + 1] = lb->at[1] + s * x + c * y;
                ++n, g += 2;
            }
            if (n >= 2 && !emit(ctx, xy, n)) return false;
            while (*g == ' ') ++g;
        }
    }
    return true;
}

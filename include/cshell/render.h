/* cshell — pictures (PNG with cairo) of 3D polylines.
 *
 * Design note: one generic scene (polylines, optionally coloured by a per-vertex
 * scalar, plus markers for supports and loads) serves single rods and linkages
 * alike. The 3D points are drawn in a fixed parallel (axonometric) projection,
 * isometric by default, so out-of-plane deflections show up; the projection is
 * fitted to the picture with equal scale on both axes. A scalar-coloured scene
 * gets a labelled colour bar; each marker kind present gets a legend entry. The
 * PNG is written through the atomic writer of cshell/io.h.
 *
 * Depth cues. A polyline with a tube width is drawn as a shaded tube of that width: each edge
 * a stroke whose colour varies across it as the diffuse light on a cylinder (a fixed light from
 * the upper left, mostly from the viewer: the middle of a tube is brighter than its edges), and
 * darker the farther the edge is from the viewer (by up to 45 % over the scene's depth). The
 * edges of all tubes are drawn back to front (painter's algorithm over edges, by the depth of
 * their midpoints), after the plain lines. A scene may also show a scale bar (true for lengths
 * parallel to the picture plane) and its overall extents (span in x and y, rise in z); a picture
 * may be a sheet of three views (top, front from -y, isometric) at one common scale. */
#ifndef CSHELL_RENDER_H
#define CSHELL_RENDER_H

#include "cshell/base.h"

#ifdef __cplusplus
extern "C" {
#endif

/* What a marker shows. */
typedef enum cs_render_marker_kind {
    CS_RENDER_MARKER_CLAMP = 0,        /* filled square */
    CS_RENDER_MARKER_PIN = 1,          /* filled triangle */
    CS_RENDER_MARKER_DISPLACEMENT = 2, /* hollow diamond */
    CS_RENDER_MARKER_TWIST = 3,        /* square with a ring */
    CS_RENDER_MARKER_FORCE = 4,        /* arrow along direction, ending at position */
    CS_RENDER_MARKER_POINT = 5         /* ring around a point named by its text (not in the legend) */
} cs_render_marker_kind;

#define CS_RENDER_MARKER_KINDS 6

/* A marker at a 3D point. */
typedef struct cs_render_marker {
    cs_render_marker_kind kind;
    double position[3];  /* m */
    double direction[3]; /* force: arrow direction (any length); unused otherwise */
    const char *text;    /* drawn beside the marker (e.g. "largest displacement 12 mm"); NULL = none */
} cs_render_marker;

/* A 3D polyline, drawn in one colour or coloured by a per-vertex scalar. */
typedef struct cs_render_polyline {
    int64_t count;        /* vertices (>= 2 to be drawn) */
    const double *points; /* 3 count coordinates (m) */
    const double *values; /* count scalars for the colour map, or NULL for color */
    double color[3];      /* RGB in [0, 1] when values is NULL */
    double width;         /* line width (px); <= 0 means 3 */
    const char *label;    /* legend entry (each distinct label shown once); NULL = none */
    double tube_width;    /* > 0: a shaded tube this wide (m, at least 2 px; header note); default 0 */
} cs_render_polyline;

/* Everything in one picture (all arrays borrowed). */
typedef struct cs_render_scene {
    const char *title;    /* top line; NULL = none */
    const char *subtitle; /* second line, smaller; NULL = none */
    int64_t npolylines;
    const cs_render_polyline *polylines; /* drawn in order (later ones on top) */
    int64_t nmarkers;
    const cs_render_marker *markers;
    const char *scalar_label;      /* colour bar caption, e.g. "von Mises stress (MPa)" */
    double scalar_unit;            /* labels show value / unit (1e6 for MPa); <= 0 means 1 */
    double scalar_min, scalar_max; /* colour range; scalar_min >= scalar_max: data range */
    bool dimensions;               /* a scale bar and the extents (span, rise); default false */
} cs_render_scene;

/* Picture options. */
typedef struct cs_render_def {
    int width, height;    /* pixels; default 1200 x 800 */
    double margin;        /* blank border (px); default 40 */
    double azimuth_deg;   /* direction towards the viewer in the xy-plane, from +x towards +y;
                             default -45 (x runs right-down, y right-up) */
    double elevation_deg; /* height of the viewer above the xy-plane; default 35.264 (isometric) */
    int views;            /* 1: the view above (default); 3: a sheet of the top, front and isometric
                             views at one scale (the view angles unused) */
} cs_render_def;

/* Default options (an isometric view, 1200 x 800). */
cs_render_def cs_render_def_default(void);
/* Colour of the colour map at t in [0, 1] (clamped), RGB in [0, 1]. */
void cs_render_colormap(double t, double rgb[3]);
/* Draw scene into a PNG file, written atomically (def NULL = defaults). */
cs_status cs_render_polylines_png(const char *path, const cs_render_scene *scene,
                                  const cs_render_def *def, cs_error *err);

#ifdef __cplusplus
}
#endif
#endif

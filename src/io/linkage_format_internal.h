/* Internal layout of a loaded linkage file, shared by reading (linkage_format.c) and by
 * building, state restore and writing (linkage_output.c). */
#ifndef CS_IO_LINKAGE_FORMAT_INTERNAL_H
#define CS_IO_LINKAGE_FORMAT_INTERNAL_H

#include <jansson.h>

#include "cshell/linkage_format.h"
#include "io/material_section.h"

/* One rod as read: a joint sequence, optional free end points, optional rest polylines. */
typedef struct csi_lf_rod {
    int64_t njoints;
    int64_t *joints;
    bool has_start, has_end;
    bool closed;           /* a closed rod: one more segment from the last joint back to the first */
    double start[3], end[3];
    int64_t nseg;          /* njoints - 1 + has_start + has_end, or njoints when closed */
    double **seg_points;   /* nseg: rest polyline (3 seg_npoints[k]) or NULL = straight */
    int64_t *seg_npoints;
    int64_t material, section; /* overrides, -1 = the file's default */
} csi_lf_rod;

struct cs_linkage_file {
    char *name, *description;
    json_t *materials_json, *sections_json; /* as read, written back verbatim */
    int64_t nmaterials, nsections;
    csi_scn_material *materials;
    csi_scn_section *sections;
    int64_t default_material, default_section;
    int64_t edges_per_segment;
    int64_t njoints;
    double *positions, *normals; /* 3 njoints; normals +z where not given */
    bool *has_normal;
    int64_t nrods;
    csi_lf_rod *rods;
    int64_t nactuated; /* 0 = all */
    int64_t *actuated;
    int64_t pin_joint;
    double attraction; /* joint attraction weight (cs_linkage_set_attraction); 0 = none */
    /* rest state and stacking (docs/formats.md "rest", "stacking") */
    cs_linkage_rest rest;
    bool rest_solve;       /* straight: run the rest-length solve when no rest_lengths are given */
    double *rest_lengths;  /* nsegments segment rest lengths, or NULL */
    cs_linkage_stacking stacking;
    double *offsets;       /* 2 njoints explicit stacking offsets (CS_LINKAGE_STACK_OFFSETS) */
    cs_linkage_deployment deployment;
    double shortening;            /* deployment.shortening, 0 = none */
    int64_t ncables;
    cs_linkage_cable_def *cables; /* ncables (docs/formats.md "Cables") */
    /* built */
    int64_t nsegments;
    cs_linkage_segment_def *segdefs;
    cs_stress_material *stress;
    int64_t *seg_rod;
    double *yield;            /* nsegments: the material's yield stress (Pa), NAN when not given */
    cs_linkage_def def;
    /* saved state */
    const json_t *state_json; /* only while reading */
    bool has_state;
    double state_energy;
    double *state_q;      /* nvars */
    double *state_frames; /* 6 njoints: bisector tangent, normal */
    double *state_d1;     /* 3 per edge, segment after segment */
};

/* Start (which = 0) or end point (1) of segment k of rod r: a joint's position, a free end, or for
 * the closing segment of a closed rod its first joint. */
const double *csi_lf_seg_end(const cs_linkage_file *f, const csi_lf_rod *r, int64_t k, int which);

#endif

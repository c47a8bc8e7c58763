/* The studio session's state and the helpers its two files share (studio/session.c: the design
 * and its deployments; studio/jobs.c: the long jobs). Internal to the studio. */
#ifndef CS_STUDIO_SESSION_IMPL_H
#define CS_STUDIO_SESSION_IMPL_H

#include <jansson.h>

#include "studio.h"

/* Deployment steps: the design's own continuation step (its deployment angle over its steps),
 * within these bounds; without deployment defaults, 1 degree. */
#define STUDIO_STEP_MIN (0.1 * CS_DEG)
#define STUDIO_STEP_MAX (5 * CS_DEG)
#define STUDIO_MAX_SOLVED 128
#define STUDIO_MAX_EDITS 64
#define STUDIO_HIST_BIN_DEG 5

typedef struct solved {
    double alpha;               /* ᾱ (rad) */
    cs_linkage_snapshot *snap;  /* the accepted state there */
    double energy, torque, max_vm;
    bool stable;
} solved;

struct cs_studio_session {
    char *tmpdir;
    char *base_text;          /* the base design or linkage as loaded */
    cs_design_file *base;     /* its design, NULL for a linkage */
    char *text;               /* the current design (base + edits) or linkage; NULL while pending */
    char *edits;              /* the current edits as a JSON array */
    cs_design_file *design;   /* current design, NULL for a linkage or while pending */
    double *pending;          /* the current design's variables q when it is an edit of the base with its
                                 nodes and curves, not yet formatted as a file (design and text NULL until
                                 csi_studio_design asks for them); else NULL */
    cs_linkage_file *file;    /* the current linkage's file: with a pending design, that of an earlier design
                                 of the base's topology (materials, section, deployment: all the same) */
    bool file_is_base;        /* file describes the base's topology (not a pruned edit) */
    int fast_edit;            /* edits of the base's topology build the linkage directly: 0 no (the base
                                 has an attraction), 1 with the pin at the joint nearest the centroid, 2
                                 with the file's pin (the base names its pin_node) */
    cs_linkage *lk;
    double step;              /* nominal continuation step (rad) */
    solved cache[STUDIO_MAX_SOLVED]; /* cache[0]: the start state */
    int ncache;
    int last;                 /* the cache entry of the last deployment, or -1 */
    cs_linkage_snapshot *warm; /* after an edit that kept the variables: the previous design's last deployed
                                  state, to start the next deployment from (NULL: none) */
    double warm_alpha;
    double *warm_params;      /* ... and its linkage's rest parameters (cshell/linkage.h) */
    bool deployed;            /* the linkage holds a deployed state (for deployed.obj) */
    char *flat;               /* the JSON of GET /api/flat */
    double *vm;               /* per-vertex von Mises stress of the linkage at the state and rest parameters in
                                 vm_key (NULL: none; csi_studio_state_stress), and its maximum */
    double *vm_key, *vm_scratch, vm_max;
    int64_t revision;         /* counts the designs loaded */
};

/* JSON number, null when not finite (JSON has no NaN). */
json_t *csi_studio_num(double v);
/* root as the reply (consumed), numbers round-trip. */
void csi_studio_reply_json(cs_studio_reply *r, json_t *root);
/* The error reply of a library status (bad input 400, numerical failures 422, the rest 500). */
void csi_studio_reply_status(cs_studio_reply *r, const cs_error *err, int64_t id);
/* The request body as a JSON object; NULL after an error reply. */
json_t *csi_studio_request_object(const char *body, int64_t id, cs_studio_reply *r);
/* Joint positions and rods (points, material frames, per-vertex stress vm when not NULL) of lk's
 * accepted state. */
json_t *csi_studio_state_geometry(cs_linkage *lk, const double *vm);
/* Add a per-vertex value (cs_linkage_von_mises order, NULL entries written as null) as member name
 * of every rod object of rods. */
void csi_studio_rod_field(json_t *rods, const cs_linkage *lk, const char *name, const double *values);
/* Make text (taken) the current design or linkage; the base too when as_base. */
cs_status csi_studio_set_current(cs_studio_session *s, char *text, const char *source, bool as_base, cs_error *err);
/* The equilibrium of the current design at s->warm_alpha from s->warm (an edit's or an optimization's
 * previous deployed state), recorded as a solved state; work (in/out): iterations, factorizations. */
cs_status csi_studio_settle(cs_studio_session *s, int64_t work[2], cs_error *err);
/* The per-vertex von Mises stress (cs_linkage_von_mises, the file's materials) of the linkage's
 * accepted state and its maximum in *vmax; kept for that state and rest parameters, so that a
 * state's record and its reply evaluate it once. NULL on error. */
const double *csi_studio_state_stress(cs_studio_session *s, double *vmax, cs_error *err);
/* The current design file (formatted and read when pending); NULL for a linkage or on error. */
const cs_design_file *csi_studio_design(cs_studio_session *s, cs_error *err);
/* The summary of the current design (GET /api/session). */
json_t *csi_studio_design_summary(const cs_studio_session *s);

#endif

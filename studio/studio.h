/* cshell studio: the interactive web studio of the cshell tool (docs/studio.md).
 *
 * Two parts, so that HTTP stays out of the model: session.c holds one design (or linkage), its
 * flat linkage and the solved deployed states, and answers every API call with JSON text, using
 * only the public library API (cshell/cshell.h) and jansson; server.c is the HTTP layer
 * (libmicrohttpd): routing, static files from the web folder, size limits, the solver thread and
 * its cancellation, and shutdown on SIGINT / SIGTERM. The library core knows nothing of either. */
#ifndef CS_STUDIO_H
#define CS_STUDIO_H

#include <stdatomic.h>
#include <stdbool.h>
#include <stdint.h>

#include "cshell/cshell.h"

/* An answer of the session: HTTP status, body (cs_malloc'd, owned by the answer) and its type. */
typedef struct cs_studio_reply {
    int http;          /* 200, 400, 404, 409, 413, 422, 500, 503 */
    char *body;        /* JSON text (or the exported file) */
    size_t size;       /* bytes of body */
    const char *type;  /* MIME type */
} cs_studio_reply;

/* Release the reply's body and zero it. */
void cs_studio_reply_free(cs_studio_reply *r);
/* A JSON error reply {"error": message, "status": name, "id": id} (id < 0: left out). */
void cs_studio_reply_error(cs_studio_reply *r, int http, const char *status, int64_t id, const char *fmt, ...)
    __attribute__((format(printf, 5, 6)));

typedef struct cs_studio_session cs_studio_session;

/* A session with no design; tmpdir holds the exported files while they are read back. */
cs_studio_session *cs_studio_session_create(const char *tmpdir);
/* Free and null. */
void cs_studio_session_destroy(cs_studio_session **s);

/* Load a design or linkage file's text (source names it in messages) as the new base design. */
void cs_studio_load(cs_studio_session *s, const char *text, const char *source, cs_studio_reply *r);

/* Stop hook of a deployment: true when the solve of request seq is to stop (a newer one came). */
typedef bool (*cs_studio_stop)(void *ctx, int64_t seq);

/* The API calls (docs/studio.md): body is the request's JSON text (NULL for a GET); id is the
 * request id echoed in the reply (-1 when none); seq the server's sequence number of the call. */
void cs_studio_get_design(cs_studio_session *s, cs_studio_reply *r);
/* What the page needs of the current design: revision, sizes, section outline, angles, edits. */
void cs_studio_summary(cs_studio_session *s, cs_studio_reply *r);
void cs_studio_generate(cs_studio_session *s, const char *body, int64_t id, cs_studio_reply *r);
void cs_studio_edit(cs_studio_session *s, const char *body, int64_t id, cs_studio_reply *r);
void cs_studio_deploy(cs_studio_session *s, const char *body, int64_t id, int64_t seq, cs_studio_stop stop,
                      void *stop_ctx, cs_studio_reply *r);
void cs_studio_flat(cs_studio_session *s, cs_studio_reply *r);
void cs_studio_history(cs_studio_session *s, cs_studio_reply *r);
/* name: "design.json", "deployed.obj" or "cut.svg". */
void cs_studio_export(cs_studio_session *s, const char *name, cs_studio_reply *r);

/* Hooks of a long job (docs/studio.md "Jobs"): accepted is called once the request is valid and
 * the job starts (the server then answers the POST); report with each progress (a JSON object's
 * text), returning false to stop the job at that point; cancelled (may be NULL) is asked within
 * the long loops (every Newton iteration, eigen-solver step, load-ramp step), true to stop there. */
typedef struct cs_studio_job_hooks {
    void (*accepted)(void *ctx, const char *kind);
    bool (*report)(void *ctx, const char *progress);
    bool (*cancelled)(void *ctx);
    void *ctx;
} cs_studio_job_hooks;
/* POST /api/job: validate body ({"kind": "optimize" | "flatten" | "inverse" | "analyze", ...}), then
 * run the job to its result in r (200), or its error (r's status; 409 "cancelled" when report or
 * cancelled asked it to stop). The result of an optimization, a flattening or an inverse design
 * becomes the new base design; an analysis leaves the design as it was. */
void cs_studio_job(cs_studio_session *s, const char *body, int64_t id, const cs_studio_job_hooks *hooks,
                   cs_studio_reply *r);

/* The request id of a JSON body ("id": integer >= 0), or -1. */
int64_t cs_studio_request_id(const char *body);

/* How the server runs. */
typedef struct cs_studio_def {
    const char *input;   /* design or linkage file to start with, or NULL (a default lattice) */
    const char *web;     /* the built web folder */
    int port;            /* 0 = any free port */
    bool allow_remote;   /* bind every interface instead of 127.0.0.1 */
    size_t max_body;     /* largest request body (bytes) */
} cs_studio_def;

/* Serve until SIGINT or SIGTERM; returns a CLI exit code. */
int cs_studio_serve(const cs_studio_def *def);

#endif

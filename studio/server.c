/* The studio's HTTP layer (docs/studio.md) on libmicrohttpd: one thread per connection reads the
 * request (bodies up to a limit), hands every API call to the one solver thread, which owns the
 * session and runs the calls in order, and waits for its answer. A newer deployment (or a new
 * design) makes the running deployment stop at its next step (cs_deploy_def.progress returns false)
 * and answers the deployments still queued as superseded; the page drops replies older than its
 * latest request id. Static files come from the web folder only: the path is resolved with
 * realpath (symbolic links followed) and must stay inside the folder's own resolved path. */
#define _XOPEN_SOURCE 700 /* realpath, mkdtemp */
#include <errno.h>
#include <limits.h>
#include <netinet/in.h>
#include <arpa/inet.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <jansson.h>
#include <microhttpd.h>

#include "studio.h"

enum job_kind { JOB_SESSION, JOB_GET_DESIGN, JOB_UPLOAD, JOB_GENERATE, JOB_EDIT, JOB_DEPLOY, JOB_FLAT, JOB_HISTORY, JOB_EXPORT,
                JOB_LONG };

typedef struct job {
    enum job_kind kind;
    const char *body;      /* request body (NUL-terminated), or NULL */
    char name[32];         /* export name */
    int64_t id, seq;
    cs_studio_reply reply;
    bool done;
    struct job *next;
} job;

/* A long job (POST /api/job): checked, then accepted (the POST answered 202) and run to its result
 * on the solver thread, its progress and result read by GET /api/job from the HTTP threads. */
enum long_state { LONG_STARTING, LONG_RUNNING, LONG_DONE, LONG_FAILED, LONG_CANCELLED };

typedef struct long_job {
    int64_t number, id;
    char kind[16];
    char *body;               /* the request body (copied: the job outlives the request) */
    enum long_state state;
    bool cancel;              /* asked to stop (DELETE /api/job) */
    char *progress;           /* the last progress report (JSON text), or NULL */
    double t0, t1;            /* accepted, finished (cs_clock_seconds) */
    cs_studio_reply result;   /* the job's answer once finished */
    job *post;                /* the POST's call while it waits for the acceptance, else NULL */
} long_job;

typedef struct server {
    cs_studio_session *session;
    char root[PATH_MAX];  /* the web folder, resolved */
    size_t max_body;
    pthread_mutex_t mu;
    pthread_cond_t cv;
    job *head, *tail;
    bool quit;
    int64_t seq;                     /* calls numbered in arrival order */
    _Atomic int_fast64_t latest;     /* the call that the running deployment must not be older than */
    _Atomic bool stopping;
    long_job *lj;                    /* the last job, or NULL */
    int64_t njobs;                   /* jobs accepted so far */
} server;

static void long_job_free(long_job **pl)
{
    long_job *l = *pl;
    if (!l) return;
    cs_free(l->body), cs_free(l->progress);
    cs_studio_reply_free(&l->result);
    cs_free(l);
    *pl = NULL;
}

static bool long_active(const server *sv) { return sv->lj && sv->lj->state <= LONG_RUNNING; }

/* ---------------------------------------------------------------------------------- */
/* The solver thread */

static bool deploy_stale(void *ctx, int64_t seq)
{
    server *sv = ctx;
    return atomic_load(&sv->stopping) || atomic_load(&sv->latest) != seq;
}

static void on_accepted(void *ctx, const char *kind)
{
    server *sv = ctx;
    pthread_mutex_lock(&sv->mu);
    long_job *l = sv->lj;
    l->state = LONG_RUNNING, l->number = ++sv->njobs, l->t0 = cs_clock_seconds();
    snprintf(l->kind, sizeof l->kind, "%s", kind);
    char text[160];
    snprintf(text, sizeof text, "{\"job\":%lld,\"kind\":\"%s\",\"state\":\"running\"", (long long)l->number, l->kind);
    if (l->id >= 0) snprintf(text + strlen(text), sizeof text - strlen(text), ",\"id\":%lld", (long long)l->id);
    strcat(text, "}");
    job *j = l->post;
    j->reply.body = cs_strdup(text);
    j->reply.size = j->reply.body ? strlen(j->reply.body) : 0;
    j->reply.http = j->reply.body ? 202 : 500, j->reply.type = "application/json";
    j->done = true, l->post = NULL;
    pthread_cond_broadcast(&sv->cv);
    pthread_mutex_unlock(&sv->mu);
}

static bool on_report(void *ctx, const char *progress)
{
    server *sv = ctx;
    pthread_mutex_lock(&sv->mu);
    long_job *l = sv->lj;
    cs_free(l->progress);
    l->progress = cs_strdup(progress);
    bool go = !l->cancel && !atomic_load(&sv->stopping);
    pthread_mutex_unlock(&sv->mu);
    return go;
}

static bool on_cancelled(void *ctx)
{
    server *sv = ctx;
    pthread_mutex_lock(&sv->mu);
    bool stop = sv->lj->cancel || atomic_load(&sv->stopping);
    pthread_mutex_unlock(&sv->mu);
    return stop;
}

/* A long job to its end (the job's call j is answered at the acceptance, or here with the error
 * of a request that was not accepted, the job then dropped). */
static void run_long(server *sv, job *j)
{
    cs_studio_job_hooks h = {on_accepted, on_report, on_cancelled, sv};
    cs_studio_reply r;
    memset(&r, 0, sizeof r);
    cs_studio_job(sv->session, sv->lj->body, j->id, &h, &r);
    pthread_mutex_lock(&sv->mu);
    long_job *l = sv->lj;
    if (l->post) { /* refused */
        l->post->reply = r;
        l->post->done = true;
        long_job_free(&sv->lj);
    } else {
        l->result = r;
        l->state = r.http == 200 ? LONG_DONE : r.http == 409 && l->cancel ? LONG_CANCELLED : LONG_FAILED;
        l->t1 = cs_clock_seconds();
    }
    pthread_cond_broadcast(&sv->cv);
    pthread_mutex_unlock(&sv->mu);
}

/* Run the call j; false when it answered j itself (a long job). */
static bool run_job(server *sv, job *j)
{
    cs_studio_session *s = sv->session;
    switch (j->kind) {
    case JOB_SESSION: cs_studio_summary(s, &j->reply); break;
    case JOB_GET_DESIGN: cs_studio_get_design(s, &j->reply); break;
    case JOB_UPLOAD: cs_studio_load(s, j->body, "uploaded design", &j->reply); break;
    case JOB_GENERATE: cs_studio_generate(s, j->body, j->id, &j->reply); break;
    case JOB_EDIT: cs_studio_edit(s, j->body, j->id, &j->reply); break;
    case JOB_DEPLOY: cs_studio_deploy(s, j->body, j->id, j->seq, deploy_stale, sv, &j->reply); break;
    case JOB_FLAT: cs_studio_flat(s, &j->reply); break;
    case JOB_HISTORY: cs_studio_history(s, &j->reply); break;
    case JOB_EXPORT: cs_studio_export(s, j->name, &j->reply); break;
    case JOB_LONG: run_long(sv, j); return false;
    }
    return true;
}

static void *solver_main(void *arg)
{
    server *sv = arg;
    pthread_mutex_lock(&sv->mu);
    for (;;) {
        while (!sv->quit && !sv->head) pthread_cond_wait(&sv->cv, &sv->mu);
        if (sv->quit) break;
        job *j = sv->head;
        sv->head = j->next;
        if (!sv->head) sv->tail = NULL;
        pthread_mutex_unlock(&sv->mu);
        bool answer = run_job(sv, j);
        pthread_mutex_lock(&sv->mu);
        if (answer) j->done = true;
        pthread_cond_broadcast(&sv->cv);
    }
    /* answer what is still queued */
    for (job *j = sv->head; j; j = j->next) {
        cs_studio_reply_error(&j->reply, 503, "shutdown", j->id, "the studio is shutting down");
        if (j->kind == JOB_LONG) long_job_free(&sv->lj);
        j->done = true;
    }
    sv->head = sv->tail = NULL;
    pthread_cond_broadcast(&sv->cv);
    pthread_mutex_unlock(&sv->mu);
    return NULL;
}

/* Queue j and wait for its answer. A deployment or a new design supersedes the deployments queued
 * before it and stops the running one. */
static void submit(server *sv, job *j)
{
    pthread_mutex_lock(&sv->mu);
    j->seq = ++sv->seq;
    if (sv->quit) {
        cs_studio_reply_error(&j->reply, 503, "shutdown", j->id, "the studio is shutting down");
        pthread_mutex_unlock(&sv->mu);
        return;
    }
    if (long_active(sv)) {
        cs_studio_reply_error(&j->reply, 409, "busy", j->id, "busy with a job (%s): GET /api/job for its progress, DELETE /api/job stops it",
                              sv->lj->state == LONG_STARTING ? "starting" : sv->lj->kind);
        pthread_mutex_unlock(&sv->mu);
        return;
    }
    if (j->kind == JOB_LONG) {
        long_job_free(&sv->lj);
        sv->lj = cs_calloc(1, sizeof *sv->lj);
        if (!sv->lj || !(sv->lj->body = cs_strdup(j->body))) {
            long_job_free(&sv->lj);
            cs_studio_reply_error(&j->reply, 500, "nomem", j->id, "out of memory");
            pthread_mutex_unlock(&sv->mu);
            return;
        }
        sv->lj->id = j->id, sv->lj->post = j;
    }
    if (j->kind == JOB_DEPLOY || j->kind == JOB_UPLOAD || j->kind == JOB_GENERATE || j->kind == JOB_EDIT ||
        j->kind == JOB_LONG) {
        atomic_store(&sv->latest, j->seq);
        job **p = &sv->head, *prev = NULL;
        while (*p) {
            job *q = *p;
            if (q->kind == JOB_DEPLOY) {
                *p = q->next;
                cs_studio_reply_error(&q->reply, 409, "superseded", q->id, "a newer request came first");
                q->done = true;
            } else {
                prev = q, p = &q->next;
            }
        }
        sv->tail = prev;
        pthread_cond_broadcast(&sv->cv);
    }
    j->next = NULL;
    if (sv->tail) sv->tail->next = j;
    else sv->head = j;
    sv->tail = j;
    pthread_cond_broadcast(&sv->cv);
    while (!j->done) pthread_cond_wait(&sv->cv, &sv->mu);
    pthread_mutex_unlock(&sv->mu);
}

/* ---------------------------------------------------------------------------------- */
/* HTTP */

typedef struct request {
    char *body;
    size_t size, cap;
    bool too_big;
} request;

static enum MHD_Result send_reply(struct MHD_Connection *c, const cs_studio_reply *r)
{
    struct MHD_Response *resp =
        MHD_create_response_from_buffer(r->size, r->body ? r->body : (void *)"", MHD_RESPMEM_MUST_COPY);
    if (!resp) return MHD_NO;
    MHD_add_response_header(resp, MHD_HTTP_HEADER_CONTENT_TYPE, r->type ? r->type : "application/json");
    MHD_add_response_header(resp, MHD_HTTP_HEADER_CACHE_CONTROL, "no-store");
    MHD_add_response_header(resp, "X-Content-Type-Options", "nosniff");
    enum MHD_Result ret = MHD_queue_response(c, (unsigned)(r->http ? r->http : 500), resp);
    MHD_destroy_response(resp);
    return ret;
}

static enum MHD_Result send_error(struct MHD_Connection *c, int http, const char *status, const char *msg)
{
    cs_studio_reply r;
    memset(&r, 0, sizeof r);
    cs_studio_reply_error(&r, http, status, -1, "%s", msg);
    enum MHD_Result ret = send_reply(c, &r);
    cs_studio_reply_free(&r);
    return ret;
}

static const char *mime_type(const char *path)
{
    static const char *const types[][2] = {
        {".html", "text/html; charset=utf-8"}, {".js", "text/javascript; charset=utf-8"},
        {".css", "text/css; charset=utf-8"},   {".json", "application/json"},
        {".svg", "image/svg+xml"},             {".png", "image/png"},
        {".map", "application/json"},          {".ico", "image/x-icon"},
        {".wasm", "application/wasm"},
    };
    const char *dot = strrchr(path, '.');
    for (size_t k = 0; dot && k < sizeof types / sizeof *types; ++k)
        if (strcmp(dot, types[k][0]) == 0) return types[k][1];
    return "application/octet-stream";
}

/* A file of the web folder: url (already %-decoded by the server) resolved inside root. */
static enum MHD_Result serve_static(server *sv, struct MHD_Connection *c, const char *url)
{
    char path[PATH_MAX + 16], real[PATH_MAX];
    if (strcmp(url, "/") == 0) url = "/index.html";
    if (url[0] != '/' || strlen(sv->root) + strlen(url) >= PATH_MAX)
        return send_error(c, 404, "invalid", "not found");
    snprintf(path, sizeof path, "%s%s", sv->root, url);
    size_t n = strlen(sv->root);
    struct stat st;
    if (!realpath(path, real) || stat(real, &st) != 0 || !S_ISREG(st.st_mode))
        return send_error(c, 404, "invalid", "not found");
    if (strncmp(real, sv->root, n) != 0 || real[n] != '/')
        return send_error(c, 403, "invalid", "outside the web folder");
    cs_error err;
    cs_error_clear(&err);
    size_t size = 0;
    char *data = cs_read_file(real, &size, &err);
    if (!data) return send_error(c, 500, "io", "cannot read the file");
    cs_studio_reply r = {200, data, size, mime_type(real)};
    enum MHD_Result ret = send_reply(c, &r);
    cs_free(data);
    return ret;
}

/* The API call of a method and path; false when there is none. */
static bool route(const char *method, const char *url, job *j)
{
    bool get = strcmp(method, "GET") == 0, post = strcmp(method, "POST") == 0;
    static const char exp[] = "/api/export/";
    if (strcmp(url, "/api/design") == 0 && (get || post)) j->kind = get ? JOB_GET_DESIGN : JOB_UPLOAD;
    else if (post && strcmp(url, "/api/generate") == 0) j->kind = JOB_GENERATE;
    else if (post && strcmp(url, "/api/edit") == 0) j->kind = JOB_EDIT;
    else if (post && strcmp(url, "/api/deploy") == 0) j->kind = JOB_DEPLOY;
    else if (post && strcmp(url, "/api/job") == 0) j->kind = JOB_LONG;
    else if (get && strcmp(url, "/api/flat") == 0) j->kind = JOB_FLAT;
    else if (get && strcmp(url, "/api/session") == 0) j->kind = JOB_SESSION;
    else if (get && strcmp(url, "/api/history") == 0) j->kind = JOB_HISTORY;
    else if (get && strncmp(url, exp, sizeof exp - 1) == 0 && strlen(url + sizeof exp - 1) < sizeof j->name) {
        j->kind = JOB_EXPORT;
        snprintf(j->name, sizeof j->name, "%s", url + sizeof exp - 1);
    } else return false;
    return true;
}

static const char *const long_states[] = {"starting", "running", "done", "failed", "cancelled"};

/* GET /api/job (and the answer of a cancel): the last job's state and progress, under sv->mu. */
static void long_status(const server *sv, cs_studio_reply *r)
{
    const long_job *l = sv->lj;
    json_t *o = json_object();
    json_object_set_new(o, "job", json_integer(l->number));
    json_object_set_new(o, "kind", json_string(l->kind));
    if (l->id >= 0) json_object_set_new(o, "id", json_integer(l->id));
    bool running = l->state == LONG_RUNNING;
    json_object_set_new(o, "state", json_string(running && l->cancel ? "cancelling" : long_states[l->state]));
    json_object_set_new(o, "elapsed", json_real((running ? cs_clock_seconds() : l->t1) - l->t0));
    json_t *p = l->progress ? json_loads(l->progress, 0, NULL) : NULL;
    json_object_set_new(o, "progress", p ? p : json_null());
    if (l->state == LONG_FAILED || l->state == LONG_CANCELLED) {
        json_t *e = l->result.body ? json_loads(l->result.body, 0, NULL) : NULL;
        json_object_set(o, "error", json_object_get(e, "error") ? json_object_get(e, "error") : json_string("failed"));
        json_object_set(o, "status", json_object_get(e, "status") ? json_object_get(e, "status") : json_string("failed"));
        json_decref(e);
    }
    json_object_set_new(o, "result", json_boolean(l->state == LONG_DONE));
    char *text = json_dumps(o, JSON_COMPACT | JSON_REAL_PRECISION(17));
    json_decref(o);
    if (!text) {
        cs_studio_reply_error(r, 500, "nomem", -1, "out of memory");
        return;
    }
    *r = (cs_studio_reply){200, text, strlen(text), "application/json"};
}

/* GET /api/job, GET /api/job/result, DELETE /api/job, POST /api/job/cancel, answered here (the
 * solver thread may be busy with the job); false when url is none of them. */
static bool long_call(server *sv, const char *method, const char *url, cs_studio_reply *r)
{
    bool get = strcmp(method, "GET") == 0, post = strcmp(method, "POST") == 0, del = strcmp(method, "DELETE") == 0;
    bool status = get && strcmp(url, "/api/job") == 0, result = get && strcmp(url, "/api/job/result") == 0;
    bool cancel = (del && strcmp(url, "/api/job") == 0) || (post && strcmp(url, "/api/job/cancel") == 0);
    if (!status && !result && !cancel) return false;
    pthread_mutex_lock(&sv->mu);
    long_job *l = sv->lj;
    if (!l || l->state == LONG_STARTING) {
        cs_studio_reply_error(r, 404, "invalid", -1, "no job (POST /api/job starts one)");
    } else if (result && l->state == LONG_RUNNING) {
        cs_studio_reply_error(r, 409, "running", l->id, "the %s job is still running", l->kind);
    } else if (result) {
        char *copy = l->result.body ? cs_malloc(l->result.size + 1) : NULL;
        if (copy) memcpy(copy, l->result.body, l->result.size + 1);
        if (copy) *r = (cs_studio_reply){l->result.http, copy, l->result.size, l->result.type};
        else cs_studio_reply_error(r, 500, "nomem", -1, "out of memory");
    } else {
        if (cancel && l->state == LONG_RUNNING) l->cancel = true;
        long_status(sv, r);
    }
    pthread_mutex_unlock(&sv->mu);
    return true;
}

static enum MHD_Result api(server *sv, struct MHD_Connection *c, const char *method, const char *url, request *rq)
{
    job j;
    memset(&j, 0, sizeof j);
    j.id = -1;
    if (long_call(sv, method, url, &j.reply)) {
        enum MHD_Result ret = send_reply(c, &j.reply);
        cs_studio_reply_free(&j.reply);
        return ret;
    }
    if (!route(method, url, &j)) return send_error(c, 404, "invalid", "no such API call");
    if (strcmp(method, "POST") == 0) {
        j.body = rq->body ? rq->body : "";
        if (strlen(j.body) != rq->size) return send_error(c, 400, "parse", "the request body holds a NUL byte");
        j.id = cs_studio_request_id(j.body);
    }
    submit(sv, &j);
    enum MHD_Result ret = send_reply(c, &j.reply);
    cs_studio_reply_free(&j.reply);
    return ret;
}

static enum MHD_Result on_request(void *cls, struct MHD_Connection *c, const char *url, const char *method,
                                  const char *version, const char *upload_data, size_t *upload_size, void **con_cls)
{
    (void)version;
    server *sv = cls;
    request *rq = *con_cls;
    if (!rq) { /* the headers: refuse an announced oversize body at once */
        rq = cs_calloc(1, sizeof *rq);
        if (!rq) return MHD_NO;
        *con_cls = rq;
        const char *len = MHD_lookup_connection_value(c, MHD_HEADER_KIND, MHD_HTTP_HEADER_CONTENT_LENGTH);
        if (len && strtoull(len, NULL, 10) > sv->max_body) rq->too_big = true;
        return MHD_YES;
    }
    if (*upload_size > 0) {
        if (!rq->too_big && rq->size + *upload_size <= sv->max_body) {
            if (rq->size + *upload_size + 1 > rq->cap) {
                size_t cap = 2 * (rq->size + *upload_size) + 1;
                char *b = cs_realloc(rq->body, cap);
                if (!b) return MHD_NO;
                rq->body = b, rq->cap = cap;
            }
            memcpy(rq->body + rq->size, upload_data, *upload_size);
            rq->size += *upload_size;
            rq->body[rq->size] = 0;
        } else {
            rq->too_big = true;
        }
        *upload_size = 0;
        return MHD_YES;
    }
    if (rq->too_big) {
        char msg[96];
        snprintf(msg, sizeof msg, "request body over %zu bytes", sv->max_body);
        return send_error(c, 413, "invalid", msg);
    }
    if (strncmp(url, "/api/", 5) == 0 || strcmp(url, "/api") == 0) return api(sv, c, method, url, rq);
    if (strcmp(method, "GET") != 0 && strcmp(method, "HEAD") != 0)
        return send_error(c, 405, "invalid", "static files are read with GET");
    return serve_static(sv, c, url);
}

static void on_completed(void *cls, struct MHD_Connection *c, void **con_cls, enum MHD_RequestTerminationCode toe)
{
    (void)cls, (void)c, (void)toe;
    request *rq = *con_cls;
    if (rq) cs_free(rq->body), cs_free(rq);
    *con_cls = NULL;
}

/* ---------------------------------------------------------------------------------- */
/* Running */

/* The first design: the input file, else a 7 x 7 lattice (docs/studio.md). */
static int first_design(server *sv, const cs_studio_def *def)
{
    cs_studio_reply r;
    memset(&r, 0, sizeof r);
    if (def->input) {
        cs_error err;
        cs_error_clear(&err);
        char *text = cs_read_file(def->input, NULL, &err);
        if (!text) {
            fprintf(stderr, "cshell: %s\n", err.message);
            return 4;
        }
        cs_studio_load(sv->session, text, def->input, &r);
        cs_free(text);
    } else {
        cs_studio_generate(sv->session,
                           "{\"family\": \"lattice\", \"options\": {\"nx\": 7, \"ny\": 7, \"dx\": 0.08, \"dy\": 0.08},"
                           " \"design\": {\"deploy_angle\": 70, \"deploy_steps\": 40}}",
                           -1, &r);
    }
    int code = r.http == 200 ? 0 : r.http == 500 ? 6 : 3;
    if (code) fprintf(stderr, "cshell: studio: %s: %.*s\n", def->input ? def->input : "default design", (int)r.size,
                      r.body ? r.body : "");
    cs_studio_reply_free(&r);
    return code;
}

static struct MHD_Daemon *start_daemon(server *sv, const cs_studio_def *def)
{
    struct sockaddr_in addr;
    memset(&addr, 0, sizeof addr);
    addr.sin_family = AF_INET;
    addr.sin_port = htons((uint16_t)def->port);
    addr.sin_addr.s_addr = htonl(def->allow_remote ? INADDR_ANY : INADDR_LOOPBACK);
    return MHD_start_daemon(MHD_USE_INTERNAL_POLLING_THREAD | MHD_USE_THREAD_PER_CONNECTION, (uint16_t)def->port,
                            NULL, NULL, on_request, sv, MHD_OPTION_SOCK_ADDR, (struct sockaddr *)&addr,
                            MHD_OPTION_NOTIFY_COMPLETED, on_completed, sv, MHD_OPTION_CONNECTION_LIMIT, 64u,
                            MHD_OPTION_CONNECTION_TIMEOUT, 600u, MHD_OPTION_END);
}

int cs_studio_serve(const cs_studio_def *def)
{
    server *sv = cs_calloc(1, sizeof *sv);
    char tmp[] = "/tmp/cshell-studio-XXXXXX";
    if (!sv || !mkdtemp(tmp)) {
        fprintf(stderr, "cshell: studio: %s\n", sv ? strerror(errno) : "out of memory");
        cs_free(sv);
        return 6;
    }
    int code = 0;
    if (!realpath(def->web, sv->root)) {
        fprintf(stderr, "cshell: studio: web folder '%s': %s (build it with 'make studio', or give --web DIR)\n",
                def->web, strerror(errno));
        code = 4;
    }
    sv->max_body = def->max_body;
    pthread_mutex_init(&sv->mu, NULL);
    pthread_cond_init(&sv->cv, NULL);
    sv->session = code ? NULL : cs_studio_session_create(tmp);
    if (!code && !sv->session) code = 6;
    if (!code) code = first_design(sv, def);
    /* the signals are taken by sigwait below, in no other thread */
    sigset_t sigs;
    sigemptyset(&sigs);
    sigaddset(&sigs, SIGINT), sigaddset(&sigs, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &sigs, NULL);
    pthread_t solver;
    bool solver_up = !code && pthread_create(&solver, NULL, solver_main, sv) == 0;
    if (!code && !solver_up) code = 6;
    struct MHD_Daemon *d = code ? NULL : start_daemon(sv, def);
    if (!code && !d) {
        fprintf(stderr, "cshell: studio: cannot listen on %s port %d\n", def->allow_remote ? "every interface" : "127.0.0.1",
                def->port);
        code = 4;
    }
    if (!code) {
        const union MHD_DaemonInfo *info = MHD_get_daemon_info(d, MHD_DAEMON_INFO_BIND_PORT);
        unsigned port = info ? info->port : (unsigned)def->port;
        if (def->allow_remote)
            fprintf(stderr, "cshell: studio: warning: listening on every interface; anyone who can reach this "
                            "machine can use the studio\n");
        printf("cshell studio: http://127.0.0.1:%u/\n", port);
        fflush(stdout);
        int sig = 0;
        sigwait(&sigs, &sig);
        fprintf(stderr, "cshell: studio: %s, shutting down\n", sig == SIGINT ? "interrupted" : "terminated");
    }
    /* stop the running deployment, answer the queue, then close the connections */
    atomic_store(&sv->stopping, true);
    if (solver_up) {
        pthread_mutex_lock(&sv->mu);
        sv->quit = true;
        pthread_cond_broadcast(&sv->cv);
        pthread_mutex_unlock(&sv->mu);
        pthread_join(solver, NULL);
    }
    if (d) MHD_stop_daemon(d);
    long_job_free(&sv->lj);
    cs_studio_session_destroy(&sv->session);
    pthread_cond_destroy(&sv->cv);
    pthread_mutex_destroy(&sv->mu);
    rmdir(tmp);
    cs_free(sv);
    return code;
}

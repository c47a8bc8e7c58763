/* `cshell kit --sweep` (kit_sweep.h): the trade-off between the number of parts and the design
 * preservation of thesis §5.7, Fig. 5.14 (Σ F and the deviation from the curved designs against the
 * number of linear parts), with the parts' reuse of Fig. 5.15 beside it. Each count is a whole kit,
 * computed afresh as `cshell kit --linear-parts M` would (docs/kit.md "Sweeping the number of parts"
 * says why nothing is carried from one count to the next). */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "commands.h"
#include "kit_sweep.h"

static const char header[] = "linear_parts,angular_parts,end_parts,pieces,F_start,F_kit,max_deviation,"
                             "mean_deviation,mean_jaccard,stage1_iterations,stage2_iterations,seconds,status";

int cs_cli_kit_sweep_check(const char *list, bool resume, bool linear_given, bool project)
{
    if (resume && !list) return cs_cli_usage_error("kit", "--resume needs --sweep M1,M2,...");
    if (!list) return CS_EXIT_OK;
    if (linear_given) return cs_cli_usage_error("kit", "--linear-parts does not apply with --sweep (the counts are its list)");
    if (project) return cs_cli_usage_error("kit", "--sweep does not apply with --project (the parts are the kit's)");
    return CS_EXIT_OK;
}

static int cmp_int(const void *a, const void *b)
{
    int x = *(const int *)a, y = *(const int *)b;
    return (x > y) - (x < y);
}

/* The counts of list, sorted (usage errors for an empty list, a count that is not an integer in
 * [1, 100000], one listed twice, too many). */
static int parse_list(const char *list, int *m, int *n)
{
    *n = 0;
    const char *s = list;
    if (!*s) return cs_cli_usage_error("kit", "--sweep: an empty list (want M1,M2,...)");
    for (;;) {
        const char *end = strchr(s, ',');
        size_t len = end ? (size_t)(end - s) : strlen(s);
        if (len == 0) return cs_cli_usage_error("kit", "--sweep '%s': an empty count (want M1,M2,...)", list);
        /* a sign or digit first: strtoll (cs_parse_int64) would skip leading blanks */
        bool digit = (s[0] >= '0' && s[0] <= '9') || ((s[0] == '-' || s[0] == '+') && len > 1 && s[1] >= '0' && s[1] <= '9');
        int64_t v;
        if (!digit || !cs_parse_int64(s, len, INT64_MIN, INT64_MAX, &v))
            return cs_cli_usage_error("kit", "--sweep: '%.*s' is not an integer", (int)len, s);
        if (v < 1 || v > 100000)
            return cs_cli_usage_error("kit", "--sweep: %lld linear parts (each count in 1..100000)", (long long)v);
        if (*n == CS_CLI_KIT_SWEEP_MAX) return cs_cli_usage_error("kit", "--sweep: at most %d counts", CS_CLI_KIT_SWEEP_MAX);
        for (int i = 0; i < *n; ++i)
            if (m[i] == v) return cs_cli_usage_error("kit", "--sweep: %lld is listed twice", (long long)v);
        m[(*n)++] = (int)v;
        if (!end) break;
        s = end + 1;
    }
    qsort(m, (size_t)*n, sizeof *m, cmp_int);
    return CS_EXIT_OK;
}

static const char *status_name(int code)
{
    return code == CS_EXIT_OK ? "ok" : code == CS_EXIT_UNSTABLE ? "unstable" : "not_converged";
}

/* A number of the table: %.17g, empty for NAN. */
static void csv_number(cs_atomic_file *f, cs_error *err, double x)
{
    if (isnan(x)) cs_atomic_printf(f, err, ",");
    else cs_atomic_printf(f, err, "%.17g,", x);
}

static cs_status write_csv(const char *path, const cs_cli_kit_sweep_row *rows, const bool *have, int n, cs_error *err)
{
    cs_atomic_file *f = cs_atomic_open(path, err);
    if (!f) return err->status;
    cs_atomic_printf(f, err, "%s\n", header);
    for (int i = 0; i < n; ++i) {
        if (!have[i]) continue;
        const cs_cli_kit_sweep_row *r = &rows[i];
        cs_atomic_printf(f, err, "%d,%d,%d,%lld,", r->parts[CS_KIT_LINEAR], r->parts[CS_KIT_ANGULAR],
                         r->parts[CS_KIT_END], (long long)r->pieces);
        csv_number(f, err, r->F_start);
        csv_number(f, err, r->F_kit);
        csv_number(f, err, r->max_deviation);
        csv_number(f, err, r->mean_deviation);
        csv_number(f, err, r->mean_jaccard);
        cs_atomic_printf(f, err, "%lld,%lld,%.6g,%s\n", (long long)r->iterations[0], (long long)r->iterations[1],
                         r->seconds, status_name(r->code));
    }
    return cs_atomic_commit(&f, err);
}

/* sweep.png (thesis Fig. 5.14): Σ F at the start and from the kit (log axis), the largest and mean
 * deviation from the curved designs, and the mean pairwise Jaccard reuse, against the linear parts. */
static cs_status write_png(const char *path, const cs_cli_kit_sweep_row *rows, const bool *have, int n, cs_error *err)
{
    double x[CS_CLI_KIT_SWEEP_MAX], y[5][CS_CLI_KIT_SWEEP_MAX];
    int k = 0;
    for (int i = 0; i < n; ++i) {
        if (!have[i]) continue;
        const cs_cli_kit_sweep_row *r = &rows[i];
        x[k] = r->parts[CS_KIT_LINEAR];
        y[0][k] = r->F_start, y[1][k] = r->F_kit;
        y[2][k] = 100 * r->max_deviation, y[3][k] = 100 * r->mean_deviation, y[4][k] = r->mean_jaccard;
        ++k;
    }
    static const char *const labels[5] = {"Σ F at the start", "Σ F from the kit", "largest", "mean",
                                          "mean pairwise Jaccard"};
    cs_plot_series s[5];
    for (int j = 0; j < 5; ++j)
        s[j] = (cs_plot_series){labels[j], k, x, y[j], {-1, -1, -1}, false};
    cs_plot_panel p[3];
    for (int j = 0; j < 3; ++j) p[j].def = cs_plot_def_default();
    p[0].series = s, p[0].nseries = 2, p[0].def.log_y = true;
    p[0].def.title = "kit of parts: design preservation against the number of parts";
    p[0].def.ylabel = "Σ F over the designs";
    p[1].series = s + 2, p[1].nseries = 2, p[1].def.ylabel = "deviation (% of the diagonal)";
    p[2].series = s + 4, p[2].nseries = 1, p[2].def.ylabel = "reuse";
    p[2].def.xlabel = "linear parts";
    return cs_plot_panels_png(path, p, 3, 1000, 1200, err);
}

/* The next field of a table line (the cursor moved past it and its comma), NUL-terminated in place. */
static char *field(char **cur)
{
    char *s = *cur, *end = s + strcspn(s, ",");
    if (*end) *end++ = 0;
    *cur = end;
    return s;
}

static bool parse_double(const char *s, double *x)
{
    if (!*s) return *x = NAN, true;
    char *end;
    *x = strtod(s, &end);
    return !*end;
}

static bool parse_int(const char *s, int64_t *x) { return cs_parse_int64(s, strlen(s), INT64_MIN, INT64_MAX, x); }

/* One row of sweep.csv (modified in place); false when it is not one. */
static bool parse_row(char *line, cs_cli_kit_sweep_row *r)
{
    int64_t v[6];
    char *cur = line;
    bool ok = parse_int(field(&cur), &v[0]) && parse_int(field(&cur), &v[1]) && parse_int(field(&cur), &v[2]) &&
              parse_int(field(&cur), &v[3]) && parse_double(field(&cur), &r->F_start) &&
              parse_double(field(&cur), &r->F_kit) && parse_double(field(&cur), &r->max_deviation) &&
              parse_double(field(&cur), &r->mean_deviation) && parse_double(field(&cur), &r->mean_jaccard) &&
              parse_int(field(&cur), &v[4]) && parse_int(field(&cur), &v[5]) && parse_double(field(&cur), &r->seconds);
    const char *st = field(&cur);
    if (!ok || *cur || v[0] < 1 || v[0] > 100000 || v[1] < 1 || v[2] < 1 || v[1] > 100000 || v[2] > 100000) return false;
    r->parts[CS_KIT_LINEAR] = (int)v[0], r->parts[CS_KIT_ANGULAR] = (int)v[1], r->parts[CS_KIT_END] = (int)v[2];
    r->pieces = v[3], r->iterations[0] = v[4], r->iterations[1] = v[5];
    r->code = !strcmp(st, "ok") ? CS_EXIT_OK : !strcmp(st, "unstable") ? CS_EXIT_UNSTABLE
            : !strcmp(st, "not_converged") ? CS_EXIT_NOT_CONVERGED : -1;
    return r->code >= 0;
}

/* --resume: the rows of an earlier sweep.csv for the counts m (same end and angular parts) whose
 * parts<M>/kit.json exists. A missing table keeps nothing; one that is not a sweep table is an error. */
static int resume_rows(const cs_cli_kit_sweep_def *def, const char *csv, const int *m, int n,
                       cs_cli_kit_sweep_row *rows, bool *have)
{
    struct stat sb;
    if (stat(csv, &sb) != 0) return CS_EXIT_OK;
    cs_error err;
    char *text = cs_read_file(csv, NULL, &err);
    if (!text) {
        cs_cli_error("%s", err.message);
        return cs_cli_exit_code(err.status);
    }
    char *cur = text;
    int line = 0, code = CS_EXIT_OK;
    while (*cur && code == CS_EXIT_OK) {
        char *s = cur, *end = s + strcspn(s, "\n");
        cur = *end ? end + 1 : end;
        *end = 0;
        if (++line == 1) {
            if (strcmp(s, header) != 0) cs_cli_error("%s: line 1: not the header of a kit sweep table", csv), code = CS_EXIT_INPUT;
            continue;
        }
        cs_cli_kit_sweep_row r;
        memset(&r, 0, sizeof r);
        if (!parse_row(s, &r)) {
            cs_cli_error("%s: line %d: not a row of a kit sweep table", csv, line), code = CS_EXIT_INPUT;
            continue;
        }
        char kit[4096];
        snprintf(kit, sizeof kit, "%s/parts%d/kit.json", def->output, r.parts[CS_KIT_LINEAR]);
        for (int i = 0; i < n; ++i)
            if (m[i] == r.parts[CS_KIT_LINEAR] && r.parts[CS_KIT_END] == def->end_parts &&
                r.parts[CS_KIT_ANGULAR] == def->angular_parts && stat(kit, &sb) == 0)
                rows[i] = r, have[i] = true;
    }
    cs_free(text);
    return code;
}

/* The sweep's directory: created when missing (its parent must exist), else a directory. */
static int make_dir(const char *dir)
{
    struct stat sb;
    if (mkdir(dir, 0777) == 0 || (errno == EEXIST && stat(dir, &sb) == 0 && S_ISDIR(sb.st_mode))) return CS_EXIT_OK;
    cs_cli_error("%s: cannot create the sweep's directory: %s", dir, errno == EEXIST ? "not a directory" : strerror(errno));
    return CS_EXIT_IO;
}

/* An exit code for st (the error printed). */
static int io_code(cs_status st, const cs_error *err)
{
    if (st == CS_OK) return CS_EXIT_OK;
    cs_cli_error("%s", err->message);
    return cs_cli_exit_code(st);
}

/* sweep.csv and sweep.png of the rows so far. */
static int write_tables(const cs_cli_kit_sweep_def *def, const cs_cli_kit_sweep_row *rows, const bool *have, int n)
{
    if (!def->writer) return CS_EXIT_OK;
    char csv[4096], png[4096];
    snprintf(csv, sizeof csv, "%s/sweep.csv", def->output);
    snprintf(png, sizeof png, "%s/sweep.png", def->output);
    cs_error err;
    cs_error_clear(&err);
    cs_status st = write_csv(csv, rows, have, n, &err);
    if (st == CS_OK) st = write_png(png, rows, have, n, &err);
    return io_code(st, &err);
}

void cs_cli_kit_sweep_fill(cs_cli_kit_sweep_row *row, const cs_cli_kit_stages *s, bool optimized,
                           const int iterations[2], const cs_kit_projection *pr, const cs_kit_element *el, int64_t nel,
                           int nd, const int64_t *el0, const int64_t *n, const double *deviation)
{
    for (int kind = 0; kind < CS_KIT_NKINDS; ++kind) row->parts[kind] = (int)cs_kit_projection_nparts(pr, (cs_kit_kind)kind);
    cs_kit_reuse r;
    cs_error err;
    bool reuse = cs_kit_reuse_compute(pr, el, nel, nd, el0, n, &r, &err) == CS_OK;
    row->pieces = reuse ? r.pieces : nel, row->mean_jaccard = reuse ? r.mean : NAN;
    cs_kit_reuse_free(&r);
    double F[2] = {0, 0}, sum = 0;
    row->max_deviation = 0;
    for (int i = 0; i < nd; ++i) {
        const bool *have = s->have[i];
        const cs_kit_preserve_eval *ev = s->ev[i];
        F[0] += have[CS_CLI_KIT_AT_START] ? ev[CS_CLI_KIT_AT_START].F : NAN;
        F[1] += have[CS_CLI_KIT_AT_KIT] ? ev[CS_CLI_KIT_AT_KIT].F : NAN;
        row->max_deviation = fmax(row->max_deviation, deviation[i]), sum += deviation[i];
    }
    row->mean_deviation = sum / nd;
    row->F_start = optimized ? F[0] : NAN, row->F_kit = optimized ? F[1] : NAN;
    for (int k = 0; k < 2; ++k) row->iterations[k] = iterations[k] > 0 ? s->rep[k].iterations : 0;
}

/* The counts of def's list (parse_list) and the length of its directory's path. */
static int sweep_counts(const cs_cli_kit_sweep_def *def, int *m, int *n)
{
    int code = parse_list(def->list, m, n);
    if (code != CS_EXIT_OK) return code;
    if (strlen(def->output) > 4000) return cs_cli_usage_error("kit", "-o: a path of over 4000 characters");
    return CS_EXIT_OK;
}

int cs_cli_kit_sweep_outputs(const cs_cli_kit_sweep_def *def)
{
    int m[CS_CLI_KIT_SWEEP_MAX], n;
    int code = sweep_counts(def, m, &n);
    if (code != CS_EXIT_OK) return code;
    cs_error err;
    cs_error_clear(&err);
    struct stat sb;
    /* missing (or not a directory): it must be creatable as a directory (its kits come into it) */
    if (stat(def->output, &sb) != 0 || !S_ISDIR(sb.st_mode)) return io_code(cs_atomic_dir_check(def->output, &err), &err);
    char path[4096 + 32];
    cs_status st = CS_OK;
    static const char *const tables[] = {"sweep.csv", "sweep.png"};
    for (int k = 0; k < 2 && st == CS_OK; ++k)
        snprintf(path, sizeof path, "%s/%s", def->output, tables[k]), st = cs_atomic_check(path, &err);
    if (st != CS_OK) return io_code(st, &err);
    cs_cli_kit_sweep_row rows[CS_CLI_KIT_SWEEP_MAX];
    bool have[CS_CLI_KIT_SWEEP_MAX] = {false};
    snprintf(path, sizeof path, "%s/sweep.csv", def->output);
    if (def->resume && (code = resume_rows(def, path, m, n, rows, have)) != CS_EXIT_OK) return code;
    for (int i = 0; i < n && st == CS_OK; ++i)
        if (!have[i]) snprintf(path, sizeof path, "%s/parts%d", def->output, m[i]), st = cs_atomic_dir_check(path, &err);
    return io_code(st, &err);
}

int cs_cli_kit_sweep(const cs_cli_kit_sweep_def *def)
{
    int m[CS_CLI_KIT_SWEEP_MAX], n;
    int code = sweep_counts(def, m, &n);
    if (code != CS_EXIT_OK) return code;
    cs_error err;
    cs_error_clear(&err);
    int64_t nlin = def->linear_elements(def->ctx, &err);
    if (nlin < 0) {
        cs_cli_error("%s", err.message);
        return cs_cli_exit_code(err.status);
    }
    if (m[n - 1] > nlin)
        return cs_cli_usage_error("kit", "--sweep: %d linear parts for the designs' %lld linear elements", m[n - 1],
                                  (long long)nlin);
    if (def->writer && (code = make_dir(def->output)) != CS_EXIT_OK) return code;
    cs_cli_kit_sweep_row rows[CS_CLI_KIT_SWEEP_MAX];
    bool have[CS_CLI_KIT_SWEEP_MAX] = {false};
    char csv[4096];
    snprintf(csv, sizeof csv, "%s/sweep.csv", def->output);
    if (def->resume && (code = resume_rows(def, csv, m, n, rows, have)) != CS_EXIT_OK) return code;
    int result = CS_EXIT_OK;
    for (int i = 0; i < n; ++i) {
        if (have[i]) {
            if (def->writer) fprintf(stderr, "kit: sweep: %d linear parts already in %s (--resume)\n", m[i], csv);
        } else {
            char dir[4096];
            snprintf(dir, sizeof dir, "%s/parts%d", def->output, m[i]);
            if (def->writer) fprintf(stderr, "kit: sweep: %d linear parts -> %s\n", m[i], dir);
            memset(&rows[i], 0, sizeof rows[i]);
            double t0 = cs_clock_seconds();
            code = def->run(def->ctx, m[i], dir, &rows[i]);
            rows[i].seconds = cs_clock_seconds() - t0, rows[i].code = code;
            if (code != CS_EXIT_OK && code != CS_EXIT_UNSTABLE && code != CS_EXIT_NOT_CONVERGED) {
                int w = write_tables(def, rows, have, n);
                (void)w; /* the count's failure is the one to report */
                return code;
            }
            have[i] = true;
        }
        if (rows[i].code != CS_EXIT_OK && result == CS_EXIT_OK) result = rows[i].code;
        if ((code = write_tables(def, rows, have, n)) != CS_EXIT_OK) return code;
    }
    if (def->writer) {
        fprintf(stderr, "kit: sweep of %d counts of linear parts (", n);
        for (int i = 0; i < n; ++i) fprintf(stderr, "%s%d", i ? ", " : "", m[i]);
        fprintf(stderr, ") -> %s/sweep.csv, sweep.png\n", def->output);
    }
    return result;
}

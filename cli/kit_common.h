/* What the kits of C-shell designs (cmd_kit.c) and of orthogonal grids (kit_ortho.c) share: the
 * concatenated element parameters of several rationalizations and kit.json (cshell.kit/1,
 * docs/formats.md). */
#ifndef CS_CLI_KIT_COMMON_H
#define CS_CLI_KIT_COMMON_H

#include "cshell/cshell.h"

/* `INDENT"KEY": "PATH",` with quotes and backslashes escaped. */
void cs_cli_kit_json_path(cs_atomic_file *f, cs_error *err, const char *indent, const char *key, const char *path);
/* `      "file": "PATH",` with quotes and backslashes escaped. */
void cs_cli_kit_json_file(cs_atomic_file *f, cs_error *err, const char *path);
/* Every design's fields of kit.json after its "file" (lines "      \"key\": value,"). */
typedef void (*cs_cli_kit_fields_fn)(void *ctx, int design, cs_atomic_file *f, cs_error *err);

/* kit.json: format, length scale, projection energy P, every kind's parts (nparts per kind; the
 * numbers of kit as its file gives them when not NULL, cshell kit --project) with their use counts
 * among the nel elements el, the parts' reuse across the designs ("reuse"), then per design (files[i], its elements from el0[i] on, n[i] of them)
 * its file, fields(ctx, i) and its elements with their parts and mirroring. */
void cs_cli_kit_json(cs_atomic_file *f, cs_error *err, const cs_kit_projection *pr, const cs_kit_file *kit, double P,
                     const cs_kit_element *el,
                     int64_t nel, const int *nparts, int ndesigns, const char *const *files, const int64_t *el0,
                     const int64_t *n, cs_cli_kit_fields_fn fields, void *ctx);
/* The designs' q̃ and elements one after another (var0[i], el0[i]: design i's first entry of each;
 * qt and el hold the sums of cs_kit_rational_nvars and _nelements). */
/* --project (thesis §5.8): the parts of the kit file kit_path (loaded into *kit, the caller's to
 * destroy), fixed, for the elements el of design (nvars entries of qt, nel elements); NULL with err
 * set, naming the design and the kit. */
cs_kit_projection *cs_cli_kit_onto(const char *kit_path, const char *design, int64_t nvars, int64_t nel,
                                   const cs_kit_element *el, double weight, const double *qt, cs_kit_file **kit,
                                   cs_error *err);
void cs_cli_kit_concat(int ndesigns, cs_kit_rational *const *r, const int64_t *var0, const int64_t *el0, double *qt,
                       cs_kit_element *el);

/* The most designs of one kit. */
enum { CS_CLI_KIT_MAX_DESIGNS = 32 };

/* The most files of a kit's cut pieces (kit_fab.h): two per sheet, parts.csv, one assembly list per design. */
enum { CS_CLI_KIT_MAX_SHEETS = 100, CS_CLI_KIT_MAX_FAB_FILES = 2 * CS_CLI_KIT_MAX_SHEETS + 1 + CS_CLI_KIT_MAX_DESIGNS };

/* The file names of a kit's output directory, kept until it is committed or aborted. */
typedef struct cs_cli_kit_names {
    char pictures[CS_CLI_KIT_MAX_DESIGNS][32];
    const char *names[CS_CLI_KIT_MAX_DESIGNS + 4 + CS_CLI_KIT_MAX_FAB_FILES];
    int more; /* index of the first of the `more` files */
} cs_cli_kit_names;

/* The kit's output directory dir (kit.json, design1.png .. designN.png for ndesigns, then extra0 and
 * extra1 where not NULL, then the NULL-terminated list more (may be NULL, at most
 * CS_CLI_KIT_MAX_FAB_FILES); names filled here) opened, with kit.json written by json(ctx) and
 * committed; the pictures and extras are the caller's (cs_atomic_dir_file 1.., then ndesigns + 1..,
 * then names->more..). NULL (err set) on failure. */
cs_atomic_dir *cs_cli_kit_outputs(const char *dir, int ndesigns, const char *extra0, const char *extra1,
                                  const char *const *more, cs_cli_kit_names *names,
                                  void (*json)(const void *ctx, cs_atomic_file *f, cs_error *err), const void *ctx,
                                  cs_error *err);

#endif

/* The two stages of `cshell kit` (thesis §5.7; docs/kit.md "Kit optimization"), shared by the kits of
 * C-shell designs (cmd_kit.c) and of orthogonal grids (kit_ortho.c): stage 1 (or the projection onto
 * an existing kit) over the designs' elements, stage 2 over the parts, the designs measured between
 * them, one progress line per iteration, report.json and history.csv. */
#ifndef CS_CLI_KIT_STAGES_H
#define CS_CLI_KIT_STAGES_H

#include "cshell/cshell.h"
#include "kit_common.h"
#include "kit_mpi.h"

/* Where the designs are measured: at the start, after stage 1, projected onto the kit before stage 2,
 * from the final kit (the stages' tracked equilibria). */
enum { CS_CLI_KIT_AT_START, CS_CLI_KIT_AT_STAGE1, CS_CLI_KIT_AT_PROJECTED, CS_CLI_KIT_AT_KIT, CS_CLI_KIT_NAT };

/* A run of the stages: the caller's part first, then what the run fills. */
typedef struct cs_cli_kit_stages {
    int ndesigns;
    cs_kit_design designs[CS_CLI_KIT_MAX_DESIGNS]; /* following their warm starts */
    const char *const *inputs;                     /* the designs' files */
    const char *structure;                         /* report.json's "structure" per design, or NULL for none */
    double energy0[CS_CLI_KIT_MAX_DESIGNS], length[CS_CLI_KIT_MAX_DESIGNS]; /* E0 (J), l0 (m) per design */
    int iterations[2];                             /* of stage 1 and 2 */
    int threads;
    const cs_cli_procs *procs; /* rank 0 reports */
    bool own_designs;          /* each process holds only its block's designs (cs_kit_parallel) */
    cs_kit_projection *pr;     /* solved on the designs' q̃ */
    const char *kit;           /* --kit: pr's parts are this kit's, fixed (stage 1 is the projection onto it) */
    double w_target, w_projection;
    int weight_rounds;    /* stage 1's rounds in w_c (>= 1) and its factor between them (cs_kit_opt_def) */
    double weight_growth;
    int snap_steps;       /* the least steps of a move to a new q̃ (>= 1, cs_kit_opt_def) */
    /* the measures (AT_START the caller's) and whether each was made */
    cs_kit_preserve_eval ev[CS_CLI_KIT_MAX_DESIGNS][CS_CLI_KIT_NAT];
    bool have[CS_CLI_KIT_MAX_DESIGNS][CS_CLI_KIT_NAT];
    cs_kit_opt *o;
    cs_opt_report rep[2];
    cs_status stage_status[2];
    double P0, P1;        /* projection energy at the start and after stage 1 */
    cs_kit_opt_row *rows; /* history */
    int64_t nrows, cap;
} cs_cli_kit_stages;

/* Stage 1 from qt (in/out) and stage 2 over the parts as s asks (P: in, the projection energy at qt;
 * out, after stage 1), every design measured after each; qk (out) the designs from the final kit,
 * every design's linkage left at its warm start (the final kit's first equilibrium). */
cs_status cs_cli_kit_stages_run(cs_cli_kit_stages *s, double *qt, double *qk, double *P, cs_error *err);
/* A measure as numbers (to share between processes): CS_CLI_KIT_EVAL_SIZE of them. */
enum { CS_CLI_KIT_EVAL_SIZE = 7 };
void cs_cli_kit_eval_pack(const cs_kit_preserve_eval *e, double *v);
cs_kit_preserve_eval cs_cli_kit_eval_unpack(const double *v);
/* Free what the run made. */
void cs_cli_kit_stages_free(cs_cli_kit_stages *s);
/* report.json (cshell.kit-report/1): the stages, and per design F and its terms at the start, after
 * stage 1, projected and from the kit. */
cs_status cs_cli_kit_write_report(const cs_cli_kit_stages *s, const char *path, cs_error *err);
/* history.csv: one row per accepted iterate of each stage. */
cs_status cs_cli_kit_write_history(const cs_cli_kit_stages *s, const char *path, cs_error *err);

#endif

/* The fabrication outputs of `cshell kit` (docs/kit.md "Cut pieces and assembly lists"): the cut
 * sheets of the kit's straight pieces (SVG and DXF per sheet), the parts list parts.csv and one
 * assembly list per design. */
#ifndef CS_CLI_KIT_FAB_H
#define CS_CLI_KIT_FAB_H

#include "cshell/cshell.h"
#include "kit_common.h"

/* The options of the cut pieces. */
typedef struct cs_cli_kit_fab_args {
    cs_cut_def cut;       /* hole diameter, sheet, gap, packing (cshell layout's options) */
    cs_cut_copies copies; /* --pieces all (default) or reuse */
    bool given;           /* any of the options was given */
} cs_cli_kit_fab_args;

/* The defaults (cs_cut_def_default, every use one piece). */
cs_cli_kit_fab_args cs_cli_kit_fab_args_default(void);
/* Take option `name` (sheet, sheet-width, gap, hole-diameter, packing, pieces) with value v; false
 * (usage message printed) for a bad value. */
bool cs_cli_kit_fab_option(cs_cli_kit_fab_args *a, const char *name, const char *v);

/* One design of the kit (C-shell or orthogonal grid), borrowed. */
typedef struct cs_cli_kit_fab_design {
    const char *file;
    double width;        /* the pieces' in-plane width (m): a C-shell's beam width, a grid's lamella height */
    double thickness;    /* the sheet's (m): a C-shell's section height, a grid's lamella thickness */
    int64_t nrods;       /* its rods (curves, lamellas) */
    const int *family;   /* per rod its family (0: A, 1: B), or NULL: rods below split are A, the rest B */
    int64_t split;
    cs_kit_rational *r;  /* its elements and rationalized linkage */
    int64_t el0;         /* its first element among the kit's */
} cs_cli_kit_fab_design;

/* A C-shell design: its beam width and thickness and curve families. */
cs_cli_kit_fab_design cs_cli_kit_fab_shell(const char *file, const cs_design_file *df, cs_kit_rational *r, int64_t el0);
/* An orthogonal grid: its lamella height and thickness, rods of constant v (family A) before those of constant u
 * (B) as cshell/kit_ortho.h lays them out. */
cs_cli_kit_fab_design cs_cli_kit_fab_grid(const char *file, const cs_ortho_file *of, cs_kit_rational *r, int64_t el0);

typedef struct cs_cli_kit_fab cs_cli_kit_fab;

/* The options against the designs' beams before the kit is made (the hole narrower than the narrowest
 * beam, cs_cut_def_check): CS_ERR_INVALID naming the option and the design. */
cs_status cs_cli_kit_fab_check(const cs_cli_kit_fab_args *a, int ndesigns, const cs_cli_kit_fab_design *d, cs_error *err);

/* The pieces of the designs' uses of pr's parts (el: every design's elements, concatenated), laid out
 * on sheets. NULL (err set) on failure. */
cs_cli_kit_fab *cs_cli_kit_fab_create(const cs_cli_kit_fab_args *a, int ndesigns, const cs_cli_kit_fab_design *d,
                                      const cs_kit_projection *pr, const cs_kit_element *el, cs_error *err);
/* Free and null. */
void cs_cli_kit_fab_destroy(cs_cli_kit_fab **f);
/* A kit's output directory with its cut pieces (cs_cli_kit_fab_create, then cs_cli_kit_outputs with
 * report.json and history.csv when optimized, and the pieces' names): *fab set to the pieces (free
 * with cs_cli_kit_fab_destroy after the commit). NULL (err set, *fab NULL) on failure. */
cs_atomic_dir *cs_cli_kit_fab_outputs(const cs_cli_kit_fab_args *a, const char *dir, int ndesigns,
                                      const cs_cli_kit_fab_design *d, const cs_kit_projection *pr,
                                      const cs_kit_element *el, bool optimized, cs_cli_kit_names *names,
                                      void (*json)(const void *ctx, cs_atomic_file *f, cs_error *err),
                                      const void *ctx, cs_cli_kit_fab **fab, cs_error *err);
/* The output file names (NULL-terminated, owned by f): parts_sheet_K.svg and .dxf per sheet,
 * parts.csv, assembly_designK.csv per design. */
const char *const *cs_cli_kit_fab_names(const cs_cli_kit_fab *f);
/* Write them into out, names[k] at cs_atomic_dir_file(out, first + k). */
cs_status cs_cli_kit_fab_write(const cs_cli_kit_fab *f, cs_atomic_dir *out, int first, cs_error *err);
/* One summary line on stderr: pieces, sheets, connectors. */
void cs_cli_kit_fab_summary(const cs_cli_kit_fab *f, const char *dir);

#endif

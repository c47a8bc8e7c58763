/* What `cshell analyze` measures on a loaded equilibrium and writes (report.json, report.md), and
 * the utilization warnings that `cshell deploy` shares. */
#ifndef CS_CLI_ANALYZE_REPORT_H
#define CS_CLI_ANALYZE_REPORT_H

#include "cshell/analysis.h"
#include "commands.h"

/* Amplitude that moves the largest position entry of v by a tenth of the joints' extent. */
double cs_analysis_mode_amplitude(const cs_linkage *lk, const double *v);
/* Print the utilization warnings of res (one line per rod above 1; a note when no material has a
 * yield stress). */
void cs_analysis_warnings(const char *cmd, const char *input, const cs_analysis_result *res);
/* Utilization warnings of a state with vertex stresses vm and the file's yield stresses (deploy). */
void cs_cli_utilization_warnings(const char *cmd, const char *input, const cs_linkage *lk,
                                 const cs_linkage_file *file, const double *vm);
/* report.json (cshell.analysis-report/1) and report.md. */
cs_status cs_analysis_report_write(const char *json_path, const char *md_path, const char *input, const char *loads,
                                   const cs_linkage *lk, const cs_linkage_support *supports, int64_t nsupports,
                                   const cs_analysis_result *res, cs_error *err);

#endif

/* cshell — atomic file output (and whole-file input).
 *
 * Design note: a result file is either the complete new file or, when anything
 * fails, the old file (or nothing): never a half-written one. Output goes to a
 * temporary file created with mkstemp in the target's directory (so the final
 * rename stays on one file system and is atomic), is flushed and fsync'ed, and
 * then renamed over the target; on any failure the temporary file is unlinked.
 * The writer is a plain byte sink, so any text or binary format can use it,
 * including cairo's PNG stream writer. */
#ifndef CSHELL_IO_H
#define CSHELL_IO_H

#include "cshell/base.h"

#ifdef __cplusplus
extern "C" {
#endif

/* An output file in progress (temporary file not yet renamed to its target). */
typedef struct cs_atomic_file cs_atomic_file;

/* Start writing path: create the temporary file ".<name>.tmp-XXXXXX" next to it. */
cs_atomic_file *cs_atomic_open(const char *path, cs_error *err);
/* Append n bytes; after a failure every later write and the commit fail too. */
cs_status cs_atomic_write(cs_atomic_file *f, const void *data, size_t n, cs_error *err);
/* printf-style append (same failure rule as cs_atomic_write). */
cs_status cs_atomic_printf(cs_atomic_file *f, cs_error *err, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
/* Flush, fsync and rename onto the target (or discard on an earlier failure); frees
 * the writer and nulls the pointer in every case. */
cs_status cs_atomic_commit(cs_atomic_file **f, cs_error *err);
/* Give up: close and unlink the temporary file, free the writer, null the pointer. */
void cs_atomic_abort(cs_atomic_file **f);
/* Target path of the writer (owned by it). */
const char *cs_atomic_path(const cs_atomic_file *f);

/* Write a whole buffer to path atomically. */
cs_status cs_write_file_atomic(const char *path, const void *data, size_t n, cs_error *err);
/* Read a whole file into a NUL-terminated buffer (cs_free() it); *n_out gets the size (may be NULL).
 */
char *cs_read_file(const char *path, size_t *n_out, cs_error *err);

#ifdef __cplusplus
}
#endif
#endif

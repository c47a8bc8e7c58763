/* cshell — atomic file output (and whole-file input).
 *
 * Design note: a result file is either the complete new file or, when anything
 * fails, the old file (or nothing): never a half-written one. Output goes to a
 * temporary file created with mkstemp in the target's directory (so the final
 * rename stays on one file system and is atomic), is flushed and fsync'ed, and
 * then renamed over the target; on any failure the temporary file is unlinked.
 * A target that is a symbolic link keeps the link: the file it names is replaced.
 * Streams, a character device (/dev/null, a terminal) or a FIFO (a pipe, such as
 * /dev/stdout in a pipeline), cannot be replaced and are written in place
 * (not atomically); any other target that is not a regular file (directory,
 * block device, socket) is refused, since the rename would replace the node by a
 * regular file. The first failed write keeps its errno for every later call and
 * the commit. The writer is a plain byte sink, so any text or binary format can
 * use it, including cairo's PNG stream writer.
 *
 * A set of outputs that belong together (cs_atomic_dir) is built in a hidden
 * staging directory beside the target directory and swapped into place at the
 * end (rename(2), RENAME_EXCHANGE where the system has it), so that a reader sees
 * the complete old set or the complete new set, never a mix.
 *
 * Temporary files and staging directories in progress are registered in a fixed
 * table; cs_atomic_handle_signals installs handlers that remove them on SIGHUP,
 * SIGINT, SIGQUIT, SIGTERM, SIGPIPE and SIGXFSZ, then re-raise the signal with
 * its default action. SIGKILL cannot be caught: it may leave one hidden temporary
 * file next to a target (".<name>.tmp-XXXXXX", safe to delete), and a staging
 * directory, which the next cs_atomic_dir_open on the same target removes. */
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

/* Check, without writing anything, that path can be written: a file whose directory takes new
 * files, or a stream open for writing (the same errors as cs_atomic_open). */
cs_status cs_atomic_check(const char *path, cs_error *err);
/* Remove the temporary files and staging directories in progress on SIGHUP, SIGINT, SIGQUIT,
 * SIGTERM, SIGPIPE and SIGXFSZ, then die of the signal (signals ignored or handled by the
 * program are left alone); call once, early. */
cs_status cs_atomic_handle_signals(cs_error *err);

/* A directory of outputs replaced as a whole (see the design note). */
typedef struct cs_atomic_dir cs_atomic_dir;

/* Start replacing the directory path by the files names (NULL-terminated list of plain names):
 * path is created if missing (its parent must exist); an existing path must be a directory
 * holding nothing but those names (and temporary files of them), else CS_ERR_IO. Removes the
 * staging directories that killed processes left beside path. */
cs_atomic_dir *cs_atomic_dir_open(const char *path, const char *const *names, cs_error *err);
/* Check, before a long computation, that cs_atomic_dir_open(path, names) can succeed whatever the
 * plain names: its checks (any subdirectory of an existing path refused), the staging directory
 * created and removed; its status and message otherwise (CS_ERR_IO, CS_ERR_INVALID for ""). */
cs_status cs_atomic_dir_check(const char *path, cs_error *err);
/* Where to write names[k] (in the staging directory; owned by d). */
const char *cs_atomic_dir_file(const cs_atomic_dir *d, int k);
/* Swap the staging directory into place and remove the old set; frees d, nulls the pointer. */
cs_status cs_atomic_dir_commit(cs_atomic_dir **d, cs_error *err);
/* Give up: remove the staging directory and what is in it (path stays as it was). */
void cs_atomic_dir_abort(cs_atomic_dir **d);

/* Write a whole buffer to path atomically. */
cs_status cs_write_file_atomic(const char *path, const void *data, size_t n, cs_error *err);
/* Read a whole file into a NUL-terminated buffer (cs_free() it); *n_out gets the size (may be NULL).
 */
char *cs_read_file(const char *path, size_t *n_out, cs_error *err);

#ifdef __cplusplus
}
#endif
#endif

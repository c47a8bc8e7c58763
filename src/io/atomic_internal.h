/* Shared between the atomic file writer (atomic.c) and the atomic directory of outputs
 * (atomic_dir.c): the table of temporary paths that the signal handlers remove.
 *
 * Design note: a process killed by SIGINT or SIGTERM must leave no temporary file or staging
 * directory behind (docs/cli.md). Every temporary path is registered in a fixed table (no
 * allocation, so that a signal handler may walk it); the handler installed by
 * cs_atomic_handle_signals unlinks the registered files, then removes the registered
 * directories, and re-raises the signal with its default action. Creating a temporary and
 * registering it, and renaming it into place and unregistering it, happen with those signals
 * blocked, so that the handler never sees a path half-way. Internal to the io layer. */
#ifndef CS_IO_ATOMIC_INTERNAL_H
#define CS_IO_ATOMIC_INTERNAL_H

#include <signal.h>
#include <stdbool.h>

/* Block the signals the cleanup handles (old mask into *old), and restore them. */
void csi_atomic_block(sigset_t *old);
void csi_atomic_unblock(const sigset_t *old);
/* Register path (a file, or a directory removed after the files) for removal on a signal; the
 * slot index, or -1 when the table is full or the path too long (then it is not cleaned). */
int csi_atomic_register(const char *path, bool is_dir);
/* Forget a slot (no-op for -1). */
void csi_atomic_unregister(int slot);

#endif

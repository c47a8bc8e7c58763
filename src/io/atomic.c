/* Atomic file output: temporary file in the target's directory, fsync, rename; streams
 * (character devices, FIFOs) written in place; temporary files removed on signals (see
 * include/cshell/io.h and io/atomic_internal.h). */
#define _XOPEN_SOURCE 700 /* realpath */
#include "cshell/io.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "io/atomic_internal.h"

struct cs_atomic_file {
    char *path;       /* target as given (for messages) */
    char *target;     /* what is renamed over: path, or the file a symbolic link names */
    char *tmp;        /* temporary file, same directory as target; NULL when direct */
    char *dir;        /* their directory, for the fsync after the rename (made here, so that
                         nothing is allocated once the file is in place); NULL when direct */
    int fd;           /* open descriptor (of tmp, or of the stream when direct), -1 once closed */
    int slot;         /* cleanup slot of tmp, -1 if none */
    bool direct;      /* a character device or FIFO, written in place */
    cs_status failed; /* first write failure, CS_OK if none */
    int failed_errno; /* its errno (0: no progress) */
};

/* ---------------------------------------------------------------------------------- */
/* Temporary paths removed on signals (atomic_internal.h) */

enum { CLEAN_SLOTS = 64, CLEAN_PATH = 4096 };
enum { SLOT_FREE, SLOT_FILLING, SLOT_FILE, SLOT_DIR };

/* A fixed table: the handler reads it without locks or allocation. */
static struct {
    atomic_int state;
    char path[CLEAN_PATH];
} clean_table[CLEAN_SLOTS];

static const int clean_signals[] = {SIGHUP, SIGINT, SIGQUIT, SIGTERM, SIGPIPE, SIGXFSZ};
#define CLEAN_NSIGNALS (int)(sizeof clean_signals / sizeof clean_signals[0])

static void clean_set(sigset_t *set)
{
    sigemptyset(set);
    for (int k = 0; k < CLEAN_NSIGNALS; ++k) sigaddset(set, clean_signals[k]);
}

void csi_atomic_block(sigset_t *old)
{
    sigset_t set;
    clean_set(&set);
    pthread_sigmask(SIG_BLOCK, &set, old);
}

void csi_atomic_unblock(const sigset_t *old) { pthread_sigmask(SIG_SETMASK, old, NULL); }

int csi_atomic_register(const char *path, bool is_dir)
{
    size_t n = strlen(path);
    if (n >= CLEAN_PATH) return -1;
    for (int k = 0; k < CLEAN_SLOTS; ++k) {
        int expect = SLOT_FREE;
        if (!atomic_compare_exchange_strong(&clean_table[k].state, &expect, SLOT_FILLING)) continue;
        memcpy(clean_table[k].path, path, n + 1);
        atomic_store(&clean_table[k].state, is_dir ? SLOT_DIR : SLOT_FILE);
        return k;
    }
    return -1;
}

void csi_atomic_unregister(int slot)
{
    if (slot >= 0 && slot < CLEAN_SLOTS) atomic_store(&clean_table[slot].state, SLOT_FREE);
}

/* Async-signal-safe: unlink and rmdir only. Files first, so that the directories are empty. */
static void clean_all(void)
{
    for (int pass = 0; pass < 2; ++pass)
        for (int k = 0; k < CLEAN_SLOTS; ++k) {
            int st = atomic_load(&clean_table[k].state);
            if (pass == 0 && st == SLOT_FILE) (void)unlink(clean_table[k].path);
            if (pass == 1 && st == SLOT_DIR) (void)rmdir(clean_table[k].path);
        }
}

static void clean_on_signal(int sig)
{
    int saved = errno;
    clean_all();
    /* SA_RESETHAND restored the default action; the signal is blocked until we return */
    raise(sig);
    errno = saved;
}

cs_status cs_atomic_handle_signals(cs_error *err)
{
    for (int k = 0; k < CLEAN_NSIGNALS; ++k) {
        struct sigaction old, sa;
        if (sigaction(clean_signals[k], NULL, &old) != 0)
            return cs_error_set(err, CS_ERR_BACKEND, "sigaction: %s", strerror(errno));
        if (old.sa_handler != SIG_DFL || (old.sa_flags & SA_SIGINFO)) continue; /* ignored or taken */
        memset(&sa, 0, sizeof sa);
        sa.sa_handler = clean_on_signal;
        sa.sa_flags = SA_RESETHAND;
        clean_set(&sa.sa_mask);
        if (sigaction(clean_signals[k], &sa, NULL) != 0)
            return cs_error_set(err, CS_ERR_BACKEND, "sigaction: %s", strerror(errno));
    }
    return CS_OK;
}

/* ---------------------------------------------------------------------------------- */
/* The writer */

/* "<dir>/.<base>.tmp-XXXXXX": hidden, and in the same directory so rename() is atomic. */
static char *atomic_temp_name(const char *path)
{
    const char *slash = strrchr(path, '/');
    size_t dir_len = slash ? (size_t)(slash - path) + 1 : 0;
    const char *base = path + dir_len;
    size_t n = dir_len + strlen(base) + sizeof "..tmp-XXXXXX";
    char *tmp = cs_malloc(n);
    if (!tmp) return NULL;
    snprintf(tmp, n, "%.*s.%s.tmp-XXXXXX", (int)dir_len, path, base);
    return tmp;
}

/* Directory part of path ("." when it has none), for the fsync after rename; NULL when out of
 * memory. */
static char *parent_dir(const char *path)
{
    const char *slash = strrchr(path, '/');
    char *dir = slash ? cs_strdup(path) : cs_strdup(".");
    if (dir && slash) dir[slash == path ? 1 : (size_t)(slash - path)] = '\0';
    return dir;
}

static void sync_parent_dir(const char *dir)
{
    int fd = open(dir, O_RDONLY | O_DIRECTORY);
    if (fd >= 0) {
        (void)fsync(fd); /* best effort: the rename itself has already succeeded */
        close(fd);
    }
}

/* mkstemp creates mode 0600; give the file the mode a plain fopen() would (or keep the
 * mode of the file being replaced). umask() can only be read by setting it. */
static void atomic_set_mode(int fd, const char *path)
{
    struct stat st;
    mode_t mode;
    if (stat(path, &st) == 0) {
        mode = st.st_mode & 07777;
    } else {
        mode_t mask = umask(022);
        umask(mask);
        mode = 0666 & ~mask;
    }
    (void)fchmod(fd, mode);
}

static void atomic_free(cs_atomic_file **f)
{
    if (!f || !*f) return;
    cs_free((*f)->path);
    cs_free((*f)->target);
    cs_free((*f)->tmp);
    cs_free((*f)->dir);
    cs_free(*f);
    *f = NULL;
}

/* What an output path is: a file to replace atomically (or to create), a stream written in
 * place (character device such as /dev/null or a terminal, FIFO such as a pipe behind
 * /dev/stdout), or something refused (directory, block device, socket): a rename over it
 * would replace a device node or a pipe by a regular file. */
typedef enum { TARGET_FILE, TARGET_STREAM } target_kind;

/* Classify path; *target gets what to rename over (the file a symbolic link names). */
static cs_status atomic_target(const char *path, target_kind *kind, char **target, cs_error *err)
{
    if (!path || !*path) return cs_error_set(err, CS_ERR_INVALID, "output path is empty");
    struct stat st, lst;
    *kind = TARGET_FILE;
    *target = NULL;
    bool link = lstat(path, &lst) == 0 && S_ISLNK(lst.st_mode);
    if (stat(path, &st) != 0) {
        if (link && errno == ENOENT)
            return cs_error_set(err, CS_ERR_IO, "%s: is a symbolic link to a missing file", path);
        *target = cs_strdup(path); /* missing (created) or unreachable (mkstemp says why) */
    } else if (S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode)) {
        *kind = TARGET_STREAM;
        *target = cs_strdup(path);
    } else if (S_ISDIR(st.st_mode)) {
        return cs_error_set(err, CS_ERR_IO, "%s: is a directory", path);
    } else if (!S_ISREG(st.st_mode)) {
        return cs_error_set(err, CS_ERR_IO, "%s: is a %s, not a regular file: refusing to replace it", path,
                            S_ISBLK(st.st_mode) ? "block device" : S_ISSOCK(st.st_mode) ? "socket" : "special file");
    } else if (link) {
        char real[PATH_MAX]; /* replace the file, keep the link */
        if (!realpath(path, real)) return cs_error_set(err, CS_ERR_IO, "%s: cannot resolve the link: %s", path, strerror(errno));
        *target = cs_strdup(real);
    } else {
        *target = cs_strdup(path);
    }
    return *target ? CS_OK : cs_error_set(err, CS_ERR_NOMEM, "%s: out of memory", path);
}

/* Open a stream target in place. O_NONBLOCK first, so that a FIFO without a reader fails
 * (ENXIO) instead of waiting forever; blocking writes afterwards. */
static int open_stream(const char *path)
{
    int fd = open(path, O_WRONLY | O_NONBLOCK | O_NOCTTY);
    if (fd >= 0) {
        int fl = fcntl(fd, F_GETFL);
        if (fl >= 0) (void)fcntl(fd, F_SETFL, fl & ~O_NONBLOCK);
    }
    return fd;
}

cs_atomic_file *cs_atomic_open(const char *path, cs_error *err)
{
    target_kind kind;
    char *target = NULL;
    if (atomic_target(path, &kind, &target, err) != CS_OK) return NULL;
    cs_atomic_file *f = cs_calloc(1, sizeof *f);
    if (f) {
        f->target = target;
        f->path = cs_strdup(path);
        f->fd = -1, f->slot = -1;
        f->direct = kind == TARGET_STREAM;
        if (!f->direct) f->tmp = atomic_temp_name(target), f->dir = parent_dir(target);
    } else {
        cs_free(target);
    }
    if (!f || !f->path || (!f->direct && (!f->tmp || !f->dir))) {
        atomic_free(&f);
        cs_error_set(err, CS_ERR_NOMEM, "%s: out of memory", path);
        return NULL;
    }
    if (f->direct) {
        f->fd = open_stream(path);
        if (f->fd < 0) {
            cs_error_set(err, CS_ERR_IO, "%s: cannot open: %s%s", path, strerror(errno),
                         errno == ENXIO ? " (a FIFO that no process reads)" : "");
            atomic_free(&f);
            return NULL;
        }
        return f;
    }
    sigset_t old;
    csi_atomic_block(&old);
    f->fd = mkstemp(f->tmp);
    int saved = errno;
    if (f->fd >= 0) f->slot = csi_atomic_register(f->tmp, false);
    csi_atomic_unblock(&old);
    if (f->fd < 0) {
        cs_error_set(err, CS_ERR_IO, "%s: cannot create a file in its directory: %s", path, strerror(saved));
        atomic_free(&f);
        return NULL;
    }
    atomic_set_mode(f->fd, target);
    f->failed = CS_OK;
    return f;
}

cs_status cs_atomic_check(const char *path, cs_error *err)
{
    target_kind kind;
    char *target = NULL;
    cs_status st = atomic_target(path, &kind, &target, err);
    cs_free(target);
    if (st != CS_OK) return st;
    if (kind == TARGET_STREAM) /* opening a pipe's writing end and closing it would end the stream */
        return access(path, W_OK) == 0 ? CS_OK : cs_error_set(err, CS_ERR_IO, "%s: cannot write: %s", path, strerror(errno));
    cs_atomic_file *f = cs_atomic_open(path, err);
    if (!f) return err ? err->status : CS_ERR_IO;
    cs_atomic_abort(&f);
    return CS_OK;
}

/* The message of the first failed write (kept for every later call and the commit). */
static cs_status atomic_failed(const cs_atomic_file *f, cs_error *err)
{
    return cs_error_set(err, f->failed, "%s: write failed: %s", f->path,
                        f->failed_errno ? strerror(f->failed_errno) : "no progress");
}

cs_status cs_atomic_write(cs_atomic_file *f, const void *data, size_t n, cs_error *err)
{
    if (!f) return cs_error_set(err, CS_ERR_INVALID, "cs_atomic_write: no file");
    if (f->failed != CS_OK) return atomic_failed(f, err);
    const char *p = data;
    while (n > 0) {
        ssize_t w = write(f->fd, p, n);
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0) {
            f->failed = CS_ERR_IO;
            f->failed_errno = w < 0 ? errno : 0;
            return atomic_failed(f, err);
        }
        p += w;
        n -= (size_t)w;
    }
    return CS_OK;
}

cs_status cs_atomic_printf(cs_atomic_file *f, cs_error *err, const char *fmt, ...)
{
    char small[512];
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(small, sizeof small, fmt, ap);
    va_end(ap);
    if (n < 0) return cs_error_set(err, CS_ERR_INVALID, "cs_atomic_printf: bad format");
    if ((size_t)n < sizeof small) return cs_atomic_write(f, small, (size_t)n, err);
    char *big = cs_malloc((size_t)n + 1);
    if (!big) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    va_start(ap, fmt);
    vsnprintf(big, (size_t)n + 1, fmt, ap);
    va_end(ap);
    cs_status st = cs_atomic_write(f, big, (size_t)n, err);
    cs_free(big);
    return st;
}

void cs_atomic_abort(cs_atomic_file **f)
{
    if (!f || !*f) return;
    if ((*f)->fd >= 0) close((*f)->fd);
    if ((*f)->tmp) unlink((*f)->tmp);
    csi_atomic_unregister((*f)->slot);
    atomic_free(f);
}

cs_status cs_atomic_commit(cs_atomic_file **fp, cs_error *err)
{
    if (!fp || !*fp) return cs_error_set(err, CS_ERR_INVALID, "cs_atomic_commit: no file");
    cs_atomic_file *f = *fp;
    cs_status st = CS_OK;
    if (f->failed != CS_OK) {
        st = atomic_failed(f, err);
    } else if (!f->direct && fsync(f->fd) != 0) { /* a stream has nothing to sync (EINVAL on pipes) */
        st = cs_error_set(err, CS_ERR_IO, "%s: fsync failed: %s", f->path, strerror(errno));
    } else {
        int rc = close(f->fd);
        f->fd = -1;
        if (rc != 0) st = cs_error_set(err, CS_ERR_IO, "%s: close failed: %s", f->path, strerror(errno));
    }
    if (st == CS_OK && !f->direct) {
        sigset_t old;
        csi_atomic_block(&old);
        if (rename(f->tmp, f->target) != 0)
            st = cs_error_set(err, CS_ERR_IO, "%s: cannot replace the file: %s", f->path, strerror(errno));
        else
            csi_atomic_unregister(f->slot), f->slot = -1;
        csi_atomic_unblock(&old);
    }
    if (st != CS_OK) {
        cs_atomic_abort(fp);
        return st;
    }
    if (!f->direct) sync_parent_dir(f->dir);
    atomic_free(fp);
    return CS_OK;
}

const char *cs_atomic_path(const cs_atomic_file *f) { return f ? f->path : NULL; }

cs_status cs_write_file_atomic(const char *path, const void *data, size_t n, cs_error *err)
{
    cs_error scratch; /* err may be NULL: a failed creator below reports its status in it */
    if (!err) err = &scratch;
    cs_atomic_file *f = cs_atomic_open(path, err);
    if (!f) return err ? err->status : CS_ERR_IO;
    cs_status st = cs_atomic_write(f, data, n, err);
    if (st != CS_OK) {
        cs_atomic_abort(&f);
        return st;
    }
    return cs_atomic_commit(&f, err);
}

char *cs_read_file(const char *path, size_t *n_out, cs_error *err)
{
    FILE *fp = fopen(path, "rb");
    if (!fp) {
        cs_error_set(err, CS_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
        return NULL;
    }
    size_t cap = 4096, n = 0;
    char *buf = cs_malloc(cap);
    while (buf) {
        n += fread(buf + n, 1, cap - 1 - n, fp);
        if (n < cap - 1) break;
        char *grown = cs_realloc(buf, cap * 2);
        if (!grown) {
            cs_free(buf);
            buf = NULL;
            break;
        }
        buf = grown;
        cap *= 2;
    }
    int failed = ferror(fp);
    int saved = errno;
    fclose(fp);
    if (!buf) {
        cs_error_set(err, CS_ERR_NOMEM, "%s: out of memory", path);
        return NULL;
    }
    if (failed) {
        cs_free(buf);
        cs_error_set(err, CS_ERR_IO, "%s: read failed: %s", path, strerror(saved));
        return NULL;
    }
    buf[n] = '\0';
    if (n_out) *n_out = n;
    return buf;
}

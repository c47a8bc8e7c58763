/* Atomic file output: temporary file in the target's directory, fsync, rename
 * (see include/cshell/io.h). */
#include "cshell/io.h"

#include <errno.h>
#include <fcntl.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

struct cs_atomic_file {
    char *path;       /* target */
    char *tmp;        /* temporary file, same directory */
    int fd;           /* open descriptor of tmp, -1 once closed */
    cs_status failed; /* first write failure, CS_OK if none */
};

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

/* Directory part of path ("." when it has none), for the fsync after rename. */
static void sync_parent_dir(const char *path)
{
    const char *slash = strrchr(path, '/');
    char *dir = slash ? cs_strdup(path) : cs_strdup(".");
    if (!dir) return;
    if (slash) dir[slash == path ? 1 : (size_t)(slash - path)] = '\0';
    int fd = open(dir, O_RDONLY | O_DIRECTORY);
    if (fd >= 0) {
        (void)fsync(fd); /* best effort: the rename itself has already succeeded */
        close(fd);
    }
    cs_free(dir);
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
    cs_free((*f)->tmp);
    cs_free(*f);
    *f = NULL;
}

cs_atomic_file *cs_atomic_open(const char *path, cs_error *err)
{
    if (!path || !*path) {
        cs_error_set(err, CS_ERR_INVALID, "output path is empty");
        return NULL;
    }
    struct stat st;
    if (stat(path, &st) == 0 && S_ISDIR(st.st_mode)) { /* would only fail at the rename */
        cs_error_set(err, CS_ERR_IO, "%s: is a directory", path);
        return NULL;
    }
    cs_atomic_file *f = cs_calloc(1, sizeof *f);
    if (f) {
        f->path = cs_strdup(path);
        f->tmp = atomic_temp_name(path);
    }
    if (!f || !f->path || !f->tmp) {
        atomic_free(&f);
        cs_error_set(err, CS_ERR_NOMEM, "%s: out of memory", path);
        return NULL;
    }
    f->fd = mkstemp(f->tmp);
    if (f->fd < 0) {
        cs_error_set(err, CS_ERR_IO, "%s: cannot create a file in its directory: %s", path,
                     strerror(errno));
        atomic_free(&f);
        return NULL;
    }
    atomic_set_mode(f->fd, path);
    f->failed = CS_OK;
    return f;
}

cs_status cs_atomic_write(cs_atomic_file *f, const void *data, size_t n, cs_error *err)
{
    if (!f) return cs_error_set(err, CS_ERR_INVALID, "cs_atomic_write: no file");
    if (f->failed != CS_OK)
        return cs_error_set(err, f->failed, "%s: an earlier write failed", f->path);
    const char *p = data;
    while (n > 0) {
        ssize_t w = write(f->fd, p, n);
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0) {
            f->failed = CS_ERR_IO;
            return cs_error_set(err, CS_ERR_IO, "%s: write failed: %s", f->path,
                                w < 0 ? strerror(errno) : "no progress");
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
    unlink((*f)->tmp);
    atomic_free(f);
}

cs_status cs_atomic_commit(cs_atomic_file **fp, cs_error *err)
{
    if (!fp || !*fp) return cs_error_set(err, CS_ERR_INVALID, "cs_atomic_commit: no file");
    cs_atomic_file *f = *fp;
    cs_status st = CS_OK;
    if (f->failed != CS_OK) {
        st = cs_error_set(err, f->failed, "%s: an earlier write failed", f->path);
    } else if (fsync(f->fd) != 0) {
        st = cs_error_set(err, CS_ERR_IO, "%s: fsync failed: %s", f->path, strerror(errno));
    } else {
        int rc = close(f->fd);
        f->fd = -1;
        if (rc != 0)
            st = cs_error_set(err, CS_ERR_IO, "%s: close failed: %s", f->path, strerror(errno));
        else if (rename(f->tmp, f->path) != 0)
            st = cs_error_set(err, CS_ERR_IO, "%s: cannot replace the file: %s", f->path,
                              strerror(errno));
    }
    if (st != CS_OK) {
        cs_atomic_abort(fp);
        return st;
    }
    sync_parent_dir(f->path);
    atomic_free(fp);
    return CS_OK;
}

const char *cs_atomic_path(const cs_atomic_file *f) { return f ? f->path : NULL; }

cs_status cs_write_file_atomic(const char *path, const void *data, size_t n, cs_error *err)
{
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

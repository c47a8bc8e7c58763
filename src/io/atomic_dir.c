/* A directory of outputs replaced as a whole: built in a hidden staging directory beside it,
 * then swapped into place (see include/cshell/io.h). */
#define _GNU_SOURCE /* renameat2 and RENAME_EXCHANGE (glibc >= 2.28) */
#include "cshell/io.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

#include "io/atomic_internal.h"

enum { DIR_MAX_NAMES = 32 };

struct cs_atomic_dir {
    char *path;    /* the target as given (for messages) */
    char *target;  /* its resolved path */
    char *parent;  /* resolved parent directory */
    char *stage;   /* the staging directory */
    int nnames;
    const char *names[DIR_MAX_NAMES];
    char *files[DIR_MAX_NAMES]; /* stage/name */
    int slots[DIR_MAX_NAMES + 1]; /* cleanup slots: the files, then the directory */
    mode_t mode;
};

/* Staging directories are ".<base>.tmp-<pid>-XXXXXX" in the parent: hidden, on the same file
 * system as the target (so that the swap is a rename), and marked with the process that owns
 * them, so that the next run can tell one a killed process left behind. */
static char *stage_prefix(const char *parent, const char *base)
{
    size_t n = strlen(parent) + strlen(base) + 48;
    char *p = cs_malloc(n);
    if (p) snprintf(p, n, "%s/.%s.tmp-", parent, base);
    return p;
}

/* An entry of the set: one of names, or a temporary file of one (".<name>.tmp-..."). */
static bool in_set(const char *entry, const char *const *names, int n)
{
    for (int k = 0; k < n; ++k) {
        size_t m = strlen(names[k]);
        if (strcmp(entry, names[k]) == 0) return true;
        if (entry[0] == '.' && strncmp(entry + 1, names[k], m) == 0 && strncmp(entry + 1 + m, ".tmp-", 5) == 0)
            return true;
    }
    return false;
}

/* The first subdirectory of dir that is not in the set (copied into other), or false if none:
 * other files are kept across the swap (hard-linked), subdirectories could not be. */
static bool foreign_dir(const char *dir, const char *const *names, int n, char *other, size_t size)
{
    other[0] = '\0';
    DIR *d = opendir(dir);
    if (!d) return false;
    struct dirent *e;
    char path[PATH_MAX];
    struct stat st;
    while ((e = readdir(d)))
        if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..") && !in_set(e->d_name, names, n) &&
            snprintf(path, sizeof path, "%s/%s", dir, e->d_name) < (int)sizeof path && lstat(path, &st) == 0 &&
            S_ISDIR(st.st_mode)) {
            snprintf(other, size, "%s", e->d_name);
            break;
        }
    closedir(d);
    return other[0] != '\0';
}

/* Remove the set's entries and the entries named in kept (nkept) from dir, then dir itself
 * (which stays if anything else is in it). */
static void remove_set(const char *dir, const char *const *names, int n, char *const *kept, int nkept)
{
    DIR *d = opendir(dir);
    if (d) {
        char path[PATH_MAX];
        struct dirent *e;
        while ((e = readdir(d))) {
            bool ours = in_set(e->d_name, names, n);
            for (int k = 0; k < nkept && !ours; ++k) ours = strcmp(e->d_name, kept[k]) == 0;
            if (ours && snprintf(path, sizeof path, "%s/%s", dir, e->d_name) < (int)sizeof path) (void)unlink(path);
        }
        closedir(d);
    }
    (void)rmdir(dir);
}

/* Remove the staging directories of base in parent whose process is gone (killed by SIGKILL,
 * or the machine stopped): their name carries the owner's pid. */
static void remove_stale(const char *parent, const char *base, const char *const *names, int n)
{
    char prefix[NAME_MAX + 16];
    snprintf(prefix, sizeof prefix, ".%s.tmp-", base);
    size_t m = strlen(prefix);
    DIR *d = opendir(parent);
    if (!d) return;
    struct dirent *e;
    char path[PATH_MAX];
    while ((e = readdir(d))) {
        if (strncmp(e->d_name, prefix, m) != 0) continue;
        char *end = NULL;
        long pid = strtol(e->d_name + m, &end, 10);
        if (end == e->d_name + m || *end != '-' || pid <= 0) continue;
        if (pid == (long)getpid() || kill((pid_t)pid, 0) == 0 || errno != ESRCH) continue;
        struct stat st;
        if (snprintf(path, sizeof path, "%s/%s", parent, e->d_name) >= (int)sizeof path) continue;
        if (lstat(path, &st) == 0 && S_ISDIR(st.st_mode)) remove_set(path, names, n, NULL, 0);
    }
    closedir(d);
}

static void dir_free(cs_atomic_dir **dp)
{
    cs_atomic_dir *d = *dp;
    for (int k = 0; k < d->nnames; ++k) cs_free(d->files[k]);
    cs_free(d->path), cs_free(d->target), cs_free(d->parent), cs_free(d->stage);
    cs_free(d);
    *dp = NULL;
}

static void dir_unregister(cs_atomic_dir *d)
{
    for (int k = 0; k <= d->nnames; ++k) csi_atomic_unregister(d->slots[k]), d->slots[k] = -1;
}

/* Resolve the target: its parent directory (must exist) and its name; *exists whether it does. */
static cs_status dir_resolve(cs_atomic_dir *d, bool *exists, cs_error *err)
{
    size_t n = strlen(d->path);
    char *given = cs_strdup(d->path);
    if (!given) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    while (n > 1 && given[n - 1] == '/') given[--n] = '\0';
    struct stat st;
    char real[PATH_MAX];
    cs_status status = CS_OK;
    *exists = stat(given, &st) == 0;
    if (*exists && !S_ISDIR(st.st_mode)) {
        status = cs_error_set(err, CS_ERR_IO, "%s: not a directory", d->path);
    } else if (*exists) {
        if (!realpath(given, real)) {
            status = cs_error_set(err, CS_ERR_IO, "%s: %s", d->path, strerror(errno));
        } else if (strcmp(real, "/") == 0) {
            status = cs_error_set(err, CS_ERR_IO, "%s: cannot replace the root directory", d->path);
        } else {
            char *slash = strrchr(real, '/');
            d->target = cs_strdup(real);
            *slash = '\0';
            d->parent = cs_strdup(slash == real ? "/" : real);
        }
        d->mode = st.st_mode & 07777;
    } else {
        char *slash = strrchr(given, '/');
        const char *base = slash ? slash + 1 : given;
        if (slash) *slash = '\0';
        const char *par = slash ? (slash == given ? "/" : given) : ".";
        if (!realpath(par, real)) {
            status = cs_error_set(err, CS_ERR_IO, "%s: cannot create the output directory: %s", d->path,
                                  strerror(errno));
        } else if (!*base || strcmp(base, ".") == 0 || strcmp(base, "..") == 0) {
            status = cs_error_set(err, CS_ERR_IO, "%s: cannot create the output directory", d->path);
        } else {
            size_t m = strlen(real) + strlen(base) + 2;
            d->parent = cs_strdup(real);
            d->target = cs_malloc(m);
            if (d->target) snprintf(d->target, m, "%s/%s", strcmp(real, "/") ? real : "", base);
        }
        mode_t mask = umask(022);
        umask(mask);
        d->mode = 0777 & ~mask;
    }
    cs_free(given);
    if (status == CS_OK && (!d->target || !d->parent)) status = cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    return status;
}

cs_atomic_dir *cs_atomic_dir_open(const char *path, const char *const *names, cs_error *err)
{
    if (!path || !*path) {
        cs_error_set(err, CS_ERR_INVALID, "output directory path is empty");
        return NULL;
    }
    cs_atomic_dir *d = cs_calloc(1, sizeof *d);
    if (!d || !(d->path = cs_strdup(path))) {
        cs_free(d);
        cs_error_set(err, CS_ERR_NOMEM, "out of memory");
        return NULL;
    }
    for (int k = 0; k <= DIR_MAX_NAMES; ++k) d->slots[k] = -1;
    while (names && names[d->nnames] && d->nnames < DIR_MAX_NAMES) d->names[d->nnames] = names[d->nnames], ++d->nnames;
    bool exists = false;
    cs_status st = dir_resolve(d, &exists, err);
    char other[NAME_MAX + 1];
    if (st == CS_OK && exists && foreign_dir(d->target, d->names, d->nnames, other, sizeof other))
        st = cs_error_set(err, CS_ERR_IO, "%s: holds the directory '%s': the outputs replace the directory as a whole "
                          "and can keep only files in it (choose another directory)", path, other);
    const char *base = st == CS_OK ? strrchr(d->target, '/') + 1 : NULL;
    if (st == CS_OK) {
        remove_stale(d->parent, base, d->names, d->nnames);
        char *prefix = stage_prefix(d->parent, base);
        size_t n = prefix ? strlen(prefix) + 32 : 0;
        d->stage = prefix ? cs_malloc(n) : NULL;
        if (d->stage) snprintf(d->stage, n, "%s%ld-XXXXXX", prefix, (long)getpid());
        cs_free(prefix);
        if (!d->stage) st = cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    }
    for (int k = 0; k < d->nnames && st == CS_OK; ++k) {
        size_t n = strlen(d->stage) + strlen(d->names[k]) + 2;
        if (!(d->files[k] = cs_malloc(n))) st = cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    }
    if (st == CS_OK) {
        sigset_t old;
        csi_atomic_block(&old);
        if (!mkdtemp(d->stage)) {
            st = cs_error_set(err, CS_ERR_IO, "%s: cannot create a directory beside it: %s", path, strerror(errno));
        } else {
            d->slots[d->nnames] = csi_atomic_register(d->stage, true);
            for (int k = 0; k < d->nnames; ++k) {
                snprintf(d->files[k], strlen(d->stage) + strlen(d->names[k]) + 2, "%s/%s", d->stage, d->names[k]);
                d->slots[k] = csi_atomic_register(d->files[k], false);
            }
        }
        csi_atomic_unblock(&old);
        if (st == CS_OK) (void)chmod(d->stage, d->mode);
    }
    if (st != CS_OK) {
        for (int k = 0; k < d->nnames; ++k) cs_free(d->files[k]), d->files[k] = NULL;
        dir_free(&d);
        return NULL;
    }
    return d;
}

cs_status cs_atomic_dir_check(const char *path, cs_error *err)
{
    /* no names: every subdirectory is foreign, whichever files the outputs turn out to be */
    static const char *const none[] = {NULL};
    cs_atomic_dir *d = cs_atomic_dir_open(path, none, err);
    if (!d) return err ? err->status : CS_ERR_IO;
    cs_atomic_dir_abort(&d);
    return CS_OK;
}

const char *cs_atomic_dir_file(const cs_atomic_dir *d, int k)
{
    CS_ASSERT(d && k >= 0 && k < d->nnames);
    return d->files[k];
}

void cs_atomic_dir_abort(cs_atomic_dir **dp)
{
    if (!dp || !*dp) return;
    cs_atomic_dir *d = *dp;
    remove_set(d->stage, d->names, d->nnames, NULL, 0);
    dir_unregister(d);
    dir_free(dp);
}

/* Swap stage and target (both exist): atomically where the system exchanges names, else by
 * moving the target aside first (a reader may then briefly find no directory, never a mix).
 * On success the old set is at *old (to remove). */
static cs_status dir_swap(cs_atomic_dir *d, char **old, cs_error *err)
{
#ifdef RENAME_EXCHANGE
    if (renameat2(AT_FDCWD, d->stage, AT_FDCWD, d->target, RENAME_EXCHANGE) == 0) {
        *old = cs_strdup(d->stage);
        return *old ? CS_OK : cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    }
    if (errno != EINVAL && errno != ENOSYS && errno != ENOTSUP && errno != EOPNOTSUPP)
        return cs_error_set(err, CS_ERR_IO, "%s: cannot replace the directory: %s", d->path, strerror(errno));
#endif
    const char *base = strrchr(d->target, '/') + 1;
    char *prefix = stage_prefix(d->parent, base);
    size_t n = prefix ? strlen(prefix) + 32 : 0;
    char *aside = prefix ? cs_malloc(n) : NULL;
    if (aside) snprintf(aside, n, "%s%ld-XXXXXX", prefix, (long)getpid());
    cs_free(prefix);
    if (!aside) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    cs_status st = CS_OK;
    if (!mkdtemp(aside) || rename(d->target, aside) != 0) { /* a directory may replace an empty one */
        st = cs_error_set(err, CS_ERR_IO, "%s: cannot move the old directory aside: %s", d->path, strerror(errno));
        (void)rmdir(aside);
    } else if (rename(d->stage, d->target) != 0) {
        st = cs_error_set(err, CS_ERR_IO, "%s: cannot replace the directory: %s", d->path, strerror(errno));
        (void)rename(aside, d->target);
    }
    if (st == CS_OK) *old = aside;
    else cs_free(aside);
    return st;
}

/* Hard-link into the staging directory every entry of the target that is not in the set (a log
 * the user keeps there, say), so that the new directory keeps it; *kept gets their names. */
static cs_status keep_others(cs_atomic_dir *d, char ***kept, int *nkept, cs_error *err)
{
    DIR *dir = opendir(d->target);
    if (!dir) return cs_error_set(err, CS_ERR_IO, "%s: cannot read the directory: %s", d->path, strerror(errno));
    cs_status st = CS_OK;
    int cap = 0;
    struct dirent *e;
    char from[PATH_MAX], to[PATH_MAX];
    while (st == CS_OK && (e = readdir(dir))) {
        if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..") || in_set(e->d_name, d->names, d->nnames)) continue;
        if (snprintf(from, sizeof from, "%s/%s", d->target, e->d_name) >= (int)sizeof from ||
            snprintf(to, sizeof to, "%s/%s", d->stage, e->d_name) >= (int)sizeof to) {
            st = cs_error_set(err, CS_ERR_IO, "%s/%s: path too long", d->path, e->d_name);
        } else if (*nkept == cap) {
            char **grown = cs_realloc(*kept, sizeof(char *) * (size_t)(cap = cap ? 2 * cap : 8));
            if (grown) *kept = grown;
            else st = cs_error_set(err, CS_ERR_NOMEM, "out of memory");
        }
        if (st == CS_OK && linkat(AT_FDCWD, from, AT_FDCWD, to, 0) != 0)
            st = cs_error_set(err, CS_ERR_IO, "%s: cannot keep '%s' in the new directory: %s", d->path, e->d_name,
                              strerror(errno));
        if (st == CS_OK && !((*kept)[*nkept] = cs_strdup(e->d_name))) st = cs_error_set(err, CS_ERR_NOMEM, "out of memory");
        if (st == CS_OK) ++*nkept;
        else (void)unlink(to);
    }
    closedir(dir);
    return st;
}

cs_status cs_atomic_dir_commit(cs_atomic_dir **dp, cs_error *err)
{
    if (!dp || !*dp) return cs_error_set(err, CS_ERR_INVALID, "cs_atomic_dir_commit: no directory");
    cs_atomic_dir *d = *dp;
    cs_status st = CS_OK;
    char *old = NULL, **kept = NULL;
    int nkept = 0;
    sigset_t mask;
    csi_atomic_block(&mask);
    if (rename(d->stage, d->target) != 0) {
        if (errno == EEXIST || errno == ENOTEMPTY || errno == EISDIR) {
            st = keep_others(d, &kept, &nkept, err);
            if (st == CS_OK) st = dir_swap(d, &old, err);
        } else {
            st = cs_error_set(err, CS_ERR_IO, "%s: cannot create the directory: %s", d->path, strerror(errno));
        }
    }
    if (st != CS_OK) /* the links made so far go with the staging directory */
        remove_set(d->stage, NULL, 0, kept, nkept);
    if (st == CS_OK) {
        if (old) remove_set(old, d->names, d->nnames, kept, nkept);
        dir_unregister(d);
        int fd = open(d->parent, O_RDONLY | O_DIRECTORY);
        if (fd >= 0) (void)fsync(fd), close(fd); /* best effort: the swap has succeeded */
    }
    csi_atomic_unblock(&mask);
    cs_free(old);
    for (int k = 0; k < nkept; ++k) cs_free(kept[k]);
    cs_free(kept);
    if (st != CS_OK) {
        cs_atomic_dir_abort(dp);
        return st;
    }
    dir_free(dp);
    return CS_OK;
}

/* Tests of the atomic writer's guarantees beyond plain files (include/cshell/io.h): targets that
 * are not regular files, the errno of the first failed write, the directory of outputs replaced
 * as a whole, and the removal of temporaries when a signal kills the process. */
#define _XOPEN_SOURCE 700 /* mknod */
#include "test_util.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include "cshell/cshell.h"

/* A fresh directory under TMPDIR for one test (path into dir). */
static void fresh_dir(const char *name, char *dir, size_t size)
{
    const char *t = getenv("TMPDIR");
    snprintf(dir, size, "%s/cshell_atomic_%s.XXXXXX", t && *t ? t : "/tmp", name);
    assert_non_null(mkdtemp(dir));
}

/* Entries of dir (not . and ..) whose name contains part. */
static int count_in(const char *dir, const char *part)
{
    DIR *d = opendir(dir);
    int n = 0;
    struct dirent *e;
    while (d && (e = readdir(d)))
        if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..") && strstr(e->d_name, part)) ++n;
    if (d) closedir(d);
    return n;
}

/* Remove dir and the plain files and directories (one level) in it. */
static void remove_tree(const char *dir)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    char p[1024];
    while (d && (e = readdir(d))) {
        if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..")) continue;
        snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
        if (unlink(p) != 0) remove_tree(p);
    }
    if (d) closedir(d);
    rmdir(dir);
}

static char *slurp(const char *path)
{
    cs_error err;
    char *t = cs_read_file(path, NULL, &err);
    if (!t) fail_msg("%s", err.message);
    return t;
}

static mode_t kind_of(const char *path)
{
    struct stat st;
    assert_int_equal(lstat(path, &st), 0);
    return st.st_mode & S_IFMT;
}

/* Streams are written in place; other special files are refused and stay what they were. */
static void atomic_special_targets(void **state)
{
    (void)state;
    char dir[256], p[320];
    fresh_dir("special", dir, sizeof dir);
    cs_error err;
    cs_error_clear(&err);
    /* /dev/null: written in place, still the device */
    assert_int_equal(cs_write_file_atomic("/dev/null", "abc", 3, &err), CS_OK);
    assert_int_equal(kind_of("/dev/null"), S_IFCHR);
    /* a FIFO without a reader fails at once (not a hang) and stays a FIFO; with a reader the
     * bytes go through it */
    snprintf(p, sizeof p, "%s/fifo", dir);
    assert_int_equal(mkfifo(p, 0600), 0);
    assert_int_equal(cs_atomic_check(p, &err), CS_OK); /* checking does not open it */
    assert_int_equal(cs_write_file_atomic(p, "abc", 3, &err), CS_ERR_IO);
    assert_non_null(strstr(err.message, "a FIFO that no process reads"));
    int rd = open(p, O_RDONLY | O_NONBLOCK);
    assert_true(rd >= 0);
    assert_int_equal(cs_write_file_atomic(p, "abc", 3, &err), CS_OK);
    char buf[8] = {0};
    assert_int_equal(read(rd, buf, sizeof buf), 3);
    assert_string_equal(buf, "abc");
    close(rd);
    assert_int_equal(kind_of(p), S_IFIFO);
    /* a socket is refused */
    snprintf(p, sizeof p, "%s/sock", dir);
    int sd = socket(AF_UNIX, SOCK_STREAM, 0);
    struct sockaddr_un sa = {.sun_family = AF_UNIX};
    assert_true(strlen(p) < sizeof sa.sun_path);
    memcpy(sa.sun_path, p, strlen(p) + 1);
    assert_int_equal(bind(sd, (struct sockaddr *)&sa, sizeof sa), 0);
    assert_int_equal(cs_write_file_atomic(p, "abc", 3, &err), CS_ERR_IO);
    assert_non_null(strstr(err.message, "sock: is a socket, not a regular file: refusing to replace it"));
    assert_int_equal(kind_of(p), S_IFSOCK);
    close(sd);
    /* device nodes of our own (as root): a character device is written in place, a block device
     * refused; neither is replaced by a regular file */
    snprintf(p, sizeof p, "%s/null", dir);
    if (geteuid() == 0 && mknod(p, S_IFCHR | 0666, makedev(1, 3)) == 0) {
        assert_int_equal(cs_write_file_atomic(p, "abc", 3, &err), CS_OK);
        assert_int_equal(kind_of(p), S_IFCHR);
        snprintf(p, sizeof p, "%s/block", dir);
        assert_int_equal(mknod(p, S_IFBLK | 0600, makedev(7, 200)), 0);
        assert_int_equal(cs_write_file_atomic(p, "abc", 3, &err), CS_ERR_IO);
        assert_non_null(strstr(err.message, "is a block device"));
        assert_int_equal(kind_of(p), S_IFBLK);
    } else {
        print_message("    (device nodes of our own skipped: not root, or no mknod here)\n");
    }
    /* a symbolic link stays a link; the file it names is replaced */
    char file[320];
    snprintf(file, sizeof file, "%s/file.txt", dir);
    snprintf(p, sizeof p, "%s/link.txt", dir);
    assert_int_equal(cs_write_file_atomic(file, "old", 3, &err), CS_OK);
    assert_int_equal(symlink("file.txt", p), 0);
    assert_int_equal(cs_write_file_atomic(p, "new", 3, &err), CS_OK);
    assert_int_equal(kind_of(p), S_IFLNK);
    char *t = slurp(file);
    assert_string_equal(t, "new");
    cs_free(t);
    assert_int_equal(count_in(dir, ".tmp-"), 0);
    remove_tree(dir);
}

/* A full device: the first failed write's errno is in every later message and in the commit. */
static void atomic_full_device_keeps_errno(void **state)
{
    (void)state;
    cs_error err;
    cs_error_clear(&err);
    assert_int_equal(cs_write_file_atomic("/dev/full", "abc", 3, &err), CS_ERR_IO);
    assert_string_equal(err.message, "/dev/full: write failed: No space left on device");
    cs_atomic_file *f = cs_atomic_open("/dev/full", &err);
    assert_non_null(f);
    assert_int_equal(cs_atomic_printf(f, &err, "%d\n", 1), CS_ERR_IO);
    cs_error_clear(&err);
    assert_int_equal(cs_atomic_printf(f, &err, "%d\n", 2), CS_ERR_IO);
    assert_string_equal(err.message, "/dev/full: write failed: No space left on device");
    cs_error_clear(&err);
    assert_int_equal(cs_atomic_commit(&f, &err), CS_ERR_IO);
    assert_null(f);
    assert_string_equal(err.message, "/dev/full: write failed: No space left on device");
}

static void write_set(cs_atomic_dir *d, const char *tag)
{
    cs_error err;
    for (int k = 0; k < 2; ++k) assert_int_equal(cs_write_file_atomic(cs_atomic_dir_file(d, k), tag, strlen(tag), &err), CS_OK);
}

static void expect_set(const char *out, const char *tag)
{
    char p[320];
    const char *names[] = {"a.txt", "b.txt"};
    for (int k = 0; k < 2; ++k) {
        snprintf(p, sizeof p, "%s/%s", out, names[k]);
        char *t = slurp(p);
        assert_string_equal(t, tag);
        cs_free(t);
    }
}

/* The directory of outputs: created, replaced as a whole, kept on abort, foreign files refused,
 * staging directories of dead processes removed. */
static void atomic_directory_set(void **state)
{
    (void)state;
    static const char *const names[] = {"a.txt", "b.txt", NULL};
    char dir[256], out[320], p[400];
    fresh_dir("dirset", dir, sizeof dir);
    snprintf(out, sizeof out, "%s/out", dir);
    cs_error err;
    cs_error_clear(&err);
    cs_atomic_dir *d = cs_atomic_dir_open(out, names, &err);
    assert_non_null(d);
    assert_int_equal(count_in(dir, ".out.tmp-"), 1);
    write_set(d, "one");
    assert_int_equal(access(out, F_OK), -1); /* nothing at the target until the commit */
    assert_int_equal(cs_atomic_dir_commit(&d, &err), CS_OK);
    assert_null(d);
    expect_set(out, "one");
    /* replaced as a whole (the old set leaves no trace) */
    d = cs_atomic_dir_open(out, names, &err);
    write_set(d, "two");
    expect_set(out, "one");
    assert_int_equal(cs_atomic_dir_commit(&d, &err), CS_OK);
    expect_set(out, "two");
    assert_int_equal(count_in(dir, ".tmp-"), 0);
    /* abort: the old set stays, the staging directory goes */
    d = cs_atomic_dir_open(out, names, &err);
    write_set(d, "three");
    cs_atomic_dir_abort(&d);
    assert_null(d);
    expect_set(out, "two");
    assert_int_equal(count_in(dir, ".tmp-"), 0);
    /* a file that is not one of the outputs is kept in the new directory (the same file: a log
     * still open for writing goes on into it) */
    snprintf(p, sizeof p, "%s/notes.txt", out);
    assert_int_equal(cs_write_file_atomic(p, "mine", 4, &err), CS_OK);
    int log = open(p, O_WRONLY | O_APPEND);
    assert_true(log >= 0);
    d = cs_atomic_dir_open(out, names, &err);
    assert_non_null(d);
    write_set(d, "four");
    assert_int_equal(cs_atomic_dir_commit(&d, &err), CS_OK);
    expect_set(out, "four");
    assert_int_equal(write(log, "+", 1), 1);
    close(log);
    char *t = slurp(p);
    assert_string_equal(t, "mine+");
    cs_free(t);
    assert_int_equal(count_in(dir, ".tmp-"), 0);
    assert_int_equal(count_in(out, ""), 3);
    unlink(p);
    /* a subdirectory could not be kept: refused before anything is written */
    snprintf(p, sizeof p, "%s/sub", out);
    assert_int_equal(mkdir(p, 0700), 0);
    assert_null(cs_atomic_dir_open(out, names, &err));
    assert_int_equal(err.status, CS_ERR_IO);
    assert_non_null(strstr(err.message, "holds the directory 'sub'"));
    assert_int_equal(count_in(dir, ".tmp-"), 0);
    rmdir(p);
    /* a regular file, a missing parent */
    snprintf(p, sizeof p, "%s/out/a.txt", dir);
    assert_null(cs_atomic_dir_open(p, names, &err));
    assert_non_null(strstr(err.message, "a.txt: not a directory"));
    snprintf(p, sizeof p, "%s/no/such", dir);
    assert_null(cs_atomic_dir_open(p, names, &err));
    assert_non_null(strstr(err.message, "cannot create the output directory: No such file or directory"));
    /* the staging directory of a process that is gone is removed by the next open */
    pid_t child = fork();
    if (child == 0) _exit(0);
    assert_int_equal(waitpid(child, NULL, 0), child);
    snprintf(p, sizeof p, "%s/.out.tmp-%ld-abcdef", dir, (long)child);
    assert_int_equal(mkdir(p, 0700), 0);
    snprintf(p, sizeof p, "%s/.out.tmp-%ld-abcdef/a.txt", dir, (long)child);
    assert_int_equal(cs_write_file_atomic(p, "stale", 5, &err), CS_OK);
    d = cs_atomic_dir_open(out, names, &err);
    assert_non_null(d);
    assert_int_equal(count_in(dir, ".out.tmp-"), 1); /* only the new one */
    cs_atomic_dir_abort(&d);
    assert_int_equal(count_in(dir, ".tmp-"), 0);
    remove_tree(out);
    remove_tree(dir);
}

/* The check before a long computation: what cs_atomic_dir_open refuses it refuses with the same
 * message, any subdirectory whatever the names, and it leaves the target and its parent as they were. */
static void atomic_directory_check(void **state)
{
    (void)state;
    static const char *const names[] = {"a.txt", NULL};
    char dir[256], out[320], p[400];
    fresh_dir("dircheck", dir, sizeof dir);
    snprintf(out, sizeof out, "%s/out", dir);
    cs_error err, open_err;
    cs_error_clear(&err);
    assert_int_equal(cs_atomic_dir_check(out, &err), CS_OK); /* missing, its parent there */
    assert_int_equal(access(out, F_OK), -1);
    assert_int_equal(count_in(dir, ""), 0);
    assert_int_equal(mkdir(out, 0700), 0);
    snprintf(p, sizeof p, "%s/notes.txt", out);
    assert_int_equal(cs_write_file_atomic(p, "mine", 4, &err), CS_OK);
    assert_int_equal(cs_atomic_dir_check(out, &err), CS_OK); /* files are kept: fine */
    /* a subdirectory named as an output: cs_atomic_dir_open takes it for that output, the check
     * (which cannot know the names) refuses it */
    snprintf(p, sizeof p, "%s/a.txt", out);
    assert_int_equal(mkdir(p, 0700), 0);
    cs_atomic_dir *d = cs_atomic_dir_open(out, names, &err);
    assert_non_null(d);
    cs_atomic_dir_abort(&d);
    assert_int_equal(cs_atomic_dir_check(out, &err), CS_ERR_IO);
    assert_non_null(strstr(err.message, "holds the directory 'a.txt'"));
    rmdir(p);
    const char *bad[3] = {"%s/out/notes.txt", "%s/no/such", "%s/out/notes.txt/x"};
    for (int k = 0; k < 3; ++k) {
        snprintf(p, sizeof p, bad[k], dir);
        assert_null(cs_atomic_dir_open(p, names, &open_err));
        assert_int_equal(cs_atomic_dir_check(p, &err), CS_ERR_IO);
        assert_string_equal(err.message, open_err.message);
    }
    assert_int_equal(cs_atomic_dir_check("", &err), CS_ERR_INVALID);
    assert_int_equal(count_in(dir, ""), 1); /* out, no staging directory */
    assert_int_equal(count_in(out, ""), 1);
    remove_tree(out);
    remove_tree(dir);
}

/* A process killed by SIGTERM with a temporary file and a staging directory (holding a finished
 * file) in progress leaves neither, and dies of the signal. */
static void atomic_signal_removes_temporaries(void **state)
{
    (void)state;
    static const char *const names[] = {"a.txt", "b.txt", NULL};
    char dir[256], out[320], file[320];
    fresh_dir("signal", dir, sizeof dir);
    snprintf(out, sizeof out, "%s/out", dir);
    snprintf(file, sizeof file, "%s/result.txt", dir);
    for (int sig = 0; sig < 2; ++sig) {
        int signo = sig ? SIGINT : SIGTERM;
        pid_t child = fork();
        assert_true(child >= 0);
        if (child == 0) {
            signal(signo, SIG_DFL);
            cs_error err;
            if (cs_atomic_handle_signals(&err) != CS_OK) _exit(10);
            cs_atomic_file *f = cs_atomic_open(file, &err);
            cs_atomic_dir *d = cs_atomic_dir_open(out, names, &err);
            if (!f || !d || cs_atomic_write(f, "x", 1, &err) != CS_OK) _exit(11);
            if (cs_write_file_atomic(cs_atomic_dir_file(d, 0), "a", 1, &err) != CS_OK) _exit(12);
            if (count_in(dir, ".tmp-") != 2) _exit(13);
            raise(signo);
            _exit(14); /* not reached: the handler re-raises with the default action */
        }
        int status = 0;
        assert_int_equal(waitpid(child, &status, 0), child);
        if (!WIFSIGNALED(status)) fail_msg("child exited with %d instead of dying of signal %d", WEXITSTATUS(status), signo);
        assert_int_equal(WTERMSIG(status), signo);
        assert_int_equal(count_in(dir, ""), 0); /* no temporary, no staging directory, no output */
    }
    remove_tree(dir);
}

int test_atomic_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(atomic_special_targets),
        cmocka_unit_test(atomic_full_device_keeps_errno),
        cmocka_unit_test(atomic_directory_set),
        cmocka_unit_test(atomic_directory_check),
        cmocka_unit_test(atomic_signal_removes_temporaries),
    };
    return cmocka_run_group_tests_name("atomic", tests, NULL, NULL);
}

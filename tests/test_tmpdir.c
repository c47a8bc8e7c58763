/* The temporary directory of a test group (see tests/test_tmpdir.h). */
#include "test_tmpdir.h"

#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static char tmpdir[64];

int test_tmpdir_setup(void **state)
{
    (void)state;
    strcpy(tmpdir, "/tmp/cshell_test_XXXXXX");
    return mkdtemp(tmpdir) ? 0 : -1;
}

int test_tmpdir_teardown(void **state)
{
    (void)state;
    DIR *d = opendir(tmpdir);
    if (!d) return 0;
    struct dirent *e;
    char path[512];
    while ((e = readdir(d)))
        if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..")) {
            snprintf(path, sizeof path, "%s/%s", tmpdir, e->d_name);
            if (remove(path) != 0) rmdir(path);
        }
    closedir(d);
    rmdir(tmpdir);
    return 0;
}

int test_tmpdir_count(const char *part)
{
    DIR *d = opendir(tmpdir);
    int n = 0;
    struct dirent *e;
    while (d && (e = readdir(d)))
        if (strstr(e->d_name, part)) ++n;
    if (d) closedir(d);
    return n;
}

void test_tmpdir_path(const char *name, char *out, size_t size)
{
    snprintf(out, size, "%s/%s", tmpdir, name);
}

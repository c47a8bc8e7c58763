/* A temporary directory for the files a test group writes: made by the group setup, removed with
 * what is in it by the group teardown. */
#ifndef CS_TEST_TMPDIR_H
#define CS_TEST_TMPDIR_H

#include <stddef.h>

/* cmocka group setup: a fresh directory under /tmp (0, or -1 when it cannot be made). */
int test_tmpdir_setup(void **state);
/* cmocka group teardown: remove the directory, its files and its empty subdirectories. */
int test_tmpdir_teardown(void **state);
/* Entries of the directory whose name contains part. */
int test_tmpdir_count(const char *part);
/* The path of name in the directory. */
void test_tmpdir_path(const char *name, char *out, size_t size);

#endif

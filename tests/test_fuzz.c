/* Replays every input the fuzzers ever found a defect with (fuzz/regressions/<reader>/, run
 * from the repository root) through the same harness that found it (fuzz/fuzz_<reader>.c):
 * the reader must return, with a result or a clean error, and the harness aborts otherwise. */
#include <dirent.h>
#include <string.h>

#include "../fuzz/fuzz.h"
#include "cshell/io.h"
#include "test_util.h"

typedef int (*harness_fn)(const uint8_t *data, size_t size);

/* Replay the files of fuzz/regressions/<reader>/ through fn; returns how many. */
static int replay(const char *reader, harness_fn fn)
{
    char dir[256];
    snprintf(dir, sizeof dir, "fuzz/regressions/%s", reader);
    DIR *d = opendir(dir);
    if (!d) return 0;
    int count = 0;
    for (struct dirent *e; (e = readdir(d));) {
        if (e->d_name[0] == '.') continue;
        char path[512];
        snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
        size_t n = 0;
        cs_error err;
        char *data = cs_read_file(path, &n, &err);
        if (!data) fail_msg("%s: %s", path, err.message);
        double t0 = cs_clock_seconds();
        fn((const uint8_t *)data, n);
        printf("    %-60s %zu bytes, %.2f s\n", path, n, cs_clock_seconds() - t0);
        cs_free(data);
        ++count;
    }
    closedir(d);
    return count;
}

static void fuzz_regressions_replay(void **state)
{
    (void)state;
    static const struct {
        const char *name;
        harness_fn fn;
    } readers[] = {
        {"scenario", csi_fuzz_scenario}, {"linkage", csi_fuzz_linkage},         {"design", csi_fuzz_design},
        {"obj", csi_fuzz_obj},           {"section_json", csi_fuzz_section_json}, {"mesh2d", csi_fuzz_mesh2d},
        {"trimesh_obj", csi_fuzz_trimesh_obj}, {"trimesh_ply", csi_fuzz_trimesh_ply},
        {"drawing_dxf", csi_fuzz_drawing_dxf}, {"drawing_svg", csi_fuzz_drawing_svg},
        {"surface", csi_fuzz_surface},         {"loads", csi_fuzz_loads},
        {"kit", csi_fuzz_kit},
    };
    int total = 0;
    for (size_t k = 0; k < sizeof readers / sizeof readers[0]; ++k) {
        int n = replay(readers[k].name, readers[k].fn);
        printf("    %s: %d regression inputs replayed\n", readers[k].name, n);
        total += n;
    }
    assert_true(total > 0); /* run from the repository root, where fuzz/regressions is */
}

int test_fuzz_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(fuzz_regressions_replay),
    };
    return cmocka_run_group_tests_name("fuzz", tests, NULL, NULL);
}

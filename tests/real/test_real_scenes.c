/* tests/real/test_real_scenes.c — svam generate on scenes of real component meshes (the
 * Debian corpus): exit 0, both materials valid solids with zero defects, the volumes
 * balance (V1 + V2 + V(components ∩ outline) = V(outline) to 1e-6 relative, the outline
 * with its corners on the clip's snapping grid, which report.json names, and the
 * components' part computed independently by scene.c) and material 1 holds --fill of the volume
 * within 0.02. Coarse options keep each run short. Skips (exit 77) only when the corpus
 * has not been extracted (scripts/corpus.sh; scripts/test.sh runs it first).
 * Based on: tests/real/scene.h. */
#define _XOPEN_SOURCE 700
#include "harness.h"
#include "scene.h"
#include "svam/io.h"
#include "svam/mesh.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#define SKIP 77
#define FILL 0.5

static const char *svam_exe; /* argv[2]: the svam program under test */

static int corpus_ready(char *corpus, size_t size)
{
    const char *env = getenv("SVAM_CORPUS_DIR");
    char ready[4200];
    struct stat st;
    if (env && env[0])
        snprintf(corpus, size, "%s", env);
    else
        snprintf(corpus, size, "%s/../build-corpus/extracted", test_srcdir());
    snprintf(ready, sizeof ready, "%s/../READY", corpus);
    return stat(ready, &st) == 0;
}

/* Run argv (argv[0] a path), stdout and stderr to log; the exit status, or -1. */
static int run(char *const argv[], const char *log)
{
    pid_t pid;
    int status;
    fflush(NULL); /* or the child would print the parent's buffered lines again */
    pid = fork();
    if (pid < 0)
        return -1;
    if (pid == 0) {
        FILE *f = freopen(log, "w", stdout);
        if (!f || dup2(fileno(stdout), 2) < 0)
            _exit(126);
        execv(argv[0], argv);
        _exit(127);
    }
    if (waitpid(pid, &status, 0) != pid)
        return -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

static void print_file(const char *path)
{
    char line[1024];
    FILE *f = fopen(path, "r");
    while (f && fgets(line, sizeof line, f))
        fprintf(stderr, "  | %s", line);
    if (f)
        fclose(f);
}

/* Read path and check it is a valid solid; its volume into *v. */
static int valid_solid(const char *path, double *v)
{
    svam_ctx ctx;
    svam_mesh m;
    svam_mesh_report r;
    char what[256];
    int ok;
    svam_ctx_init(&ctx);
    *v = 0;
    if (!CHECK_MSG(svam_io_read_mesh(&ctx, path, NULL, &m) == SVAM_OK, "%s", ctx.message))
        return 0;
    ok = CHECK_MSG(svam_mesh_diagnose(&ctx, &m, NULL, &r) == SVAM_OK, "%s", ctx.message);
    if (ok) {
        svam_mesh_report_describe(&r, what, sizeof what);
        ok = CHECK_MSG(svam_mesh_report_is_solid(&r) && r.self_intersections_tested, "%s: %s",
                       path, what);
        *v = r.volume;
    }
    svam_mesh_free(&ctx, &m);
    return ok;
}

/* The number after "key": in report.json in out (the first one), or -1. */
static double report_number(const char *out, const char *key)
{
    char path[4400], line[512], quoted[64];
    double x = -1;
    FILE *f;
    snprintf(path, sizeof path, "%s/report.json", out);
    snprintf(quoted, sizeof quoted, "\"%s\":", key);
    f = fopen(path, "r");
    while (f && fgets(line, sizeof line, f)) {
        const char *at = strstr(line, quoted);
        if (at && sscanf(at + strlen(quoted), "%lf", &x) == 1)
            break;
    }
    if (f)
        fclose(f);
    return x;
}

/* The outline box lo..hi with its corners on the nearest multiples of step: what the
 * clip's faces on the outline enclose. */
static double box_volume_on_grid(const double lo[3], const double hi[3], double step)
{
    double v = 1;
    int k;
    for (k = 0; k < 3; k++)
        v *= (floor(hi[k] / step + 0.5) - floor(lo[k] / step + 0.5)) * step;
    return v;
}

static void check_scene(const char *name)
{
    static real_built b;
    const real_scene *s = real_scene_find(name);
    const char *svam = svam_exe;
    char corpus[4096], prov[4096], dir[4200], out[4300], log[4300], m1[4400], m2[4400],
        err[1024];
    char *argv[REAL_MAX_PARTS + 20];
    double v1, v2, balance, step, v_grid;
    size_t i;
    int k = 0, rc;
    if (!corpus_ready(corpus, sizeof corpus)) {
        printf("SKIP: the real-component corpus is not extracted in %s (run scripts/corpus.sh: "
               "it needs apt-get download of the Debian packages in tests/data/real/PROVENANCE)\n",
               corpus);
        exit(SKIP);
    }
    if (!CHECK_MSG(s != NULL, "no scene %s", name) || !CHECK_MSG(svam != NULL, "usage: test_real_scenes CASE SVAM"))
        return;
    snprintf(prov, sizeof prov, "%s/data/real/PROVENANCE", test_srcdir());
    snprintf(dir, sizeof dir, "%s/%s", test_tmpdir(), name);
    rc = real_scene_build(prov, corpus, s, dir, &b, err, sizeof err);
    if (!CHECK_MSG(rc == 0, "building %s: %s", name, err))
        return;
    snprintf(out, sizeof out, "%s/out", dir);
    snprintf(log, sizeof log, "%s/generate.log", dir);
    argv[k++] = (char *)svam;
    argv[k++] = "generate";
    argv[k++] = "--layers";
    argv[k++] = "4";
    argv[k++] = "--mesh-size";
    argv[k++] = "2";
    argv[k++] = "--tolerance"; /* one mesh: the bench runs the scenes at the defaults */
    argv[k++] = "0";
    argv[k++] = "--max-seconds";
    argv[k++] = "240";
    if (s->needs_union) {
        argv[k++] = "--repair";
        argv[k++] = s->needs_union == 2 ? "all" : "union";
    }
    argv[k++] = "--shape";
    argv[k++] = b.outline;
    for (i = 0; i < b.n; i++)
        argv[k++] = b.files[i];
    argv[k++] = "-o";
    argv[k++] = out;
    argv[k] = NULL;
    printf("%s\n", b.command);
    rc = run(argv, log);
    if (!CHECK_MSG(rc == 0, "%s: svam generate exit %d; its output:", name, rc)) {
        print_file(log);
        return;
    }
    snprintf(m1, sizeof m1, "%s/material_1.stl", out);
    snprintf(m2, sizeof m2, "%s/material_2.stl", out);
    if (!valid_solid(m1, &v1) | !valid_solid(m2, &v2))
        return;
    /* The clip puts the outline's faces on its grid (half a step at most away): the
       materials must fill that box exactly. The step must be fine: below 2^-14 of the
       outline's largest side (about 6e-5 of it). */
    step = report_number(out, "grid_step");
    CHECK_MSG(step > 0 && step <= ldexp(fmax(b.hi[0] - b.lo[0], fmax(b.hi[1] - b.lo[1],
                                                                      b.hi[2] - b.lo[2])), -14),
              "%s: report.json's grid_step %g is missing or coarse", name, step);
    v_grid = step > 0 ? box_volume_on_grid(b.lo, b.hi, step) : b.v_outline;
    if (s->needs_union == 2) {
        /* Open parts: the volume of an open mesh is not defined, and the repair's hole
           fills decide it (the divergence-theorem figure of an open mesh even depends on
           the origin). Their volume in the balance is svam's (report.json), which must
           stay within 1% of that figure of the raw parts (r12: +0.21%, the LED's open
           base filled). */
        double v_repaired = report_number(out, "components_in_outline");
        CHECK_MSG(fabs(v_repaired - b.v_inside) <= 1e-2 * b.v_inside,
                  "%s: the repaired parts' volume %.9g is not within 1%% of the raw parts' "
                  "%.9g", name, v_repaired, b.v_inside);
        b.v_inside = v_repaired;
    }
    balance = (v1 + v2 + b.v_inside - v_grid) / v_grid;
    printf("%s: V1 %.9g, V2 %.9g, V(components inside) %.9g, V(outline) %.9g, on the clip's "
           "grid (step %g) %.9g: balance %.3g, fill %.4f\n",
           name, v1, v2, b.v_inside, b.v_outline, step, v_grid, balance, v1 / (v1 + v2));
    CHECK_MSG(fabs(balance) <= 1e-6, "%s: V1 + V2 + V(components inside) - V(outline on the "
              "grid) = %.3g of it, more than 1e-6", name, balance);
    CHECK_MSG(fabs(v1 / (v1 + v2) - FILL) <= 0.02, "%s: material 1 holds %.4f of the volume "
              "for --fill %.1f", name, v1 / (v1 + v2), FILL);
}

static int same_bytes(const char *a, const char *b)
{
    FILE *fa = fopen(a, "rb"), *fb = fopen(b, "rb");
    int ca, cb, same = fa && fb;
    while (same) {
        ca = getc(fa), cb = getc(fb);
        same = ca == cb;
        if (ca == EOF)
            break;
    }
    if (fa)
        fclose(fa);
    if (fb)
        fclose(fb);
    return same;
}

/* The same scene built twice: byte-identical files (the PRNG is ours, nothing depends on
 * the clock or the machine). */
TEST(real_scene_maker_writes_identical_bytes_when_rerun)
{
    static real_built a, b;
    const real_scene *s = real_scene_find("r08_outline_cuts_a_part");
    char corpus[4096], prov[4096], da[4200], db[4200], err[1024];
    size_t i;
    if (!corpus_ready(corpus, sizeof corpus)) {
        printf("SKIP: the real-component corpus is not extracted in %s\n", corpus);
        exit(SKIP);
    }
    snprintf(prov, sizeof prov, "%s/data/real/PROVENANCE", test_srcdir());
    snprintf(da, sizeof da, "%s/a", test_tmpdir());
    snprintf(db, sizeof db, "%s/b", test_tmpdir());
    CHECK(real_scene_build(prov, corpus, s, da, &a, err, sizeof err) == 0);
    CHECK(real_scene_build(prov, corpus, s, db, &b, err, sizeof err) == 0);
    CHECK(a.n == 3 && b.n == 3 && a.v_inside == b.v_inside && a.v_outline == b.v_outline);
    CHECK_MSG(same_bytes(a.outline, b.outline), "%s differs from %s", a.outline, b.outline);
    for (i = 0; i < a.n && i < b.n; i++)
        CHECK_MSG(same_bytes(a.files[i], b.files[i]), "%s differs from %s", a.files[i],
                  b.files[i]);
    /* the outline cuts the disc capacitor (27.6 mm^3) about through its middle */
    CHECK_MSG(a.v_whole - a.v_inside > 5 && a.v_whole - a.v_inside < 20, "whole %g, inside %g",
              a.v_whole, a.v_inside);
}

/* One case per scene the CI runs; the expected failures are listed in meson.build. */
TEST(real_r01_resistor_disc_is_valid_and_balanced) { check_scene("r01_resistor_disc"); }
TEST(real_r02_led_to92_opto_is_valid_and_balanced) { check_scene("r02_led_to92_opto"); }
TEST(real_r03_five_tht_is_valid_and_balanced) { check_scene("r03_five_tht"); }
TEST(real_r04_smd_carrier_is_valid_and_balanced) { check_scene("r04_smd_carrier"); }
TEST(real_r08_outline_cuts_a_part_is_valid_and_balanced) { check_scene("r08_outline_cuts_a_part"); }
TEST(real_r09_screw_nut_opto_is_valid_and_balanced) { check_scene("r09_screw_nut_opto"); }
TEST(real_r10_smd_close_is_valid_and_balanced) { check_scene("r10_smd_close"); }
TEST(real_r16_outline_cuts_the_relay_is_valid_and_balanced)
{
    check_scene("r16_outline_cuts_the_relay");
}
TEST(real_r11_broken_inputs_is_valid_and_balanced) { check_scene("r11_broken_inputs"); }
TEST(real_r12_open_parts_is_valid_and_balanced) { check_scene("r12_open_parts"); }
TEST(real_r15_packages_is_valid_and_balanced) { check_scene("r15_packages"); }
TEST(real_r13_usb_overlapping_shells_is_valid_and_balanced)
{
    check_scene("r13_usb_overlapping_shells");
}

static const test_case cases[] = {
    T(real_scene_maker_writes_identical_bytes_when_rerun),
    T(real_r01_resistor_disc_is_valid_and_balanced),
    T(real_r02_led_to92_opto_is_valid_and_balanced),
    T(real_r03_five_tht_is_valid_and_balanced),
    T(real_r04_smd_carrier_is_valid_and_balanced),
    T(real_r08_outline_cuts_a_part_is_valid_and_balanced),
    T(real_r09_screw_nut_opto_is_valid_and_balanced),
    T(real_r10_smd_close_is_valid_and_balanced),
    T(real_r11_broken_inputs_is_valid_and_balanced),
    T(real_r12_open_parts_is_valid_and_balanced),
    T(real_r13_usb_overlapping_shells_is_valid_and_balanced),
    T(real_r15_packages_is_valid_and_balanced),
    T(real_r16_outline_cuts_the_relay_is_valid_and_balanced),
};

int main(int argc, char **argv)
{
    svam_exe = argc > 2 ? argv[2] : NULL;
    return test_main(argc, argv, cases, N_CASES(cases));
}

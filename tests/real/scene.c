/* tests/real/scene.c — building the real-circuit scenes: corpus parts read with svam's
 * readers (KiCad VRML in 0.1 inch scaled to mm), rotated by seeded uniform random
 * rotations, placed where their boxes keep a gap (an exact test on the coordinates as
 * written, so the parts cannot overlap), written in rotating formats, with a box outline.
 * Based on: K. Shoemake, "Uniform random rotations", Graphics Gems III (1992); the
 * splitmix64 generator (S. Vigna); the divergence theorem for the clipped volume. */
#define _XOPEN_SOURCE 700
#include "scene.h"
#include "svam/io.h"
#include "svam/mesh.h"
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

/* Parts, by PROVENANCE id. Scenes marked cut have the outline's +x face through one part;
 * offgrid scenes have an outline at arbitrary float coordinates (a margin of 2.3 mm plus a
 * scene-dependent fraction) rather than on multiples of 1/1024 mm;
 * r11-r13 and r15 hold parts with defects (open, degenerate, self-intersecting, overlapping
 * shells): they must stop with a precise message (or be repaired), not crash. */
const real_scene real_scenes[] = {
    {"r01_resistor_disc", 1, 1.0, 0, 0, 0, {"r_axial_0207", "cap_disc_d5", NULL}},
    {"r02_led_to92_opto", 2, 1.0, 0, 0, 1, {"led_d3", "to92", "opto_itr8307", NULL}},
    {"r03_five_tht", 3, 1.0, 0, 0, 0,
     {"r_axial_0207", "relay_schrack_ryii", "cap_disc_d5", "opto_itr8307", "led_d3", NULL}},
    {"r04_smd_carrier", 4, 0.5, 0, 0, 0,
     {"sot23", "c_0603", "l_0603", "xtal_smd3225", "lqfp32", "trimmer_3314g", NULL}},
    {"r05_mixed_eight", 5, 1.0, 0, 0, 1,
     {"buzzer_12", "pinheader_1x04", "to92", "sot23", "sw_push_6mm", "trimmer_3314g", "c_0603",
      "led_d3", NULL}},
    {"r06_twelve", 6, 1.0, 0, 0, 0,
     {"r_axial_0207", "cap_disc_d5", "led_d3", "to92", "opto_itr8307", "sot23", "c_0603",
      "l_0603", "opto_kps5130", "xtal_smd3225", "lqfp32", "trimmer_3314g", NULL}},
    {"r07_fifteen", 7, 1.0, 0, 0, 0,
     {"r_axial_0207", "r_axial_0204", "cap_disc_d5", "led_d3", "to92", "opto_itr8307", "sot23",
      "c_0603", "l_0603", "opto_kps5130", "xtal_smd3225", "lqfp32", "trimmer_3314g",
      "pinheader_1x04", "terminal_mkds_2", NULL}},
    {"r08_outline_cuts_a_part", 20, 1.0, 1, 0, 1, {"r_axial_0207", "to92", "cap_disc_d5", NULL}},
    {"r09_screw_nut_opto", 9, 1.0, 0, 0, 0, {"m3x10_screw", "m3_nut", "opto_kps5130", NULL}},
    {"r10_smd_close", 10, 0.3, 0, 0, 1, {"sot23", "c_0603", "xtal_smd3225", NULL}},
    {"r11_broken_inputs", 11, 1.0, 0, 2, 0, {"cap_elec_d5", "r_0805", "soic8", "qfn16", NULL}},
    {"r12_open_parts", 12, 1.0, 0, 2, 0, {"led_d5", "to220", "xtal_hc49", NULL}},
    {"r13_usb_overlapping_shells", 13, 1.0, 0, 1, 0, {"usb_a", "r_axial_0204", NULL}},
    {"r14_relay_buzzer_terminal", 14, 1.5, 0, 0, 0,
     {"relay_schrack_ryii", "buzzer_12", "terminal_mkds_2", "sw_push_6mm", NULL}},
    {"r15_packages", 15, 0.5, 0, 2, 0, {"lqfp32", "tfbga64", "dip8", "r_axial_0204", NULL}},
    {"r16_outline_cuts_the_relay", 31, 1.0, 1, 0, 0,
     {"relay_schrack_ryii", "led_d3", "c_0603", "sot23", "opto_itr8307", NULL}},
};
const size_t real_n_scenes = sizeof real_scenes / sizeof real_scenes[0];

const real_scene *real_scene_find(const char *name)
{
    size_t k;
    for (k = 0; k < real_n_scenes; k++)
        if (!strcmp(real_scenes[k].name, name))
            return &real_scenes[k];
    return NULL;
}

static uint64_t splitmix64(uint64_t *state)
{
    uint64_t z = (*state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* Uniform in [0, 1), 53 bits. */
static double uniform(uint64_t *state) { return (double)(splitmix64(state) >> 11) * 0x1p-53; }

/* A uniformly distributed rotation matrix (row-major 3×3) from three uniforms. */
static void random_rotation(uint64_t *state, double R[9])
{
    const double pi = 3.14159265358979323846;
    double u1 = uniform(state), u2 = uniform(state), u3 = uniform(state);
    double x = sqrt(1 - u1) * sin(2 * pi * u2), y = sqrt(1 - u1) * cos(2 * pi * u2);
    double z = sqrt(u1) * sin(2 * pi * u3), w = sqrt(u1) * cos(2 * pi * u3);
    R[0] = 1 - 2 * (y * y + z * z), R[1] = 2 * (x * y - z * w), R[2] = 2 * (x * z + y * w);
    R[3] = 2 * (x * y + z * w), R[4] = 1 - 2 * (x * x + z * z), R[5] = 2 * (y * z - x * w);
    R[6] = 2 * (x * z - y * w), R[7] = 2 * (y * z + x * w), R[8] = 1 - 2 * (x * x + y * y);
}

/* The package and path of PROVENANCE entry id, as corpus/<package>/<path>. */
static int provenance_path(const char *prov, const char *corpus, const char *id, char *out,
                           size_t size, char *err, size_t errlen)
{
    FILE *f = fopen(prov, "r");
    char line[4096];
    if (!f) {
        snprintf(err, errlen, "%s: %s", prov, strerror(errno));
        return 2;
    }
    while (fgets(line, sizeof line, f)) {
        char *field[5];
        int k;
        char *p = line;
        if (line[0] == '#')
            continue;
        for (k = 0; k < 5 && p; k++) {
            field[k] = p;
            p = strstr(p, " | ");
            if (p) {
                *p = '\0';
                p += 3;
            }
        }
        if (k == 5 && !strcmp(field[0], id)) {
            fclose(f);
            snprintf(out, size, "%s/%s/%s", corpus, field[1], field[3]);
            return 0;
        }
    }
    fclose(f);
    snprintf(err, errlen, "%s: no part with id '%s'", prov, id);
    return 2;
}

static void bbox_of(const svam_mesh *m, double lo[3], double hi[3])
{
    size_t i;
    int k;
    for (k = 0; k < 3; k++)
        lo[k] = INFINITY, hi[k] = -INFINITY;
    for (i = 0; i < m->nv; i++)
        for (k = 0; k < 3; k++) {
            double x = m->V[3 * i + k];
            lo[k] = x < lo[k] ? x : lo[k];
            hi[k] = x > hi[k] ? x : hi[k];
        }
}

/* Do the boxes [alo,ahi] and [blo,bhi] come closer than gap along every axis? */
static int boxes_within(const double *alo, const double *ahi, const double *blo,
                        const double *bhi, double gap)
{
    int k;
    for (k = 0; k < 3; k++)
        if (alo[k] > bhi[k] + gap || blo[k] > ahi[k] + gap)
            return 0;
    return 1;
}

/* ∫ (x - x0) n_x dA over the part of the surface with x <= x0: by the divergence theorem
 * (div of (x - x0, 0, 0) is 1, and the field vanishes on the plane x = x0, so the cap adds
 * nothing) the volume of the solid on the side x <= x0. Each triangle is clipped to that
 * half-space and the clipped polygon fanned. */
static double volume_below_x(const svam_mesh *m, double x0)
{
    double v = 0;
    size_t t;
    for (t = 0; t < m->nt; t++) {
        double P[4][3], Q[5][3];
        int n = 0, i, k;
        for (i = 0; i < 3; i++)
            memcpy(P[i], m->V + 3 * m->T[3 * t + i], sizeof P[i]);
        for (i = 0; i < 3; i++) { /* Sutherland-Hodgman against x <= x0 */
            const double *a = P[i], *b = P[(i + 1) % 3];
            int ain = a[0] <= x0, bin = b[0] <= x0;
            if (ain)
                memcpy(Q[n++], a, sizeof Q[0]);
            if (ain != bin) {
                double s = (x0 - a[0]) / (b[0] - a[0]);
                for (k = 0; k < 3; k++)
                    Q[n][k] = a[k] + s * (b[k] - a[k]);
                Q[n][0] = x0;
                n++;
            }
        }
        for (i = 1; i + 1 < n; i++) {
            const double *a = Q[0], *b = Q[i], *c = Q[i + 1];
            double cx = (b[1] - a[1]) * (c[2] - a[2]) - (b[2] - a[2]) * (c[1] - a[1]);
            v += cx / 2 * ((a[0] + b[0] + c[0]) / 3 - x0);
        }
    }
    return v;
}

/* Read part id, in mm, rotated about its box centre by R. */
static int load_part(svam_ctx *ctx, const char *prov, const char *corpus, const char *id,
                     const double R[9], svam_mesh *m, char *err, size_t errlen)
{
    char path[2048];
    double lo[3], hi[3], c[3], unit;
    size_t i;
    int rc = provenance_path(prov, corpus, id, path, sizeof path, err, errlen), k;
    struct stat st;
    if (rc)
        return rc;
    if (stat(path, &st) != 0) {
        snprintf(err, errlen, "%s: not extracted (run scripts/corpus.sh)", path);
        return 1;
    }
    if (svam_io_read_mesh(ctx, path, NULL, m)) {
        snprintf(err, errlen, "%s", ctx->message);
        return 2;
    }
    unit = strlen(path) > 4 && !strcmp(path + strlen(path) - 4, ".wrl") ? 2.54 : 1.0;
    bbox_of(m, lo, hi);
    for (k = 0; k < 3; k++)
        c[k] = (lo[k] + hi[k]) / 2;
    for (i = 0; i < m->nv; i++) {
        double p[3], *q = m->V + 3 * i;
        for (k = 0; k < 3; k++)
            p[k] = (q[k] - c[k]) * unit;
        for (k = 0; k < 3; k++)
            q[k] = R[3 * k] * p[0] + R[3 * k + 1] * p[1] + R[3 * k + 2] * p[2];
    }
    return 0;
}

/* Move m by t; binary STL parts are rounded to float32 here, so that the mesh held is
 * the one written. */
static void place(svam_mesh *m, const double t[3], int to_float)
{
    size_t i;
    int k;
    for (i = 0; i < m->nv; i++)
        for (k = 0; k < 3; k++) {
            double x = m->V[3 * i + k] + t[k];
            m->V[3 * i + k] = to_float ? (double)(float)x : x;
        }
}

/* A box mesh [lo,hi] (12 outward triangles). */
static void box_mesh(const double lo[3], const double hi[3], double V[24], uint32_t T[36])
{
    static const uint32_t F[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                     {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    int v, f;
    for (v = 0; v < 8; v++) {
        V[3 * v] = v & 1 ? hi[0] : lo[0];
        V[3 * v + 1] = v & 2 ? hi[1] : lo[1];
        V[3 * v + 2] = v & 4 ? hi[2] : lo[2];
    }
    for (f = 0; f < 6; f++) {
        uint32_t *t = T + 6 * f;
        t[0] = F[f][0], t[1] = F[f][1], t[2] = F[f][2];
        t[3] = F[f][0], t[4] = F[f][2], t[5] = F[f][3];
    }
}

/* Round outward to a multiple of 1/1024 mm (exact in float32 and in the text formats). */
static double grid_down(double x) { return floor(x * 1024) / 1024; }
static double grid_up(double x) { return ceil(x * 1024) / 1024; }

typedef struct placed {
    double lo[3], hi[3];
} placed;

/* Choose a position for a part whose box (centred) is [-ext, ext]: uniform in a cube that
 * grows slowly while no free place is found. */
static void choose_position(uint64_t *rng, const double ext[3], const placed *done, size_t n,
                            double gap, double t[3])
{
    double side = 4;
    long tries;
    size_t j;
    int k;
    for (tries = 0;; tries++) {
        double lo[3], hi[3];
        int free_place = 1;
        for (k = 0; k < 3; k++) {
            t[k] = (2 * uniform(rng) - 1) * side;
            lo[k] = t[k] - ext[k], hi[k] = t[k] + ext[k];
        }
        for (j = 0; j < n && free_place; j++)
            free_place = !boxes_within(lo, hi, done[j].lo, done[j].hi, gap);
        if (free_place)
            return;
        if (tries % 20 == 19)
            side *= 1.02;
    }
}

static const char *const suffix[3] = {".stl", "_ascii.stl", ".obj"};
static const svam_mesh_format formats[3] = {SVAM_FORMAT_STL_BINARY, SVAM_FORMAT_STL_ASCII,
                                            SVAM_FORMAT_OBJ};

int real_scene_build(const char *prov, const char *corpus, const real_scene *s, const char *dir,
                     real_built *out, char *err, size_t errlen)
{
    svam_ctx ctx;
    svam_mesh parts[REAL_MAX_PARTS];
    placed boxes[REAL_MAX_PARTS];
    uint64_t rng = s->seed * 0x2545F4914F6CDD1Dull + 1;
    double lo[3], hi[3], V[24];
    uint32_t T[36];
    svam_mesh box;
    size_t n = 0, i, j, cut = 0;
    int rc = 0, k;
    size_t used;
    svam_ctx_init(&ctx);
    memset(out, 0, sizeof *out);
    memset(parts, 0, sizeof parts);
    if (mkdir(dir, 0777) != 0 && errno != EEXIST) {
        snprintf(err, errlen, "%s: %s", dir, strerror(errno));
        return 2;
    }
    for (n = 0; s->parts[n] && !rc; n++) {
        double R[9], t[3], ext[3], plo[3], phi[3];
        random_rotation(&rng, R);
        rc = load_part(&ctx, prov, corpus, s->parts[n], R, &parts[n], err, errlen);
        if (rc)
            break;
        bbox_of(&parts[n], plo, phi);
        for (k = 0; k < 3; k++)
            ext[k] = (phi[k] > -plo[k] ? phi[k] : -plo[k]) + 1e-3; /* rounding margin */
        choose_position(&rng, ext, boxes, n, s->gap, t);
        place(&parts[n], t, n % 3 == 0);
        bbox_of(&parts[n], boxes[n].lo, boxes[n].hi);
        for (j = 0; j < n && !rc; j++) /* exact, on the coordinates as written */
            if (boxes_within(boxes[n].lo, boxes[n].hi, boxes[j].lo, boxes[j].hi, 0)) {
                snprintf(err, errlen, "%s: parts %zu and %zu overlap", s->name, j, n);
                rc = 2;
            }
    }
    if (!rc) {
        for (k = 0; k < 3; k++) {
            lo[k] = INFINITY, hi[k] = -INFINITY;
            for (i = 0; i < n; i++) {
                lo[k] = boxes[i].lo[k] < lo[k] ? boxes[i].lo[k] : lo[k];
                hi[k] = boxes[i].hi[k] > hi[k] ? boxes[i].hi[k] : hi[k];
            }
            if (s->offgrid) { /* as a user's outline would be: any float coordinates */
                lo[k] = (double)(float)(lo[k] - 2.3 - 0.1 * uniform(&rng));
                hi[k] = (double)(float)(hi[k] + 2.3 + 0.1 * uniform(&rng));
            } else {
                lo[k] = grid_down(lo[k] - 2), hi[k] = grid_up(hi[k] + 2);
            }
        }
        if (s->cut) { /* the +x face through the centre of the part reaching furthest */
            for (i = 1; i < n; i++)
                if (boxes[i].hi[0] > boxes[cut].hi[0])
                    cut = i;
            hi[0] = (boxes[cut].lo[0] + boxes[cut].hi[0]) / 2;
            hi[0] = s->offgrid ? (double)(float)hi[0] : grid_up(hi[0]);
            for (i = 0; i < n && !rc; i++)
                if (i != cut && boxes[i].hi[0] >= hi[0]) {
                    snprintf(err, errlen, "%s: the cut plane x = %g meets part %zu too", s->name,
                             hi[0], i);
                    rc = 2;
                }
        }
    }
    used = (size_t)snprintf(out->command, sizeof out->command, "svam generate%s --shape %s/outline.stl",
                            s->needs_union == 2 ? " --repair all" : s->needs_union ? " --repair union" : "",
                            dir);
    for (i = 0; i < n && !rc; i++) {
        snprintf(out->files[i], sizeof out->files[i], "%s/c%02zu_%s%s", dir, i, s->parts[i],
                 suffix[i % 3]);
        if (svam_io_write_mesh(&ctx, out->files[i], &parts[i], formats[i % 3])) {
            snprintf(err, errlen, "%s", ctx.message);
            rc = 2;
        }
        out->v_inside += volume_below_x(&parts[i], hi[0]);
        out->v_whole += svam_mesh_volume(&parts[i]);
        used += (size_t)snprintf(out->command + used, sizeof out->command - used, " %s",
                                 out->files[i]);
    }
    out->n = n;
    if (!rc) {
        box_mesh(lo, hi, V, T);
        box.V = V, box.T = T, box.nv = 8, box.nt = 12;
        snprintf(out->outline, sizeof out->outline, "%s/outline.stl", dir);
        if (svam_io_write_mesh(&ctx, out->outline, &box, SVAM_FORMAT_STL_BINARY)) {
            snprintf(err, errlen, "%s", ctx.message);
            rc = 2;
        }
        out->v_outline = (hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2]);
        memcpy(out->lo, lo, sizeof out->lo);
        memcpy(out->hi, hi, sizeof out->hi);
        snprintf(out->command + used, sizeof out->command - used, " -o %s/out", dir);
    }
    for (i = 0; i < REAL_MAX_PARTS; i++)
        svam_mesh_free(&ctx, &parts[i]);
    return rc;
}

/* tests/real/scene.h — the real-circuit scenes: parts of the Debian corpus (listed in
 * tests/data/real/PROVENANCE, extracted by scripts/corpus.sh) randomly rotated and placed
 * apart from each other inside a box outline, written as svam inputs, deterministically.
 *
 *   real_built b;
 *   rc = real_scene_build(prov, corpus, &real_scenes[k], dir, &b, err, sizeof err);
 *   then: svam generate [--repair union] --shape b.outline b.files[0..n-1] -o OUT
 *   and V(material 1) + V(material 2) + b.v_inside = b.v_outline.
 */
#ifndef SVAM_TESTS_REAL_SCENE_H
#define SVAM_TESTS_REAL_SCENE_H

#include <stddef.h>
#include <stdint.h>

#define REAL_MAX_PARTS 16

typedef struct real_scene {
    const char *name;
    uint64_t seed;
    double gap;         /* mm, at least, between the parts' axis-aligned boxes */
    int cut;            /* the outline's +x face passes through the part that reaches
                           furthest along +x (through its box centre) */
    int needs_union;    /* 1: a part has shells that overlap: generate needs --repair union;
                           2: parts are open or degenerate: generate needs --repair all */
    int offgrid;        /* the outline's coordinates are arbitrary floats, not multiples
                           of 1/1024 mm */
    const char *parts[REAL_MAX_PARTS + 1]; /* PROVENANCE ids, NULL-terminated */
} real_scene;

extern const real_scene real_scenes[];
extern const size_t real_n_scenes;

typedef struct real_built {
    char files[REAL_MAX_PARTS][1024]; /* the components, in order */
    size_t n;
    char outline[1024];
    double v_outline;   /* V(outline) */
    double lo[3], hi[3];/* the outline box's corners */
    double v_inside;    /* V(components ∩ outline), by the divergence theorem on the
                           components clipped to the outline's cutting half-space */
    double v_whole;     /* the components' whole volume (svam_mesh_volume) */
    char command[16384];/* the svam generate command line (without options) */
} real_built;

/* The scene named name, or NULL. */
const real_scene *real_scene_find(const char *name);

/* Build scene s into directory dir (created): components c<k>_<id>.stl / _ascii.stl / .obj
 * in rotation (binary STL, ASCII STL, OBJ), outline.stl. prov: the PROVENANCE file; corpus:
 * the directory holding <package>/<path> of every PROVENANCE entry.
 * Returns 0 on success, 1 when a corpus file is missing (err says which), 2 on any other
 * failure (err says what). */
int real_scene_build(const char *prov, const char *corpus, const real_scene *s, const char *dir,
                     real_built *out, char *err, size_t errlen);

#endif

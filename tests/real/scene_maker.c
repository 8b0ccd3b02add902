/* tests/real/scene_maker.c — write the real-circuit scenes (all, or those named) into a
 * directory and print, per scene, its svam generate command line and the volumes a
 * correct result must balance: V(material 1) + V(material 2) + inside = outline.
 * Usage: scene_maker PROVENANCE CORPUS_DIR OUT_DIR [SCENE...]
 * Exit: 0 written, 1 the corpus is missing (run scripts/corpus.sh), 2 another failure.
 * Based on: tests/real/scene.h. */
#define _XOPEN_SOURCE 700
#include "scene.h"
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

static int make(const char *prov, const char *corpus, const char *outdir, const real_scene *s)
{
    static real_built b; /* large; one at a time */
    char dir[1024], err[1024], path[1100];
    FILE *f;
    int rc;
    snprintf(dir, sizeof dir, "%s/%s", outdir, s->name);
    rc = real_scene_build(prov, corpus, s, dir, &b, err, sizeof err);
    if (rc) {
        fprintf(stderr, "scene_maker: %s: %s\n", s->name, err);
        return rc;
    }
    snprintf(path, sizeof path, "%s/scene.txt", dir);
    f = fopen(path, "w");
    if (!f) {
        fprintf(stderr, "scene_maker: cannot write %s\n", path);
        return 2;
    }
    fprintf(f, "command %s\nparts %zu\nv_outline %.17g\nv_inside %.17g\nneeds_union %d\ncut %d\n",
            b.command, b.n, b.v_outline, b.v_inside, s->needs_union, s->cut);
    if (fclose(f) != 0)
        return 2;
    printf("%s (%zu parts%s%s): %s\n  V(outline) %.17g, V(components inside) %.17g\n", s->name,
           b.n, s->cut ? ", the outline cuts a part" : "",
           s->needs_union == 2 ? ", needs --repair all" : s->needs_union ? ", needs --repair union" : "", b.command, b.v_outline, b.v_inside);
    return 0;
}

int main(int argc, char **argv)
{
    size_t k;
    int i, rc = 0;
    if (argc < 4) {
        fprintf(stderr, "usage: scene_maker PROVENANCE CORPUS_DIR OUT_DIR [SCENE...]\n");
        return 2;
    }
    mkdir(argv[3], 0777); /* an existing directory is fine; a failure shows below */
    if (argc == 4)
        for (k = 0; k < real_n_scenes && rc != 1; k++) {
            int r = make(argv[1], argv[2], argv[3], &real_scenes[k]);
            rc = r > rc ? r : rc;
        }
    for (i = 4; i < argc; i++) {
        const real_scene *s = real_scene_find(argv[i]);
        int r;
        if (!s) {
            fprintf(stderr, "scene_maker: no scene named %s\n", argv[i]);
            return 2;
        }
        r = make(argv[1], argv[2], argv[3], s);
        rc = r > rc ? r : rc;
    }
    return rc;
}

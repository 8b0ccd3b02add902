/* cli/main.c — the svam command: dispatch to one subcommand. */
#include "svam/common.h"
#include <stdio.h>
#include <string.h>

static void usage(FILE *out)
{
    fprintf(out, "usage: svam COMMAND [options]\n"
                 "commands:\n"
                 "  check      diagnose meshes (closed, manifold, oriented, self-intersections)\n"
                 "  --version  print the version\n");
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return 2;
    }
    if (!strcmp(argv[1], "--version")) {
        printf("svam %s\n", svam_version());
        return 0;
    }
    if (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h")) {
        usage(stdout);
        return 0;
    }
    fprintf(stderr, "svam: unknown command '%s' (try svam --help)\n", argv[1]);
    return 2;
}

/* cli/main.c — the svam command: dispatch to one subcommand (one file each, cmd_*.c). */
#include "svam/common.h"
#include <stdio.h>
#include <string.h>

typedef int (*command_fn)(int argc, char **argv);

int svam_cli_check(int argc, char **argv);
int svam_cli_cells(int argc, char **argv);
int svam_cli_boolean(int argc, char **argv);
int svam_cli_generate(int argc, char **argv);
int svam_cli_export(int argc, char **argv);
int svam_cli_slice(int argc, char **argv);
int svam_cli_coupler(int argc, char **argv);
int svam_cli_crosstalk(int argc, char **argv);

typedef struct command {
    const char *name;
    command_fn fn;
    const char *help;
} command;

static const command commands[] = {
#ifdef SVAM_CLI_HAVE_GENERATE
    {"generate", svam_cli_generate, "build the SVAM of a circuit (no inputs: the demo)"},
    {"demo", svam_cli_generate, "generate the built-in demo circuit's SVAM"},
#endif
#ifdef SVAM_CLI_HAVE_CHECK
    {"check", svam_cli_check, "diagnose meshes (closed, manifold, oriented, intersections)"},
#endif
#ifdef SVAM_CLI_HAVE_CELLS
    {"cells", svam_cli_cells, "write the Voronoi cell of each component"},
#endif
#ifdef SVAM_CLI_HAVE_BOOLEAN
    {"boolean", svam_cli_boolean, "exact union / intersection / difference of two meshes"},
#endif
#ifdef SVAM_CLI_HAVE_EXPORT
    {"export", svam_cli_export, "write a generated SVAM as a two-material 3MF"},
#endif
#ifdef SVAM_CLI_HAVE_SLICE
    {"slice", svam_cli_slice, "draw a cross-section of a generated SVAM (SVG/PNG)"},
#endif
#ifdef SVAM_CLI_HAVE_COUPLER
    {"coupler", svam_cli_coupler, "simulate the paper's Fig. 2 coupler (homogeneous, NUM, layers)"},
#endif
#ifdef SVAM_CLI_HAVE_CROSSTALK
    {"crosstalk", svam_cli_crosstalk, "2D full-wave coupling between two components of a design"},
#endif
    {NULL, NULL, NULL}
};

static void usage(FILE *out)
{
    const command *c;
    fprintf(out, "usage: svam COMMAND [options]   (svam COMMAND --help for its options)\n"
                 "commands:\n");
    for (c = commands; c->name; c++)
        fprintf(out, "  %-10s %s\n", c->name, c->help);
    fprintf(out, "  --version  print the version\n");
}

int main(int argc, char **argv)
{
    const command *c;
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
    for (c = commands; c->name; c++)
        if (!strcmp(argv[1], c->name))
            return c->fn(argc - 1, argv + 1);
    fprintf(stderr, "svam: unknown command '%s' (try svam --help)\n", argv[1]);
    return 2;
}

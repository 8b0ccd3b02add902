/* cli/cli_util.c — small helpers the svam subcommands share. */
#include "cli_util.h"
#include "svam/mesh.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

void svam_cli_json_string(FILE *f, const char *s)
{
    fputc('"', f);
    for (; *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\')
            fprintf(f, "\\%c", c);
        else if (c < 0x20)
            fprintf(f, "\\u%04x", c);
        else
            fputc(c, f);
    }
    fputc('"', f);
}

static int parse_positive(const char *s, double *tol)
{
    char *end;
    double v = strtod(s, &end);
    if (end == s || *end != '\0' || !(v > 0) || !isfinite(v))
        return 0;
    *tol = v;
    return 1;
}

int svam_cli_parse_repair(const char *cmd, const char *list, unsigned *flags, double *tol,
                          size_t *max_hole)
{
    char buf[512], *tok, *save = NULL;
    size_t n = strlen(list);
    if (n == 0 || n >= sizeof buf)
        return 0;
    memcpy(buf, list, n + 1);
    for (tok = buf; tok; tok = save) {
        save = strchr(tok, ',');
        if (save)
            *save++ = '\0';
        if (!strcmp(tok, "weld"))
            *flags |= SVAM_REPAIR_WELD;
        else if (!strcmp(tok, "weld=auto"))
            *flags |= SVAM_REPAIR_WELD | SVAM_REPAIR_WELD_NEAR;
        else if (!strncmp(tok, "weld=", 5)) {
            if (!parse_positive(tok + 5, tol)) {
                fprintf(stderr, "%s: weld tolerance '%s' is not a positive number\n",
                        cmd, tok + 5);
                return 0;
            }
            *flags |= SVAM_REPAIR_WELD | SVAM_REPAIR_WELD_NEAR;
        } else if (!strcmp(tok, "tjunctions"))
            *flags |= SVAM_REPAIR_WELD | SVAM_REPAIR_TJUNCTIONS;
        else if (!strcmp(tok, "holes"))
            *flags |= SVAM_REPAIR_HOLES;
        else if (!strncmp(tok, "holes=", 6)) {
            char *end;
            long n = strtol(tok + 6, &end, 10);
            if (end == tok + 6 || *end || n < 3 || n > 1000) {
                fprintf(stderr, "%s: holes=%s: give the largest hole to fill in edges, "
                        "3..1000\n", cmd, tok + 6);
                return 0;
            }
            *max_hole = (size_t)n;
            *flags |= SVAM_REPAIR_HOLES;
        } else if (!strcmp(tok, "union"))
            *flags |= SVAM_REPAIR_UNION | SVAM_REPAIR_OUTWARD;
        else if (!strcmp(tok, "degenerate"))
            *flags |= SVAM_REPAIR_DEGENERATE;
        else if (!strcmp(tok, "duplicates"))
            *flags |= SVAM_REPAIR_DUPLICATES;
        else if (!strcmp(tok, "orient"))
            *flags |= SVAM_REPAIR_ORIENT | SVAM_REPAIR_OUTWARD;
        else if (!strcmp(tok, "outward"))
            *flags |= SVAM_REPAIR_OUTWARD;
        else if (!strcmp(tok, "unreferenced"))
            *flags |= SVAM_REPAIR_UNREFERENCED;
        else if (!strcmp(tok, "all"))
            *flags |= SVAM_REPAIR_ALL | SVAM_REPAIR_WELD_NEAR | SVAM_REPAIR_UNION;
        else {
            fprintf(stderr, "%s: unknown repair '%s' (try svam check --help)\n", cmd, tok);
            return 0;
        }
    }
    return 1;
}


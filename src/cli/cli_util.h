/* cli/cli_util.h — small helpers the svam subcommands share. */
#ifndef SVAM_CLI_UTIL_H
#define SVAM_CLI_UTIL_H
#include <stddef.h>
#include <stdio.h>

/* Write s to f as a JSON string literal (quotes, backslashes and control characters
 * escaped). */
void svam_cli_json_string(FILE *f, const char *s);

/* The --repair LIST of svam check and svam generate ("weld=auto,holes=50,union", see
 * svam check --help) into SVAM_REPAIR_* flags (or-ed into *flags), the weld tolerance
 * (*tol, untouched for auto) and the hole limit (*max_hole, untouched unless given).
 * 0 (message on stderr, prefixed by cmd) for a bad list. */
int svam_cli_parse_repair(const char *cmd, const char *list, unsigned *flags, double *tol,
                          size_t *max_hole);

#endif

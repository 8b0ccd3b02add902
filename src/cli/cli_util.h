/* cli/cli_util.h — small helpers the svam subcommands share. */
#ifndef SVAM_CLI_UTIL_H
#define SVAM_CLI_UTIL_H
#include <stdio.h>

/* Write s to f as a JSON string literal (quotes, backslashes and control characters
 * escaped). */
void svam_cli_json_string(FILE *f, const char *s);

#endif

/* fuzz/fuzz_common.h — the property every reader fuzzer checks: a reader either returns a
 * valid mesh (triangles > 0, every index < nv, every coordinate finite) or an error with
 * a message and a zeroed output; sanitizers catch the rest (overflows, leaks, UB). */
#ifndef SVAM_FUZZ_COMMON_H
#define SVAM_FUZZ_COMMON_H

#include "svam/io.h"
#include <math.h>
#include <stdint.h>
#include <string.h>

static void fuzz_require(int ok)
{
    if (!ok)
        __builtin_trap();
}

static int fuzz_read(const uint8_t *data, size_t size, const char *name, svam_mesh_format fmt)
{
    svam_ctx ctx;
    svam_mesh m;
    svam_read_options opt;
    svam_status s;
    size_t i;
    svam_ctx_init(&ctx);
    svam_read_options_init(&opt);
    opt.max_triangles = (size_t)1 << 20; /* keep each run small */
    s = svam_io_read_mesh_memory(&ctx, data, size, name, fmt, &opt, &m);
    if (s != SVAM_OK) {
        fuzz_require(m.V == NULL && m.T == NULL && m.nv == 0 && m.nt == 0);
        fuzz_require(ctx.message[0] != '\0' && strstr(ctx.message, name) != NULL);
        fuzz_require(s == SVAM_E_PARSE || s == SVAM_E_LIMIT || s == SVAM_E_NOMEM ||
                     s == SVAM_E_UNSUPPORTED);
        return 0;
    }
    fuzz_require(m.nt > 0 && m.nt <= opt.max_triangles);
    for (i = 0; i < 3 * m.nt; i++)
        fuzz_require(m.T[i] < m.nv);
    for (i = 0; i < 3 * m.nv; i++)
        fuzz_require(isfinite(m.V[i]));
    svam_mesh_free(&ctx, &m);
    return 0;
}

#endif

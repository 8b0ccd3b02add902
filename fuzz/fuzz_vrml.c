/* fuzz/fuzz_vrml.c — libFuzzer target for the VRML 2.0 reader (format fixed, so that every
 * input reaches that parser), plus the auto-detecting entry on the same bytes.
 * Based on: libFuzzer's LLVMFuzzerTestOneInput contract. */
#include "fuzz_common.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fuzz_read(data, size, "fuzz.wrl", SVAM_FORMAT_VRML);
    fuzz_read(data, size, "fuzz.wrl", SVAM_FORMAT_AUTO);
    return 0;
}

/* fuzz/fuzz_obj.c — libFuzzer target for the obj reader (format fixed, so that every
 * input reaches that parser), plus the auto-detecting entry on the same bytes.
 * Based on: libFuzzer's LLVMFuzzerTestOneInput contract. */
#include "fuzz_common.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fuzz_read(data, size, "fuzz.obj", SVAM_FORMAT_OBJ);
    fuzz_read(data, size, "fuzz.obj", SVAM_FORMAT_AUTO);
    return 0;
}

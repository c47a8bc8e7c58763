/* libFuzzer entry point of one harness: compiled with -DCS_FUZZ_MAIN=<reader> (see fuzz/fuzz.h). */
#include "fuzz.h"

#define CAT2(a, b) a##b
#define CAT(a, b) CAT2(a, b)

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) { return CAT(csi_fuzz_, CS_FUZZ_MAIN)(data, size); }

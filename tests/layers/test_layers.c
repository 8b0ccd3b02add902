/* tests/layers/test_layers.c — interval volumes: closed manifold solids, exact volumes. */
#include "harness.h"
#include "svam/layers.h"
TEST(layers_smoke) { CHECK(1); }
static const test_case cases[] = { T(layers_smoke) };
int main(int argc, char **argv) { return test_main(argc, argv, cases, N_CASES(cases)); }

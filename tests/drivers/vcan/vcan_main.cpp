// main() of the vcan test binaries: skips (exit 77) without vcan, says where it runs.
#define DOCTEST_CONFIG_IMPLEMENT
#include "vcan_support.hpp"

int main(int argc, char** argv) { return wbc::test::vcanTestMain(argc, argv); }

// A deliberately oversized bare-metal image, never built by default: 132 KiB of state marked
// BM_DTCM, 4 KiB more than the DTCM region of mps2_an500.ld holds. The ctest
// baremetal_dtcm_overflow_fails_the_link builds it and expects the linker to refuse it, which
// is what guards the controller's state (the same region) against growing past 128 KiB.
#include <cstdint>

#include "bm_runtime.h"

namespace {
BM_DTCM volatile std::uint8_t g_state[132 * 1024];
}  // namespace

int main() {
  g_state[sizeof(g_state) - 1] = 1;
  return g_state[0];
}

// A fixed number of control steps, for instruction counts with valgrind --tool=callgrind
// (scripts/bench-controller.sh runs it twice and divides the difference by the step count,
// so that the set-up cancels). Usage: wbc_callgrind_controller balance|dual-arm STEPS
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "controller_fixture.hpp"

int main(int argc, char** argv) {
  using namespace wbc;
  if (argc != 3 || (std::strcmp(argv[1], "balance") != 0 && std::strcmp(argv[1], "dual-arm") != 0)) {
    std::fprintf(stderr, "usage: wbc_callgrind_controller balance|dual-arm STEPS\n");
    return 2;
  }
  char* end = nullptr;
  const long steps = std::strtol(argv[2], &end, 10);
  if (end == argv[2] || *end != '\0' || steps < 0 || steps > 10000000) {
    std::fprintf(stderr, "wbc_callgrind_controller: STEPS must be an integer in [0, 1e7], got '%s'\n", argv[2]);
    return 2;
  }
  const bool dual = std::strcmp(argv[1], "dual-arm") == 0;
  bench::tl::BalanceController& c = dual ? bench::dualArmController() : bench::activeController();
  const auto& x = dual ? bench::holdingSnapshots() : bench::snapshots();
  std::uint32_t& cycle = dual ? bench::dualArmCycle() : bench::activeCycle();
  bench::tl::Command cmd;
  ControllerStatus st;
  unsigned flags = 0;
  for (long k = 0; k < steps; ++k) {
    if (dual) bench::keepObjectMoving(c, static_cast<std::size_t>(k));
    (void)c.step(bench::nextSnapshot(x, static_cast<std::size_t>(k), cycle), cmd, st);
    flags |= st.fault_flags;
  }
  std::printf("%s: %ld steps, flags seen 0x%x\n", argv[1], steps, flags);
  if (c.safeMode()) {
    std::fprintf(stderr, "wbc_callgrind_controller: the controller went to safe mode (flags 0x%x): the count is not of the control step\n",
                 flags);
    return 1;
  }
  if (dual && (flags & control::kFlagGraspLost) != 0u) {
    std::fprintf(stderr, "wbc_callgrind_controller: the grasp was lost: the count is not of the dual-arm step\n");
    return 1;
  }
  return 0;
}

// wbc_can_broker: opens raw CAN FD sockets for processes that cannot, and hands them over
// (drivers/include/wbc/drivers/can_broker.hpp). Used to run the aarch64 wbc_board under
// qemu-aarch64, whose system-call layer refuses the SOL_CAN_RAW socket options:
//
//   wbc_can_broker --socket /tmp/wbc-can-broker &
//   WBC_CAN_BROKER=/tmp/wbc-can-broker qemu-aarch64-static -L /usr/aarch64-linux-gnu wbc_board ...
//
//   wbc_can_broker --socket PATH [--max-requests N] [--quiet]
// Runs until SIGINT/SIGTERM or N sockets were handed out. Exit status: 0, 1 cannot listen, 2 usage.
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "wbc/drivers/can_broker.hpp"

namespace {
volatile bool g_stop = false;
extern "C" void onSignal(int) { g_stop = true; }
}  // namespace

int main(int argc, char** argv) {
  const char* path = nullptr;
  long max_requests = 0;
  bool verbose = true;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--socket") == 0 && i + 1 < argc) {
      path = argv[++i];
    } else if (std::strcmp(argv[i], "--max-requests") == 0 && i + 1 < argc) {
      char* end = nullptr;
      max_requests = std::strtol(argv[++i], &end, 10);
      if (end == nullptr || *end != '\0' || max_requests < 0) {
        std::fprintf(stderr, "wbc_can_broker: --max-requests '%s': not a count >= 0\n", argv[i]);
        return 2;
      }
    } else if (std::strcmp(argv[i], "--quiet") == 0) {
      verbose = false;
    } else {
      std::fprintf(stderr, "usage: wbc_can_broker --socket PATH [--max-requests N] [--quiet]\n");
      return std::strcmp(argv[i], "--help") == 0 ? 0 : 2;
    }
  }
  if (path == nullptr) {
    std::fprintf(stderr, "usage: wbc_can_broker --socket PATH [--max-requests N] [--quiet]\n");
    return 2;
  }
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  std::fprintf(stderr, "wbc_can_broker: listening on %s\n", path);
  return wbc::drivers::runCanBroker(path, &g_stop, max_requests, verbose);
}

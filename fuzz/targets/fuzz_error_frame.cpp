// Fuzz target: the SocketCAN error-frame decoder (any id, flags, length, payload).
#include <cstdlib>

#include "fuzz_input.hpp"
#include "wbc/drivers/error_frames.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  wbc::fuzz::Input in(data, size);
  wbc::drivers::CanFrame f = in.frame();
  f.id |= static_cast<std::uint32_t>(in.byte()) << 3;  // error classes use bits up to 0x200
  wbc::drivers::BusErrorEvents e;
  const bool ok = wbc::drivers::decodeErrorFrame(f, e);
  if (ok != ((f.flags & wbc::drivers::CanFrame::kError) != 0 && (f.flags & wbc::drivers::CanFrame::kFd) == 0 && f.len == 8))
    std::abort();
  return 0;
}

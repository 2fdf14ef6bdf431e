// Fuzz target: the state-frame decoder. Invariant: whatever decodes re-encodes to the very same
// bytes (the layout is canonical: reserved bits zero, source byte = identifier, CRC over both).
#include <cstdlib>

#include "fuzz_input.hpp"
#include "wbc/drivers/joint_protocol.hpp"

namespace proto = wbc::drivers::proto;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  wbc::fuzz::Input in(data, size);
  const wbc::drivers::CanFrame f = in.frame();
  int bus = 0, node = 0;
  if (!proto::parseStateId(f.id, bus, node)) {
    bus = static_cast<int>((f.id >> 4) & 7);
    node = static_cast<int>(f.id & 7) + 1;
  }
  proto::StateFrameData d;
  if (proto::decodeState(f, bus, node, d) != proto::DecodeStatus::kOk) return 0;
  wbc::drivers::CanFrame g;
  if (proto::encodeState(d, bus, node, g) != proto::EncodeStatus::kOk) std::abort();
  if (g.id != f.id || g.len != f.len) std::abort();
  for (int i = 0; i < proto::kStateLength; ++i)
    if (g.data[i] != f.data[i]) std::abort();
  return 0;
}

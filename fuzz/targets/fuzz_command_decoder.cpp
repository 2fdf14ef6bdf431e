// Fuzz target: the command-frame decoder. Invariant: whatever decodes re-encodes to the very same
// 48 bytes, and every decoded value is finite and inside the wire range.
#include <cmath>
#include <cstdlib>

#include "fuzz_input.hpp"
#include "wbc/drivers/joint_protocol.hpp"

namespace proto = wbc::drivers::proto;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  wbc::fuzz::Input in(data, size);
  const wbc::drivers::CanFrame f = in.frame();
  const int bus = static_cast<int>(f.id & 7);
  proto::CommandFrameData d;
  if (proto::decodeCommand(f, bus, d) != proto::DecodeStatus::kOk) return 0;
  for (int i = 0; i < d.num_slots; ++i) {
    const proto::CommandSlot& s = d.slots[static_cast<std::size_t>(i)];
    if (!std::isfinite(s.torque_Nm) || std::abs(s.torque_Nm) > 327.68 || !(s.damping_Nm_s_per_rad >= 0.0) ||
        s.damping_Nm_s_per_rad > 655.35)
      std::abort();
  }
  wbc::drivers::CanFrame g;
  if (proto::encodeCommand(d, bus, g) != proto::EncodeStatus::kOk) std::abort();
  for (int i = 0; i < proto::kCommandLength; ++i)
    if (g.data[i] != f.data[i]) std::abort();
  return 0;
}

// Fuzz target: the joints' side: an emulated bus fed arbitrary frames on its command identifier.
// Invariants: a node only ever applies a command slot that decoded with a valid CRC (checked by
// re-decoding the frame), torque stays within the drive limit, and the bus never answers more
// than one state frame per node per accepted command.
#include <cmath>
#include <cstdlib>

#include "fuzz_input.hpp"
#include "wbc/drivers/joint_emulator.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace wbc::drivers;
  EmulatorBus bus;
  EmulatedJointConfig cfg;
  bus.configure(1, 6, cfg, 1'000'000, 1'500'000, 0);
  wbc::fuzz::Input in(data, size);
  std::uint64_t now = 0;
  for (int steps = 0; steps < 2048 && !in.empty(); ++steps) {
    CanFrame f = in.frame();
    if ((f.flags & 0x10) == 0) f.id = proto::commandId(1);  // mostly on the bus's identifier
    const std::uint64_t accepted = bus.counters().commands_accepted;
    OutQueue out;
    bus.onFrame(f, now, now + static_cast<std::uint64_t>(in.byte()) * 10'000, 0, nullptr, out);
    if (bus.counters().commands_accepted != accepted) {
      proto::CommandFrameData d;
      if (proto::decodeCommand(f, 1, d) != proto::DecodeStatus::kOk) std::abort();  // applied a bad frame
      if (out.count != 6) std::abort();
      for (int n = 1; n <= 6; ++n) {
        const proto::CommandSlot& got = bus.node(n).lastCommand();
        const proto::CommandSlot& want = d.slots[static_cast<std::size_t>(n - 1)];
        if (got.torque_Nm != want.torque_Nm || got.mode != want.mode) std::abort();
      }
    } else if (out.count != 0) {
      std::abort();  // answered a frame it did not accept
    }
    now += 1'000'000;
    bus.advanceTo(now);
    for (int n = 1; n <= 6; ++n)
      if (!(std::abs(bus.node(n).appliedTorque_Nm()) <= cfg.torque_limit_Nm)) std::abort();
  }
  return 0;
}

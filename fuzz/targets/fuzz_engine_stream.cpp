// Fuzz target: the controller-side engine fed an arbitrary stream of frames (state, error,
// anything) on its four buses, interleaved with read/write cycles. Invariants: no counter ever
// decreases, health is always one of the defined values, a kOk joint has finite values, and the
// command frames it builds always decode.
#include <cmath>
#include <cstdlib>
#include <cstring>

#include "fuzz_input.hpp"
#include "wbc/drivers/joint_bus_engine.hpp"

namespace {
using namespace wbc::drivers;
using wbc::JointMode;

template <class T>
void mustNotDecrease(const T& before, const T& after) {
  std::uint64_t a[sizeof(T) / 8], b[sizeof(T) / 8];
  std::memcpy(a, &before, sizeof(T));
  std::memcpy(b, &after, sizeof(T));
  for (std::size_t i = 0; i < sizeof(T) / 8; ++i)
    if (b[i] < a[i]) std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const char* names[4] = {"can0", "can1", "can2", "can3"};
  static JointDriverConfig config = [] {
    JointDriverConfig c = toroLikeDriverConfig(names);
    c.restart_holdoff_cycles = 3;
    c.recovery_timeout_cycles = 5;
    return c;
  }();
  JointBusEngine engine;
  if (engine.configure(config, 25) != wbc::hal::HalStatus::kOk) std::abort();
  wbc::fuzz::Input in(data, size);
  JointMode mode[25];
  double tau[25], damp[25];
  for (int j = 0; j < 25; ++j) {
    mode[j] = JointMode::kTorque;
    tau[j] = 1.0;
    damp[j] = 0.5;
  }
  JointCounters jc_before[25];
  BusCounters bc_before[4];
  for (int steps = 0; steps < 4096 && !in.empty(); ++steps) {
    for (int j = 0; j < 25; ++j) jc_before[j] = engine.jointCounters(j);
    for (int b = 0; b < 4; ++b) bc_before[b] = engine.busCounters(b);
    const std::uint8_t op = in.byte();
    const int bus = op & 3;
    switch ((op >> 2) % 4) {
      case 0:
      case 1: engine.onFrame(bus, in.frame(), 0); break;
      case 2: {  // a whole cycle: close the reads, write commands
        engine.finishRead();
        std::array<CanFrame, proto::kMaxBuses> frames{};
        std::array<bool, proto::kMaxBuses> send{};
        tau[op % 25] = static_cast<double>(static_cast<std::int8_t>(in.byte())) * 3.0;
        engine.buildCommands(mode, tau, damp, frames, send);
        for (int b = 0; b < 4; ++b) {
          if (!send[static_cast<std::size_t>(b)]) continue;
          proto::CommandFrameData d;
          if (proto::decodeCommand(frames[static_cast<std::size_t>(b)], b, d) != proto::DecodeStatus::kOk) std::abort();
          engine.noteSent(b, (op & 0x80) == 0);
        }
        if ((op & 0x40) != 0) engine.requestReenable();
        break;
      }
      case 3: {  // a state frame made valid for a random node, counter and echo
        proto::StateFrameData s;
        s.counter = in.byte();
        s.echo = in.byte();
        s.mode = static_cast<JointMode>(in.byte() % 3);
        s.position_rad = static_cast<double>(static_cast<std::int8_t>(in.byte()));
        CanFrame f;
        if (proto::encodeState(s, bus, 1 + (op >> 4) % 7, f) == proto::EncodeStatus::kOk) engine.onFrame(bus, f, 0);
        break;
      }
    }
    for (int j = 0; j < 25; ++j) {
      mustNotDecrease(jc_before[j], engine.jointCounters(j));
      const JointReading& r = engine.reading(j);
      if (static_cast<int>(r.health) > 4) std::abort();
      if (r.health == wbc::ChannelHealth::kOk &&
          (!std::isfinite(r.position_rad) || !std::isfinite(r.velocity_rad_s) || !std::isfinite(r.torque_Nm)))
        std::abort();
    }
    for (int b = 0; b < 4; ++b) mustNotDecrease(bc_before[b], engine.busCounters(b));
  }
  return 0;
}

// Driver benchmarks (Google Benchmark). Figures and commands: docs/drivers.md.
//
//   BM_Codec*            one frame encoded / decoded (CRC included)
//   BM_EngineCycle       the protocol work of one 25-joint cycle without I/O: 25 state frames
//                        decoded and checked, the cycle closed, 4 command frames built
//   BM_DriverCycleVcan   CanJointDriver::read() + write() for 25 joints on 4 vcan buses, the
//                        emulated joints answering in between (their time is not counted);
//                        reports system calls per cycle. Needs vcan (scripts/vcan-run.sh).
#include <benchmark/benchmark.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>
#include <linux/can.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <memory>

#include "wbc/drivers/can_joint_driver.hpp"
#include "wbc/drivers/joint_emulator.hpp"

namespace {

using namespace wbc::drivers;
constexpr int NJ = 25;

JointDriverConfig benchConfig() {
  const char* names[4] = {"wbcvcan0", "wbcvcan1", "wbcvcan2", "wbcvcan3"};
  return toroLikeDriverConfig(names);
}

void BM_CodecEncodeState(benchmark::State& state) {
  proto::StateFrameData s;
  s.position_rad = 0.5;
  s.velocity_rad_s = -1.25;
  s.torque_Nm = 12.0;
  CanFrame f;
  for (auto _ : state) {
    s.counter = static_cast<std::uint8_t>(s.counter + 1);
    benchmark::DoNotOptimize(proto::encodeState(s, 2, 3, f));
    benchmark::DoNotOptimize(f.data[14]);
  }
}
BENCHMARK(BM_CodecEncodeState);

void BM_CodecDecodeState(benchmark::State& state) {
  proto::StateFrameData s;
  s.position_rad = 0.5;
  CanFrame f;
  proto::encodeState(s, 2, 3, f);
  proto::StateFrameData d;
  for (auto _ : state) benchmark::DoNotOptimize(proto::decodeState(f, 2, 3, d));
}
BENCHMARK(BM_CodecDecodeState);

void BM_CodecEncodeCommand(benchmark::State& state) {
  proto::CommandFrameData c;
  c.num_slots = 7;
  for (auto& s : c.slots) s = proto::CommandSlot{wbc::JointMode::kTorque, false, 3.5, 1.0};
  CanFrame f;
  for (auto _ : state) {
    c.counter = static_cast<std::uint8_t>(c.counter + 1);
    benchmark::DoNotOptimize(proto::encodeCommand(c, 2, f));
  }
}
BENCHMARK(BM_CodecEncodeCommand);

void BM_CodecDecodeCommand(benchmark::State& state) {
  proto::CommandFrameData c;
  c.num_slots = 7;
  CanFrame f;
  proto::encodeCommand(c, 2, f);
  proto::CommandFrameData d;
  for (auto _ : state) benchmark::DoNotOptimize(proto::decodeCommand(f, 2, d));
}
BENCHMARK(BM_CodecDecodeCommand);

void BM_EngineCycle(benchmark::State& state) {
  auto engine = std::make_unique<JointBusEngine>();
  engine->configure(benchConfig(), NJ);
  std::array<CanFrame, proto::kMaxBuses> frames{};
  std::array<bool, proto::kMaxBuses> send{};
  wbc::JointMode mode[NJ];
  double tau[NJ], damp[NJ];
  for (int j = 0; j < NJ; ++j) {
    mode[j] = wbc::JointMode::kTorque;
    tau[j] = 0.1 * j;
    damp[j] = 1.0;
  }
  // The 25 answers of one cycle, prepared once; their counters and echoes are patched per cycle.
  std::array<CanFrame, NJ> answers{};
  std::array<int, NJ> bus_of{};
  std::array<int, NJ> node_of{};
  const JointDriverConfig cfg = benchConfig();
  for (int b = 0, j = 0; b < 4; ++b)
    for (int n = 1; n <= cfg.buses[static_cast<std::size_t>(b)].num_nodes; ++n, ++j) {
      bus_of[static_cast<std::size_t>(j)] = b;
      node_of[static_cast<std::size_t>(j)] = n;
    }
  proto::StateFrameData s;
  s.mode = wbc::JointMode::kTorque;
  std::uint8_t alive = 0;
  for (auto _ : state) {
    engine->buildCommands(mode, tau, damp, frames, send);
    for (int b = 0; b < 4; ++b) engine->noteSent(b, true);
    s.counter = alive++;
    for (int j = 0; j < NJ; ++j) {
      const auto k = static_cast<std::size_t>(j);
      s.echo = engine->lastCommandCounter(bus_of[k]);
      s.position_rad = 0.01 * j;
      proto::encodeState(s, bus_of[k], node_of[k], answers[k]);  // the joints' side, counted too
      engine->onFrame(bus_of[k], answers[k], 0);
    }
    engine->finishRead();
    benchmark::DoNotOptimize(engine->reading(24).position_rad);
  }
  state.counters["frames_per_cycle"] = 29;
}
BENCHMARK(BM_EngineCycle);

bool vcanPresent() {
  const int fd = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (fd < 0) return false;
  ::close(fd);
  for (const char* n : {"wbcvcan0", "wbcvcan1", "wbcvcan2", "wbcvcan3"})
    if (if_nametoindex(n) == 0) return false;
  return true;
}

void BM_DriverCycleVcan(benchmark::State& state) {
  if (!vcanPresent()) {
    state.SkipWithError("no vcan interfaces wbcvcan0..3 (run through scripts/vcan-run.sh)");
    return;
  }
  const JointDriverConfig cfg = benchConfig();
  auto driver = std::make_unique<CanJointDriver<NJ>>(cfg);
  auto emulator = std::make_unique<JointEmulator>();
  if (emulator->open(emulatorConfigFor(cfg), 0) != wbc::hal::HalStatus::kOk || driver->configure() != wbc::hal::HalStatus::kOk ||
      driver->activate() != wbc::hal::HalStatus::kOk) {
    state.SkipWithError("cannot open the vcan sockets");
    return;
  }
  auto meas = std::make_unique<wbc::JointMeasurements<NJ>>();
  auto cmd = std::make_unique<wbc::JointCommand<NJ>>();
  for (int j = 0; j < NJ; ++j) {
    cmd->mode[static_cast<std::size_t>(j)] = wbc::JointMode::kTorque;
    cmd->damping_Nm_s_per_rad[j] = 1.0;
  }
  std::uint64_t k = 0;
  std::uint64_t syscalls = 0;
  std::uint64_t fresh = 0;
  std::uint64_t commands_sent = 0;
  for (auto _ : state) {
    // Not timed: the joints take the previous command (once it is in their sockets) and answer;
    // then wait until every bus has answers queued for the driver.
    for (int tries = 0; tries < 1000; ++tries) {
      std::uint64_t got = 0;
      for (int b = 0; b < 4; ++b) got += static_cast<std::uint64_t>(emulator->collect(b, k * 1'000'000));
      if (got >= (k == 0 ? 0 : 4)) break;
      waitAnyReadable(&emulator->transport(0), 4, 1'000'000);
    }
    emulator->service(k * 1'000'000, k);
    if (k > 0)
      for (int b = 0; b < 4; ++b) waitAnyReadable(&driver->transport(b), 1, 100'000'000);
    const std::uint64_t s0 = driver->syscalls();
    const auto t0 = std::chrono::steady_clock::now();
    driver->read(*meas);
    cmd->torque_Nm[static_cast<int>(k % NJ)] = 0.5;
    driver->write(*cmd);
    const auto t1 = std::chrono::steady_clock::now();
    syscalls += driver->syscalls() - s0;
    commands_sent += 4;
    state.SetIterationTime(std::chrono::duration<double>(t1 - t0).count());
    for (int j = 0; j < NJ; ++j) fresh += meas->health[static_cast<std::size_t>(j)] == wbc::ChannelHealth::kOk ? 1u : 0u;
    ++k;
  }
  state.counters["syscalls_per_cycle"] = benchmark::Counter(static_cast<double>(syscalls) / static_cast<double>(k));
  state.counters["fresh_joints_per_cycle"] = benchmark::Counter(static_cast<double>(fresh) / static_cast<double>(k));
  benchmark::DoNotOptimize(commands_sent);
}
BENCHMARK(BM_DriverCycleVcan)->UseManualTime()->Unit(benchmark::kMicrosecond)->Iterations(20000);

}  // namespace

BENCHMARK_MAIN();

#pragma once
// Fault-injection scenarios, run on any Rig (in memory: test_engine_faults; over vcan:
// test_vcan_faults). Every step checks that (a) no counter ever decreases and (b) no corrupted
// command reaches a joint: whatever an emulated node applied must equal, field for field, the
// decoded command frame the controller sent with that counter.
//
// Target joints: per-joint faults hit bus 2 node 3 (joint 14, r_shoulder_roll); per-bus faults
// hit a whole bus. F is the first faulty emulator cycle; the controller reads the answers to
// cycle F at step F + 1, so "detected at F + 1" means detected one cycle after the fault.
#include <doctest/doctest.h>
#include <linux/can/error.h>

#include <array>
#include <cmath>
#include <cstring>
#include <memory>

#include "rig.hpp"

namespace wbc::test {

using drivers::BusState;
using drivers::FaultKind;
using drivers::FaultRule;
using drivers::FaultTarget;
using drivers::JointCounters;

inline constexpr int kTargetJoint = 14;  // bus 2, node 3
inline constexpr int kTargetBus = 2;
inline constexpr int kTargetNode = 3;
inline constexpr int kBusFirstJoint[4] = {0, 6, 12, 19};
inline constexpr int kBusJoints[4] = {6, 6, 7, 6};

/// All counters of both sides, as flat arrays of uint64 (every counter struct is only uint64).
struct Snapshot {
  std::array<drivers::JointCounters, NJ> joints{};
  std::array<drivers::BusCounters, 4> buses{};
  std::array<drivers::EmulatorBusCounters, 4> emulator{};
};

template <class T>
bool neverDecreased(const T& before, const T& after) {
  static_assert(sizeof(T) % sizeof(std::uint64_t) == 0, "counter structs hold only uint64");
  std::uint64_t a[sizeof(T) / 8];
  std::uint64_t b[sizeof(T) / 8];
  std::memcpy(a, &before, sizeof(T));
  std::memcpy(b, &after, sizeof(T));
  for (std::size_t i = 0; i < sizeof(T) / 8; ++i)
    if (b[i] < a[i]) return false;
  return true;
}

inline bool isUnchanged(const JointCounters& a, const JointCounters& b) { return std::memcmp(&a, &b, sizeof(a)) == 0; }

/// The command of controller cycle k: small torques, distinct per joint.
inline void makeCommand(std::uint64_t k, Command& c) {
  c.sequence = static_cast<std::uint32_t>(k);
  for (int j = 0; j < NJ; ++j) {
    c.mode[static_cast<std::size_t>(j)] = JointMode::kTorque;
    c.torque_Nm[j] = 0.5 * std::sin(0.01 * static_cast<double>(k) + 0.3 * j);
    c.damping_Nm_s_per_rad[j] = 1.0 + 0.01 * j;
  }
}

/// Drives a rig and checks the invariants each step.
template <class R>
class Run {
 public:
  template <class... A>
  explicit Run(A&&... args) : rig_(std::make_unique<R>(static_cast<A&&>(args)...)) {
    sent_ = std::make_unique<std::array<std::array<drivers::proto::CommandFrameData, 256>, 4>>();
    take(prev_);
  }
  R& rig() { return *rig_; }
  const drivers::JointBusEngine& engine() const { return rig_->engine(); }
  ChannelHealth h(int j) const { return meas_.health[static_cast<std::size_t>(j)]; }
  const Measurements& meas() const { return meas_; }
  const JointCounters& jc(int j) const { return rig_->engine().jointCounters(j); }
  const drivers::BusCounters& bc(int b) const { return rig_->engine().busCounters(b); }
  std::uint64_t cycle() const { return rig_->cycle(); }
  Command& command() { return cmd_; }
  bool use_own_command = false;
  std::uint64_t corrupted_commands_applied = 0;
  std::uint64_t counters_decreased = 0;

  void step() {
    if (!use_own_command) makeCommand(rig_->cycle(), cmd_);
    std::array<std::uint64_t, 4 * drivers::proto::kMaxNodesPerBus> applied_before{};
    for (int b = 0; b < 4; ++b)
      for (int n = 1; n <= kBusJoints[b]; ++n)
        applied_before[static_cast<std::size_t>(b * 8 + n - 1)] = rig_->emulatorBus(b).node(n).commandsApplied();
    const std::array<std::uint64_t, 4> tx_before = {bc(0).tx_frames, bc(1).tx_frames, bc(2).tx_frames, bc(3).tx_frames};
    rig_->step(cmd_, meas_);
    for (int b = 0; b < 4; ++b) {
      if (bc(b).tx_frames == tx_before[static_cast<std::size_t>(b)]) continue;
      drivers::proto::CommandFrameData d;
      REQUIRE(drivers::proto::decodeCommand(rig_->lastCommandFrame(b), b, d) == drivers::proto::DecodeStatus::kOk);
      (*sent_)[static_cast<std::size_t>(b)][d.counter] = d;
    }
    // No corrupted (or invented) command passes: what a node applied is what was sent.
    for (int b = 0; b < 4; ++b) {
      for (int n = 1; n <= kBusJoints[b]; ++n) {
        const drivers::EmulatedJointNode& node = rig_->emulatorBus(b).node(n);
        if (node.commandsApplied() == applied_before[static_cast<std::size_t>(b * 8 + n - 1)]) continue;
        const drivers::proto::CommandSlot& want =
            (*sent_)[static_cast<std::size_t>(b)][node.lastCommandCounter()].slots[static_cast<std::size_t>(n - 1)];
        const drivers::proto::CommandSlot& got = node.lastCommand();
        if (want.mode != got.mode || want.clear_latch != got.clear_latch || want.torque_Nm != got.torque_Nm ||
            want.damping_Nm_s_per_rad != got.damping_Nm_s_per_rad)
          ++corrupted_commands_applied;
      }
    }
    Snapshot now;
    take(now);
    bool ok = true;
    for (int j = 0; j < NJ; ++j) ok = ok && neverDecreased(prev_.joints[static_cast<std::size_t>(j)], now.joints[static_cast<std::size_t>(j)]);
    for (int b = 0; b < 4; ++b) {
      ok = ok && neverDecreased(prev_.buses[static_cast<std::size_t>(b)], now.buses[static_cast<std::size_t>(b)]);
      ok = ok && neverDecreased(prev_.emulator[static_cast<std::size_t>(b)], now.emulator[static_cast<std::size_t>(b)]);
    }
    if (!ok) ++counters_decreased;
    prev_ = now;
  }
  void steps(int n) {
    for (int i = 0; i < n; ++i) step();
  }

  /// 30 clean cycles; then everything must be healthy and no error counted.
  void warmup() {
    steps(30);
    REQUIRE(allHealthy());
    REQUIRE(errorFree());
  }
  bool allHealthy() const {
    for (int j = 0; j < NJ; ++j)
      if (h(j) != ChannelHealth::kOk) return false;
    return true;
  }
  bool healthyExceptBus(int bus) const {
    for (int j = 0; j < NJ; ++j) {
      if (j >= kBusFirstJoint[bus] && j < kBusFirstJoint[bus] + kBusJoints[bus]) continue;
      if (h(j) != ChannelHealth::kOk) return false;
    }
    return true;
  }
  bool healthyExcept(int joint) const {
    for (int j = 0; j < NJ; ++j)
      if (j != joint && h(j) != ChannelHealth::kOk) return false;
    return true;
  }
  bool busHealth(int bus, ChannelHealth want) const {
    for (int j = kBusFirstJoint[bus]; j < kBusFirstJoint[bus] + kBusJoints[bus]; ++j)
      if (h(j) != want) return false;
    return true;
  }
  /// No frame lost, corrupted, repeated, reordered, delayed or unknown, on either side.
  bool errorFree() const {
    const JointCounters t = engine().totalJointCounters();
    const drivers::BusCounters b = engine().totalBusCounters();
    std::uint64_t e = 0;
    for (int k = 0; k < 4; ++k) {
      const drivers::EmulatorBusCounters& c = rig_->emulatorBus(k).counters();
      e += c.crc_errors + c.malformed + c.repeated + c.reordered + c.too_old + c.lost + c.stale + c.send_failed + c.queue_overflows;
    }
    return t.crc_errors + t.wrong_source + t.malformed + t.repeated + t.reordered + t.too_old + t.lost + t.delayed +
                   t.stale_events + b.unknown_id + b.tx_failed + b.socket_drops + b.error_frames + e ==
               0 &&
           corrupted_commands_applied == 0 && counters_decreased == 0;
  }
  void addRule(FaultKind kind, FaultTarget target, int bus, int node, std::uint64_t first, std::uint64_t last, int param = 0) {
    FaultRule r;
    r.kind = kind;
    r.target = target;
    r.bus = bus;
    r.node = node;
    r.first_cycle = first;
    r.last_cycle = last;
    r.param = param;
    REQUIRE(rig_->faults().add(r));
  }
  /// Finishes a scenario: the invariants held throughout.
  void checkInvariants() const {
    CHECK(corrupted_commands_applied == 0);
    CHECK(counters_decreased == 0);
  }

 private:
  void take(Snapshot& s) const {
    for (int j = 0; j < NJ; ++j) s.joints[static_cast<std::size_t>(j)] = rig_->engine().jointCounters(j);
    for (int b = 0; b < 4; ++b) {
      s.buses[static_cast<std::size_t>(b)] = rig_->engine().busCounters(b);
      s.emulator[static_cast<std::size_t>(b)] = rig_->emulatorBus(b).counters();
    }
  }
  std::unique_ptr<R> rig_;
  std::unique_ptr<std::array<std::array<drivers::proto::CommandFrameData, 256>, 4>> sent_;
  Measurements meas_;
  Command cmd_;
  Snapshot prev_;
};

inline drivers::CanFrame errorFrame(std::uint32_t error_class, std::uint8_t controller_bits) {
  drivers::CanFrame f;
  f.flags = drivers::CanFrame::kError;
  f.id = error_class;
  f.len = 8;
  f.data[1] = controller_bits;
  return f;
}

/// A protocol-violation error frame (CAN_ERR_PROT) of the given type and location.
inline drivers::CanFrame protocolErrorFrame(std::uint8_t type, std::uint8_t location) {
  drivers::CanFrame f = errorFrame(CAN_ERR_PROT, 0);
  f.data[2] = type;
  f.data[3] = location;
  return f;
}

inline constexpr int kTestClearCycles = 20;  // testDriverConfig: degraded_clear_cycles, babble_clear_cycles

// ---- the scenarios (doctest test-case templates over the rig type) -------------------------------

TEST_CASE_TEMPLATE_DEFINE("GIVEN a clean bus WHEN 200 cycles run THEN every joint is fresh and nothing is counted wrong", R,
                          clean_case) {
  Run<R> run;
  run.steps(200);
  CHECK(run.allHealthy());
  CHECK(run.errorFree());
  const JointCounters t = run.engine().totalJointCounters();
  CHECK(t.frames_accepted == 25u * 199u);  // the first read has nothing yet
  CHECK(t.held_cycles == 0);
  for (int b = 0; b < 4; ++b) {
    CHECK(run.rig().emulatorBus(b).counters().commands_accepted == 200);
    for (int n = 1; n <= kBusJoints[b]; ++n) {
      CHECK(run.rig().emulatorBus(b).node(n).commandsApplied() == 200);
      CHECK(!run.rig().emulatorBus(b).node(n).latched());
    }
  }
  // The measurements are the emulated joints' state (quantised: 1 urad, 1 mrad/s, 0.01 N m).
  for (int b = 0; b < 4; ++b) {
    for (int n = 1; n <= kBusJoints[b]; ++n) {
      const int j = kBusFirstJoint[b] + n - 1;
      CHECK(std::abs(run.meas().position_rad[j] - run.rig().emulatorBus(b).node(n).position_rad()) < 0.01);
    }
  }
  CHECK(!run.engine().safeMode());
}

TEST_CASE_TEMPLATE_DEFINE("GIVEN one joint's state frame dropped once or twice WHEN read THEN held for those cycles, lost counted, no stale",
                          R, drop_short) {
  for (int len = 1; len <= 2; ++len) {
    CAPTURE(len);
    Run<R> run;
    run.warmup();
    const std::uint64_t F = run.cycle();
    run.addRule(FaultKind::kDrop, FaultTarget::kState, kTargetBus, kTargetNode, F, F + static_cast<std::uint64_t>(len) - 1);
    run.step();  // emulator cycle F: the answer is dropped
    for (int i = 0; i < len; ++i) {
      run.step();
      CHECK(run.h(kTargetJoint) == ChannelHealth::kHeld);  // detected at once: 1 cycle
      CHECK(run.healthyExcept(kTargetJoint));
    }
    run.step();
    CHECK(run.h(kTargetJoint) == ChannelHealth::kOk);
    run.steps(10);
    CHECK(run.jc(kTargetJoint).lost == static_cast<std::uint64_t>(len));
    CHECK(run.jc(kTargetJoint).held_cycles == static_cast<std::uint64_t>(len));
    CHECK(run.jc(kTargetJoint).stale_events == 0);
    CHECK(!run.engine().safeMode());
    run.checkInvariants();
  }
}

TEST_CASE_TEMPLATE_DEFINE("GIVEN a joint silent for 5 cycles WHEN read THEN held twice, stale on the 3rd cycle, safe mode, back after re-enable",
                          R, drop_long) {
  Run<R> run;
  run.warmup();
  const std::uint64_t F = run.cycle();
  run.addRule(FaultKind::kDrop, FaultTarget::kState, kTargetBus, kTargetNode, F, F + 4);
  run.step();
  run.step();
  CHECK(run.h(kTargetJoint) == ChannelHealth::kHeld);
  run.step();
  CHECK(run.h(kTargetJoint) == ChannelHealth::kHeld);
  CHECK(!run.engine().safeMode());
  run.step();
  CHECK(run.h(kTargetJoint) == ChannelHealth::kStale);  // detected as stale on the 3rd cycle
  CHECK(run.engine().safeMode());
  CHECK(run.jc(kTargetJoint).stale_events == 1);
  run.steps(2);
  CHECK(run.h(kTargetJoint) == ChannelHealth::kStale);
  run.step();
  CHECK(run.h(kTargetJoint) == ChannelHealth::kOk);
  CHECK(run.engine().safeMode());  // latched until the controller re-enables
  CHECK(run.rig().requestReenable());
  run.steps(3);
  CHECK(!run.engine().safeMode());
  CHECK(run.allHealthy());
  CHECK(run.jc(kTargetJoint).lost == 5);
  CHECK(run.jc(kTargetJoint).stale_cycles == 3);
  run.checkInvariants();
}

TEST_CASE_TEMPLATE_DEFINE("GIVEN a node that never answers WHEN activated THEN it stays missing and safe mode comes after the startup grace",
                          R, silent_node) {
  Run<R> run;
  const int joint = 24;  // bus 3 node 6
  run.addRule(FaultKind::kDrop, FaultTarget::kState, 3, 6, 0, UINT64_MAX);
  int safe_at = -1;
  for (int k = 0; k < 12; ++k) {
    run.step();
    CHECK(run.h(joint) == ChannelHealth::kMissing);
    if (safe_at < 0 && run.engine().safeMode()) safe_at = k;
  }
  CHECK(safe_at >= 0);
  CHECK(safe_at <= 4);  // startup grace: hold budget + 1 cycle after the first answers are due
  CHECK(run.jc(joint).missing_cycles == 12);
  CHECK(run.healthyExcept(joint));
  CHECK(!run.rig().requestReenable());
  run.checkInvariants();
}

TEST_CASE_TEMPLATE_DEFINE("GIVEN a node falling silent for good WHEN read THEN stale from the 3rd cycle on", R, falls_silent) {
  Run<R> run;
  run.warmup();
  const std::uint64_t F = run.cycle();
  run.addRule(FaultKind::kDrop, FaultTarget::kState, kTargetBus, kTargetNode, F, UINT64_MAX);
  run.step();
  run.steps(2);
  CHECK(run.h(kTargetJoint) == ChannelHealth::kHeld);
  run.step();
  CHECK(run.h(kTargetJoint) == ChannelHealth::kStale);
  run.steps(17);
  CHECK(run.h(kTargetJoint) == ChannelHealth::kStale);
  CHECK(run.jc(kTargetJoint).stale_cycles == 18);
  CHECK(run.jc(kTargetJoint).stale_events == 1);
  CHECK(run.engine().safeMode());
  CHECK(!run.rig().requestReenable());
  run.checkInvariants();
}

TEST_CASE_TEMPLATE_DEFINE("GIVEN a whole bus's state frames dropped WHEN read THEN all its joints held, then stale on the 3rd cycle", R,
                          drop_bus) {
  Run<R> run;
  run.warmup();
  std::uint64_t F = run.cycle();
  run.addRule(FaultKind::kDrop, FaultTarget::kState, 1, 0, F, F);
  run.step();
  run.step();
  CHECK(run.busHealth(1, ChannelHealth::kHeld));
  CHECK(run.healthyExceptBus(1));
  run.step();
  CHECK(run.allHealthy());
  F = run.cycle();
  run.addRule(FaultKind::kDrop, FaultTarget::kState, 1, 0, F, F + 4);
  run.step();
  run.steps(2);
  CHECK(run.busHealth(1, ChannelHealth::kHeld));
  run.step();
  CHECK(run.busHealth(1, ChannelHealth::kStale));
  CHECK(run.healthyExceptBus(1));
  CHECK(run.engine().safeMode());
  run.steps(5);
  CHECK(run.allHealthy());
  for (int j = 6; j < 12; ++j) CHECK(run.jc(j).lost == 6);
  run.checkInvariants();
}

TEST_CASE_TEMPLATE_DEFINE("GIVEN one state frame one cycle late WHEN read THEN held once, counted delayed, not lost", R, delay_once) {
  Run<R> run;
  run.warmup();
  const std::uint64_t F = run.cycle();
  run.addRule(FaultKind::kDelay, FaultTarget::kState, kTargetBus, kTargetNode, F, F, 1);
  run.step();
  run.step();
  CHECK(run.h(kTargetJoint) == ChannelHealth::kHeld);
  run.step();
  CHECK(run.h(kTargetJoint) == ChannelHealth::kOk);
  run.steps(10);
  CHECK(run.jc(kTargetJoint).delayed == 1);
  CHECK(run.jc(kTargetJoint).lost == 0);
  CHECK(run.jc(kTargetJoint).reordered == 0);
  CHECK(run.jc(kTargetJoint).held_cycles == 1);
  run.checkInvariants();
}

TEST_CASE_TEMPLATE_DEFINE("GIVEN a joint answering 2 cycles late for 10 cycles WHEN read THEN its frames are delayed, stale on the 3rd cycle, no loss",
                          R, delay_sustained) {
  Run<R> run;
  run.warmup();
  const std::uint64_t F = run.cycle();
  run.addRule(FaultKind::kDelay, FaultTarget::kState, kTargetBus, kTargetNode, F, F + 9, 2);
  run.step();
  run.steps(2);
  CHECK(run.h(kTargetJoint) == ChannelHealth::kHeld);
  run.step();
  CHECK(run.h(kTargetJoint) == ChannelHealth::kStale);
  run.steps(20);
  CHECK(run.h(kTargetJoint) == ChannelHealth::kOk);
  // Frames F..F+8 arrive late (delayed); F+9 is overtaken by the first prompt one (reordered).
  CHECK(run.jc(kTargetJoint).delayed == 9);
  CHECK(run.jc(kTargetJoint).reordered == 1);
  CHECK(run.jc(kTargetJoint).lost == 0);
  CHECK(run.jc(kTargetJoint).repeated == 0);
  CHECK(run.jc(kTargetJoint).stale_events == 1);
  run.checkInvariants();
}

TEST_CASE_TEMPLATE_DEFINE("GIVEN duplicated state frames WHEN read THEN each repetition is rejected and counted, health stays ok", R,
                          duplicate) {
  Run<R> run;
  run.warmup();
  const std::uint64_t F = run.cycle();
  run.addRule(FaultKind::kDuplicate, FaultTarget::kState, kTargetBus, kTargetNode, F, F + 9);
  for (int i = 0; i < 15; ++i) {
    run.step();
    CHECK(run.allHealthy());
  }
  CHECK(run.jc(kTargetJoint).repeated == 10);
  CHECK(run.jc(kTargetJoint).held_cycles == 0);
  CHECK(run.jc(kTargetJoint).lost == 0);
  run.checkInvariants();
}

TEST_CASE_TEMPLATE_DEFINE("GIVEN a state frame overtaken by the next WHEN read THEN held once, the late one counted reordered, none lost", R,
                          reorder) {
  Run<R> run;
  run.warmup();
  const std::uint64_t F = run.cycle();
  run.addRule(FaultKind::kReorder, FaultTarget::kState, kTargetBus, kTargetNode, F, F);
  run.step();
  run.step();
  CHECK(run.h(kTargetJoint) == ChannelHealth::kHeld);
  run.step();
  CHECK(run.h(kTargetJoint) == ChannelHealth::kOk);
  run.steps(10);
  CHECK(run.jc(kTargetJoint).reordered == 1);
  CHECK(run.jc(kTargetJoint).lost == 0);
  CHECK(run.jc(kTargetJoint).delayed == 0);
  run.checkInvariants();
}

TEST_CASE_TEMPLATE_DEFINE("GIVEN a corrupted state frame (payload or CRC bit) WHEN read THEN rejected by CRC, held, counted", R, corrupt) {
  for (int bit : {0, 5 * 8 + 1, 9 * 8 + 7, 14 * 8 + 3, 15 * 8 + 7}) {
    CAPTURE(bit);
    Run<R> run;
    run.warmup();
    const std::uint64_t F = run.cycle();
    run.addRule(FaultKind::kCorrupt, FaultTarget::kState, kTargetBus, kTargetNode, F, F, bit);
    run.step();
    run.step();
    CHECK(run.h(kTargetJoint) == ChannelHealth::kHeld);
    run.steps(10);
    CHECK(run.h(kTargetJoint) == ChannelHealth::kOk);
    CHECK(run.jc(kTargetJoint).crc_errors + run.jc(kTargetJoint).wrong_source == 1);
    CHECK(run.jc(kTargetJoint).lost == 1);
    run.checkInvariants();
  }
}

TEST_CASE_TEMPLATE_DEFINE("GIVEN a whole bus's state frames corrupted once WHEN read THEN every joint of it rejects one frame", R,
                          corrupt_bus) {
  Run<R> run;
  run.warmup();
  const std::uint64_t F = run.cycle();
  run.addRule(FaultKind::kCorrupt, FaultTarget::kState, 0, 0, F, F, 6 * 8 + 2);
  run.step();
  run.step();
  CHECK(run.busHealth(0, ChannelHealth::kHeld));
  run.steps(10);
  CHECK(run.allHealthy());
  for (int j = 0; j < 6; ++j) CHECK(run.jc(j).crc_errors == 1);
  run.checkInvariants();
}

TEST_CASE_TEMPLATE_DEFINE("GIVEN a node's frames also sent on another node's identifier WHEN read THEN counted wrong-source there, both stay ok",
                          R, masquerade) {
  Run<R> run;
  run.warmup();
  const std::uint64_t F = run.cycle();
  run.addRule(FaultKind::kMasquerade, FaultTarget::kState, kTargetBus, kTargetNode, F, F + 4, kTargetNode + 1);
  for (int i = 0; i < 8; ++i) {
    run.step();
    CHECK(run.allHealthy());
  }
  CHECK(run.jc(kTargetJoint + 1).wrong_source == 5);
  CHECK(run.jc(kTargetJoint).wrong_source == 0);
  run.checkInvariants();
}

TEST_CASE_TEMPLATE_DEFINE("GIVEN a drive reporting a fault WHEN read THEN kFault with its code, then ok again", R, drive_fault) {
  Run<R> run;
  run.warmup();
  const std::uint64_t F = run.cycle();
  run.addRule(FaultKind::kDriveFault, FaultTarget::kState, kTargetBus, kTargetNode, F, F + 4, drivers::proto::fault::kOverCurrent);
  run.step();
  for (int i = 0; i < 5; ++i) {
    run.step();
    CHECK(run.h(kTargetJoint) == ChannelHealth::kFault);
    CHECK(run.meas().fault_code[kTargetJoint] == drivers::proto::fault::kOverCurrent);
  }
  run.step();
  CHECK(run.h(kTargetJoint) == ChannelHealth::kOk);
  CHECK(run.meas().fault_code[kTargetJoint] == 0);
  CHECK(run.jc(kTargetJoint).node_fault_events == 1);
  run.checkInvariants();
}

TEST_CASE_TEMPLATE_DEFINE("GIVEN a command frame dropped once WHEN the joints miss it THEN they hold the last command, answer nothing, no latch",
                          R, command_drop_once) {
  Run<R> run;
  run.warmup();
  const std::uint64_t F = run.cycle();
  run.addRule(FaultKind::kDrop, FaultTarget::kCommand, kTargetBus, 0, F, F);
  run.step();
  run.step();
  CHECK(run.busHealth(kTargetBus, ChannelHealth::kHeld));
  run.step();
  CHECK(run.allHealthy());
  run.steps(10);
  CHECK(run.rig().emulatorBus(kTargetBus).counters().lost == 1);
  CHECK(run.rig().emulatorBus(kTargetBus).node(1).latchEvents() == 0);
  run.checkInvariants();
}

TEST_CASE_TEMPLATE_DEFINE("GIVEN commands missing for 4 cycles WHEN the joints' watchdog runs THEN they latch into capped damping until re-enabled",
                          R, command_watchdog) {
  Run<R> run;
  run.warmup();
  const std::uint64_t F = run.cycle();
  run.addRule(FaultKind::kDrop, FaultTarget::kCommand, kTargetBus, 0, F, F + 3);
  run.steps(4);
  for (int n = 1; n <= kBusJoints[kTargetBus]; ++n) {
    const drivers::EmulatedJointNode& node = run.rig().emulatorBus(kTargetBus).node(n);
    CHECK(node.latched());  // the 3rd tick without a command latched it
    CHECK(node.appliedMode() == JointMode::kDamping);
    CHECK(std::abs(node.appliedTorque_Nm()) <= 20.0);
  }
  run.steps(2);
  CHECK(run.busHealth(kTargetBus, ChannelHealth::kFault));
  CHECK(run.meas().fault_code[kTargetJoint] == drivers::proto::fault::kCommandWatchdog);
  CHECK(run.engine().safeMode());
  // Commands flow again but the joints stay latched until the controller re-enables.
  run.steps(5);
  CHECK(run.busHealth(kTargetBus, ChannelHealth::kFault));
  CHECK(run.rig().requestReenable());
  run.steps(3);
  CHECK(run.allHealthy());
  CHECK(!run.engine().safeMode());
  for (int n = 1; n <= kBusJoints[kTargetBus]; ++n) {
    CHECK(run.rig().emulatorBus(kTargetBus).node(n).latchEvents() == 1);
    CHECK(run.rig().emulatorBus(kTargetBus).node(n).unlatchEvents() == 2);  // power-up latch + this one
  }
  run.checkInvariants();
}

TEST_CASE_TEMPLATE_DEFINE("GIVEN corrupted, duplicated, delayed or reordered command frames WHEN the joints check them THEN no bad command is applied",
                          R, command_faults) {
  SUBCASE("corrupt") {
    Run<R> run;
    run.warmup();
    const std::uint64_t F = run.cycle();
    run.addRule(FaultKind::kCorrupt, FaultTarget::kCommand, 0, 0, F, F, 4 * 8 + 9);
    run.step();
    run.step();
    CHECK(run.busHealth(0, ChannelHealth::kHeld));
    run.steps(5);
    CHECK(run.allHealthy());
    CHECK(run.rig().emulatorBus(0).counters().crc_errors == 1);
    run.checkInvariants();
  }
  SUBCASE("duplicate") {
    Run<R> run;
    run.warmup();
    const std::uint64_t F = run.cycle();
    run.addRule(FaultKind::kDuplicate, FaultTarget::kCommand, 0, 0, F, F + 4);
    for (int i = 0; i < 8; ++i) {
      run.step();
      CHECK(run.allHealthy());
    }
    CHECK(run.rig().emulatorBus(0).counters().repeated == 5);
    CHECK(run.engine().totalJointCounters().repeated == 0);  // answered once per command
    run.checkInvariants();
  }
  SUBCASE("delay by one cycle") {
    Run<R> run;
    run.warmup();
    const std::uint64_t F = run.cycle();
    run.addRule(FaultKind::kDelay, FaultTarget::kCommand, 3, 0, F, F, 1);
    run.step();
    run.step();
    CHECK(run.busHealth(3, ChannelHealth::kHeld));
    run.step();
    CHECK(run.allHealthy());
    for (int j = 19; j < 25; ++j) CHECK(run.jc(j).delayed == 1);  // answers to the late command
    run.checkInvariants();
  }
  SUBCASE("delay beyond the command age limit") {
    Run<R> run;
    run.warmup();
    const std::uint64_t F = run.cycle();
    run.addRule(FaultKind::kDelay, FaultTarget::kCommand, 3, 0, F, F + 4, 2);
    run.steps(8);
    CHECK(run.rig().emulatorBus(3).counters().stale >= 3);
    CHECK(run.busHealth(3, ChannelHealth::kFault));  // the joints' watchdog latched meanwhile
    CHECK(run.rig().requestReenable());
    run.steps(3);
    CHECK(run.allHealthy());
    run.checkInvariants();
  }
  SUBCASE("reorder") {
    Run<R> run;
    run.warmup();
    const std::uint64_t F = run.cycle();
    run.addRule(FaultKind::kReorder, FaultTarget::kCommand, 1, 0, F, F);
    run.step();
    run.step();
    CHECK(run.busHealth(1, ChannelHealth::kHeld));
    run.steps(5);
    CHECK(run.allHealthy());
    CHECK(run.rig().emulatorBus(1).counters().reordered == 1);
    run.checkInvariants();
  }
}

TEST_CASE_TEMPLATE_DEFINE("GIVEN frames with unknown or foreign identifiers WHEN received THEN rejected and counted, nothing else changes", R,
                          insertion) {
  Run<R> run;
  run.warmup();
  drivers::CanFrame f;
  f.flags = drivers::CanFrame::kFd | drivers::CanFrame::kBrs;
  f.len = 16;
  f.id = drivers::proto::stateId(0, 7);  // no node 7 on the 6-node bus 0
  run.rig().injectToController(0, f);
  f.id = drivers::proto::stateId(0, 15);  // node id outside the protocol's range
  run.rig().injectToController(0, f);
  f.id = drivers::proto::stateId(2, 1);  // bus 2's node, seen on bus 0 (cross-wired)
  run.rig().injectToController(0, f);
  run.step();
  CHECK(run.bc(0).unknown_id == 3);
  CHECK(run.allHealthy());
  // Joint side: garbage on the command identifier, and a valid-CRC command for the wrong slot count.
  drivers::CanFrame g;
  g.flags = drivers::CanFrame::kFd | drivers::CanFrame::kBrs;
  g.id = drivers::proto::commandId(1);
  g.len = 48;
  for (int i = 0; i < 48; ++i) g.data[i] = static_cast<std::uint8_t>(0xA5 ^ i);
  run.rig().injectToJoints(1, g);
  drivers::proto::CommandFrameData wrong;
  wrong.counter = 0x55;
  wrong.num_slots = 3;
  wrong.slots[0].mode = JointMode::kTorque;
  wrong.slots[0].torque_Nm = 99.0;
  REQUIRE(drivers::proto::encodeCommand(wrong, 1, g) == drivers::proto::EncodeStatus::kOk);
  run.rig().injectToJoints(1, g);
  run.steps(3);
  CHECK(run.rig().emulatorBus(1).counters().crc_errors == 1);
  CHECK(run.rig().emulatorBus(1).counters().malformed == 1);
  CHECK(run.allHealthy());
  run.checkInvariants();
}

TEST_CASE_TEMPLATE_DEFINE("GIVEN an error-passive bus WHEN a frame is missing there THEN it is stale at once (no hold) until error-active again",
                          R, error_passive) {
  Run<R> run;
  run.warmup();
  run.rig().injectToController(kTargetBus, errorFrame(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_PASSIVE));
  run.step();
  CHECK(run.engine().busState(kTargetBus) == BusState::kErrorPassive);
  CHECK(run.bc(kTargetBus).error_passive == 1);
  CHECK(run.allHealthy());
  std::uint64_t F = run.cycle();
  run.addRule(FaultKind::kDrop, FaultTarget::kState, kTargetBus, kTargetNode, F, F);
  run.step();
  run.step();
  CHECK(run.h(kTargetJoint) == ChannelHealth::kStale);  // degraded: no hold budget
  run.step();
  CHECK(run.h(kTargetJoint) == ChannelHealth::kOk);
  run.rig().injectToController(kTargetBus, errorFrame(CAN_ERR_CRTL, CAN_ERR_CRTL_ACTIVE));
  run.step();
  CHECK(run.engine().busState(kTargetBus) == BusState::kActive);
  CHECK(run.rig().requestReenable());
  run.step();
  F = run.cycle();
  run.addRule(FaultKind::kDrop, FaultTarget::kState, kTargetBus, kTargetNode, F, F);
  run.step();
  run.step();
  CHECK(run.h(kTargetJoint) == ChannelHealth::kHeld);
  CHECK(run.bc(kTargetBus).back_to_active == 1);
  run.checkInvariants();
}

TEST_CASE_TEMPLATE_DEFINE("GIVEN a bus-off WHEN it happens THEN the bus's joints are stale at once, safe mode, silence, restart, recovery", R,
                          bus_off) {
  Run<R> run;
  run.warmup();
  run.rig().injectToController(1, errorFrame(CAN_ERR_BUSOFF, 0));
  const std::uint64_t tx_before = run.bc(1).tx_frames;
  run.step();
  CHECK(run.engine().busState(1) == BusState::kBusOff);
  CHECK(run.busHealth(1, ChannelHealth::kStale));  // detected in 1 cycle
  CHECK(run.healthyExceptBus(1));
  CHECK(run.engine().safeMode());
  run.steps(8);  // holdoff: 10 cycles in all
  CHECK(run.bc(1).tx_frames == tx_before);  // nothing sent on a bus-off bus
  CHECK(run.engine().busState(1) == BusState::kBusOff);
  CHECK(run.rig().emulatorBus(1).node(1).latched());  // the joints' own watchdog took over
  run.step();
  CHECK(run.engine().busState(1) == BusState::kRecovering);
  CHECK(run.bc(1).restarts_requested == 1);
  run.steps(3);
  CHECK(run.engine().busState(1) == BusState::kActive);
  CHECK(run.busHealth(1, ChannelHealth::kFault));  // latched joints answer
  CHECK(run.rig().requestReenable());
  run.steps(3);
  CHECK(run.allHealthy());
  CHECK(run.bc(1).bus_off == 1);
  run.checkInvariants();
}

TEST_CASE_TEMPLATE_DEFINE("GIVEN a bus-off the kernel restarts WHEN CAN_ERR_RESTARTED arrives THEN recovery starts without the holdoff", R,
                          bus_off_kernel_restart) {
  Run<R> run;
  run.warmup();
  run.rig().injectToController(1, errorFrame(CAN_ERR_BUSOFF, 0));
  run.step();
  CHECK(run.engine().busState(1) == BusState::kBusOff);
  run.rig().injectToController(1, errorFrame(CAN_ERR_RESTARTED, 0));
  run.step();
  CHECK(run.engine().busState(1) == BusState::kRecovering);
  CHECK(run.bc(1).restarts_requested == 0);
  run.steps(2);
  CHECK(run.engine().busState(1) == BusState::kActive);
  CHECK(run.bc(1).restarted == 1);
  run.checkInvariants();
}

TEST_CASE_TEMPLATE_DEFINE("GIVEN repeated bus-offs WHEN the restart budget is used up THEN the bus fails and the controller side goes to error",
                          R, bus_off_budget) {
  Run<R> run;
  run.warmup();
  for (int k = 1; k <= 3; ++k) {
    run.rig().injectToController(3, errorFrame(CAN_ERR_BUSOFF, 0));
    run.step();
    CHECK(run.engine().busState(3) == BusState::kBusOff);
    run.rig().injectToController(3, errorFrame(CAN_ERR_RESTARTED, 0));
    run.steps(4);
    CHECK(run.engine().busState(3) == BusState::kActive);
    CHECK(!run.rig().controllerFailed());
  }
  run.rig().injectToController(3, errorFrame(CAN_ERR_BUSOFF, 0));
  run.step();
  CHECK(run.engine().busState(3) == BusState::kFailed);
  CHECK(run.rig().controllerFailed());
  CHECK(run.bc(3).bus_off == 4);
  run.checkInvariants();
}

TEST_CASE_TEMPLATE_DEFINE("GIVEN a bus that stays dead after its restart WHEN the recovery times out THEN the bus fails", R,
                          recovery_timeout) {
  Run<R> run;
  run.warmup();
  const std::uint64_t F = run.cycle();
  run.addRule(FaultKind::kDrop, FaultTarget::kState, 0, 0, F, UINT64_MAX);
  run.rig().injectToController(0, errorFrame(CAN_ERR_BUSOFF, 0));
  run.steps(10);
  CHECK(run.engine().busState(0) == BusState::kRecovering);
  run.steps(40);
  CHECK(run.engine().busState(0) == BusState::kRecovering);
  run.step();
  CHECK(run.engine().busState(0) == BusState::kFailed);
  CHECK(run.rig().controllerFailed());
  run.checkInvariants();
}

TEST_CASE_TEMPLATE_DEFINE("GIVEN non-finite, negative or too large commands WHEN written THEN the joints get damping or the limit, never the value",
                          R, sanitize) {
  Run<R> run;
  run.warmup();
  run.use_own_command = true;
  makeCommand(run.cycle(), run.command());
  Command& c = run.command();
  c.torque_Nm[3] = std::nan("");
  c.damping_Nm_s_per_rad[4] = HUGE_VAL;
  c.torque_Nm[5] = 1e6;
  c.damping_Nm_s_per_rad[6] = -1.0;
  c.mode[7] = static_cast<JointMode>(7);
  c.damping_Nm_s_per_rad[8] = 1e4;
  run.step();
  for (int j : {3, 4, 6, 7}) {
    const drivers::EmulatedJointNode& node = run.rig().emulatorBus(j / 6).node(j % 6 + 1);
    CHECK(node.lastCommand().mode == JointMode::kDamping);
    CHECK(node.lastCommand().torque_Nm == 0.0);
    CHECK(node.lastCommand().damping_Nm_s_per_rad == doctest::Approx(2.0));
  }
  CHECK(run.rig().emulatorBus(0).node(6).lastCommand().torque_Nm == doctest::Approx(100.0));  // joint 5 limit
  CHECK(run.rig().emulatorBus(1).node(3).lastCommand().damping_Nm_s_per_rad == doctest::Approx(50.0));
  CHECK(run.bc(0).commands_sanitized == 2);  // joints 3 and 4
  CHECK(run.bc(1).commands_sanitized == 2);  // joints 6 and 7
  CHECK(run.bc(0).torque_clamped == 1);
  CHECK(run.bc(1).torque_clamped == 1);
  run.step();
  CHECK(run.allHealthy());
  run.checkInvariants();
}

// ---- bus fault classes (docs/drivers.md, "Bus fault classes") -----------------------------------

TEST_CASE_TEMPLATE_DEFINE("GIVEN single bit, stuff, form and CRC errors below the burst threshold WHEN read THEN counted by type, the bus "
                          "stays active and a missing frame is still held",
                          R, protocol_errors_single) {
  Run<R> run;
  run.warmup();
  const std::uint8_t types[4] = {CAN_ERR_PROT_BIT, CAN_ERR_PROT_STUFF, CAN_ERR_PROT_FORM, CAN_ERR_PROT_UNSPEC};
  const std::uint8_t locations[4] = {CAN_ERR_PROT_LOC_DATA, CAN_ERR_PROT_LOC_ID28_21, CAN_ERR_PROT_LOC_EOF,
                                     CAN_ERR_PROT_LOC_CRC_SEQ};
  for (int i = 0; i < 4; ++i) {  // 4 errors within the 10-cycle window: one fewer than a burst
    run.rig().injectToController(kTargetBus, protocolErrorFrame(types[i], locations[i]));
    run.step();
    CHECK(run.engine().busDegradation(kTargetBus) == drivers::BusDegradation::kNone);
    CHECK(run.engine().busState(kTargetBus) == BusState::kActive);
  }
  CHECK(run.bc(kTargetBus).bit_errors == 1);
  CHECK(run.bc(kTargetBus).stuff_errors == 1);
  CHECK(run.bc(kTargetBus).form_errors == 1);
  CHECK(run.bc(kTargetBus).crc_errors == 1);
  CHECK(run.bc(kTargetBus).protocol_errors == 4);
  CHECK(run.bc(kTargetBus).error_bursts == 0);
  const std::uint64_t F = run.cycle();
  run.addRule(FaultKind::kDrop, FaultTarget::kState, kTargetBus, kTargetNode, F, F);
  run.step();
  run.step();
  CHECK(run.h(kTargetJoint) == ChannelHealth::kHeld);  // the normal hold budget
  CHECK(!run.engine().safeMode());
  run.checkInvariants();
}

TEST_CASE_TEMPLATE_DEFINE("GIVEN a burst of protocol errors WHEN read THEN the bus is degraded at once (a missing frame is stale, safe "
                          "mode), and normal again after 20 error-free cycles",
                          R, protocol_error_burst) {
  Run<R> run;
  run.warmup();
  const std::uint8_t types[5] = {CAN_ERR_PROT_BIT0, CAN_ERR_PROT_BIT1, CAN_ERR_PROT_STUFF, CAN_ERR_PROT_FORM,
                                 CAN_ERR_PROT_BIT | CAN_ERR_PROT_TX};
  for (std::uint8_t t : types) run.rig().injectToController(kTargetBus, protocolErrorFrame(t, CAN_ERR_PROT_LOC_DATA));
  run.step();  // the cycle that reads them: detected at once
  CHECK(run.engine().busDegradation(kTargetBus) == drivers::BusDegradation::kErrorBurst);
  CHECK(run.bc(kTargetBus).error_bursts == 1);
  CHECK(run.bc(kTargetBus).degraded_events == 1);
  CHECK(run.bc(kTargetBus).bit_errors == 3);
  CHECK(run.allHealthy());  // degraded, not dead: every frame still arrives
  CHECK(!run.engine().safeMode());
  CHECK(run.engine().busDegradation(1) == drivers::BusDegradation::kNone);  // other buses untouched
  const std::uint64_t F = run.cycle();
  run.addRule(FaultKind::kDrop, FaultTarget::kState, kTargetBus, kTargetNode, F, F);
  run.step();
  run.step();
  CHECK(run.h(kTargetJoint) == ChannelHealth::kStale);  // no hold budget on a degraded bus
  CHECK(run.engine().safeMode());
  run.steps(kTestClearCycles - 3);  // 19 error-free cycles after the burst
  CHECK(run.engine().busDegradation(kTargetBus) == drivers::BusDegradation::kErrorBurst);
  run.step();  // the 20th
  CHECK(run.engine().busDegradation(kTargetBus) == drivers::BusDegradation::kNone);
  CHECK(run.bc(kTargetBus).degraded_cycles == static_cast<std::uint64_t>(kTestClearCycles));
  CHECK(run.rig().requestReenable());
  run.step();
  const std::uint64_t G = run.cycle();
  run.addRule(FaultKind::kDrop, FaultTarget::kState, kTargetBus, kTargetNode, G, G);
  run.step();
  run.step();
  CHECK(run.h(kTargetJoint) == ChannelHealth::kHeld);  // the hold budget is back
  CHECK(!run.engine().safeMode());
  // Errors spread out (one every 3 cycles: at most 4 in any 10-cycle window) never make a burst.
  for (int i = 0; i < 6; ++i) {
    run.rig().injectToController(kTargetBus, protocolErrorFrame(CAN_ERR_PROT_STUFF, CAN_ERR_PROT_LOC_DATA));
    run.steps(3);
  }
  CHECK(run.bc(kTargetBus).error_bursts == 1);
  CHECK(run.engine().busDegradation(kTargetBus) == drivers::BusDegradation::kNone);
  run.checkInvariants();
}

TEST_CASE_TEMPLATE_DEFINE("GIVEN an ACK error WHEN read THEN the bus is degraded at once: a missing frame is stale, safe mode; normal after 20 "
                          "error-free cycles",
                          R, ack_error) {
  Run<R> run;
  run.warmup();
  run.rig().injectToController(kTargetBus, errorFrame(CAN_ERR_ACK, 0));
  run.step();
  CHECK(run.engine().busDegradation(kTargetBus) == drivers::BusDegradation::kNoAck);
  CHECK(run.bc(kTargetBus).ack_errors == 1);
  CHECK(run.allHealthy());
  run.rig().injectToController(kTargetBus, protocolErrorFrame(CAN_ERR_PROT_UNSPEC, CAN_ERR_PROT_LOC_ACK));
  run.step();  // an error in the ACK slot is an ACK error too; it restarts the 20 cycles
  CHECK(run.bc(kTargetBus).ack_errors == 2);
  CHECK(run.bc(kTargetBus).degraded_events == 1);
  CHECK(run.bc(kTargetBus).error_bursts == 0);
  const std::uint64_t F = run.cycle();
  run.addRule(FaultKind::kDrop, FaultTarget::kState, kTargetBus, kTargetNode, F, F);
  run.step();
  run.step();
  CHECK(run.h(kTargetJoint) == ChannelHealth::kStale);
  CHECK(run.engine().safeMode());
  run.steps(kTestClearCycles - 3);
  CHECK(run.engine().busDegradation(kTargetBus) == drivers::BusDegradation::kNoAck);
  run.step();
  CHECK(run.engine().busDegradation(kTargetBus) == drivers::BusDegradation::kNone);
  CHECK(run.rig().requestReenable());
  run.checkInvariants();
}

TEST_CASE_TEMPLATE_DEFINE("GIVEN error-warning WHEN a frame is missing THEN held one cycle only (stale on the 2nd); passive -> warning -> "
                          "active follow the controller",
                          R, error_warning) {
  Run<R> run;
  run.warmup();
  run.rig().injectToController(kTargetBus, errorFrame(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_WARNING));
  run.step();
  CHECK(run.engine().busState(kTargetBus) == BusState::kErrorWarning);
  CHECK(run.bc(kTargetBus).error_warning == 1);
  CHECK(run.allHealthy());
  const std::uint64_t F = run.cycle();
  run.addRule(FaultKind::kDrop, FaultTarget::kState, kTargetBus, kTargetNode, F, F + 1);
  run.step();
  run.step();
  CHECK(run.h(kTargetJoint) == ChannelHealth::kHeld);
  CHECK(!run.engine().safeMode());
  run.step();
  CHECK(run.h(kTargetJoint) == ChannelHealth::kStale);  // on an active bus: held, held, stale
  CHECK(run.engine().safeMode());
  run.step();
  CHECK(run.h(kTargetJoint) == ChannelHealth::kOk);
  run.rig().injectToController(kTargetBus, errorFrame(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_PASSIVE));
  run.step();
  CHECK(run.engine().busState(kTargetBus) == BusState::kErrorPassive);
  run.rig().injectToController(kTargetBus, errorFrame(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_WARNING));
  run.step();
  CHECK(run.engine().busState(kTargetBus) == BusState::kErrorWarning);  // counters going down
  run.rig().injectToController(kTargetBus, errorFrame(CAN_ERR_CRTL, CAN_ERR_CRTL_ACTIVE));
  run.step();
  CHECK(run.engine().busState(kTargetBus) == BusState::kActive);
  CHECK(run.bc(kTargetBus).back_to_active == 1);
  CHECK(run.rig().requestReenable());
  run.step();
  const std::uint64_t G = run.cycle();
  run.addRule(FaultKind::kDrop, FaultTarget::kState, kTargetBus, kTargetNode, G, G + 1);
  run.steps(3);
  CHECK(run.h(kTargetJoint) == ChannelHealth::kHeld);  // two held cycles again
  CHECK(!run.engine().safeMode());
  run.checkInvariants();
}

TEST_CASE_TEMPLATE_DEFINE("GIVEN a controller overflow, a transceiver fault or a TX timeout WHEN read THEN counted and the bus is degraded at "
                          "once",
                          R, immediate_classes) {
  struct Case {
    std::uint32_t cls;
    std::uint8_t controller_bits;
    drivers::BusDegradation want;
    std::uint64_t drivers::BusCounters::*counter;
  };
  const Case cases[] = {
      {CAN_ERR_CRTL, CAN_ERR_CRTL_RX_OVERFLOW, drivers::BusDegradation::kControllerOverflow, &drivers::BusCounters::controller_overflows},
      {CAN_ERR_CRTL, CAN_ERR_CRTL_TX_OVERFLOW, drivers::BusDegradation::kControllerOverflow, &drivers::BusCounters::controller_overflows},
      {CAN_ERR_TRX, 0, drivers::BusDegradation::kTransceiver, &drivers::BusCounters::transceiver_errors},
      {CAN_ERR_TX_TIMEOUT, 0, drivers::BusDegradation::kTxTimeout, &drivers::BusCounters::tx_timeouts},
  };
  for (const Case& c : cases) {
    CAPTURE(drivers::describe(c.want));
    Run<R> run;
    run.warmup();
    run.rig().injectToController(1, errorFrame(c.cls, c.controller_bits));
    run.step();
    CHECK(run.engine().busDegradation(1) == c.want);
    CHECK(run.bc(1).*(c.counter) == 1);
    CHECK(run.engine().busState(1) == BusState::kActive);
    CHECK(run.allHealthy());
    const std::uint64_t F = run.cycle();
    run.addRule(FaultKind::kDrop, FaultTarget::kState, 1, 2, F, F);
    run.step();
    run.step();
    CHECK(run.h(7) == ChannelHealth::kStale);  // bus 1 node 2
    CHECK(run.engine().safeMode());
    run.steps(kTestClearCycles - 2);
    CHECK(run.engine().busDegradation(1) == drivers::BusDegradation::kNone);
    CHECK(run.rig().requestReenable());
    run.checkInvariants();
  }
}

TEST_CASE_TEMPLATE_DEFINE("GIVEN a babbling node WHEN it sends more frames per cycle than the protocol allows THEN its joint is a fault at once "
                          "(driver code kBabbling), safe mode, the bus degraded; cleared after 20 cycles within the rate",
                          R, babbling_node) {
  Run<R> run;
  run.warmup();
  std::uint64_t F = run.cycle();
  // At the limit (3 frames per cycle: the answer and 2 copies) it is only counted repeated.
  run.addRule(FaultKind::kBabble, FaultTarget::kState, kTargetBus, kTargetNode, F, F + 4, 2);
  run.steps(7);
  CHECK(run.allHealthy());
  CHECK(run.jc(kTargetJoint).babbling_events == 0);
  CHECK(run.jc(kTargetJoint).repeated == 10);
  CHECK(!run.engine().safeMode());
  F = run.cycle();
  run.addRule(FaultKind::kBabble, FaultTarget::kState, kTargetBus, kTargetNode, F, F + 4, 5);  // 6 per cycle
  run.step();
  for (int i = 0; i < 5; ++i) {
    run.step();  // detected in the first cycle that reads them
    CHECK(run.h(kTargetJoint) == ChannelHealth::kFault);
    CHECK(run.meas().fault_code[kTargetJoint] == drivers::driver_fault::kBabbling);
    CHECK(run.engine().babbling(kTargetJoint));
    CHECK(run.engine().safeMode());
    CHECK(run.engine().busDegradation(kTargetBus) == drivers::BusDegradation::kBabblingNode);
    CHECK(run.healthyExcept(kTargetJoint));
  }
  CHECK(run.jc(kTargetJoint).babbling_events == 1);
  CHECK(run.bc(kTargetBus).babbling_events == 1);
  CHECK(!run.rig().requestReenable());
  run.steps(kTestClearCycles - 1);  // 19 cycles within the rate
  CHECK(run.h(kTargetJoint) == ChannelHealth::kFault);
  run.step();  // the 20th
  CHECK(run.h(kTargetJoint) == ChannelHealth::kOk);
  CHECK(!run.engine().babbling(kTargetJoint));
  CHECK(run.jc(kTargetJoint).babbling_cycles == 5u + static_cast<std::uint64_t>(kTestClearCycles) - 1u);
  CHECK(run.engine().safeMode());  // latched until the controller re-enables
  CHECK(run.rig().requestReenable());
  run.steps(3);
  CHECK(run.allHealthy());
  CHECK(!run.engine().safeMode());
  // Babbling garbage (bad CRC) is detected by its rate just the same.
  drivers::CanFrame junk;
  junk.flags = drivers::CanFrame::kFd | drivers::CanFrame::kBrs;
  junk.len = 16;
  junk.id = drivers::proto::stateId(0, 4);
  for (int i = 0; i < 5; ++i) {
    junk.data[0] = static_cast<std::uint8_t>(i);
    run.rig().injectToController(0, junk);
  }
  run.step();
  CHECK(run.h(3) == ChannelHealth::kFault);
  CHECK(run.meas().fault_code[3] == drivers::driver_fault::kBabbling);
  CHECK(run.jc(3).babbling_events == 1);
  run.checkInvariants();
}

TEST_CASE_TEMPLATE_DEFINE("GIVEN frames on unknown identifiers over the rate WHEN read THEN a babbling foreign node: the bus is degraded, no "
                          "joint blamed",
                          R, babbling_foreign) {
  Run<R> run;
  run.warmup();
  drivers::CanFrame f;
  f.flags = drivers::CanFrame::kFd | drivers::CanFrame::kBrs;
  f.len = 16;
  f.id = drivers::proto::stateId(0, 7);  // no node 7 on the 6-node bus 0
  for (int i = 0; i < 4; ++i) run.rig().injectToController(0, f);
  run.step();
  CHECK(run.bc(0).unknown_id == 4);
  CHECK(run.bc(0).babbling_foreign_events == 1);
  CHECK(run.engine().busDegradation(0) == drivers::BusDegradation::kBabblingForeign);
  CHECK(run.allHealthy());
  CHECK(!run.engine().safeMode());
  run.checkInvariants();
}

}  // namespace wbc::test

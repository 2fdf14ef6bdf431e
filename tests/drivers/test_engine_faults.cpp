// The fault-injection scenarios (scenarios.hpp) on the in-memory rig: the engine and the
// emulated joints exchange frames directly. The same scenarios run over vcan in
// vcan/test_vcan_faults.cpp. Plus: no allocation after configure.
#include <doctest/doctest.h>

#include "../core/alloc_counter.hpp"
#include "scenarios.hpp"

namespace wbc::test {

TEST_CASE_TEMPLATE_APPLY(clean_case, std::tuple<MemoryRig>);
TEST_CASE_TEMPLATE_APPLY(drop_short, std::tuple<MemoryRig>);
TEST_CASE_TEMPLATE_APPLY(drop_long, std::tuple<MemoryRig>);
TEST_CASE_TEMPLATE_APPLY(silent_node, std::tuple<MemoryRig>);
TEST_CASE_TEMPLATE_APPLY(falls_silent, std::tuple<MemoryRig>);
TEST_CASE_TEMPLATE_APPLY(drop_bus, std::tuple<MemoryRig>);
TEST_CASE_TEMPLATE_APPLY(delay_once, std::tuple<MemoryRig>);
TEST_CASE_TEMPLATE_APPLY(delay_sustained, std::tuple<MemoryRig>);
TEST_CASE_TEMPLATE_APPLY(duplicate, std::tuple<MemoryRig>);
TEST_CASE_TEMPLATE_APPLY(reorder, std::tuple<MemoryRig>);
TEST_CASE_TEMPLATE_APPLY(corrupt, std::tuple<MemoryRig>);
TEST_CASE_TEMPLATE_APPLY(corrupt_bus, std::tuple<MemoryRig>);
TEST_CASE_TEMPLATE_APPLY(masquerade, std::tuple<MemoryRig>);
TEST_CASE_TEMPLATE_APPLY(drive_fault, std::tuple<MemoryRig>);
TEST_CASE_TEMPLATE_APPLY(command_drop_once, std::tuple<MemoryRig>);
TEST_CASE_TEMPLATE_APPLY(command_watchdog, std::tuple<MemoryRig>);
TEST_CASE_TEMPLATE_APPLY(command_faults, std::tuple<MemoryRig>);
TEST_CASE_TEMPLATE_APPLY(insertion, std::tuple<MemoryRig>);
TEST_CASE_TEMPLATE_APPLY(error_passive, std::tuple<MemoryRig>);
TEST_CASE_TEMPLATE_APPLY(bus_off, std::tuple<MemoryRig>);
TEST_CASE_TEMPLATE_APPLY(bus_off_kernel_restart, std::tuple<MemoryRig>);
TEST_CASE_TEMPLATE_APPLY(bus_off_budget, std::tuple<MemoryRig>);
TEST_CASE_TEMPLATE_APPLY(recovery_timeout, std::tuple<MemoryRig>);
TEST_CASE_TEMPLATE_APPLY(sanitize, std::tuple<MemoryRig>);
TEST_CASE_TEMPLATE_APPLY(protocol_errors_single, std::tuple<MemoryRig>);
TEST_CASE_TEMPLATE_APPLY(protocol_error_burst, std::tuple<MemoryRig>);
TEST_CASE_TEMPLATE_APPLY(ack_error, std::tuple<MemoryRig>);
TEST_CASE_TEMPLATE_APPLY(error_warning, std::tuple<MemoryRig>);
TEST_CASE_TEMPLATE_APPLY(immediate_classes, std::tuple<MemoryRig>);
TEST_CASE_TEMPLATE_APPLY(babbling_node, std::tuple<MemoryRig>);
TEST_CASE_TEMPLATE_APPLY(babbling_foreign, std::tuple<MemoryRig>);

// A rig whose joint 0 "applies" a forged command after each step: the guard must catch it.
class TamperingRig final : public MemoryRig {
 public:
  void step(const Command& cmd, Measurements& meas) override {
    MemoryRig::step(cmd, meas);
    if (tamper) {
      drivers::proto::CommandSlot forged;
      forged.mode = JointMode::kTorque;
      forged.torque_Nm = 42.0;
      emulatorBus(0).node(1).applyCommand(forged, engine().lastCommandCounter(0));
    }
  }
  bool tamper = false;
};

TEST_CASE("GIVEN the per-step guards WHEN a counter decreases or a joint applies a command nobody sent THEN they fire") {
  drivers::JointCounters a, b;
  a.lost = 3;
  b.lost = 2;
  CHECK(!neverDecreased(a, b));
  CHECK(neverDecreased(b, a));
  Run<TamperingRig> run;
  run.warmup();
  CHECK(run.corrupted_commands_applied == 0);
  run.rig().tamper = true;
  run.step();
  CHECK(run.corrupted_commands_applied == 1);
}

TEST_CASE("GIVEN a configured engine WHEN 300 cycles with faults, injections, fault classes, a babbling node and bus-off run THEN nothing is "
          "allocated") {
  Run<MemoryRig> run;
  REQUIRE(run.rig().ok());
  run.warmup();
  const std::uint64_t F = run.cycle();
  run.addRule(FaultKind::kDrop, FaultTarget::kState, 2, 3, F + 5, F + 9);
  run.addRule(FaultKind::kDuplicate, FaultTarget::kState, 0, 0, F + 20, F + 30);
  run.addRule(FaultKind::kCorrupt, FaultTarget::kCommand, 1, 0, F + 40, F + 41, 77);
  run.addRule(FaultKind::kDelay, FaultTarget::kState, 3, 2, F + 50, F + 70, 2);
  run.addRule(FaultKind::kReorder, FaultTarget::kState, 3, 4, F + 80, F + 90);
  run.addRule(FaultKind::kBabble, FaultTarget::kState, 0, 2, F + 120, F + 125, 6);  // the babbling-node path
  resetAllocationCounts();
  for (int i = 0; i < 300; ++i) {
    if (i == 60)  // the fault-class paths: a protocol-error burst, an ACK error, an overflow
      for (int k = 0; k < 5; ++k) run.rig().injectToController(2, protocolErrorFrame(CAN_ERR_PROT_STUFF, 0));
    if (i == 61) run.rig().injectToController(3, errorFrame(CAN_ERR_ACK, 0));
    if (i == 62) run.rig().injectToController(0, errorFrame(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_OVERFLOW | CAN_ERR_CRTL_TX_WARNING));
    if (i == 100) run.rig().injectToController(1, errorFrame(CAN_ERR_BUSOFF, 0));
    if (i == 200 && run.engine().safeMode()) run.rig().requestReenable();
    run.step();
  }
  const AllocationCounts c = allocationCounts();
  CHECK(c.operator_new == 0);
  if (mallocIsCounted()) CHECK(c.malloc == 0);
  CHECK(run.engine().busCounters(1).bus_off == 1);
  CHECK(run.engine().busCounters(2).error_bursts == 1);
  CHECK(run.engine().busCounters(3).ack_errors == 1);
  CHECK(run.engine().busCounters(0).controller_overflows == 1);
  CHECK(run.engine().jointCounters(1).babbling_events == 1);
  run.checkInvariants();
}

TEST_CASE("GIVEN the allocation counter WHEN something allocates THEN it counts (the guard can fire)") {
  resetAllocationCounts();
  void* p = ::operator new(16);  // a direct call: the compiler may not elide it
  ::operator delete(p);
  CHECK(allocationCounts().operator_new == 1);
}

}  // namespace wbc::test

namespace wbc::test {

TEST_CASE("GIVEN the kernel dropped frames of a bus's socket WHEN read THEN counted and the bus is degraded at once") {
  Run<MemoryRig> run;
  run.warmup();
  run.rig().mutableEngine().onSocketDrops(3, 7);
  run.step();
  CHECK(run.bc(3).socket_drops == 7);
  CHECK(run.engine().busDegradation(3) == drivers::BusDegradation::kSocketOverflow);
  run.rig().mutableEngine().onSocketDrops(3, 7);  // the same cumulative count: nothing new
  run.steps(kTestClearCycles);
  CHECK(run.bc(3).socket_drops == 7);
  CHECK(run.engine().busDegradation(3) == drivers::BusDegradation::kNone);
  run.checkInvariants();
}

TEST_CASE("GIVEN fault-class settings out of range WHEN configured THEN kInvalidConfig") {
  const char* names[4] = {"a", "b", "c", "d"};
  const drivers::JointDriverConfig good = testDriverConfig(names);
  drivers::JointBusEngine engine;
  REQUIRE(engine.configure(good, NJ) == hal::HalStatus::kOk);
  auto bad = [&](auto change) {
    drivers::JointDriverConfig c = good;
    change(c);
    return engine.configure(c, NJ) == hal::HalStatus::kInvalidConfig;
  };
  CHECK(bad([](drivers::JointDriverConfig& c) { c.error_burst_threshold = 0; }));
  CHECK(bad([](drivers::JointDriverConfig& c) { c.error_window_cycles = drivers::kMaxErrorWindowCycles + 1; }));
  CHECK(bad([](drivers::JointDriverConfig& c) { c.degraded_clear_cycles = 0; }));
  CHECK(bad([](drivers::JointDriverConfig& c) { c.babble_max_frames_per_cycle = 0; }));
  CHECK(bad([](drivers::JointDriverConfig& c) { c.babble_clear_cycles = -1; }));
}

}  // namespace wbc::test

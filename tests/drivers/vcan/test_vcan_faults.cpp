// The fault-injection scenarios of scenarios.hpp over real SocketCAN: CanJointDriver on four
// vcan interfaces against JointEmulator on the same interfaces, in lockstep (deterministic, so
// the detection-time assertions hold in the slow VM too). Every frame sent must arrive.
#include "../../core/alloc_counter.hpp"
#include "scenarios.hpp"
#include "vcan_support.hpp"

namespace wbc::test {

TEST_CASE_TEMPLATE_APPLY(clean_case, std::tuple<VcanRig>);
TEST_CASE_TEMPLATE_APPLY(drop_short, std::tuple<VcanRig>);
TEST_CASE_TEMPLATE_APPLY(drop_long, std::tuple<VcanRig>);
TEST_CASE_TEMPLATE_APPLY(silent_node, std::tuple<VcanRig>);
TEST_CASE_TEMPLATE_APPLY(falls_silent, std::tuple<VcanRig>);
TEST_CASE_TEMPLATE_APPLY(drop_bus, std::tuple<VcanRig>);
TEST_CASE_TEMPLATE_APPLY(delay_once, std::tuple<VcanRig>);
TEST_CASE_TEMPLATE_APPLY(delay_sustained, std::tuple<VcanRig>);
TEST_CASE_TEMPLATE_APPLY(duplicate, std::tuple<VcanRig>);
TEST_CASE_TEMPLATE_APPLY(reorder, std::tuple<VcanRig>);
TEST_CASE_TEMPLATE_APPLY(corrupt, std::tuple<VcanRig>);
TEST_CASE_TEMPLATE_APPLY(corrupt_bus, std::tuple<VcanRig>);
TEST_CASE_TEMPLATE_APPLY(masquerade, std::tuple<VcanRig>);
TEST_CASE_TEMPLATE_APPLY(drive_fault, std::tuple<VcanRig>);
TEST_CASE_TEMPLATE_APPLY(command_drop_once, std::tuple<VcanRig>);
TEST_CASE_TEMPLATE_APPLY(command_watchdog, std::tuple<VcanRig>);
TEST_CASE_TEMPLATE_APPLY(command_faults, std::tuple<VcanRig>);
TEST_CASE_TEMPLATE_APPLY(insertion, std::tuple<VcanRig>);
TEST_CASE_TEMPLATE_APPLY(error_passive, std::tuple<VcanRig>);
TEST_CASE_TEMPLATE_APPLY(bus_off, std::tuple<VcanRig>);
TEST_CASE_TEMPLATE_APPLY(bus_off_kernel_restart, std::tuple<VcanRig>);
TEST_CASE_TEMPLATE_APPLY(bus_off_budget, std::tuple<VcanRig>);
TEST_CASE_TEMPLATE_APPLY(recovery_timeout, std::tuple<VcanRig>);
TEST_CASE_TEMPLATE_APPLY(sanitize, std::tuple<VcanRig>);
TEST_CASE_TEMPLATE_APPLY(protocol_errors_single, std::tuple<VcanRig>);
TEST_CASE_TEMPLATE_APPLY(protocol_error_burst, std::tuple<VcanRig>);
TEST_CASE_TEMPLATE_APPLY(ack_error, std::tuple<VcanRig>);
TEST_CASE_TEMPLATE_APPLY(error_warning, std::tuple<VcanRig>);
TEST_CASE_TEMPLATE_APPLY(immediate_classes, std::tuple<VcanRig>);
TEST_CASE_TEMPLATE_APPLY(babbling_node, std::tuple<VcanRig>);
TEST_CASE_TEMPLATE_APPLY(babbling_foreign, std::tuple<VcanRig>);

TEST_CASE("GIVEN the driver on vcan WHEN a bus-off restart is requested THEN netlink refuses it on vcan and recovery proceeds anyway") {
  Run<VcanRig> run;
  run.warmup();
  run.rig().injectToController(0, errorFrame(CAN_ERR_BUSOFF, 0));
  run.steps(12);
  CHECK(run.rig().driver().ioCounters().restart_requests_sent == 1);
  REQUIRE(run.rig().driver().restarter().waitIdle(2'000'000'000));  // the helper thread answers later
  run.step();
  CHECK(run.rig().driver().ioCounters().restart_requests_failed == 1);  // vcan is no CAN controller
  CHECK(run.engine().busState(0) == BusState::kActive);
}

TEST_CASE("GIVEN the driver and the emulator configured on vcan WHEN 200 cycles with faults and a bus-off run THEN neither allocates") {
  Run<VcanRig> run;
  run.warmup();
  const std::uint64_t F = run.cycle();
  run.addRule(FaultKind::kDrop, FaultTarget::kState, 2, 3, F + 5, F + 9);
  run.addRule(FaultKind::kDuplicate, FaultTarget::kState, 0, 0, F + 20, F + 30);
  run.addRule(FaultKind::kCorrupt, FaultTarget::kCommand, 1, 0, F + 40, F + 41, 77);
  run.addRule(FaultKind::kDelay, FaultTarget::kState, 3, 2, F + 50, F + 70, 2);
  resetAllocationCounts();
  for (int i = 0; i < 200; ++i) {
    if (i == 100) run.rig().injectToController(1, errorFrame(CAN_ERR_BUSOFF, 0));
    run.step();
  }
  const AllocationCounts c = allocationCounts();
  CHECK(c.operator_new == 0);
  if (mallocIsCounted()) CHECK(c.malloc == 0);
  CHECK(run.bc(1).bus_off == 1);
  run.checkInvariants();
}

}  // namespace wbc::test

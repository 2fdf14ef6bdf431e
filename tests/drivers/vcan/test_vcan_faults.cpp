// The fault-injection scenarios of scenarios.hpp over real SocketCAN: CanJointDriver on four
// vcan interfaces against JointEmulator on the same interfaces, in lockstep (deterministic, so
// the detection-time assertions hold in the slow VM too). Every frame sent must arrive.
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

TEST_CASE("GIVEN the driver on vcan WHEN a bus-off restart is requested THEN netlink refuses it on vcan and recovery proceeds anyway") {
  Run<VcanRig> run;
  run.warmup();
  run.rig().injectToController(0, errorFrame(CAN_ERR_BUSOFF, 0));
  run.steps(12);
  CHECK(run.rig().driver().ioCounters().restart_requests_failed == 1);  // vcan is no CAN controller
  CHECK(run.engine().busState(0) == BusState::kActive);
}

}  // namespace wbc::test

// Bare-metal proof image of the whole-body controller: configure, activate and 200 balancing
// steps of the TORO-like BalanceController on a Cortex-M7 (qemu mps2-an500), no heap, no
// exceptions; two runtime commands through the lock-free ControllerMailbox (one applied, one
// refused and its result reported); then the dual-arm task: approach (object and coupling
// compliances blended in), grasp of a 4 kg object (its model ramped in), a load-share step to
// 0.25, release. The snapshot is synthesised from the core model
// (tests/support/synthetic_sensors.hpp) as a standing robot, delivered each step as a live
// stream would (stamped as the producer's next cycle, with a few ULPs of sensor noise: the
// controller rejects repeated snapshots and frozen sensors). Checks: every step returns kOk
// with a finite torque command, the QP's foot forces carry the weight (m g, then (m + 4 kg) g,
// within 0.1 %), the right hand carries 25 % of the object after the step, and no allocation
// path is ever reached (each would end the run with "HEAP TRAP", heap_traps.cpp).
//
// Exit status: 0 ok, 1 a check failed, 2 configure/activate refused.
#include <cmath>
#include <cstdint>

#include "bm_runtime.h"
// The Model the controller uses lives in DTCM with the controller (the link checks the size).
#define WBC_SYNTHETIC_MODEL_STORAGE __attribute__((section(".bss.dtcm.model")))
#include "../support/synthetic_sensors.hpp"
#include "footprint_report.hpp"
#include "wbc/core/control/controller_mailbox.hpp"

namespace {

namespace robot = wbc::toro_like;

// Static storage: the controller is ~113 kB (in the DTCM region), far beyond a sensible stack.
BM_DTCM robot::BalanceController g_controller;
robot::Snapshot g_snapshot;  // the ideal sensors (the state to report)
robot::Snapshot g_live;      // what the producer delivers in cycle g_cycle
std::uint32_t g_cycle = 0;
robot::Command g_command;
// Runtime commands through the lock-free mailbox: its std::atomic<uint32_t> operations must
// compile to LDREX/STREX here, with no libatomic (the link would fail otherwise).
wbc::control::ControllerMailbox<robot::BalanceController, 4> g_mailbox;

wbc::Status stepOnce(wbc::ControllerStatus& status) {
  wbc::test::liveSnapshot(g_snapshot, ++g_cycle, g_live);
  return g_controller.step(g_live, g_command, status);
}

int fail(const char* why) {
  bm_puts("FAIL: ");
  bm_puts(why);
  bm_puts("\n");
  return 1;
}

}  // namespace

int main() {
  bm_puts("wbc_baremetal_controller: balancing controller steps on Cortex-M7, no heap, no exceptions\n");
  robot::BalanceConfig config = robot::defaultBalanceConfig();
  config.dual_arm.blend_s = 0.05;  // short phases: each qemu step is slow
  const wbc::control::ConfigCheck check = g_controller.configure(wbc::test::syntheticModel(), config);
  if (!check.ok()) {
    bm_puts("configure refused: ");
    bm_puts(wbc::control::describe(check.error));
    bm_puts("\n");
    return 2;
  }
  g_snapshot = wbc::test::standingSnapshot(wbc::test::standingState());
  wbc::test::liveSnapshot(g_snapshot, g_cycle, g_live);
  if (g_controller.activate(g_live) != wbc::Status::kOk) return 2;
  wbc::test::reportFootprint();

  wbc::ControllerStatus status;
  for (int k = 0; k < 200; ++k) {
    // A small torso-yaw wobble so that the steps differ.
    g_snapshot.joints.position_rad[robot::kTorsoYaw] = 0.01 * std::sin(0.05 * k);
    if (stepOnce(status) != wbc::Status::kOk) return fail("step did not return kOk");
    if (!g_command.torque_Nm.allFinite()) return fail("non-finite torque");
  }
  const auto& t = g_controller.telemetry();
  const double fz = t.wrench_W[robot::kEeLeftFoot][2] + t.wrench_W[robot::kEeRightFoot][2];
  const double mg = wbc::test::syntheticModel().total_mass_kg * 9.81;
  bm_puts("foot f_z sum [N]     = ");
  bm_put_f64(fz, 3);
  bm_puts("\nm g [N]              = ");
  bm_put_f64(mg, 3);
  bm_puts("\nknee torque [N m]    = ");
  bm_put_f64(g_command.torque_Nm[3], 3);
  bm_puts("\nQP iterations (last) = ");
  bm_put_u32(static_cast<uint32_t>(t.qp_iterations));
  bm_puts("\n");
  if (!(std::fabs(fz - mg) < 1e-3 * mg)) return fail("foot forces do not carry the weight");
  if (t.qp_status != wbc::qp::QpStatus::kOptimal) return fail("QP not optimal");

  // ---- a command through the mailbox, and a refused one whose result comes back ----
  const wbc::control::PostResult hold = g_mailbox.setComSetpoint(t.com_desired_W, 0.5);
  const wbc::control::PostResult bad = g_mailbox.moveEndEffector(99, wbc::Vector3::Zero(), 0.5);
  if (!hold.ok() || !bad.ok()) return fail("mailbox post refused");
  if (g_mailbox.apply(g_controller) != 2) return fail("mailbox apply");
  if (stepOnce(status) != wbc::Status::kOk) return fail("step after the mailbox not kOk");
  wbc::control::CommandResult r;
  if (g_mailbox.result(hold.ticket, r) != wbc::control::MailboxStatus::kOk || !r.check.ok()) return fail("mailbox result");
  if (g_mailbox.result(bad.ticket, r) != wbc::control::MailboxStatus::kOk ||
      r.check.error != wbc::control::ConfigError::kCommandRefused || g_mailbox.refused() != 1u)
    return fail("mailbox refusal not reported");
  bm_puts("mailbox: 2 applied, 1 refused and reported\n");

  // ---- the dual-arm task ----
  wbc::control::ObjectInertia object;
  object.mass_kg = 4.0;
  object.inertia_com_O_kgm2 = wbc::Vector3(0.08, 0.02, 0.08).asDiagonal();
  if (!g_controller.beginApproach(wbc::control::GraspSpec{}).ok()) return fail("beginApproach refused");
  for (int k = 0; k < 60; ++k)
    if (stepOnce(status) != wbc::Status::kOk) return fail("approach step not kOk");
  if (!g_controller.closeGrasp(object, 0.05).ok()) return fail("closeGrasp refused");
  for (int k = 0; k < 60; ++k)
    if (stepOnce(status) != wbc::Status::kOk) return fail("grasp step not kOk");
  if (!g_controller.setLoadShare(0.25, 0.0).ok()) return fail("setLoadShare refused");
  for (int k = 0; k < 20; ++k)
    if (stepOnce(status) != wbc::Status::kOk) return fail("hold step not kOk");
  if (!g_command.torque_Nm.allFinite()) return fail("non-finite torque (dual-arm)");
  const double fz2 = t.wrench_W[robot::kEeLeftFoot][2] + t.wrench_W[robot::kEeRightFoot][2];
  const double mg2 = mg + 4.0 * 9.81;
  const double fr = t.wrench_W[robot::kEeRightHand][2], fl = t.wrench_W[robot::kEeLeftHand][2];
  bm_puts("dual-arm: foot f_z sum [N] = ");
  bm_put_f64(fz2, 3);
  bm_puts("\ndual-arm: (m + 4 kg) g [N] = ");
  bm_put_f64(mg2, 3);
  bm_puts("\ndual-arm: right hand share  = ");
  bm_put_f64(fr / (fr + fl), 4);
  bm_puts("\n");
  if (!(std::fabs(fz2 - mg2) < 1e-3 * mg2)) return fail("foot forces do not carry robot + object");
  if (!(std::fabs(fr / (fr + fl) - 0.25) < 1e-6)) return fail("load share not 0.25");
  if (!g_controller.releaseGrasp(wbc::Vector3::Zero(), 0.05).ok()) return fail("releaseGrasp refused");
  for (int k = 0; k < 120; ++k)
    if (stepOnce(status) != wbc::Status::kOk) return fail("release step not kOk");
  if (g_controller.dualArm().phase() != wbc::control::DualArmPhase::kFree) return fail("not back to free hands");
  bm_puts("controller: OK\n");
  return 0;
}

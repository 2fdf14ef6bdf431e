#pragma once
/// The simulation bridge (docs/firmware.md, "The bridge"): the Simbody plant served as the
/// robot's CAN nodes, speaking the firmware's own protocol over SocketCAN -- the 25 joint
/// drives (joint_protocol.hpp), the IMU and the two foot F/T sensors (sensor_protocol.hpp) --
/// so that the firmware, wbc_board, runs unchanged against the simulated robot. The deliberate
/// exception to "host-sim never links drivers".
///
/// The nodes are the joint emulator's (drivers/joint_emulator.hpp: the same end-to-end checks,
/// drive watchdog and latch, fault injector), with their motion and sensor values taken from the
/// plant and their answers deferred until the plant has stepped.
///
/// Real time (runRealtime): the plant at wall-clock pace, the firmware on its own timer.
/// Lockstep (runLockstep): for each period, at bridge time t
///   1. every bus's state frames (the plant at t, answering the last command) and then its time
///      frame for t (sensor::TickFrameData) go out; the firmware's lockstep clock
///      (drivers/lockstep_clock.hpp) releases its cycle of t on their arrival;
///   2. the bridge waits for the command frame of every bus (the complete command set);
///   3. it applies the commands (a latched drive: damping) and steps the plant one period (ZOH).
/// So a run is deterministic and independent of host speed. Until the first command arrives
/// (the firmware starting), time advances one period per first_contact wall interval; at the
/// first set the bridge waits one more interval for the sets of a slow first cycle. The plant
/// is held (paused at its initial state, "the gantry") until gantry_ns: the firmware starts,
/// holds and hands over to balancing while the robot stands still; the plant's time is the
/// bridge's minus gantry_ns.
/// Host only: allocates at open(), throws on set-up errors.
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "scenario.hpp"
#include "simbody_plant.hpp"
#include "wbc/drivers/joint_emulator.hpp"

namespace wbc::sim {

/// A push (the in-process push scenario's), in bridge time, at BridgeConfig::push_body.
struct BridgePush {
  double start_s = 0.0;  ///< bridge time
  double duration_s = 0.2;
  double force_N = 75.0;
  PushDirection direction = PushDirection::kFront;
};

/// A wire fault on the state side (what the nodes send), by bridge cycle (drivers::FaultRule).
struct BridgeFault {
  drivers::FaultKind kind = drivers::FaultKind::kDrop;
  std::string node = "0";  ///< a joint index 0..24, "imu", "ft_left" or "ft_right"
  double from_s = 0.0;     ///< bridge time
  std::uint64_t cycles = 0;  ///< 0: to the end
  int param = 0;           ///< corrupt: the bit flipped; delay: cycles
};

struct BridgeConfig {
  std::string urdf_path;  ///< the plant's URDF (required)
  std::array<std::string, 4> interfaces{"vcan0", "vcan1", "vcan2", "vcan3"};
  double duration_s = 10.0;     ///< bridge time at which the run ends
  double gantry_s = 0.5;        ///< the plant is held until this bridge time
  double first_contact_s = 0.2; ///< wall time per period before the first command arrives
  double timeout_s = 10.0;      ///< wall time to wait for a command set once the firmware runs
  double startup_timeout_s = 120.0;  ///< wall time to wait for the firmware's first command set
  /// The drives' watchdog tick (3 ticks without a command latch a drive): the plant's period by
  /// default; real time against a firmware at a longer period needs that period here.
  double watchdog_period_s = 0.0;
  std::vector<BridgePush> pushes;
  std::vector<BridgeFault> faults;
  /// The in-process scenario whose plant set-up (objects, table, initial posture) the plant
  /// takes: "" or a balancing one: the robot alone in toro_like::standingPosture(); a dual-arm
  /// one (e.g. exp_b): its bar or box, table and posture. What the controller is told comes from
  /// the firmware's commands (wbc_board --at), not from here.
  std::string scenario;
  std::string csv_path;  ///< "" = no log
  int log_every = 5;
  bool noise = false;
  int latency_cycles = 0;
  // ---- the plant (as wbc_sim's; defaults: the ideal plant) ----
  bool realistic_drives = false;   ///< PlantConfig::drives (torque loop, friction, rotor inertia, delay, end stops)
  SensorProfile sensor_profile;    ///< the realistic sensors (biases, walks, yaw drift, F/T offsets and foot mass, encoders)
  std::uint32_t sensor_seed = 1;   ///< the plant's noise seed
  ModelErrorProfile model_error;   ///< the plant's robot perturbed (printed by wbc_sim_bridge)
  bool whole_body_contact = false; ///< the ground touches every body, not only the soles
  /// Where the pushes act: push_body's origin, or (push_height_m finite) the point vertically
  /// above it at that height when the robot stands (as wbc_sim's --push-at BODY[:HEIGHT]).
  std::string push_body = "pelvis";
  double push_height_m = std::numeric_limits<double>::quiet_NaN();
};

/// What a run did (ground truth: evaluation only; never sent to the firmware).
struct BridgeResult {
  std::uint64_t cycles = 0;               ///< periods of bridge time
  std::uint64_t plant_cycles = 0;         ///< periods the plant was stepped
  std::int64_t first_contact_cycle = -1;  ///< the first cycle with a command set
  std::uint64_t extra_command_frames = 0; ///< command frames beyond one per bus and period after contact (must be 0)
  std::uint64_t startup_catchup_frames = 0;  ///< at contact: frames beyond the first set, answers to the periods
                                             ///< published while the firmware's first cycle ran (absorbed)
  bool firmware_silent = false;           ///< the run ended early: no complete command set within timeout_s
                                          ///< (or none at all within startup_timeout_s)
  bool interrupted = false;               ///< stopped by the caller's stop flag
  std::int64_t first_all_damping_cycle = -1;  ///< first cycle where every joint was commanded (or latched) in damping
  bool fell = false;                      ///< base below 0.55 m or tilted > 0.5 rad (the in-process criterion)
  double sole_slip_max_m = 0.0, sole_tilt_max_rad = 0.0;
  double base_height_min_m = 10.0;
  std::uint64_t non_sole_contact_cycles = 0;  ///< plant periods with a contact other than the soles (whole_body_contact)
  bool has_bar = false;
  bool bar_grasped_at_end = false;  ///< both hands' grasps engaged when the run ended
  double wall_time_s = 0.0;
  bool mode_realtime = false;
  std::uint64_t realtime_overruns = 0;        ///< real time: plant periods that ended after the next one was due
  std::uint64_t realtime_skipped_periods = 0; ///< real time: periods lost to being behind (the plant's time then lags)
  drivers::EmulatorBusCounters bus{};  ///< the nodes' counters, all buses
  std::uint64_t latch_events = 0;
};

class SimBridge {
 public:
  /// Validates the config, builds the plant, opens the sockets (unless open_sockets is false:
  /// the plant only, e.g. for graspCommand()). Throws std::invalid_argument
  /// (bad config) or std::runtime_error (an interface cannot be opened) with a clear message.
  explicit SimBridge(const BridgeConfig& config, bool open_sockets = true);
  ~SimBridge();
  /// The lockstep run until duration_s (or *stop becomes non-zero, or the firmware falls
  /// silent). Progress lines go to progress (nullptr: none).
  BridgeResult runLockstep(const volatile int* stop, std::FILE* progress);
  /// Real time: the plant steps every period of CLOCK_MONOTONIC with the nodes' latest
  /// commands, and every command is answered on arrival with the plant's latest state (the
  /// firmware runs on its own timer, --clock monotonic). Where the plant cannot keep up, the
  /// lost periods are skipped and counted (realtime_overruns): run lockstep there.
  BridgeResult runRealtime(const volatile int* stop, std::FILE* progress);
  /// With a bar: the firmware's grasp command for it ("grasp:M,CX,CY,CZ,IXX,IYY,IZZ,IXY,IXZ,IYZ,T"
  /// with T = ramp_s: the bar's mass properties about the bar frame origin in W axes, as the
  /// in-process dual-arm scenarios give them); "" without a bar.
  std::string graspCommand(double ramp_s) const;

 private:
  void finish(BridgeResult& r, std::chrono::steady_clock::time_point wall0);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The bus and node a --fault names ("0".."24", "imu", "ft_left", "ft_right"); false if none.
bool bridgeNodeOf(const std::string& name, int& bus, int& node);

}  // namespace wbc::sim

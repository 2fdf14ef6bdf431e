#pragma once
/// The plain data the controller core consumes and produces. hal/ carries these between the
/// core and the world (drivers on the board, Simbody in host-sim); the core never includes hal/.
/// All fixed-size; copying one is a memcpy. Units and frames are in the names.
#include <array>
#include <cstdint>

#include "wbc/core/status.hpp"
#include "wbc/core/types.hpp"

namespace wbc {

/// Health of one measured or commanded channel, as judged by whoever delivered it.
enum class ChannelHealth : std::uint8_t {
  kOk = 0,
  kHeld = 1,     ///< a frame was missed or rejected; the last good value is held (<= 2 cycles)
  kStale = 2,    ///< no valid data for longer than the hold budget: do not use
  kFault = 3,    ///< the device reports a fault (see its fault code)
  kMissing = 4,  ///< never heard from since activation
};

/// Joint measurements for NJ joints, in the robot description's joint order.
template <int NJ>
struct JointMeasurements {
  VectorN<NJ> position_rad = VectorN<NJ>::Zero();
  VectorN<NJ> velocity_rad_s = VectorN<NJ>::Zero();
  VectorN<NJ> torque_Nm = VectorN<NJ>::Zero();  ///< joint torque sensor
  std::array<float, NJ> temperature_degC{};
  std::array<ChannelHealth, NJ> health{};
  std::array<std::uint16_t, NJ> fault_code{};  ///< device fault code, 0 = none
};

/// IMU sample. Orientation of the IMU frame in W (as the IMU's filter estimates it, with
/// gravity along -z of W); rates and specific force in the IMU frame.
struct ImuMeasurement {
  Quaternion orientation_W_imu = Quaternion::Identity();
  Vector3 angular_velocity_imu_rad_s = Vector3::Zero();
  Vector3 linear_acceleration_imu_m_s2 = Vector3::Zero();  ///< specific force (reads +9.81 z at rest)
  ChannelHealth health = ChannelHealth::kMissing;
};

/// Six-axis force-torque sensor: the wrench (force; moment) the sensor measures, in its frame,
/// moment about the sensor origin.
struct ForceTorqueMeasurement {
  Vector6 wrench_sensor = Vector6::Zero();  ///< (N, N m)
  ChannelHealth health = ChannelHealth::kMissing;
};

/// Everything the controller reads in one cycle.
template <int NJ, int NFT>
struct SensorSnapshot {
  std::uint64_t timestamp_ns = 0;  ///< monotonic time of the sample
  std::uint32_t sequence = 0;      ///< cycle counter of the producer
  JointMeasurements<NJ> joints;
  ImuMeasurement imu;
  std::array<ForceTorqueMeasurement, NFT> force_torque{};  ///< e.g. left foot, right foot
};

/// How a joint should act on its torque set-point.
enum class JointMode : std::uint8_t {
  kDisabled = 0,  ///< no torque (brake / freewheel as the drive defines it)
  kTorque = 1,    ///< tau = torque_Nm - damping_Nm_s_per_rad * qdot
  kDamping = 2,   ///< safe mode: tau = -damping qdot, capped by the drive
};

/// Everything the controller writes in one cycle.
template <int NJ>
struct JointCommand {
  std::uint32_t sequence = 0;
  std::array<JointMode, NJ> mode{};
  VectorN<NJ> torque_Nm = VectorN<NJ>::Zero();
  VectorN<NJ> damping_Nm_s_per_rad = VectorN<NJ>::Zero();
};

/// What the controller reports about itself each cycle.
struct ControllerStatus {
  Status status = Status::kOk;
  std::uint32_t cycle = 0;
  std::uint32_t fault_flags = 0;  ///< bit set, meaning defined by the controller
};

}  // namespace wbc

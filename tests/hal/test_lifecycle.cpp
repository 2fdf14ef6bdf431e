// GIVEN a HAL component WHEN it is driven through its lifecycle THEN only the documented
// transitions happen, failures leave the state alone, and read()/write() work only when active.
#include <doctest/doctest.h>

#include "wbc/hal/devices.hpp"

namespace {

using wbc::hal::HalStatus;
using wbc::hal::LifecycleState;

constexpr int kJoints = 3;

// A joint bus double that records the hooks called and can be told to fail.
class FakeJointBus final : public wbc::hal::JointBus<kJoints> {
 public:
  HalStatus fail_configure = HalStatus::kOk;
  HalStatus fail_activate = HalStatus::kOk;
  int configures = 0, activates = 0, deactivates = 0, cleanups = 0, errors = 0, reads = 0, writes = 0;
  bool break_on_read = false;

  void breakNow(HalStatus cause) { enterError(cause); }

 protected:
  HalStatus onConfigure() override {
    ++configures;
    return fail_configure;
  }
  HalStatus onActivate() override {
    ++activates;
    return fail_activate;
  }
  HalStatus onDeactivate() override {
    ++deactivates;
    return HalStatus::kOk;
  }
  HalStatus onCleanup() override {
    ++cleanups;
    return HalStatus::kOk;
  }
  void onError() override { ++errors; }
  HalStatus onRead(wbc::JointMeasurements<kJoints>& out) override {
    ++reads;
    out.position_rad.setConstant(1.5);
    if (break_on_read) {
      enterError(HalStatus::kBusFailed);
      return HalStatus::kBusFailed;
    }
    return HalStatus::kOk;
  }
  HalStatus onWrite(const wbc::JointCommand<kJoints>&) override {
    ++writes;
    return HalStatus::kOk;
  }
};

class FakeImu final : public wbc::hal::ImuSource {
 protected:
  HalStatus onConfigure() override { return HalStatus::kOk; }
  HalStatus onActivate() override { return HalStatus::kOk; }
  HalStatus onDeactivate() override { return HalStatus::kOk; }
  HalStatus onCleanup() override { return HalStatus::kOk; }
  HalStatus onRead(wbc::ImuMeasurement& out) override {
    out.health = wbc::ChannelHealth::kOk;
    out.linear_acceleration_imu_m_s2 = wbc::Vector3(0.0, 0.0, 9.81);
    return HalStatus::kOk;
  }
};

class FakeFeet final : public wbc::hal::ForceTorqueSource<2> {
 protected:
  HalStatus onConfigure() override { return HalStatus::kOk; }
  HalStatus onActivate() override { return HalStatus::kOk; }
  HalStatus onDeactivate() override { return HalStatus::kOk; }
  HalStatus onCleanup() override { return HalStatus::kOk; }
  HalStatus onRead(std::array<wbc::ForceTorqueMeasurement, 2>& out) override {
    for (auto& ft : out) {
      ft.health = wbc::ChannelHealth::kOk;
      ft.wrench_sensor[2] = 400.0;
    }
    return HalStatus::kOk;
  }
};

}  // namespace

TEST_CASE("GIVEN an unconfigured component WHEN it goes configure-activate-deactivate-cleanup THEN each hook runs once") {
  FakeJointBus bus;
  CHECK(bus.state() == LifecycleState::kUnconfigured);
  CHECK(bus.activate() == HalStatus::kWrongState);  // not configured yet
  CHECK(bus.activates == 0);
  CHECK(bus.configure() == HalStatus::kOk);
  CHECK(bus.state() == LifecycleState::kInactive);
  CHECK(bus.configure() == HalStatus::kWrongState);
  CHECK(bus.activate() == HalStatus::kOk);
  CHECK(bus.state() == LifecycleState::kActive);
  CHECK(bus.cleanup() == HalStatus::kWrongState);  // must deactivate first
  CHECK(bus.deactivate() == HalStatus::kOk);
  CHECK(bus.state() == LifecycleState::kInactive);
  CHECK(bus.cleanup() == HalStatus::kOk);
  CHECK(bus.state() == LifecycleState::kUnconfigured);
  CHECK(bus.configures == 1);
  CHECK(bus.activates == 1);
  CHECK(bus.deactivates == 1);
  CHECK(bus.cleanups == 1);
}

TEST_CASE("GIVEN a failing hook WHEN the transition is attempted THEN the state is unchanged and the cause returned") {
  FakeJointBus bus;
  bus.fail_configure = HalStatus::kInterfaceNotFound;
  CHECK(bus.configure() == HalStatus::kInterfaceNotFound);
  CHECK(bus.state() == LifecycleState::kUnconfigured);
  bus.fail_configure = HalStatus::kOk;
  REQUIRE(bus.configure() == HalStatus::kOk);
  bus.fail_activate = HalStatus::kSocketFailed;
  CHECK(bus.activate() == HalStatus::kSocketFailed);
  CHECK(bus.state() == LifecycleState::kInactive);
}

TEST_CASE("GIVEN a component not active WHEN read or write is called THEN kNotActive and the output is untouched") {
  FakeJointBus bus;
  wbc::JointMeasurements<kJoints> m;
  wbc::JointCommand<kJoints> c;
  CHECK(bus.read(m) == HalStatus::kNotActive);
  CHECK(bus.write(c) == HalStatus::kNotActive);
  CHECK(m.position_rad.isZero());
  REQUIRE(bus.configure() == HalStatus::kOk);
  CHECK(bus.read(m) == HalStatus::kNotActive);
  REQUIRE(bus.activate() == HalStatus::kOk);
  CHECK(bus.read(m) == HalStatus::kOk);
  CHECK(bus.write(c) == HalStatus::kOk);
  CHECK(m.position_rad[0] == doctest::Approx(1.5));
  CHECK(bus.reads == 1);
  CHECK(bus.writes == 1);
}

TEST_CASE("GIVEN an active component WHEN it enters the error state THEN only reset() leaves it, through onError and onCleanup") {
  FakeJointBus bus;
  REQUIRE(bus.configure() == HalStatus::kOk);
  REQUIRE(bus.activate() == HalStatus::kOk);
  bus.break_on_read = true;
  wbc::JointMeasurements<kJoints> m;
  CHECK(bus.read(m) == HalStatus::kBusFailed);
  CHECK(bus.state() == LifecycleState::kError);
  CHECK(bus.errorCause() == HalStatus::kBusFailed);
  CHECK(bus.read(m) == HalStatus::kNotActive);
  CHECK(bus.activate() == HalStatus::kWrongState);
  CHECK(bus.deactivate() == HalStatus::kWrongState);
  CHECK(bus.cleanup() == HalStatus::kWrongState);
  CHECK(bus.reset() == HalStatus::kOk);
  CHECK(bus.errors == 1);
  CHECK(bus.cleanups == 1);
  CHECK(bus.state() == LifecycleState::kUnconfigured);
  CHECK(bus.reset() == HalStatus::kWrongState);
  // and it can be brought up again
  bus.break_on_read = false;
  CHECK(bus.configure() == HalStatus::kOk);
  CHECK(bus.activate() == HalStatus::kOk);
  CHECK(bus.read(m) == HalStatus::kOk);
}

TEST_CASE("GIVEN an unconfigured component WHEN it reports an error THEN nothing happens (error needs resources)") {
  FakeJointBus bus;
  bus.breakNow(HalStatus::kIoError);
  CHECK(bus.state() == LifecycleState::kUnconfigured);
  REQUIRE(bus.configure() == HalStatus::kOk);
  bus.breakNow(HalStatus::kIoError);
  CHECK(bus.state() == LifecycleState::kError);
}

TEST_CASE("GIVEN a joint bus without a safe mode WHEN a re-enable is requested THEN it is refused; and never outside kActive") {
  FakeJointBus bus;
  CHECK(!bus.safeMode());
  CHECK(!bus.requestReenable());
  REQUIRE(bus.configure() == HalStatus::kOk);
  REQUIRE(bus.activate() == HalStatus::kOk);
  CHECK(!bus.requestReenable());  // the default implementation has nothing to re-enable
}

TEST_CASE("GIVEN IMU and foot F/T sources WHEN active THEN they deliver the core's types") {
  FakeImu imu;
  FakeFeet feet;
  wbc::ImuMeasurement im;
  std::array<wbc::ForceTorqueMeasurement, 2> ft{};
  CHECK(imu.read(im) == HalStatus::kNotActive);
  CHECK(im.health == wbc::ChannelHealth::kMissing);
  CHECK(feet.read(ft) == HalStatus::kNotActive);
  REQUIRE(imu.configure() == HalStatus::kOk);
  REQUIRE(imu.activate() == HalStatus::kOk);
  REQUIRE(feet.configure() == HalStatus::kOk);
  REQUIRE(feet.activate() == HalStatus::kOk);
  CHECK(imu.read(im) == HalStatus::kOk);
  CHECK(im.health == wbc::ChannelHealth::kOk);
  CHECK(im.linear_acceleration_imu_m_s2[2] == doctest::Approx(9.81));
  CHECK(feet.read(ft) == HalStatus::kOk);
  CHECK(ft[1].wrench_sensor[2] == doctest::Approx(400.0));
}

TEST_CASE("GIVEN every status and state WHEN described THEN the text is specific") {
  for (int v = 0; v < 256; ++v) {
    const char* d = wbc::hal::describe(static_cast<HalStatus>(v));
    REQUIRE(d != nullptr);
  }
  CHECK(std::string(wbc::hal::describe(HalStatus::kBusOff)) == "bus off");
  CHECK(std::string(wbc::hal::describe(static_cast<HalStatus>(200))) == "unknown status");
  CHECK(std::string(wbc::hal::describe(LifecycleState::kError)) == "error");
}

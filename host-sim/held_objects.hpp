#pragma once
/// wbc::sim::HeldObjects: the Simbody side of the plant's held objects (plant_objects.hpp):
/// the bar on its two grasp bushings and the box squeezed between the palms, the table, and
/// their contacts with the ground plane. Internal to SimbodyPlant (host only: allocates and
/// throws); docs/simulator.md, "Held objects", gives the models.
///
/// Each object is one MobilizedBody::Free from Ground added after the robot's bodies (see
/// SimbodyRobot, "Extra bodies"). All object forces (bushings, palm pads, table and ground
/// contacts) are one Force::Custom element of their own; it exists only when an object is
/// enabled, so a plant without objects is the robot alone, exactly as before.
#include <Simbody.h>

#include <memory>

#include "plant_objects.hpp"

namespace wbc::sim {

struct PlantConfig;
class SimbodyRobot;

class HeldObjects {
 public:
  /// Adds the enabled objects' bodies and their force element to the robot's system: call
  /// before robot.finalize(). `config` is already validated (validateObjectConfig).
  HeldObjects(const PlantConfig& config, SimbodyRobot& robot);
  ~HeldObjects();
  HeldObjects(const HeldObjects&) = delete;
  HeldObjects& operator=(const HeldObjects&) = delete;

  bool has(PlantObject object) const;
  /// Mass the feet carry at reset() besides the robot (a bar that starts grasped), kg.
  double heldMassAtStart() const;
  /// Places the objects in robot.state() (the robot already placed and realized to Velocity),
  /// at rest; engages the bushings of a bar that starts grasped; re-anchors every contact;
  /// the palm slip reference is now. Throws std::invalid_argument on a placement that cannot be
  /// (bar handles farther apart than its length, a box not over the table, ...).
  void reset(SimbodyRobot& robot);
  /// Between control periods, at state s: lost grasps, grasps that close, friction anchors.
  void betweenPeriods(const SimTK::State& s);
  void requestGrasp(Hand hand);
  void releaseGrasp(Hand hand);
  bool graspEngaged(Hand hand) const;
  /// The box's palm slip is measured from state s on.
  void markGraspClosed(const SimTK::State& s);
  ObjectTruth truth(PlantObject object, const SimTK::State& s) const;

  struct Model;  // what the force element reads (held_objects.cpp)

 private:
  std::unique_ptr<Model> m_;
};

/// Throws std::invalid_argument naming the field for a bad bar, box, table or support config.
void validateObjectConfig(const PlantConfig& config);

}  // namespace wbc::sim

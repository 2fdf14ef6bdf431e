#pragma once
/// What the two views of a run draw (live_view.hpp: Simbody's visualizer; replay_writer.hpp:
/// replay.html), from the plant's GROUND TRUTH only (evaluation side; the controller never
/// reads it): the robot's links as the URDF's visual boxes, the held object and the table,
/// the CoM and the controller's desired CoM, the support polygon, the feet's CoPs and the
/// ground's contact forces. Host only (allocates, throws).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <string>
#include <vector>

namespace wbc::sim {

class SimbodyPlant;

/// One URDF visual box of a link, in the link's frame.
struct VisualBox {
  int link = 0;  ///< index into SceneModel::links
  Eigen::Vector3d size_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d position_link = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation_link = Eigen::Quaterniond::Identity();
};

/// The fixed part: the drawn links and their boxes, the object and the table.
struct SceneModel {
  std::vector<std::string> links;  ///< the URDF links that have a visual box, by name
  std::vector<VisualBox> boxes;
  enum class Object { kNone, kBar, kBox } object = Object::kNone;
  Eigen::Vector3d object_size_m = Eigen::Vector3d::Zero();  ///< box: x, y, z; bar: 2 r, length (along y), 2 r
  bool table = false;
  Eigen::Vector3d table_centre_W = Eigen::Vector3d::Zero(), table_size_m = Eigen::Vector3d::Zero();
};

/// The plant's links with a <visual><geometry><box> in its URDF (other visual shapes are not
/// drawn), its object and table. Throws std::runtime_error if the URDF cannot be read.
SceneModel makeSceneModel(const SimbodyPlant& plant);

/// One instant, all in W.
struct SceneSample {
  double t = 0.0;
  std::vector<Eigen::Vector3d> link_position;       ///< per SceneModel::links
  std::vector<Eigen::Quaterniond> link_orientation;
  Eigen::Vector3d com = Eigen::Vector3d::Zero(), com_desired = Eigen::Vector3d::Zero();
  std::array<Eigen::Vector3d, 2> cop{}, force{};     ///< [0] left, [1] right: the ground's force on the foot
  std::array<bool, 2> contact{};
  std::vector<Eigen::Vector2d> support;              ///< convex hull of the soles in contact (x, y), counter-clockwise
  Eigen::Vector3d object_position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond object_orientation = Eigen::Quaterniond::Identity();
};

SceneSample sampleScene(const SceneModel& model, const SimbodyPlant& plant, double t, const Eigen::Vector3d& com_desired_W);

}  // namespace wbc::sim

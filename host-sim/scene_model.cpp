// The views' scene (scene_model.hpp): the URDF's visual boxes, placed by the plant's bodies.
#include "scene_model.hpp"

#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <stdexcept>

#include "simbody_plant.hpp"
#include "simbody_robot.hpp"

namespace wbc::sim {

namespace {

Eigen::Vector3d toEigen(const SimTK::Vec3& v) { return {v[0], v[1], v[2]}; }

/// Andrew's monotone chain: the convex hull, counter-clockwise, without collinear points.
std::vector<Eigen::Vector2d> convexHull(std::vector<Eigen::Vector2d> p) {
  if (p.size() < 3) return p;
  std::sort(p.begin(), p.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  const auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
  };
  std::vector<Eigen::Vector2d> h(2 * p.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0.0) --k;
    h[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(h[k - 2], h[k - 1], p[i - 1]) <= 0.0) --k;
    h[k++] = p[i - 1];
  }
  h.resize(k - 1);
  return h;
}

}  // namespace

SceneModel makeSceneModel(const SimbodyPlant& plant) {
  const std::string& path = plant.config().urdf_path;
  const urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDFFile(path);
  if (!urdf) throw std::runtime_error("the views: cannot read the URDF " + path);
  const SimbodyRobot& robot = plant.robot();
  SceneModel m;
  std::vector<urdf::LinkSharedPtr> links;  // urdfdom's map order: by name
  urdf->getLinks(links);
  for (const urdf::LinkSharedPtr& link : links) {
    if (!robot.hasLink(link->name)) continue;
    int index = -1;
    for (const urdf::VisualSharedPtr& v : link->visual_array) {
      if (!v || !v->geometry || v->geometry->type != urdf::Geometry::BOX) continue;
      const auto& box = static_cast<const urdf::Box&>(*v->geometry);
      if (index < 0) {
        index = static_cast<int>(m.links.size());
        m.links.push_back(link->name);
      }
      VisualBox b;
      b.link = index;
      b.size_m = {box.dim.x, box.dim.y, box.dim.z};
      b.position_link = {v->origin.position.x, v->origin.position.y, v->origin.position.z};
      double w = 1, x = 0, y = 0, z = 0;
      v->origin.rotation.getQuaternion(x, y, z, w);
      b.orientation_link = Eigen::Quaterniond(w, x, y, z).normalized();
      m.boxes.push_back(b);
    }
  }
  const PlantConfig& c = plant.config();
  if (c.bar.enabled) {
    m.object = SceneModel::Object::kBar;
    m.object_size_m = {2.0 * c.bar.radius_m, c.bar.length_m, 2.0 * c.bar.radius_m};
  } else if (c.box.enabled) {
    m.object = SceneModel::Object::kBox;
    m.object_size_m = c.box.size_m;
  }
  if (c.table.enabled) {
    m.table = true;
    m.table_size_m = {c.table.size_xy_m.x(), c.table.size_xy_m.y(), c.table.thickness_m};
    m.table_centre_W = {c.table.centre_xy_W.x(), c.table.centre_xy_W.y(), c.table.top_height_m - 0.5 * c.table.thickness_m};
  }
  return m;
}

SceneSample sampleScene(const SceneModel& model, const SimbodyPlant& plant, double t, const Eigen::Vector3d& com_desired_W) {
  const SimbodyRobot& robot = plant.robot();
  const SimTK::State& s = plant.simbodyState();
  SceneSample out;
  out.t = t;
  out.link_position.reserve(model.links.size());
  out.link_orientation.reserve(model.links.size());
  for (const std::string& link : model.links) {
    const SimbodyFrame f = robot.frame(link);
    const SimTK::Transform X = robot.matter().getMobilizedBody(f.body).getBodyTransform(s) * f.X_BF;
    const SimTK::Quaternion q = X.R().convertRotationToQuaternion();
    out.link_position.push_back(toEigen(X.p()));
    out.link_orientation.push_back(Eigen::Quaterniond(q[0], q[1], q[2], q[3]));
  }
  const GroundTruth g = plant.truth();
  out.com = g.com_W;
  out.com_desired = com_desired_W;
  std::vector<Eigen::Vector2d> corners;
  const PlantConfig& c = plant.config();
  for (int i = 0; i < 2; ++i) {
    out.cop[i] = g.foot_cop_W[i];
    out.force[i] = g.foot_wrench_W[i].head<3>();
    out.contact[i] = g.foot_in_contact[i];
    if (!out.contact[i]) continue;
    const Eigen::Matrix3d R = g.sole_orientation_W[i].toRotationMatrix();
    for (const double sx : {-0.5, 0.5})
      for (const double sy : {-0.5, 0.5})
        corners.push_back((g.sole_position_W[i] + R * Eigen::Vector3d(sx * c.sole_length_m, sy * c.sole_width_m, 0.0)).head<2>());
  }
  out.support = convexHull(corners);
  if (model.object != SceneModel::Object::kNone) {
    const ObjectTruth o = plant.objectTruth(model.object == SceneModel::Object::kBar ? PlantObject::kBar : PlantObject::kBox);
    out.object_position = o.position_W;
    out.object_orientation = o.orientation_W;
  }
  return out;
}

}  // namespace wbc::sim

// Validation of the held objects' configuration (plant_objects.hpp): every bad value is an
// std::invalid_argument naming its PlantConfig field.
#include <cmath>
#include <stdexcept>
#include <string>

#include "held_objects.hpp"
#include "simbody_plant.hpp"

namespace wbc::sim {
namespace {

void require(bool ok, const std::string& message) {
  if (!ok) throw std::invalid_argument("SimbodyPlant: " + message);
}

std::string num(double x) { return std::to_string(x); }

void positive(double x, const std::string& field, const char* unit) {
  require(std::isfinite(x) && x > 0.0, field + " must be > 0 (" + unit + "), got " + num(x));
}
void nonNegative(double x, const std::string& field, const char* unit) {
  require(std::isfinite(x) && x >= 0.0, field + " must be >= 0 (" + unit + "), got " + num(x));
}
void finite(const Eigen::Vector3d& v, const std::string& field) {
  require(v.allFinite(), field + " must be finite");
}
void orientation(const Eigen::Quaterniond& q, const std::string& field) {
  require(q.coeffs().allFinite() && q.norm() > 1e-9, field + " must be a finite, non-zero quaternion");
}
void points(int n, const std::string& field) {
  require(n >= 2 && n <= 20, field + " must be in [2, 20] (corners included), got " + std::to_string(n));
}
void friction(double mu_s, double mu_d, const std::string& prefix) {
  require(std::isfinite(mu_d) && mu_d > 0.0, prefix + "friction_dynamic must be > 0, got " + num(mu_d));
  require(std::isfinite(mu_s) && mu_s >= mu_d,
          prefix + "friction_static must be finite and >= " + prefix + "friction_dynamic, got " + num(mu_s));
}

void validateBar(const BarConfig& b) {
  positive(b.length_m, "bar.length_m", "m");
  positive(b.radius_m, "bar.radius_m", "m");
  require(b.radius_m < 0.25 * b.length_m, "bar.radius_m must be < bar.length_m / 4 (a rod), got " + num(b.radius_m));
  positive(b.mass_kg, "bar.mass_kg", "kg");
  nonNegative(b.handle_spacing_m, "bar.handle_spacing_m", "m; 0 = the TCP distance at reset()");
  require(b.handle_spacing_m <= b.length_m, "bar.handle_spacing_m must be <= bar.length_m (the handles lie on the rod), got " +
                                                num(b.handle_spacing_m));
  nonNegative(b.payload_mass_kg, "bar.payload_mass_kg", "kg");
  finite(b.payload_offset_bar_m, "bar.payload_offset_bar_m");
  positive(b.payload_radius_m, "bar.payload_radius_m", "m");
  finite(b.initial_position_W, "bar.initial_position_W");
  orientation(b.initial_orientation_W, "bar.initial_orientation_W");
  const GraspBushingConfig& g = b.grasp;
  positive(g.stiffness_N_per_m, "bar.grasp.stiffness_N_per_m", "N/m");
  nonNegative(g.damping_N_s_per_m, "bar.grasp.damping_N_s_per_m", "N s/m");
  for (int i = 0; i < 3; ++i) {
    positive(g.rot_stiffness_Nm_per_rad[i], "bar.grasp.rot_stiffness_Nm_per_rad[" + std::to_string(i) + "]", "N m/rad");
    nonNegative(g.rot_damping_Nm_s_per_rad[i], "bar.grasp.rot_damping_Nm_s_per_rad[" + std::to_string(i) + "]", "N m s/rad");
  }
  positive(g.engage_distance_m, "bar.grasp.engage_distance_m", "m");
  positive(g.break_distance_m, "bar.grasp.break_distance_m", "m");
  require(std::isfinite(g.engage_angle_rad) && g.engage_angle_rad > 0.0 && g.engage_angle_rad < 3.0,
          "bar.grasp.engage_angle_rad must be in (0, 3) rad, got " + num(g.engage_angle_rad));
  require(std::isfinite(g.break_angle_rad) && g.break_angle_rad > 0.0 && g.break_angle_rad < 3.0,
          "bar.grasp.break_angle_rad must be in (0, 3) rad, got " + num(g.break_angle_rad));
}

void validateBox(const BoxConfig& x, const TableConfig& table) {
  for (int i = 0; i < 3; ++i) positive(x.size_m[i], "box.size_m[" + std::to_string(i) + "]", "m");
  positive(x.mass_kg, "box.mass_kg", "kg");
  finite(x.initial_position_W, "box.initial_position_W");
  orientation(x.initial_orientation_W, "box.initial_orientation_W");
  require(!x.rest_on_table || table.enabled, "box.rest_on_table needs a table (set table.enabled, or box.rest_on_table = false)");
  points(x.bottom_points, "box.bottom_points");
  const PalmContactConfig& p = x.palm;
  positive(p.length_x_m, "box.palm.length_x_m", "m");
  positive(p.width_y_m, "box.palm.width_y_m", "m");
  points(p.points_x, "box.palm.points_x");
  points(p.points_y, "box.palm.points_y");
  positive(p.stiffness_N_per_m1_5, "box.palm.stiffness_N_per_m1_5", "N/m^1.5");
  nonNegative(p.dissipation_s_per_m, "box.palm.dissipation_s_per_m", "s/m");
  friction(p.friction_static, p.friction_dynamic, "box.palm.");
  positive(p.tangential_stiffness_N_per_m, "box.palm.tangential_stiffness_N_per_m", "N/m");
  nonNegative(p.tangential_damping_N_s_per_m, "box.palm.tangential_damping_N_s_per_m", "N s/m");
}

void validateTable(const TableConfig& t) {
  positive(t.top_height_m, "table.top_height_m", "m");
  require(t.centre_xy_W.allFinite(), "table.centre_xy_W must be finite");
  positive(t.size_xy_m.x(), "table.size_xy_m.x", "m");
  positive(t.size_xy_m.y(), "table.size_xy_m.y", "m");
  positive(t.thickness_m, "table.thickness_m", "m");
}

void validateSupport(const ObjectSupportContactConfig& c) {
  positive(c.stiffness_N_per_m1_5, "object_support.stiffness_N_per_m1_5", "N/m^1.5");
  nonNegative(c.dissipation_s_per_m, "object_support.dissipation_s_per_m", "s/m");
  friction(c.friction_static, c.friction_dynamic, "object_support.");
  positive(c.tangential_stiffness_N_per_m, "object_support.tangential_stiffness_N_per_m", "N/m");
  nonNegative(c.tangential_damping_N_s_per_m, "object_support.tangential_damping_N_s_per_m", "N s/m");
}

}  // namespace

void validateObjectConfig(const PlantConfig& config) {
  if (config.bar.enabled) validateBar(config.bar);
  if (config.table.enabled) validateTable(config.table);
  if (config.box.enabled) validateBox(config.box, config.table);
  if (config.bar.enabled || config.box.enabled) validateSupport(config.object_support);
}

}  // namespace wbc::sim

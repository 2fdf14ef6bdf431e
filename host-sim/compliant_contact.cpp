#include "compliant_contact.hpp"

#include <algorithm>
#include <cmath>

namespace wbc::sim::contact {

using SimTK::MobilizedBody;
using SimTK::Vec3;

namespace {
/// On reset, a point at most this far through a bounded plane counts as having entered it.
constexpr double kResetEnteredDepthM = 2e-3;
bool bounded(const Plane& p) { return std::isfinite(p.max_depth_m); }
}  // namespace

Law patchLaw(double stiffness_N_per_m1_5, double dissipation_s_per_m, double tangential_stiffness_N_per_m,
             double tangential_damping_N_s_per_m, double mu_static, double mu_dynamic, double mu_viscous_s_per_m,
             int n_points) {
  const double n = static_cast<double>(n_points);
  Law L;
  L.k_n = stiffness_N_per_m1_5 / n;
  L.c = dissipation_s_per_m;
  L.k_t = tangential_stiffness_N_per_m / n;
  L.d_t = tangential_damping_N_s_per_m / n;
  L.mu_s = mu_static;
  L.mu_d = mu_dynamic;
  L.mu_v = mu_viscous_s_per_m;
  return L;
}

SetFrames framesOf(const SimTK::SimbodyMatterSubsystem& matter, const PointSet& set, const SimTK::State& s) {
  const MobilizedBody& point_body = matter.getMobilizedBody(set.body);
  const MobilizedBody& plane_body = matter.getMobilizedBody(set.plane.body);
  SetFrames f;
  f.X_GB = point_body.getBodyTransform(s);
  f.V_B = point_body.getBodyVelocity(s);
  f.X_GA = plane_body.getBodyTransform(s);
  f.V_A = plane_body.getBodyVelocity(s);
  f.X_GP = f.X_GA * set.plane.X_BP;
  return f;
}

PointContact contactAt(const PointSet& set, const SetFrames& f, std::size_t i) {
  PointContact c;
  const Vec3 r_G = f.X_GB.R() * set.station[i];
  c.p_G = f.X_GB.p() + r_G;
  const Vec3 v_station_G = f.V_B[1] + f.V_B[0] % r_G;
  // The velocity of the plane body's material point at the station.
  const Vec3 v_plane_G = f.V_A[1] + f.V_A[0] % (c.p_G - f.X_GA.p());
  c.p_P = ~f.X_GP.R() * (c.p_G - f.X_GP.p());
  c.v_P = ~f.X_GP.R() * (v_station_G - v_plane_G);
  c.f_G = Vec3(0.0);
  const double depth = -c.p_P[2];
  c.depth_m = depth;
  c.within = std::abs(c.p_P[0]) <= set.plane.half_x_m && std::abs(c.p_P[1]) <= set.plane.half_y_m;
  if (depth <= 0.0 || depth > set.plane.max_depth_m || !c.within) return c;
  if (bounded(set.plane) && !set.entered[i]) return c;
  if (set.normal_B.normSqr() > 0.0 && SimTK::dot(f.X_GB.R() * set.normal_B, f.X_GP.z().asVec3()) > -set.min_facing_cos)
    return c;
  c.touching = true;
  const Law& L = set.law;
  // Hunt-Crossley: f_n = k delta^1.5 (1 + 1.5 c delta_dot), never pulling.
  const double depth_rate = -c.v_P[2];
  c.fn = std::max(0.0, L.k_n * depth * std::sqrt(depth) * (1.0 + 1.5 * L.c * depth_rate));
  // Stick spring to the anchor plus damping, limited by Coulomb (+ viscous) friction.
  const double ex = c.p_P[0] - set.anchor[i][0], ey = c.p_P[1] - set.anchor[i][1];
  double fx = -L.k_t * ex - L.d_t * c.v_P[0];
  double fy = -L.k_t * ey - L.d_t * c.v_P[1];
  const double vt = std::hypot(c.v_P[0], c.v_P[1]);
  const double mu = (set.sliding[i] ? L.mu_d : L.mu_s) + L.mu_v * vt;
  const double limit = mu * c.fn;
  const double ft = std::hypot(fx, fy);
  if (ft > limit) {
    const double scale = ft > 0.0 ? limit / ft : 0.0;
    fx *= scale;
    fy *= scale;
    c.at_limit = true;
  }
  c.f_G = f.X_GP.R() * Vec3(fx, fy, c.fn);
  return c;
}

void applyForces(const SimTK::SimbodyMatterSubsystem& matter, const PointSet& set, const SimTK::State& s,
                 SimTK::Vector_<SimTK::SpatialVec>& body_forces) {
  const SetFrames f = framesOf(matter, set, s);
  const bool plane_moves = set.plane.body != SimTK::GroundIndex;
  const Vec3& origin = f.X_GB.p();
  const Vec3& plane_origin = f.X_GA.p();
  SimTK::SpatialVec& F = body_forces[set.body];
  for (std::size_t i = 0; i < set.station.size(); ++i) {
    const PointContact c = contactAt(set, f, i);
    if (!c.touching) continue;
    F[0] += (c.p_G - origin) % c.f_G;
    F[1] += c.f_G;
    if (plane_moves) {
      SimTK::SpatialVec& FA = body_forces[set.plane.body];
      FA[0] -= (c.p_G - plane_origin) % c.f_G;
      FA[1] -= c.f_G;
    }
  }
}

SetWrench wrenchOn(const SimTK::SimbodyMatterSubsystem& matter, const PointSet& set, const SimTK::State& s,
                   const Vec3& about_G) {
  const SetFrames f = framesOf(matter, set, s);
  SetWrench w;
  for (std::size_t i = 0; i < set.station.size(); ++i) {
    const PointContact c = contactAt(set, f, i);
    if (!c.touching) continue;
    ++w.touching;
    if (c.at_limit && c.fn > 0.0) ++w.slipping;
    w.force_G += c.f_G;
    w.moment_G += (c.p_G - about_G) % c.f_G;
  }
  return w;
}

double potentialEnergy(const SimTK::SimbodyMatterSubsystem& matter, const PointSet& set, const SimTK::State& s) {
  const SetFrames f = framesOf(matter, set, s);
  double e = 0.0;
  for (std::size_t i = 0; i < set.station.size(); ++i) {
    const PointContact c = contactAt(set, f, i);
    if (!c.touching) continue;
    const double depth = -c.p_P[2];
    e += set.law.k_n * std::pow(depth, 2.5) / 2.5;
    const double ex = c.p_P[0] - set.anchor[i][0], ey = c.p_P[1] - set.anchor[i][1];
    e += 0.5 * set.law.k_t * (ex * ex + ey * ey);
  }
  return e;
}

void updateAnchors(const SimTK::SimbodyMatterSubsystem& matter, PointSet& set, const SimTK::State& s) {
  const SetFrames f = framesOf(matter, set, s);
  const Law& L = set.law;
  const bool is_bounded = bounded(set.plane);
  for (std::size_t i = 0; i < set.station.size(); ++i) {
    const PointContact c = contactAt(set, f, i);
    if (!c.touching || c.fn <= 0.0) {
      set.anchor[i] = SimTK::Vec2(c.p_P[0], c.p_P[1]);
      set.sliding[i] = 0;
    } else {
      const double ex = c.p_P[0] - set.anchor[i][0], ey = c.p_P[1] - set.anchor[i][1];
      const double e = std::hypot(ex, ey);
      const double vt = std::hypot(c.v_P[0], c.v_P[1]);
      const double mu = (set.sliding[i] ? L.mu_d : L.mu_s) + L.mu_v * vt;
      if (L.k_t * e > mu * c.fn) {
        const double stretch = (L.mu_d + L.mu_v * vt) * c.fn / L.k_t;
        set.anchor[i] = SimTK::Vec2(c.p_P[0] - ex / e * stretch, c.p_P[1] - ey / e * stretch);
        set.sliding[i] = 1;
      } else {
        set.sliding[i] = 0;
      }
    }
    if (is_bounded)
      set.entered[i] = c.within && (c.depth_m <= 0.0 || (set.entered[i] && c.depth_m <= set.plane.max_depth_m));
  }
}

void resetAnchors(const SimTK::SimbodyMatterSubsystem& matter, PointSet& set, const SimTK::State& s) {
  const SetFrames f = framesOf(matter, set, s);
  set.anchor.assign(set.station.size(), SimTK::Vec2(0.0));
  set.sliding.assign(set.station.size(), 0);
  set.entered.assign(set.station.size(), 0);
  for (std::size_t i = 0; i < set.station.size(); ++i) {
    const PointContact c = contactAt(set, f, i);
    set.anchor[i] = SimTK::Vec2(c.p_P[0], c.p_P[1]);
    set.entered[i] = c.within && c.depth_m <= kResetEnteredDepthM;
  }
}

}  // namespace wbc::sim::contact

#include "held_objects.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "compliant_contact.hpp"
#include "simbody_plant.hpp"
#include "simbody_robot.hpp"

namespace wbc::sim {
namespace {

using SimTK::MobilizedBody;
using SimTK::MobilizedBodyIndex;
using SimTK::Rotation;
using SimTK::Transform;
using SimTK::Vec3;

constexpr double kGravity = 9.81;
/// A palm point touches a face only if the palm's normal is within 60 degrees of facing it.
constexpr double kPalmFacingCos = 0.5;

Eigen::Vector3d toEigen(const Vec3& v) { return Eigen::Vector3d(v[0], v[1], v[2]); }
Vec3 toVec3(const Eigen::Vector3d& v) { return Vec3(v[0], v[1], v[2]); }
Eigen::Quaterniond toEigenQ(const Rotation& R) {
  const SimTK::Quaternion q = R.convertRotationToQuaternion();  // (w, x, y, z)
  return Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized();
}
Rotation toRotation(const Eigen::Quaterniond& q) {
  const Eigen::Quaterniond n = q.normalized();
  return Rotation(SimTK::Quaternion(n.w(), n.x(), n.y(), n.z()));
}
Eigen::Matrix<double, 6, 1> wrench(const Vec3& force, const Vec3& moment) {
  Eigen::Matrix<double, 6, 1> w;
  w << force[0], force[1], force[2], moment[0], moment[1], moment[2];
  return w;
}
Vec3 cwise(const Vec3& a, const Vec3& b) { return Vec3(a[0] * b[0], a[1] * b[1], a[2] * b[2]); }

/// A rotation with the given z and (orthogonalised) x axes.
Rotation fromAxes(const Vec3& z, const Vec3& x) {
  Rotation R;
  R.setRotationFromTwoAxes(SimTK::UnitVec3(z), SimTK::ZAxis, x, SimTK::XAxis);
  return R;
}

void fail(const std::string& message) { throw std::invalid_argument("SimbodyPlant: " + message); }

enum class Support : std::uint8_t { kGround, kTable, kPalm };

/// One object's contact point set, tagged with what it touches.
struct ObjectContact {
  contact::PointSet set;
  PlantObject object = PlantObject::kBar;
  Support support = Support::kGround;
  Hand hand = Hand::kRight;  // palms only
};

/// One hand's grasp of its bar handle.
struct Bushing {
  MobilizedBodyIndex tcp;       // the TCP link's body (its body frame is the TCP frame)
  Transform X_bar_handle;       // handle frame in the bar frame
  Transform X_handle_grasp;     // grasp frame M in the handle frame, fixed when the grasp closed
  bool requested = false, engaged = false, lost = false;
};

/// The bushing's state and the wrench it puts on the hand.
struct BushingNow {
  Transform X_GF, X_GM, X_G_handle;
  Vec3 stretch_G{0.0};     // p_M - p_F
  double angle_rad = 0.0;  // |log(R_FM)|
  Vec3 force_hand_G{0.0}, moment_hand_G{0.0};
  double energy_J = 0.0;
};

}  // namespace

struct HeldObjects::Model {
  const SimTK::SimbodyMatterSubsystem* matter = nullptr;
  BarConfig bar;
  BoxConfig box;
  TableConfig table;
  ObjectSupportContactConfig support;
  MobilizedBodyIndex bar_body, box_body;
  std::array<MobilizedBodyIndex, kNumHands> tcp{};
  std::array<Bushing, kNumHands> bushing{};
  double handle_spacing_m = 0.0;
  double bar_mass_kg = 0.0;
  Vec3 bar_com_B{0.0};
  std::vector<ObjectContact> contacts;
  std::array<Vec3, kNumHands> palm_ref_box{};  // palm centre in the box frame at markGraspClosed()

  const MobilizedBody& body(MobilizedBodyIndex i) const { return matter->getMobilizedBody(i); }

  BushingNow evalBushing(const Bushing& b, const SimTK::State& s) const {
    const GraspBushingConfig& g = bar.grasp;
    const MobilizedBody& hand = body(b.tcp);
    const MobilizedBody& rod = body(bar_body);
    BushingNow n;
    n.X_GF = hand.getBodyTransform(s);
    n.X_G_handle = rod.getBodyTransform(s) * b.X_bar_handle;
    n.X_GM = n.X_G_handle * b.X_handle_grasp;
    n.stretch_G = n.X_GM.p() - n.X_GF.p();
    const Rotation R_FM = ~n.X_GF.R() * n.X_GM.R();
    const SimTK::Vec4 aa = R_FM.convertRotationToAngleAxis();  // (angle, axis)
    n.angle_rad = aa[0];
    const Vec3 theta = aa[0] * Vec3(aa[1], aa[2], aa[3]);  // in F (== in M)
    // Spring: force k (p_M - p_F) at the TCP origin; moment of V = 1/2 theta^T K theta on F,
    // J_l^{-T}(theta) K theta with J_l^{-T} = I + [theta]x / 2 + beta [theta]x^2 (exact).
    const double a = n.angle_rad;
    const double beta = a < 1e-4 ? 1.0 / 12.0 + a * a / 720.0
                                 : 1.0 / (a * a) - (1.0 + std::cos(a)) / (2.0 * a * std::sin(a));
    const Vec3 k_theta = cwise(toVec3(g.rot_stiffness_Nm_per_rad), theta);
    const Vec3 tau_F = k_theta + 0.5 * (theta % k_theta) + beta * (theta % (theta % k_theta));
    // Dampers on the relative velocity of the two frames (M's origin is a point of the bar).
    const Vec3 v_F = hand.getBodyOriginVelocity(s);
    const Vec3 v_M = rod.findStationVelocityInGround(s, b.X_bar_handle * b.X_handle_grasp.p());
    const Vec3 w_rel_F = ~n.X_GF.R() * (rod.getBodyAngularVelocity(s) - hand.getBodyAngularVelocity(s));
    n.force_hand_G = g.stiffness_N_per_m * n.stretch_G + g.damping_N_s_per_m * (v_M - v_F);
    n.moment_hand_G = n.X_GF.R() * (tau_F + cwise(toVec3(g.rot_damping_Nm_s_per_rad), w_rel_F));
    n.energy_J = 0.5 * g.stiffness_N_per_m * n.stretch_G.normSqr() + 0.5 * (~theta * k_theta);
    return n;
  }
};

namespace {

/// The objects' one Simbody force element: bushings, palm pads, table and ground contacts.
class ObjectForceElement final : public SimTK::Force::Custom::Implementation {
 public:
  explicit ObjectForceElement(const HeldObjects::Model* model) : m_(model) {}

  void calcForce(const SimTK::State& s, SimTK::Vector_<SimTK::SpatialVec>& body_forces,
                 SimTK::Vector_<Vec3>& /*particle_forces*/, SimTK::Vector& /*mobility_forces*/) const override {
    const HeldObjects::Model& M = *m_;
    for (const Bushing& b : M.bushing) {
      if (!b.engaged) continue;
      const BushingNow n = M.evalBushing(b, s);
      body_forces[b.tcp] += SimTK::SpatialVec(n.moment_hand_G, n.force_hand_G);  // at the TCP origin
      const Vec3 r = n.X_GM.p() - M.body(M.bar_body).getBodyOriginLocation(s);
      body_forces[M.bar_body] -= SimTK::SpatialVec(n.moment_hand_G + r % n.force_hand_G, n.force_hand_G);
    }
    for (const ObjectContact& c : M.contacts) contact::applyForces(*M.matter, c.set, s, body_forces);
  }

  SimTK::Real calcPotentialEnergy(const SimTK::State& s) const override {
    const HeldObjects::Model& M = *m_;
    double e = 0.0;
    for (const Bushing& b : M.bushing)
      if (b.engaged) e += M.evalBushing(b, s).energy_J;
    for (const ObjectContact& c : M.contacts) e += contact::potentialEnergy(*M.matter, c.set, s);
    return e;
  }

 private:
  const HeldObjects::Model* m_;
};

contact::Law supportLaw(const ObjectSupportContactConfig& c) {  // per point
  return contact::patchLaw(c.stiffness_N_per_m1_5, c.dissipation_s_per_m, c.tangential_stiffness_N_per_m,
                           c.tangential_damping_N_s_per_m, c.friction_static, c.friction_dynamic, 0.0, 1);
}

contact::Law palmLaw(const PalmContactConfig& c) {  // the whole palm, shared by its points
  return contact::patchLaw(c.stiffness_N_per_m1_5, c.dissipation_s_per_m, c.tangential_stiffness_N_per_m,
                           c.tangential_damping_N_s_per_m, c.friction_static, c.friction_dynamic, 0.0,
                           c.points_x * c.points_y);
}

contact::Plane groundPlane() {
  contact::Plane p;
  p.body = SimTK::GroundIndex;
  return p;
}

contact::Plane tablePlane(const TableConfig& t) {
  contact::Plane p;
  p.body = SimTK::GroundIndex;
  p.X_BP = Transform(Vec3(t.centre_xy_W.x(), t.centre_xy_W.y(), t.top_height_m));
  p.half_x_m = 0.5 * t.size_xy_m.x();
  p.half_y_m = 0.5 * t.size_xy_m.y();
  p.max_depth_m = t.thickness_m;
  return p;
}

/// Grid of nx x ny points, corners included, on a rectangle centred at the origin of a plane
/// spanned by the unit vectors ex, ey (body frame), offset by `origin`.
void appendGrid(std::vector<Vec3>& out, int nx, int ny, double lx, double ly, const Vec3& ex, const Vec3& ey,
                const Vec3& origin) {
  for (int ix = 0; ix < nx; ++ix)
    for (int iy = 0; iy < ny; ++iy) {
      const double x = lx * (static_cast<double>(ix) / (nx - 1) - 0.5);
      const double y = ly * (static_cast<double>(iy) / (ny - 1) - 0.5);
      out.push_back(origin + x * ex + y * ey);
    }
}

/// An object's points against the ground and, if there is one, the table.
void addSupportContacts(std::vector<ObjectContact>& out, PlantObject object, MobilizedBodyIndex body,
                        const std::vector<Vec3>& points, const contact::Law& law, const TableConfig& table) {
  for (int on_table = 0; on_table < (table.enabled ? 2 : 1); ++on_table) {
    ObjectContact c;
    c.object = object;
    c.support = on_table ? Support::kTable : Support::kGround;
    c.set.body = body;
    c.set.station = points;
    c.set.plane = on_table ? tablePlane(table) : groundPlane();
    c.set.law = law;
    out.push_back(c);
  }
}

/// Static sinking of the box's bottom grid under its weight on the table (m).
double boxStaticPenetration(const BoxConfig& box, const ObjectSupportContactConfig& support) {
  const double n = static_cast<double>(box.bottom_points * box.bottom_points);
  return std::pow(box.mass_kg * kGravity / (n * support.stiffness_N_per_m1_5), 2.0 / 3.0);
}

}  // namespace

HeldObjects::HeldObjects(const PlantConfig& config, SimbodyRobot& robot) : m_(std::make_unique<Model>()) {
  Model& M = *m_;
  M.matter = &robot.matter();
  M.bar = config.bar;
  M.box = config.box;
  M.table = config.table;
  M.support = config.object_support;
  if (!config.bar.enabled && !config.box.enabled) return;
  SimTK::SimbodyMatterSubsystem& matter = robot.matter();
  const char* tcp_names[kNumHands] = {"r_hand_tcp", "l_hand_tcp"};  // Hand::kRight, Hand::kLeft
  for (int h = 0; h < kNumHands; ++h) {
    if (!robot.hasLink(tcp_names[h])) fail(std::string("URDF has no frame (link) '") + tcp_names[h] + "'");
    M.tcp[static_cast<std::size_t>(h)] = robot.frame(tcp_names[h]).body;  // the TCP is its own body
    M.bushing[static_cast<std::size_t>(h)].tcp = M.tcp[static_cast<std::size_t>(h)];
  }
  const contact::Law support = supportLaw(config.object_support);

  if (config.bar.enabled) {
    const BarConfig& b = config.bar;
    // Solid rod along y, centred; a solid-sphere payload at its offset. About the bar origin.
    const double r2 = b.radius_m * b.radius_m, L2 = b.length_m * b.length_m;
    const double i_perp = b.mass_kg * (3.0 * r2 + L2) / 12.0, i_axial = 0.5 * b.mass_kg * r2;
    SimTK::Inertia I_origin(i_perp, i_axial, i_perp);
    M.bar_mass_kg = b.mass_kg;
    if (b.payload_mass_kg > 0.0) {
      const double i_p = 0.4 * b.payload_mass_kg * b.payload_radius_m * b.payload_radius_m;
      const Vec3 o = toVec3(b.payload_offset_bar_m);
      I_origin += SimTK::Inertia(i_p).shiftFromMassCenter(o, b.payload_mass_kg);
      M.bar_mass_kg += b.payload_mass_kg;
      M.bar_com_B = (b.payload_mass_kg / M.bar_mass_kg) * o;
    }
    const SimTK::MassProperties mp(M.bar_mass_kg, M.bar_com_B, I_origin);
    M.bar_body = MobilizedBody::Free(matter.Ground(), Transform(), SimTK::Body::Rigid(mp), Transform())
                     .getMobilizedBodyIndex();
    // Ground / table contact: a hexagon of points on each end circle of the rod, and the
    // payload's six extreme points (its sphere's +-x, +-y, +-z).
    std::vector<Vec3> points;
    for (double y : {-0.5 * b.length_m, 0.5 * b.length_m})
      for (int k = 0; k < 6; ++k) {
        const double a = k * SimTK::Pi / 3.0;
        points.push_back(Vec3(b.radius_m * std::cos(a), y, b.radius_m * std::sin(a)));
      }
    if (b.payload_mass_kg > 0.0)
      for (int axis = 0; axis < 3; ++axis)
        for (double sign : {-1.0, 1.0}) {
          Vec3 p = toVec3(b.payload_offset_bar_m);
          p[axis] += sign * b.payload_radius_m;
          points.push_back(p);
        }
    addSupportContacts(M.contacts, PlantObject::kBar, M.bar_body, points, support, config.table);
  }

  if (config.box.enabled) {
    const BoxConfig& x = config.box;
    const Vec3 size = toVec3(x.size_m);
    const double m12 = x.mass_kg / 12.0;
    const SimTK::Inertia I(m12 * (size[1] * size[1] + size[2] * size[2]), m12 * (size[0] * size[0] + size[2] * size[2]),
                           m12 * (size[0] * size[0] + size[1] * size[1]));
    M.box_body = MobilizedBody::Free(matter.Ground(), Transform(), SimTK::Body::Rigid(SimTK::MassProperties(x.mass_kg, Vec3(0.0), I)),
                                     Transform())
                     .getMobilizedBodyIndex();
    // Table / ground: a grid on the bottom face and the four top corners.
    std::vector<Vec3> points;
    appendGrid(points, x.bottom_points, x.bottom_points, size[0], size[1], Vec3(1, 0, 0), Vec3(0, 1, 0),
               Vec3(0.0, 0.0, -0.5 * size[2]));
    appendGrid(points, 2, 2, size[0], size[1], Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0.0, 0.0, 0.5 * size[2]));
    addSupportContacts(M.contacts, PlantObject::kBox, M.box_body, points, support, config.table);
    // Palms against the +-y faces. Face frames: z = outward normal, origin at the face centre.
    const PalmContactConfig& p = x.palm;
    std::vector<Vec3> palm_points;
    appendGrid(palm_points, p.points_x, p.points_y, p.length_x_m, p.width_y_m, Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0.0));
    for (int h = 0; h < kNumHands; ++h)
      for (int face = 0; face < 2; ++face) {
        const double sign = face == 0 ? 1.0 : -1.0;
        ObjectContact c;
        c.object = PlantObject::kBox;
        c.support = Support::kPalm;
        c.hand = static_cast<Hand>(h);
        c.set.body = M.tcp[static_cast<std::size_t>(h)];
        c.set.station = palm_points;
        c.set.normal_B = Vec3(0.0, 0.0, 1.0);  // the palm pushes with its TCP +z side only
        c.set.min_facing_cos = kPalmFacingCos;
        c.set.plane.body = M.box_body;
        c.set.plane.X_BP = Transform(fromAxes(Vec3(0.0, sign, 0.0), Vec3(1.0, 0.0, 0.0)), Vec3(0.0, 0.5 * sign * size[1], 0.0));
        c.set.plane.half_x_m = 0.5 * size[0];  // plane x = box x, plane y = +-box z
        c.set.plane.half_y_m = 0.5 * size[2];
        c.set.plane.max_depth_m = 0.5 * size[1];
        c.set.law = palmLaw(p);
        M.contacts.push_back(c);
      }
  }
  for (ObjectContact& c : M.contacts) {
    c.set.anchor.assign(c.set.station.size(), SimTK::Vec2(0.0));
    c.set.sliding.assign(c.set.station.size(), 0);
    c.set.entered.assign(c.set.station.size(), 0);
  }
  SimTK::Force::Custom(robot.forces(), new ObjectForceElement(m_.get()));
}

HeldObjects::~HeldObjects() = default;

bool HeldObjects::has(PlantObject object) const {
  return object == PlantObject::kBar ? m_->bar.enabled : object == PlantObject::kBox && m_->box.enabled;
}

double HeldObjects::heldMassAtStart() const {
  return m_->bar.enabled && m_->bar.start_grasped ? m_->bar_mass_kg : 0.0;
}

void HeldObjects::reset(SimbodyRobot& robot) {
  Model& M = *m_;
  SimTK::State& s = robot.state();
  // 1. Every placement, checked; nothing changes if one cannot be.
  double spacing = 0.0;
  Transform X_G_bar, X_G_box;
  std::array<Transform, kNumHands> X_bar_handle{};
  if (M.bar.enabled) {
    const BarConfig& b = M.bar;
    const Transform X_GR = M.body(M.tcp[handIndex(Hand::kRight)]).getBodyTransform(s);
    const Transform X_GL = M.body(M.tcp[handIndex(Hand::kLeft)]).getBodyTransform(s);
    const Vec3 d = X_GL.p() - X_GR.p();
    spacing = b.handle_spacing_m > 0.0 ? b.handle_spacing_m : d.norm();
    if (spacing > b.length_m)
      fail("reset(): bar.handle_spacing_m " + std::to_string(spacing) +
           (b.handle_spacing_m > 0.0 ? " m" : " m (0: the TCP distance of this posture)") + " is larger than bar.length_m " +
           std::to_string(b.length_m) +
           " m: the handles must lie on the rod (bring the hands closer, e.g. barHoldPosture(), or lengthen the bar)");
    if (spacing < 2.0 * b.radius_m)
      fail("reset(): bar.handle_spacing_m " + std::to_string(spacing) +
           " m is below the rod's diameter 2 bar.radius_m (0: the TCP distance of this posture)");
    const Vec3 handle_R(0.0, -0.5 * spacing, 0.0), handle_L(0.0, 0.5 * spacing, 0.0);
    if (b.start_grasped) {
      // Origin midway, y from the right TCP to the left, z the TCPs' mean x axis made normal
      // to y; each handle frame is its TCP frame, so the grasps start undeflected.
      const Vec3 x_mean = X_GR.R().x().asVec3() + X_GL.R().x().asVec3();
      X_G_bar = Transform(Rotation(SimTK::UnitVec3(d), SimTK::YAxis, x_mean, SimTK::ZAxis), 0.5 * (X_GR.p() + X_GL.p()));
      X_bar_handle[handIndex(Hand::kRight)] = Transform(~X_G_bar.R() * X_GR.R(), handle_R);
      X_bar_handle[handIndex(Hand::kLeft)] = Transform(~X_G_bar.R() * X_GL.R(), handle_L);
    } else {
      X_G_bar = Transform(toRotation(b.initial_orientation_W), toVec3(b.initial_position_W));
      // Nominal handle frames: z along the bar towards the other hand, x along the bar's z.
      X_bar_handle[handIndex(Hand::kRight)] = Transform(fromAxes(Vec3(0, 1, 0), Vec3(0, 0, 1)), handle_R);
      X_bar_handle[handIndex(Hand::kLeft)] = Transform(fromAxes(Vec3(0, -1, 0), Vec3(0, 0, 1)), handle_L);
    }
  }
  if (M.box.enabled) {
    const BoxConfig& x = M.box;
    X_G_box = Transform(toRotation(x.initial_orientation_W), toVec3(x.initial_position_W));
    if (x.rest_on_table) {
      if (X_G_box.R().z()[2] < std::cos(0.01))
        fail("reset(): box.initial_orientation_W tilts the box by more than 0.01 rad; with box.rest_on_table it must stand upright");
      // The bottom face on the table top, sunk to its static penetration.
      X_G_box.updP()[2] = M.table.top_height_m + 0.5 * x.size_m.z() - boxStaticPenetration(x, M.support);
      for (double sx : {-0.5, 0.5})
        for (double sy : {-0.5, 0.5}) {
          const Vec3 corner = X_G_box * Vec3(sx * x.size_m.x(), sy * x.size_m.y(), -0.5 * x.size_m.z());
          if (std::abs(corner[0] - M.table.centre_xy_W.x()) > 0.5 * M.table.size_xy_m.x() ||
              std::abs(corner[1] - M.table.centre_xy_W.y()) > 0.5 * M.table.size_xy_m.y())
            fail("reset(): box.initial_position_W puts the box (partly) beside the table top (table.centre_xy_W, "
                 "table.size_xy_m); with box.rest_on_table it must stand on it");
        }
    }
  }
  // 2. Commit: poses at rest, grasps, anchors, slip reference.
  const SimTK::SpatialVec at_rest(Vec3(0.0), Vec3(0.0));
  if (M.bar.enabled) {
    M.handle_spacing_m = spacing;
    for (int h = 0; h < kNumHands; ++h) {
      Bushing& bu = M.bushing[static_cast<std::size_t>(h)];
      bu.X_bar_handle = X_bar_handle[static_cast<std::size_t>(h)];
      bu.X_handle_grasp = Transform();
      bu.requested = bu.engaged = M.bar.start_grasped;
      bu.lost = false;
    }
    M.body(M.bar_body).setQToFitTransform(s, X_G_bar);
    M.body(M.bar_body).setUToFitVelocity(s, at_rest);
  }
  if (M.box.enabled) {
    M.body(M.box_body).setQToFitTransform(s, X_G_box);
    M.body(M.box_body).setUToFitVelocity(s, at_rest);
  }
  robot.system().realize(s, SimTK::Stage::Velocity);
  for (ObjectContact& c : M.contacts) contact::resetAnchors(*M.matter, c.set, s);
  if (M.box.enabled) markGraspClosed(s);
}

void HeldObjects::betweenPeriods(const SimTK::State& s) {
  Model& M = *m_;
  if (M.bar.enabled) {
    const GraspBushingConfig& g = M.bar.grasp;
    for (Bushing& b : M.bushing) {
      if (b.engaged) {
        const BushingNow n = M.evalBushing(b, s);
        if (n.stretch_G.norm() > g.break_distance_m || n.angle_rad > g.break_angle_rad) {
          b.engaged = b.requested = false;  // the hand lost it: it is open now
          b.lost = true;
        }
      } else if (b.requested) {
        // Close if the TCP is within the tolerance of the handle frame, where the hand is
        // (grasp frame = the TCP now: no snap, no stored energy at closing).
        const Transform X_GF = M.body(b.tcp).getBodyTransform(s);
        const Transform X_G_handle = M.body(M.bar_body).getBodyTransform(s) * b.X_bar_handle;
        const Transform X_handle_F = ~X_G_handle * X_GF;
        const double angle = X_handle_F.R().convertRotationToAngleAxis()[0];
        if (X_handle_F.p().norm() <= g.engage_distance_m && angle <= g.engage_angle_rad) {
          b.X_handle_grasp = X_handle_F;
          b.engaged = true;
        }
      }
    }
  }
  for (ObjectContact& c : M.contacts) contact::updateAnchors(*M.matter, c.set, s);
}

void HeldObjects::requestGrasp(Hand hand) {
  if (!m_->bar.enabled) fail("requestGrasp(): there is no bar (config.bar.enabled is false)");
  Bushing& b = m_->bushing[handIndex(hand)];
  b.requested = true;
  b.lost = false;
}

void HeldObjects::releaseGrasp(Hand hand) {
  if (!m_->bar.enabled) fail("releaseGrasp(): there is no bar (config.bar.enabled is false)");
  Bushing& b = m_->bushing[handIndex(hand)];
  b.requested = b.engaged = false;
}

bool HeldObjects::graspEngaged(Hand hand) const { return m_->bar.enabled && m_->bushing[handIndex(hand)].engaged; }

void HeldObjects::markGraspClosed(const SimTK::State& s) {
  Model& M = *m_;
  if (!M.box.enabled) fail("markGraspClosed(): there is no box (config.box.enabled is false)");
  const Transform& X_G_box = M.body(M.box_body).getBodyTransform(s);
  for (int h = 0; h < kNumHands; ++h)
    M.palm_ref_box[static_cast<std::size_t>(h)] = ~X_G_box * M.body(M.tcp[static_cast<std::size_t>(h)]).getBodyOriginLocation(s);
}

ObjectTruth HeldObjects::truth(PlantObject object, const SimTK::State& s) const {
  const Model& M = *m_;
  if (!has(object))
    fail(std::string("objectTruth(): there is no ") + (object == PlantObject::kBar ? "bar (config.bar.enabled" : "box (config.box.enabled") +
         " is false)");
  const bool is_bar = object == PlantObject::kBar;
  const MobilizedBody& body = M.body(is_bar ? M.bar_body : M.box_body);
  ObjectTruth t;
  t.object = object;
  const Transform& X = body.getBodyTransform(s);
  t.position_W = toEigen(X.p());
  t.orientation_W = toEigenQ(X.R());
  const SimTK::SpatialVec& V = body.getBodyVelocity(s);  // (angular; linear at the origin)
  t.twist_W << V[1][0], V[1][1], V[1][2], V[0][0], V[0][1], V[0][2];
  t.com_W = toEigen(body.findMassCenterLocationInGround(s));
  t.com_velocity_W = toEigen(body.findStationVelocityInGround(s, body.getBodyMassCenterStation(s)));
  t.mass_kg = body.getBodyMass(s);
  if (is_bar) {
    t.handle_spacing_m = M.handle_spacing_m;
    for (int h = 0; h < kNumHands; ++h) {
      const Bushing& b = M.bushing[static_cast<std::size_t>(h)];
      HandObjectTruth& ht = t.hand[static_cast<std::size_t>(h)];
      const BushingNow n = M.evalBushing(b, s);
      ht.grasp_requested = b.requested;
      ht.engaged = ht.in_contact = b.engaged;
      ht.grasp_lost = b.lost;
      ht.handle_position_W = toEigen(n.X_G_handle.p());
      ht.handle_orientation_W = toEigenQ(n.X_G_handle.R());
      if (b.engaged) {
        ht.wrench_W = wrench(n.force_hand_G, n.moment_hand_G);
        ht.stretch_W_m = toEigen(n.stretch_G);
        ht.stretch_angle_rad = n.angle_rad;
      }
    }
  }
  for (const ObjectContact& c : M.contacts) {
    if (c.object != object) continue;
    if (c.support == Support::kPalm) {
      HandObjectTruth& ht = t.hand[handIndex(c.hand)];
      const Vec3 tcp_origin = M.body(c.set.body).getBodyOriginLocation(s);
      const contact::SetWrench w = contact::wrenchOn(*M.matter, c.set, s, tcp_origin);
      ht.wrench_W += wrench(w.force_G, w.moment_G);  // on the hand (the set's point body)
      ht.contact_points += w.touching;
      ht.slipping_points += w.slipping;
      ht.in_contact = ht.contact_points > 0;
    } else {
      const contact::SetWrench w = contact::wrenchOn(*M.matter, c.set, s, Vec3(0.0));
      (c.support == Support::kTable ? t.table_force_W : t.ground_force_W) += toEigen(w.force_G);
      t.support_slipping_points += w.slipping;
    }
  }
  if (!is_bar) {
    for (int h = 0; h < kNumHands; ++h) {
      const auto hh = static_cast<std::size_t>(h);
      const Vec3 now = ~X * M.body(M.tcp[hh]).getBodyOriginLocation(s);
      const Vec3 slip = now - M.palm_ref_box[hh];
      t.hand[hh].palm_slip_box_m = toEigen(slip);
      t.hand[hh].palm_slip_m = std::hypot(slip[0], slip[2]);  // in the +-y faces' plane
    }
  }
  return t;
}

}  // namespace wbc::sim

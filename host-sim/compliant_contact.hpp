#pragma once
/// wbc::sim::contact: the plant's compliant point-on-plane contact (host only, Simbody).
///
/// A PointSet is a set of points (material points, stations) fixed on one body, each against
/// one plane fixed on another body (Ground for the floor). Per point in contact:
///   * normal force, Hunt-Crossley: f_n = k delta^1.5 (1 + 1.5 c delta_dot), f_n >= 0, with
///     delta the penetration through the plane along its normal (plane frame +z);
///   * tangential force, elasto-plastic: a stick spring k_t (plus damping d_t on the relative
///     velocity) to an anchor held in the PLANE's frame, limited by (mu + mu_v |v_t|) f_n
///     (mu_s while sticking, mu_d while sliding). updateAnchors() (between control periods)
///     drags the anchor of a point whose spring exceeds the limit, so there is no creep below
///     the limit; anchors move with the plane's body (a held box's face).
/// The force acts at the point: + on the point's body, - on the plane's body. (Material points
/// only, no spheres: the stick spring of a rolling sphere's moving contact point would do work
/// the body does not see; round objects carry a ring of points instead.) With the plane on Ground (identity frame, unbounded),
/// every expression reduces exactly to the sole-on-floor model of docs/simulator.md.
#include <Simbody.h>

#include <limits>
#include <vector>

namespace wbc::sim::contact {

/// The contact law of one point (all per contact point).
struct Law {
  double k_n = 0.0;   ///< Hunt-Crossley stiffness, N/m^1.5
  double c = 0.0;     ///< Hunt-Crossley dissipation, s/m
  double k_t = 0.0;   ///< stick-spring stiffness, N/m
  double d_t = 0.0;   ///< tangential damping, N s/m
  double mu_s = 0.0, mu_d = 0.0;  ///< static / dynamic Coulomb coefficients
  double mu_v = 0.0;  ///< viscous friction coefficient, s/m
};

/// The law of each of n_points points sharing a patch's whole stiffness, damping and
/// friction (n_points = 1: values per point).
Law patchLaw(double stiffness_N_per_m1_5, double dissipation_s_per_m, double tangential_stiffness_N_per_m,
             double tangential_damping_N_s_per_m, double mu_static, double mu_dynamic, double mu_viscous_s_per_m,
             int n_points);

/// A plane fixed on a body: frame P (X_BP in the body frame), +z the outward normal, origin
/// on the surface. A point touches it only within the rectangle |x| <= half_x, |y| <= half_y
/// and at most max_depth below it (deeper is the far side of a thin face). A BOUNDED plane
/// (finite max_depth: a table top, a box face) is touched only by a point that entered it
/// from its outer side: one that was above it within its rectangle at a control-period
/// boundary and has stayed within its rectangle and depth since (so a point that comes in
/// from beside a table top, or onto a box face from its top, is not shoved out sideways).
/// The floor is unbounded: always.
struct Plane {
  SimTK::MobilizedBodyIndex body;  ///< SimTK::GroundIndex for the floor or a table
  SimTK::Transform X_BP;
  double half_x_m = std::numeric_limits<double>::infinity();
  double half_y_m = std::numeric_limits<double>::infinity();
  double max_depth_m = std::numeric_limits<double>::infinity();
};

/// Points on one body against one plane, with their friction anchors.
struct PointSet {
  SimTK::MobilizedBodyIndex body;     ///< the body carrying the points
  std::vector<SimTK::Vec3> station;   ///< the points in that body's frame
  /// One-sided points (a pad): touch only while their outward normal normal_B (point body
  /// frame) faces the plane, n . plane normal <= -min_facing_cos. normal_B = 0: any side.
  SimTK::Vec3 normal_B{0.0};
  double min_facing_cos = 0.0;
  Plane plane;
  Law law;
  std::vector<SimTK::Vec2> anchor;    ///< stick-spring anchor (x, y) of each point, in plane frame P
  std::vector<unsigned char> sliding; ///< the anchor was dragged at the last update
  std::vector<unsigned char> entered; ///< bounded planes: the point came in from the outer side
};

/// One point: where it touches, how fast (relative to the plane's body), and the force on the
/// point's body.
struct PointContact {
  SimTK::Vec3 p_G;  ///< the point, Ground
  SimTK::Vec3 p_P;  ///< the point in plane frame P
  SimTK::Vec3 v_P;  ///< velocity relative to the plane's body, in P
  SimTK::Vec3 f_G;  ///< force on the point's body, Ground
  double fn = 0.0;
  double depth_m = 0.0;   ///< below the plane (> 0: through it)
  bool within = false;    ///< within the plane's rectangle
  bool touching = false;  ///< within the plane's rectangle, below it (and entered, if bounded)
  bool at_limit = false;  ///< friction saturated (slipping)
};

/// Sum over a set of the forces on the point's body: force, and moment about a point (Ground).
struct SetWrench {
  SimTK::Vec3 force_G{0.0}, moment_G{0.0};
  int touching = 0;  ///< points in contact
  int slipping = 0;  ///< of those, with friction at the limit and f_n > 0
};

/// The two bodies' poses and velocities and the plane's frame, read from the State once per set.
struct SetFrames {
  SimTK::Transform X_GB;   ///< the points' body
  SimTK::SpatialVec V_B;   ///< its (angular; linear at its origin) velocity, Ground
  SimTK::Transform X_GA;   ///< the plane's body
  SimTK::SpatialVec V_A;
  SimTK::Transform X_GP;   ///< the plane's frame
};
SetFrames framesOf(const SimTK::SimbodyMatterSubsystem& matter, const PointSet& set, const SimTK::State& s);
PointContact contactAt(const PointSet& set, const SetFrames& frames, std::size_t i);
/// Adds the set's contact forces to body_forces (the point's body and, unless Ground, the plane's).
void applyForces(const SimTK::SimbodyMatterSubsystem& matter, const PointSet& set, const SimTK::State& s,
                 SimTK::Vector_<SimTK::SpatialVec>& body_forces);
/// The wrench of the set's forces on the point's body, moment about about_G.
SetWrench wrenchOn(const SimTK::SimbodyMatterSubsystem& matter, const PointSet& set, const SimTK::State& s,
                   const SimTK::Vec3& about_G);
/// Elastic energy in the set's normal (Hertz) and stick springs, J.
double potentialEnergy(const SimTK::SimbodyMatterSubsystem& matter, const PointSet& set, const SimTK::State& s);
/// Between control periods: a point out of contact re-anchors under itself; a point whose
/// stick spring exceeds the Coulomb limit drags its anchor to the dynamic limit (it slips).
void updateAnchors(const SimTK::SimbodyMatterSubsystem& matter, PointSet& set, const SimTK::State& s);
/// Every anchor under its point, nothing sliding (a fresh start); on a bounded plane a point
/// within its rectangle at most 2 mm below it (e.g. resting at its static sinking) has entered.
void resetAnchors(const SimTK::SimbodyMatterSubsystem& matter, PointSet& set, const SimTK::State& s);

}  // namespace wbc::sim::contact

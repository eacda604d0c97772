// The firmware's model of the 7-joint KUKA LWR4+ (seed 004's robot): standard Denavit-Hartenberg
// kinematics, geometric Jacobian, gravity torques and joint-space inertia from its own link
// parameters. Written independently of the plant simulator, Pinocchio style: a constant Model
// and a Data of preallocated scratch, passed to free functions. Fixed-size Eigen only.
//
// Kinematics (public figures, ../shared/seeds/README.md): standard DH, a_i = 0 for all joints,
//   d = (0.3105, 0, 0.4, 0, 0.39, 0, 0.078) m, alpha = (pi/2, -pi/2, -pi/2, pi/2, pi/2, -pi/2, 0),
// so that q = 0 is the arm straight up: joints 1, 3, 5, 7 turn about the vertical, 2, 4, 6 about
// horizontal axes, and the flange is at z = 0.3105 + 0.4 + 0.39 + 0.078 = 1.1785 m.
// T_{i-1,i} = Rz(q_i + offset_i) Tz(d_i) Tx(a_i) Rx(alpha_i); frame 7 is the flange; a constant
// tool transform (flange -> tool centre point) gives the controlled frame.
//
// Joint limits (README): +-170 deg for joints 1, 3, 5, 7 and +-120 deg for joints 2, 4, 6.
//
// Dynamics parameters. Only the link masses come from the public reverse-engineered model (Gaz,
// Flacco, De Luca, ICRA 2014, as quoted in the README: about 4, 4, 3, 2.7, 1.7, 1.8, 0.3 kg). The
// centres of mass and inertias below are this project's own estimates, not that paper's values:
// each link is taken as a solid cylinder of radius 0.06 m (0.04 m for the flange) along the
// segment of the arm it occupies at q = 0, its centre of mass at the middle of that segment,
// slightly off the axis where the housing is asymmetric:
//   link 1: z in [0.11, 0.3105] below joint 2 -> 0.10 m below frame 1's origin (frame 1: y up)
//   link 2: z in [0.3105, 0.51]  above joint 2 -> 0.10 m along z2 (frame 2 = base at q = 0)
//   link 3: z in [0.51, 0.7105]  below joint 4 -> 0.10 m along y3 (frame 3: y down)
//   link 4: z in [0.7105, 0.91]  above joint 4 -> 0.10 m along z4
//   link 5: z in [0.91, 1.1005]  below joint 6 -> 0.09 m along -y5 (frame 5: y up)
//   link 6: the wrist housing around joint 6, 0.01 m along z6
//   link 7: the flange disc, 0.015 m below the flange face (-z7)
// inertia about the centre of mass, in the link frame: m r^2 / 2 about the cylinder axis and
// m (3 r^2 + L^2) / 12 about the other two (L = 0.2 m, 0.1 m for the wrist, 0.03 m for the flange).
// A payload (tool) mass at a point of the flange frame can be added.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "math/se3.hpp"

namespace models::lwr4 {

inline constexpr int kDof = 7;

using JointVector = Eigen::Matrix<double, kDof, 1>;
using JointMatrix = Eigen::Matrix<double, kDof, kDof>;
/// Geometric Jacobian: rows 0-2 linear velocity of the tool point, 3-5 angular velocity, both in
/// the base frame: v = [pdot; omega] = J(q) qdot.
using Jacobian = Eigen::Matrix<double, 6, kDof>;

/// One standard DH row.
struct DhRow {
  double a = 0.0;
  double alpha = 0.0;
  double d = 0.0;
  double theta_offset = 0.0;
};

/// Mass properties of one link in its own DH frame.
struct LinkInertia {
  double mass = 0.0;                        ///< [kg]
  math::Vec3 com = math::Vec3::Zero();      ///< centre of mass in the link frame [m]
  math::Mat3 inertia = math::Mat3::Zero();  ///< about the centre of mass, link axes [kg m^2]
};

/// Constant model: everything the firmware believes about the arm.
struct Model {
  std::array<DhRow, kDof> dh{};
  std::array<LinkInertia, kDof> links{};
  JointVector q_min = JointVector::Zero();           ///< [rad]
  JointVector q_max = JointVector::Zero();           ///< [rad]
  math::Vec3 gravity = math::Vec3(0.0, 0.0, -9.81);  ///< in the base frame [m/s^2]
  math::Pose tool{};                                 ///< tool centre point in the flange frame
  double payload_mass = 0.0;                         ///< extra mass carried by the flange [kg]
  math::Vec3 payload_com = math::Vec3::Zero();       ///< its centre of mass in the flange frame [m]
  /// Reflected rotor inertia of each drive (motor through its gear), added to the diagonal of
  /// M(q) [kg m^2]; zero in make_lwr4_model() (the link model alone), set by an image that
  /// knows its drives (firmware/apps/lwr).
  JointVector rotor_inertia = JointVector::Zero();
};

/// The LWR4+ with the figures above and no tool (the tool centre point is the flange).
[[nodiscard]] Model make_lwr4_model();

/// Preallocated scratch: the frames of the last forward_kinematics() call.
struct Data {
  std::array<math::Mat3, kDof + 1> r{};  ///< R_0i, i = 0 (base) .. 7 (flange)
  std::array<math::Vec3, kDof + 1> o{};  ///< origin of frame i in the base
  math::Mat3 r_tool = math::Mat3::Identity();
  math::Vec3 p_tool = math::Vec3::Zero();
};

/// All link frames and the tool frame for the joint angles q.
void forward_kinematics(const Model& model, Data& data, const JointVector& q);

/// Tool centre point pose (position + unit quaternion with eta >= 0) after forward_kinematics().
[[nodiscard]] math::Pose tool_pose(const Data& data);

/// Flange pose (frame 7) after forward_kinematics().
[[nodiscard]] math::Pose flange_pose(const Data& data);

/// Geometric Jacobian of the tool centre point after forward_kinematics():
/// column i = [z_{i-1} x (p_tool - o_{i-1}); z_{i-1}].
void tool_jacobian(const Data& data, Jacobian& jac);

/// Joint torques that hold the arm against gravity, g(q) = dU/dq with U the potential energy
/// sum_i m_i (-gravity)^T c_i(q) (payload included). Runs forward_kinematics() itself.
[[nodiscard]] JointVector gravity_torque(const Model& model, Data& data, const JointVector& q);

/// Joint-space inertia M(q) = sum_i m_i Jv_i^T Jv_i + Jw_i^T R_i I_i R_i^T Jw_i (payload as a
/// point mass) + diag(rotor_inertia). Runs forward_kinematics() itself.
void mass_matrix(const Model& model, Data& data, const JointVector& q, JointMatrix& m);

/// Potential energy U(q) relative to the base height [J]. Runs forward_kinematics() itself.
[[nodiscard]] double potential_energy(const Model& model, Data& data, const JointVector& q);

/// True when every joint is within [q_min, q_max].
[[nodiscard]] bool within_limits(const Model& model, const JointVector& q);

/// q clamped into [q_min, q_max].
[[nodiscard]] JointVector clamp_to_limits(const Model& model, const JointVector& q);

}  // namespace models::lwr4

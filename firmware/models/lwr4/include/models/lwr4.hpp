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
//
// Scalar type (issue 8): ModelT<S>, DataT<S> and the functions on them are templates on the
// scalar, instantiated for double and float in lwr4.cpp (which computes float in float:
// -Wdouble-promotion is an error there). The names of before (Model, Data, JointVector, ...) are
// the double instantiation, bit-identical to the untemplated code; the model is built in double
// (make_lwr4_model()) and rounded to float with Model::cast<float>().
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "math/se3.hpp"

namespace models::lwr4 {

inline constexpr int kDof = 7;

template <class S>
using JointVectorT = Eigen::Matrix<S, kDof, 1>;
template <class S>
using JointMatrixT = Eigen::Matrix<S, kDof, kDof>;
/// Geometric Jacobian: rows 0-2 linear velocity of the tool point, 3-5 angular velocity, both in
/// the base frame: v = [pdot; omega] = J(q) qdot.
template <class S>
using JacobianT = Eigen::Matrix<S, 6, kDof>;

using JointVector = JointVectorT<double>;
using JointMatrix = JointMatrixT<double>;
using Jacobian = JacobianT<double>;

/// One standard DH row.
template <class S>
struct DhRowT {
  S a = S(0);
  S alpha = S(0);
  S d = S(0);
  S theta_offset = S(0);
};
using DhRow = DhRowT<double>;

/// Mass properties of one link in its own DH frame.
template <class S>
struct LinkInertiaT {
  S mass = S(0);                                ///< [kg]
  math::Vec3T<S> com = math::Vec3T<S>::Zero();  ///< centre of mass in the link frame [m]
  math::Mat3T<S> inertia =
      math::Mat3T<S>::Zero();  ///< about the centre of mass, link axes [kg m^2]
};
using LinkInertia = LinkInertiaT<double>;

/// Constant model: everything the firmware believes about the arm.
template <class S>
struct ModelT {
  std::array<DhRowT<S>, kDof> dh{};
  std::array<LinkInertiaT<S>, kDof> links{};
  JointVectorT<S> q_min = JointVectorT<S>::Zero();                ///< [rad]
  JointVectorT<S> q_max = JointVectorT<S>::Zero();                ///< [rad]
  math::Vec3T<S> gravity = math::Vec3T<S>(S(0), S(0), S(-9.81));  ///< in the base frame [m/s^2]
  math::PoseT<S> tool{};  ///< tool centre point in the flange frame
  S payload_mass = S(0);  ///< extra mass carried by the flange [kg]
  math::Vec3T<S> payload_com =
      math::Vec3T<S>::Zero();  ///< its centre of mass in the flange frame [m]
  /// Reflected rotor inertia of each drive (motor through its gear), added to the diagonal of
  /// M(q) [kg m^2]; zero in make_lwr4_model() (the link model alone), set by an image that
  /// knows its drives (firmware/apps/lwr).
  JointVectorT<S> rotor_inertia = JointVectorT<S>::Zero();

  /// The same model in another scalar type (every figure rounded to T).
  template <class T>
  [[nodiscard]] ModelT<T> cast() const {
    ModelT<T> m;
    for (std::size_t i = 0; i < dh.size(); ++i) {
      m.dh[i] = DhRowT<T>{static_cast<T>(dh[i].a), static_cast<T>(dh[i].alpha),
                          static_cast<T>(dh[i].d), static_cast<T>(dh[i].theta_offset)};
      m.links[i].mass = static_cast<T>(links[i].mass);
      m.links[i].com = links[i].com.template cast<T>();
      m.links[i].inertia = links[i].inertia.template cast<T>();
    }
    m.q_min = q_min.template cast<T>();
    m.q_max = q_max.template cast<T>();
    m.gravity = gravity.template cast<T>();
    m.tool = tool.template cast<T>();
    m.payload_mass = static_cast<T>(payload_mass);
    m.payload_com = payload_com.template cast<T>();
    m.rotor_inertia = rotor_inertia.template cast<T>();
    return m;
  }
};
using Model = ModelT<double>;

/// The LWR4+ with the figures above and no tool (the tool centre point is the flange).
[[nodiscard]] Model make_lwr4_model();

/// Preallocated scratch: the frames of the last forward_kinematics() call.
template <class S>
struct DataT {
  std::array<math::Mat3T<S>, kDof + 1> r{};  ///< R_0i, i = 0 (base) .. 7 (flange)
  std::array<math::Vec3T<S>, kDof + 1> o{};  ///< origin of frame i in the base
  math::Mat3T<S> r_tool = math::Mat3T<S>::Identity();
  math::Vec3T<S> p_tool = math::Vec3T<S>::Zero();
};
using Data = DataT<double>;

/// A joint-space argument whose scalar is not deduced from it (an Eigen expression converts).
template <class S>
using JointArg = std::type_identity_t<JointVectorT<S>>;

/// All link frames and the tool frame for the joint angles q.
template <class S>
void forward_kinematics(const ModelT<S>& model, DataT<S>& data, const JointArg<S>& q);

/// Tool centre point pose (position + unit quaternion with eta >= 0) after forward_kinematics().
template <class S>
[[nodiscard]] math::PoseT<S> tool_pose(const DataT<S>& data);

/// Flange pose (frame 7) after forward_kinematics().
template <class S>
[[nodiscard]] math::PoseT<S> flange_pose(const DataT<S>& data);

/// Geometric Jacobian of the tool centre point after forward_kinematics():
/// column i = [z_{i-1} x (p_tool - o_{i-1}); z_{i-1}].
template <class S>
void tool_jacobian(const DataT<S>& data, JacobianT<S>& jac);

/// Joint torques that hold the arm against gravity, g(q) = dU/dq with U the potential energy
/// sum_i m_i (-gravity)^T c_i(q) (payload included). Runs forward_kinematics() itself.
template <class S>
[[nodiscard]] JointVectorT<S> gravity_torque(const ModelT<S>& model, DataT<S>& data,
                                             const JointArg<S>& q);

/// Joint-space inertia M(q) = sum_i m_i Jv_i^T Jv_i + Jw_i^T R_i I_i R_i^T Jw_i (payload as a
/// point mass) + diag(rotor_inertia). Runs forward_kinematics() itself.
template <class S>
void mass_matrix(const ModelT<S>& model, DataT<S>& data, const JointArg<S>& q, JointMatrixT<S>& m);

/// Potential energy U(q) relative to the base height [J]. Runs forward_kinematics() itself.
template <class S>
[[nodiscard]] S potential_energy(const ModelT<S>& model, DataT<S>& data, const JointArg<S>& q);

/// True when every joint is within [q_min, q_max].
template <class S>
[[nodiscard]] bool within_limits(const ModelT<S>& model, const JointArg<S>& q);

/// q clamped into [q_min, q_max].
template <class S>
[[nodiscard]] JointVectorT<S> clamp_to_limits(const ModelT<S>& model, const JointArg<S>& q);

}  // namespace models::lwr4

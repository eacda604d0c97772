// Kinematics of seed 000's planar 2-link arm for contour work: the Jacobian (Appendix), the
// velocity product J_dot theta_dot of eq. (3), the inverse kinematics (39) and the joint
// reference of a work-space contour sample.
//
// Conventions as models::Arm2Model: q1 from the x axis, q2 relative to link 1,
// h(q) = (l1 c1 + l2 c12, l1 s1 + l2 s12).
//   J = [ -l1 s1 - l2 s12   -l2 s12 ]        det J = l1 l2 sin q2
//       [  l1 c1 + l2 c12    l2 c12 ]
//   J_dot qd = -( l1 (c1, s1) qd1^2 + l2 (c12, s12) (qd1 + qd2)^2 )
// (differentiate each column of J in time; the centripetal accelerations of the two links).
//
// seed 000 eq. (39), with atan2 in place of the printed tan^-1(y/x) (the quadrant matters):
//   q2 = elbow * acos((x^2 + y^2 - l1^2 - l2^2) / (2 l1 l2)),  elbow = +1 or -1 (the "+-")
//   q1 = atan2(y, x) - atan2(l2 sin q2, l1 + l2 cos q2)
//
// Scalar type (issue 8): the functions and results are templated on the scalar S (double, or
// float); Arm2Lengths, Arm2IkResult, Arm2JointReference are the double instantiation. S is
// deduced from the lengths (or the Jacobian) alone. Both instantiations are compiled in
// arm2_kinematics.cpp.
#pragma once

#include <Eigen/Core>

#include "trajectory/contour/contour_reference.hpp"

namespace trajectory {

template <class S>
struct Arm2LengthsT {
  S l1 = S(0.25);  ///< [m]
  S l2 = S(0.21);  ///< [m]
};
using Arm2Lengths = Arm2LengthsT<double>;

template <class S>
[[nodiscard]] Vec2T<S> arm2_position(const Arm2LengthsT<S>& l, const Vec2Arg<S>& q);
template <class S>
[[nodiscard]] Mat2T<S> arm2_jacobian(const Arm2LengthsT<S>& l, const Vec2Arg<S>& q);
/// J_dot(q, qd) qd [m/s^2].
template <class S>
[[nodiscard]] Vec2T<S> arm2_jacobian_dot_qd(const Arm2LengthsT<S>& l, const Vec2Arg<S>& q,
                                            const Vec2Arg<S>& qd);

/// J^-1 in closed form, adj(J) / det J. When |det J| < min_det [m^2] the determinant is replaced
/// by +-min_det (bounded result near the stretched and folded singularities q2 = 0, pi) and
/// *clamped (when given) is set.
template <class S>
[[nodiscard]] Mat2T<S> arm2_jacobian_inverse(const Mat2T<S>& j, std::type_identity_t<S> min_det,
                                             bool* clamped = nullptr);

template <class S>
struct Arm2IkResultT {
  Vec2T<S> q = Vec2T<S>::Zero();  ///< [rad]
  /// False when the point is out of reach (|cos q2| > 1): q is then the nearest stretched or
  /// folded pose in the point's direction (the cosine clamped to +-1).
  bool reachable = true;
};
using Arm2IkResult = Arm2IkResultT<double>;

/// seed 000 eq. (39). elbow >= 0 selects q2 >= 0, elbow < 0 selects q2 <= 0.
template <class S>
[[nodiscard]] Arm2IkResultT<S> arm2_inverse_kinematics(const Arm2LengthsT<S>& l,
                                                       const Vec2Arg<S>& p, int elbow);

template <class S>
struct Arm2JointReferenceT {
  Vec2T<S> q = Vec2T<S>::Zero();    ///< (39) of P_d [rad]
  Vec2T<S> qd = Vec2T<S>::Zero();   ///< J^-1 dP_d/dt [rad/s]
  Vec2T<S> qdd = Vec2T<S>::Zero();  ///< J^-1 (d2P_d/dt2 - J_dot qd) [rad/s^2]
  bool reachable = true;
  bool singular = false;  ///< |det J| fell below min_det
};
using Arm2JointReference = Arm2JointReferenceT<double>;

/// The joint reference that puts the end effector on the contour sample (positions from (39),
/// velocities and accelerations from differentiating P_d = h(q_d) once and twice).
template <class S>
[[nodiscard]] Arm2JointReferenceT<S> arm2_joint_reference(const Arm2LengthsT<S>& l,
                                                          const ContourSampleT<S>& s, int elbow,
                                                          std::type_identity_t<S> min_det);

}  // namespace trajectory

#include "trajectory/contour/arm2_kinematics.hpp"

#include <cmath>

// The float instantiation must compute in float: no silent promotion to double.
#pragma GCC diagnostic error "-Wdouble-promotion"

namespace trajectory {

// seed 000 eq. (2), Appendix h(theta)
template <class S>
Vec2T<S> arm2_position(const Arm2LengthsT<S>& l, const Vec2Arg<S>& q) {
  const S a = q[0] + q[1];
  return {l.l1 * std::cos(q[0]) + l.l2 * std::cos(a), l.l1 * std::sin(q[0]) + l.l2 * std::sin(a)};
}

// seed 000 Appendix, J
template <class S>
Mat2T<S> arm2_jacobian(const Arm2LengthsT<S>& l, const Vec2Arg<S>& q) {
  const S s1 = std::sin(q[0]);
  const S c1 = std::cos(q[0]);
  const S s12 = std::sin(q[0] + q[1]);
  const S c12 = std::cos(q[0] + q[1]);
  Mat2T<S> j;
  j << -l.l1 * s1 - l.l2 * s12, -l.l2 * s12, l.l1 * c1 + l.l2 * c12, l.l2 * c12;
  return j;
}

// seed 000 eq. (3): the J_dot theta_dot term
template <class S>
Vec2T<S> arm2_jacobian_dot_qd(const Arm2LengthsT<S>& l, const Vec2Arg<S>& q, const Vec2Arg<S>& qd) {
  const S a = q[0] + q[1];
  const S w1 = qd[0] * qd[0];
  const S w12 = (qd[0] + qd[1]) * (qd[0] + qd[1]);
  return {-l.l1 * std::cos(q[0]) * w1 - l.l2 * std::cos(a) * w12,
          -l.l1 * std::sin(q[0]) * w1 - l.l2 * std::sin(a) * w12};
}

template <class S>
Mat2T<S> arm2_jacobian_inverse(const Mat2T<S>& j, std::type_identity_t<S> min_det, bool* clamped) {
  S det = j(0, 0) * j(1, 1) - j(0, 1) * j(1, 0);
  const bool small = !(std::fabs(det) >= min_det);
  if (small) det = det < S(0) ? -min_det : min_det;
  if (clamped != nullptr) *clamped = small;
  Mat2T<S> inv;
  inv << j(1, 1), -j(0, 1), -j(1, 0), j(0, 0);
  return inv / det;
}

// seed 000 eq. (39)
template <class S>
Arm2IkResultT<S> arm2_inverse_kinematics(const Arm2LengthsT<S>& l, const Vec2Arg<S>& p, int elbow) {
  Arm2IkResultT<S> r;
  S c2 = (p.squaredNorm() - l.l1 * l.l1 - l.l2 * l.l2) / (S(2) * l.l1 * l.l2);
  if (!(c2 >= S(-1) && c2 <= S(1))) {
    r.reachable = false;
    c2 = c2 > S(1) ? S(1) : S(-1);  // NaN input also lands here (folded pose)
  }
  const S q2 = (elbow < 0 ? S(-1) : S(1)) * std::acos(c2);
  const S q1 = std::atan2(p[1], p[0]) - std::atan2(l.l2 * std::sin(q2), l.l1 + l.l2 * std::cos(q2));
  r.q << q1, q2;
  return r;
}

template <class S>
Arm2JointReferenceT<S> arm2_joint_reference(const Arm2LengthsT<S>& l, const ContourSampleT<S>& s,
                                            int elbow, std::type_identity_t<S> min_det) {
  Arm2JointReferenceT<S> r;
  const Arm2IkResultT<S> ik = arm2_inverse_kinematics(l, s.p, elbow);
  r.q = ik.q;
  r.reachable = ik.reachable;
  bool clamped = false;
  const Mat2T<S> jinv = arm2_jacobian_inverse(arm2_jacobian(l, r.q), min_det, &clamped);
  r.singular = clamped;
  r.qd = jinv * s.pd;                                           // dP_d = J qd_d
  r.qdd = jinv * (s.pdd - arm2_jacobian_dot_qd(l, r.q, r.qd));  // eq. (3) solved for qdd_d
  return r;
}

#define MC_ARM2_KINEMATICS_INSTANTIATE(S)                                                         \
  template Vec2T<S> arm2_position<S>(const Arm2LengthsT<S>&, const Vec2Arg<S>&);                  \
  template Mat2T<S> arm2_jacobian<S>(const Arm2LengthsT<S>&, const Vec2Arg<S>&);                  \
  template Vec2T<S> arm2_jacobian_dot_qd<S>(const Arm2LengthsT<S>&, const Vec2Arg<S>&,            \
                                            const Vec2Arg<S>&);                                   \
  template Mat2T<S> arm2_jacobian_inverse<S>(const Mat2T<S>&, std::type_identity_t<S>, bool*);    \
  template Arm2IkResultT<S> arm2_inverse_kinematics<S>(const Arm2LengthsT<S>&, const Vec2Arg<S>&, \
                                                       int);                                      \
  template Arm2JointReferenceT<S> arm2_joint_reference<S>(                                        \
      const Arm2LengthsT<S>&, const ContourSampleT<S>&, int, std::type_identity_t<S>);
MC_ARM2_KINEMATICS_INSTANTIATE(double)
MC_ARM2_KINEMATICS_INSTANTIATE(float)
#undef MC_ARM2_KINEMATICS_INSTANTIATE

}  // namespace trajectory

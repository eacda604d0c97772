// Unit quaternion tools of seed 004 (Papageorgiou et al.), Appendix A.
//
// Convention (the seed's): Q = [eta, eps^T]^T, scalar first, stored in an Eigen 4-vector so that
// the 4-D geometry of the appendix (J_Q, great circles, Q^T Q_d) is plain linear algebra.
// eta = cos(theta / 2), eps = sin(theta / 2) k for the rotation Rot(k, theta).
//
// Products are Hamilton products: quat_multiply(Q2, Q1) = Q2 * Q1 is the rotation R2 R1
// (seed 004 eq. (29)). Angular velocities are expressed in the base (world) frame:
// Qdot = 1/2 J_Q omega (eq. (30)) with J_Q = [-eps^T; eta I - S(eps)] (eq. (31)); equivalently
// J_Q omega = [0, omega] * Q, so the rotation Rot(w, gamma) * Q0 of eq. (35) turns about a
// world-frame axis w.
//
// Scalar type (issue 8): every function is a template on its scalar S, called with the scalar
// named (quat_multiply<float>(a, b)); the scalar is not deduced, so Eigen expressions convert
// as before. The untemplated names (Quat, Vec3, quat_multiply(a, b), ...) are the double
// versions, unchanged: they call the S = double template, whose arithmetic is the same
// expression for expression. Constants are written S(...) so that no float expression is
// promoted to double. The small-argument thresholds are per scalar (SmallArg<S>): the double
// values are the ones of before; the float ones are chosen where the series or the direct
// formula is accurate to float's precision (comments at each).
//
// Header-only, heap-free, no exceptions: usable in the firmware core and on the MCU.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products
#include <cmath>
#include <type_traits>

namespace math {

template <class S>
using Vec3T = Eigen::Matrix<S, 3, 1>;
template <class S>
using Mat3T = Eigen::Matrix<S, 3, 3>;
/// Unit quaternion [eta, eps^T]^T (scalar first).
template <class S>
using QuatT = Eigen::Matrix<S, 4, 1>;
/// J_Q of eq. (31): maps a world-frame angular velocity to 2 Qdot.
template <class S>
using QuatJacobianT = Eigen::Matrix<S, 4, 3>;

using Vec3 = Vec3T<double>;
using Mat3 = Mat3T<double>;
using Quat = QuatT<double>;
using QuatJacobian = QuatJacobianT<double>;

inline constexpr double kPi = 3.14159265358979323846;

/// A parameter of type T whose scalar is not deduced from it (the caller names S).
template <class T>
using NoDeduce = std::type_identity_t<T>;

/// Small-argument thresholds of the functions below, per scalar type.
template <class S>
struct SmallArg;
template <>
struct SmallArg<double> {
  static constexpr double kNormMin = 1e-300;  ///< quat_normalized: below it, the identity
  static constexpr double kExp = 1e-8;        ///< quat_exp: first-order series below
  static constexpr double kExpJac = 1e-4;     ///< quat_exp_jacobian: series below
  static constexpr double kLog = 1e-12;       ///< quat_log: phi ~ 2 eps below
};
template <>
struct SmallArg<float> {
  // 1e-30f: a normal float (the double 1e-300 would flush to 0).
  static constexpr float kNormMin = 1e-30F;
  // cos(a/2) = 1 - a^2/8 rounds to 1 in float for a < 2.4e-4; the first-order series
  // [1, phi/2] normalised then has a relative error ~ a^2/24 < 2.4e-9, far below 2^-24.
  static constexpr float kExp = 2e-4F;
  // The direct c = (cos(a/2)/2 - s)/a^2 loses ~ 2^-24 / a^2 absolutely (cancellation of two
  // values ~ 1/2); the series s = 1/2 - a^2/48, c = -1/24 truncates at a^4/3840 and a^2/960.
  // At a = 0.02 both are ~ 1.5e-4 relative to c (4e-7 absolute for c, 4e-11 for s), the
  // direct form's error falling and the series' rising away from it.
  static constexpr float kExpJac = 2e-2F;
  static constexpr float kLog = 1e-12F;
};

/// S(a): a x b = S(a) b.
template <class S>
[[nodiscard]] inline Mat3T<S> skew(const NoDeduce<Vec3T<S>>& a) {
  Mat3T<S> s;
  s << S(0), -a.z(), a.y(), a.z(), S(0), -a.x(), -a.y(), a.x(), S(0);
  return s;
}

template <class S>
[[nodiscard]] inline QuatT<S> quat_identity() {
  return QuatT<S>(S(1), S(0), S(0), S(0));
}

template <class S>
[[nodiscard]] inline S quat_eta(const NoDeduce<QuatT<S>>& q) {
  return q(0);
}
template <class S>
[[nodiscard]] inline Vec3T<S> quat_eps(const NoDeduce<QuatT<S>>& q) {
  return q.template tail<3>();
}

template <class S>
[[nodiscard]] inline QuatT<S> make_quat(NoDeduce<S> eta, const NoDeduce<Vec3T<S>>& eps) {
  return QuatT<S>(eta, eps.x(), eps.y(), eps.z());
}

/// Q^-1 = [eta, -eps^T]^T (Appendix A; the inverse of a unit quaternion).
template <class S>
[[nodiscard]] inline QuatT<S> quat_conjugate(const NoDeduce<QuatT<S>>& q) {
  return QuatT<S>(q(0), -q(1), -q(2), -q(3));
}

/// Q / |Q|; the identity for a zero or non-finite input (never NaN).
template <class S>
[[nodiscard]] inline QuatT<S> quat_normalized(const NoDeduce<QuatT<S>>& q) {
  const S n = q.norm();
  if (!(n > SmallArg<S>::kNormMin) || !std::isfinite(n)) return quat_identity<S>();
  return q / n;
}

/// Q2 * Q1 (seed 004 eq. (29)): [[eta1, -eps1^T], [eps1, eta1 I - S(eps1)]] Q2, the rotation
/// R2 R1. Written out: eta = eta2 eta1 - eps2.eps1, eps = eta2 eps1 + eta1 eps2 + eps2 x eps1.
template <class S>
[[nodiscard]] inline QuatT<S> quat_multiply(const NoDeduce<QuatT<S>>& q2,
                                            const NoDeduce<QuatT<S>>& q1) {
  const S e2 = q2(0);
  const S e1 = q1(0);
  const Vec3T<S> v2 = q2.template tail<3>();
  const Vec3T<S> v1 = q1.template tail<3>();
  return make_quat<S>(e2 * e1 - v2.dot(v1), e2 * v1 + e1 * v2 + v2.cross(v1));
}

/// Rotation matrix of a unit quaternion.
template <class S>
[[nodiscard]] inline Mat3T<S> quat_to_rotation(const NoDeduce<QuatT<S>>& q) {
  const S w = q(0);
  const S x = q(1);
  const S y = q(2);
  const S z = q(3);
  const S one(1);
  const S two(2);
  Mat3T<S> r;
  r << one - two * (y * y + z * z), two * (x * y - w * z), two * (x * z + w * y),
      two * (x * y + w * z), one - two * (x * x + z * z), two * (y * z - w * x),
      two * (x * z - w * y), two * (y * z + w * x), one - two * (x * x + y * y);
  return r;
}

/// Unit quaternion of a rotation matrix (Shepperd's method: the largest of the four squared
/// components is taken first, so no square root of a small number), returned with eta >= 0.
template <class S>
[[nodiscard]] inline QuatT<S> rotation_to_quat(const NoDeduce<Mat3T<S>>& r) {
  const S tr = r.trace();
  const S one(1);
  const S two(2);
  const S quarter(0.25);
  QuatT<S> q;
  if (tr >= r(0, 0) && tr >= r(1, 1) && tr >= r(2, 2)) {
    const S s = two * std::sqrt(one + tr);  // s = 4 eta
    q << quarter * s, (r(2, 1) - r(1, 2)) / s, (r(0, 2) - r(2, 0)) / s, (r(1, 0) - r(0, 1)) / s;
  } else if (r(0, 0) >= r(1, 1) && r(0, 0) >= r(2, 2)) {
    const S s = two * std::sqrt(one + r(0, 0) - r(1, 1) - r(2, 2));  // s = 4 x
    q << (r(2, 1) - r(1, 2)) / s, quarter * s, (r(0, 1) + r(1, 0)) / s, (r(0, 2) + r(2, 0)) / s;
  } else if (r(1, 1) >= r(2, 2)) {
    const S s = two * std::sqrt(one + r(1, 1) - r(0, 0) - r(2, 2));  // s = 4 y
    q << (r(0, 2) - r(2, 0)) / s, (r(0, 1) + r(1, 0)) / s, quarter * s, (r(1, 2) + r(2, 1)) / s;
  } else {
    const S s = two * std::sqrt(one + r(2, 2) - r(0, 0) - r(1, 1));  // s = 4 z
    q << (r(1, 0) - r(0, 1)) / s, (r(0, 2) + r(2, 0)) / s, (r(1, 2) + r(2, 1)) / s, quarter * s;
  }
  if (q(0) < S(0)) q = -q;
  return quat_normalized<S>(q);
}

/// Rot(k, theta) as a quaternion; `axis` must be a unit vector.
template <class S>
[[nodiscard]] inline QuatT<S> quat_from_axis_angle(const NoDeduce<Vec3T<S>>& axis,
                                                   NoDeduce<S> angle) {
  return make_quat<S>(std::cos(S(0.5) * angle), std::sin(S(0.5) * angle) * axis);
}

/// Quaternion of the rotation vector phi (angle |phi| about phi / |phi|).
template <class S>
[[nodiscard]] inline QuatT<S> quat_exp(const NoDeduce<Vec3T<S>>& phi) {
  const S a = phi.norm();
  if (a < SmallArg<S>::kExp) {
    return quat_normalized<S>(make_quat<S>(S(1), S(0.5) * phi));  // sin(a/2)/a -> 1/2
  }
  return make_quat<S>(std::cos(S(0.5) * a), (std::sin(S(0.5) * a) / a) * phi);
}

/// d quat_exp(phi) / d phi (4 x 3). With a = |phi|, s = sin(a/2)/a: d eta/d phi = -s/2 phi^T,
/// d eps/d phi = s I + c phi phi^T, c = (cos(a/2)/2 - s)/a^2 (-> -1/24 as a -> 0).
template <class S>
[[nodiscard]] inline Eigen::Matrix<S, 4, 3> quat_exp_jacobian(const NoDeduce<Vec3T<S>>& phi) {
  const S a = phi.norm();
  S s(0);
  S c(0);
  if (a < SmallArg<S>::kExpJac) {
    s = S(0.5) - a * a / S(48.0);
    c = S(-1.0) / S(24.0);
  } else {
    s = std::sin(S(0.5) * a) / a;
    c = (S(0.5) * std::cos(S(0.5) * a) - s) / (a * a);
  }
  Eigen::Matrix<S, 4, 3> j;
  j.row(0) = S(-0.5) * s * phi.transpose();
  j.template bottomRows<3>() = s * Mat3T<S>::Identity() + c * phi * phi.transpose();
  return j;
}

/// Rotation vector of Q: angle 2 atan2(|eps|, eta) in [0, 2 pi] about eps / |eps| (the inverse
/// of quat_exp on the ball |phi| <= 2 pi, so Q and -Q give different vectors).
template <class S>
[[nodiscard]] inline Vec3T<S> quat_log(const NoDeduce<QuatT<S>>& q) {
  const Vec3T<S> eps = q.template tail<3>();
  const S s = eps.norm();
  if (s < SmallArg<S>::kLog) {
    // Near +1: phi ~ 2 eps. At -1 (a turn of 2 pi) the axis is undefined: any one will do.
    return q(0) >= S(0) ? Vec3T<S>(S(2.0) * eps) : Vec3T<S>(S(2.0 * kPi), S(0), S(0));
  }
  const S angle = S(2.0) * std::atan2(s, q(0));
  return (angle / s) * eps;
}

/// Angle of the rotation Q in [0, pi] (the sign of Q does not matter).
template <class S>
[[nodiscard]] inline S quat_angle(const NoDeduce<QuatT<S>>& q) {
  const S s = q.template tail<3>().norm();
  return S(2.0) * std::atan2(s, std::fabs(q(0)));
}

/// J_Q (seed 004 eq. (31)): [-eps^T; eta I3 - S(eps)]. Its columns are an orthonormal basis of
/// the hyperplane tangent to S^3 at Q: J_Q^T J_Q = I3, J_Q^T Q = 0 (Appendix A).
template <class S>
[[nodiscard]] inline QuatJacobianT<S> quat_jacobian(const NoDeduce<QuatT<S>>& q) {
  QuatJacobianT<S> j;
  j.row(0) = -q.template tail<3>().transpose();
  j.template bottomRows<3>() = q(0) * Mat3T<S>::Identity() - skew<S>(q.template tail<3>());
  return j;
}

/// Qdot = 1/2 J_Q omega (seed 004 eq. (30)), omega in the world frame.
template <class S>
[[nodiscard]] inline QuatT<S> quat_rate(const NoDeduce<QuatT<S>>& q,
                                        const NoDeduce<Vec3T<S>>& omega) {
  return S(0.5) * quat_jacobian<S>(q) * omega;
}

/// Q_e = Q_c * Q_d^-1 (seed 004 eq. (5) and (32)): eta_e = Q_c^T Q_d,
/// eps_e = -eta_c eps_d + eta_d eps_c + eps_d x eps_c.
template <class S>
[[nodiscard]] inline QuatT<S> quat_error(const NoDeduce<QuatT<S>>& qc,
                                         const NoDeduce<QuatT<S>>& qd) {
  return quat_multiply<S>(qc, quat_conjugate<S>(qd));
}

/// Q with its sign chosen so that Q^T ref >= 0 (same rotation, the hemisphere of ref). The
/// metric (6) of seed 004 uses 1 - eta_e = 1 - Q^T Q_d, which tells Q from -Q although both are
/// the same orientation; measured quaternions are therefore put in the hemisphere of the desired
/// one before they are compared.
template <class S>
[[nodiscard]] inline QuatT<S> quat_align(const NoDeduce<QuatT<S>>& q,
                                         const NoDeduce<QuatT<S>>& ref) {
  return q.dot(ref) < S(0) ? QuatT<S>(-q) : q;
}

/// Great circle of S^3 through Q0 in the direction delta Q0 = J_Q0 w (seed 004 eq. (35)):
/// Q_gc(gamma) = Q0 cos(gamma / 2) + J_Q0 w sin(gamma / 2) = Rot(w, gamma) * Q0, w a unit
/// world-frame axis. gamma in [-2 pi, 2 pi) runs the circle once (two turns about w).
template <class S>
[[nodiscard]] inline QuatT<S> great_circle(NoDeduce<S> gamma, const NoDeduce<QuatT<S>>& q0,
                                           const NoDeduce<Vec3T<S>>& w) {
  return q0 * std::cos(S(0.5) * gamma) + quat_jacobian<S>(q0) * w * std::sin(S(0.5) * gamma);
}

/// d Q_gc / d gamma.
template <class S>
[[nodiscard]] inline QuatT<S> great_circle_derivative(NoDeduce<S> gamma,
                                                      const NoDeduce<QuatT<S>>& q0,
                                                      const NoDeduce<Vec3T<S>>& w) {
  return S(0.5) *
         (-q0 * std::sin(S(0.5) * gamma) + quat_jacobian<S>(q0) * w * std::cos(S(0.5) * gamma));
}

/// gamma* = 2 atan2(dQ0^T Q1, Q0^T Q1) (Appendix A): the point of the great circle nearest to Q1
/// (largest Q1^T Q_gc, i.e. smallest 1 - eta_e), in (-2 pi, 2 pi].
template <class S>
[[nodiscard]] inline S great_circle_nearest(const NoDeduce<QuatT<S>>& q1,
                                            const NoDeduce<QuatT<S>>& q0,
                                            const NoDeduce<Vec3T<S>>& w) {
  const QuatT<S> dq0 = quat_jacobian<S>(q0) * w;
  return S(2.0) * std::atan2(dq0.dot(q1), q0.dot(q1));
}

/// The same restricted to gamma in [lo, hi] (hi - lo <= 4 pi). Q1^T Q_gc(gamma) =
/// rho cos(gamma / 2 - phi) with phi = gamma* / 2 is unimodal on the circle, so the bounded
/// maximiser is gamma* when an equivalent of it lies in [lo, hi] and otherwise the better end.
template <class S>
[[nodiscard]] inline S great_circle_nearest_bounded(const NoDeduce<QuatT<S>>& q1,
                                                    const NoDeduce<QuatT<S>>& q0,
                                                    const NoDeduce<Vec3T<S>>& w, NoDeduce<S> lo,
                                                    NoDeduce<S> hi) {
  const S g = great_circle_nearest<S>(q1, q0, w);
  // Equivalents of g differ by 4 pi (one full turn of gamma / 2 by 2 pi).
  const S turn = S(4.0 * kPi);
  S c = g;
  while (c < lo) c += turn;
  while (c - turn >= lo) c -= turn;
  if (c <= hi) return c;
  const S f_lo = q1.dot(great_circle<S>(lo, q0, w));
  const S f_hi = q1.dot(great_circle<S>(hi, q0, w));
  return f_lo >= f_hi ? lo : hi;
}

/// The bounded nearest point of the great circle to the orientation of Q1, either sign of Q1
/// (Q1 and -Q1 are the same orientation): the gamma in [lo, hi] with the largest |Q1^T Q_gc|.
template <class S>
[[nodiscard]] inline S great_circle_nearest_unsigned(const NoDeduce<QuatT<S>>& q1,
                                                     const NoDeduce<QuatT<S>>& q0,
                                                     const NoDeduce<Vec3T<S>>& w, NoDeduce<S> lo,
                                                     NoDeduce<S> hi) {
  const S gp = great_circle_nearest_bounded<S>(q1, q0, w, lo, hi);
  const S gm = great_circle_nearest_bounded<S>(QuatT<S>(-q1), q0, w, lo, hi);
  const S fp = q1.dot(great_circle<S>(gp, q0, w));
  const S fm = -q1.dot(great_circle<S>(gm, q0, w));
  return fp >= fm ? gp : gm;
}

// ---- The double names of before (the S = double templates). ----

[[nodiscard]] inline Mat3 skew(const Vec3& a) { return skew<double>(a); }
[[nodiscard]] inline Quat quat_identity() { return quat_identity<double>(); }
[[nodiscard]] inline double quat_eta(const Quat& q) { return quat_eta<double>(q); }
[[nodiscard]] inline Vec3 quat_eps(const Quat& q) { return quat_eps<double>(q); }
[[nodiscard]] inline Quat make_quat(double eta, const Vec3& eps) {
  return make_quat<double>(eta, eps);
}
[[nodiscard]] inline Quat quat_conjugate(const Quat& q) { return quat_conjugate<double>(q); }
[[nodiscard]] inline Quat quat_normalized(const Quat& q) { return quat_normalized<double>(q); }
[[nodiscard]] inline Quat quat_multiply(const Quat& q2, const Quat& q1) {
  return quat_multiply<double>(q2, q1);
}
[[nodiscard]] inline Mat3 quat_to_rotation(const Quat& q) { return quat_to_rotation<double>(q); }
[[nodiscard]] inline Quat rotation_to_quat(const Mat3& r) { return rotation_to_quat<double>(r); }
[[nodiscard]] inline Quat quat_from_axis_angle(const Vec3& axis, double angle) {
  return quat_from_axis_angle<double>(axis, angle);
}
[[nodiscard]] inline Quat quat_exp(const Vec3& phi) { return quat_exp<double>(phi); }
[[nodiscard]] inline Eigen::Matrix<double, 4, 3> quat_exp_jacobian(const Vec3& phi) {
  return quat_exp_jacobian<double>(phi);
}
[[nodiscard]] inline Vec3 quat_log(const Quat& q) { return quat_log<double>(q); }
[[nodiscard]] inline double quat_angle(const Quat& q) { return quat_angle<double>(q); }
[[nodiscard]] inline QuatJacobian quat_jacobian(const Quat& q) { return quat_jacobian<double>(q); }
[[nodiscard]] inline Quat quat_rate(const Quat& q, const Vec3& omega) {
  return quat_rate<double>(q, omega);
}
[[nodiscard]] inline Quat quat_error(const Quat& qc, const Quat& qd) {
  return quat_error<double>(qc, qd);
}
[[nodiscard]] inline Quat quat_align(const Quat& q, const Quat& ref) {
  return quat_align<double>(q, ref);
}
[[nodiscard]] inline Quat great_circle(double gamma, const Quat& q0, const Vec3& w) {
  return great_circle<double>(gamma, q0, w);
}
[[nodiscard]] inline Quat great_circle_derivative(double gamma, const Quat& q0, const Vec3& w) {
  return great_circle_derivative<double>(gamma, q0, w);
}
[[nodiscard]] inline double great_circle_nearest(const Quat& q1, const Quat& q0, const Vec3& w) {
  return great_circle_nearest<double>(q1, q0, w);
}
[[nodiscard]] inline double great_circle_nearest_bounded(const Quat& q1, const Quat& q0,
                                                         const Vec3& w, double lo, double hi) {
  return great_circle_nearest_bounded<double>(q1, q0, w, lo, hi);
}
[[nodiscard]] inline double great_circle_nearest_unsigned(const Quat& q1, const Quat& q0,
                                                          const Vec3& w, double lo, double hi) {
  return great_circle_nearest_unsigned<double>(q1, q0, w, lo, hi);
}

}  // namespace math

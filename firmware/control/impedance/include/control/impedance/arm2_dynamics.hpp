// The firmware's model of seed 002's 2-joint arm (Section 2.1, eq. (1)):
//   M(q) qdd + C(q, qd) qd + G(q) = tau + w_e
// with link masses m_i, the distances d_i from joint i to the centre of mass of link i, the
// link inertias I_i about their centres of mass and the link lengths l_i. Angle convention as
// the rest of this tree: vertical plane, y up, gravity along -y, q1 from the horizontal x axis,
// q2 relative to link 1.
//
// Derived with Lagrange (the printed matrices of Section 2.1 have typos, read as follows):
//   M11 = m1 d1^2 + I1 + I2 + m2 (l1^2 + d2^2 + 2 l1 d2 cos q2)
//         (printed P11 has 2 l1 l2 cos q2: the cross term of link 2's centre of mass is l1 d2)
//   M12 = M21 = I2 + m2 (d2^2 + l1 d2 cos q2)   (printed P12 = m2 l2 d2 cos q2: l1 d2)
//   M22 = I2 + m2 d2^2                          (printed P22 = I2 counts I2 twice)
//   C   = [ -h qd2   -h (qd1 + qd2) ]   h = m2 l1 d2 sin q2 (as printed with l1 d2)
//         [  h qd1    0             ]
//   G1  = (m1 d1 + m2 l1) g cos q1 + m2 d2 g cos(q1 + q2)
//         (printed G1 = Q1 + l1 cos q1 with Q1 lacking m2 l1 g cos q1: the term m2 g l1 cos q1 of
//         link 2's weight on joint 1, units of a torque)
//   G2  = m2 d2 g cos(q1 + q2)
// Tip: x = l1 cos q1 + l2 cos(q1 + q2), y = l1 sin q1 + l2 sin(q1 + q2).
// Templated on the scalar; fixed-size Eigen only.
#pragma once

#include <cmath>

#include <Eigen/Core>

namespace control::impedance {

template <typename S>
struct Arm2Model {
  S m1 = S(3.5);   ///< kg
  S m2 = S(3.5);   ///< kg
  S d1 = S(0.25);  ///< joint 1 to centre of mass of link 1 [m]
  S d2 = S(0.25);  ///< joint 2 to centre of mass of link 2 [m]
  S i1 = S(1.3);   ///< inertia of link 1 about its centre of mass [kg m^2]
  S i2 = S(1.9);   ///< inertia of link 2 [kg m^2]
  S l1 = S(0.52);  ///< m
  S l2 = S(0.52);  ///< m
  S g = S(9.8);    ///< m/s^2
};

template <typename S>
using Vec2 = Eigen::Matrix<S, 2, 1>;
template <typename S>
using Mat2 = Eigen::Matrix<S, 2, 2>;

template <typename S>
[[nodiscard]] Mat2<S> mass_matrix(const Arm2Model<S>& m, const Vec2<S>& q) {
  using std::cos;
  const S c2 = cos(q[1]);
  Mat2<S> M;
  M(0, 0) = m.m1 * m.d1 * m.d1 + m.i1 + m.i2 +
            m.m2 * (m.l1 * m.l1 + m.d2 * m.d2 + S(2) * m.l1 * m.d2 * c2);
  M(0, 1) = m.i2 + m.m2 * (m.d2 * m.d2 + m.l1 * m.d2 * c2);
  M(1, 0) = M(0, 1);
  M(1, 1) = m.i2 + m.m2 * m.d2 * m.d2;
  return M;
}

template <typename S>
[[nodiscard]] Mat2<S> coriolis_matrix(const Arm2Model<S>& m, const Vec2<S>& q, const Vec2<S>& qd) {
  using std::sin;
  const S h = m.m2 * m.l1 * m.d2 * sin(q[1]);
  Mat2<S> C;
  C(0, 0) = -h * qd[1];
  C(0, 1) = -h * (qd[0] + qd[1]);
  C(1, 0) = h * qd[0];
  C(1, 1) = S(0);
  return C;
}

template <typename S>
[[nodiscard]] Vec2<S> gravity(const Arm2Model<S>& m, const Vec2<S>& q) {
  using std::cos;
  const S c12 = cos(q[0] + q[1]);
  Vec2<S> G;
  G[0] = (m.m1 * m.d1 + m.m2 * m.l1) * m.g * cos(q[0]) + m.m2 * m.d2 * m.g * c12;
  G[1] = m.m2 * m.d2 * m.g * c12;
  return G;
}

template <typename S>
[[nodiscard]] Vec2<S> tip_position(const Arm2Model<S>& m, const Vec2<S>& q) {
  using std::cos;
  using std::sin;
  return Vec2<S>(m.l1 * cos(q[0]) + m.l2 * cos(q[0] + q[1]),
                 m.l1 * sin(q[0]) + m.l2 * sin(q[0] + q[1]));
}

/// Tip Jacobian d(x, y)/dq.
template <typename S>
[[nodiscard]] Mat2<S> tip_jacobian(const Arm2Model<S>& m, const Vec2<S>& q) {
  using std::cos;
  using std::sin;
  const S s1 = sin(q[0]), c1 = cos(q[0]);
  const S s12 = sin(q[0] + q[1]), c12 = cos(q[0] + q[1]);
  Mat2<S> J;
  J(0, 0) = -m.l1 * s1 - m.l2 * s12;
  J(0, 1) = -m.l2 * s12;
  J(1, 0) = m.l1 * c1 + m.l2 * c12;
  J(1, 1) = m.l2 * c12;
  return J;
}

/// Inverse kinematics of the tip; elbow = +1 or -1 selects the sign of q2. Returns false (and
/// the nearest stretched pose) when the point is out of reach.
template <typename S>
bool inverse_kinematics(const Arm2Model<S>& m, const Vec2<S>& p, int elbow, Vec2<S>& q) {
  using std::acos;
  using std::atan2;
  using std::cos;
  using std::sin;
  const S r2 = p.squaredNorm();
  S c2 = (r2 - m.l1 * m.l1 - m.l2 * m.l2) / (S(2) * m.l1 * m.l2);
  bool ok = true;
  if (c2 > S(1)) {
    c2 = S(1);
    ok = false;
  } else if (c2 < S(-1)) {
    c2 = S(-1);
    ok = false;
  }
  const S q2 = (elbow < 0 ? S(-1) : S(1)) * acos(c2);
  const S q1 = atan2(p[1], p[0]) - atan2(m.l2 * sin(q2), m.l1 + m.l2 * cos(q2));
  q = Vec2<S>(q1, q2);
  return ok;
}

/// 2x2 inverse with a determinant floor (returns false and zero when |det| < min_det).
template <typename S>
bool inverse2(const Mat2<S>& A, Mat2<S>& inv, S min_det = S(1e-12)) {
  using std::fabs;
  const S det = A(0, 0) * A(1, 1) - A(0, 1) * A(1, 0);
  if (!(fabs(det) >= min_det)) {
    inv.setZero();
    return false;
  }
  inv(0, 0) = A(1, 1) / det;
  inv(0, 1) = -A(0, 1) / det;
  inv(1, 0) = -A(1, 0) / det;
  inv(1, 1) = A(0, 0) / det;
  return true;
}

}  // namespace control::impedance

// Test-side reference computations for the hexapod, written independently of
// firmware/models/hexapod: joint positions, inverse kinematics, Euler-angle motion with the
// twist in B, and the inverse dynamics of the lumped machine (platform + point masses at the
// platform joints) by a numerical Lagrange formulation in the pose coordinates.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <cmath>

namespace hexref {

using V3 = Eigen::Vector3d;
using V6 = Eigen::Matrix<double, 6, 1>;
using M3 = Eigen::Matrix3d;
using M6 = Eigen::Matrix<double, 6, 6>;

constexpr double kPi = 3.14159265358979323846;
constexpr double kG = 9.81;

struct Joints {
  std::array<V3, 6> b;
  std::array<V3, 6> pp;
};

inline Joints contract_joints() {
  const double bd[6] = {-12, 12, 108, 132, 228, 252};
  const double pd[6] = {-48, 48, 72, 168, 192, 288};
  Joints j;
  for (int i = 0; i < 6; ++i) {
    j.b[i] = V3(0.30 * std::cos(bd[i] * kPi / 180), 0.30 * std::sin(bd[i] * kPi / 180), 0);
    j.pp[i] = V3(0.12 * std::cos(pd[i] * kPi / 180), 0.12 * std::sin(pd[i] * kPi / 180), 0);
  }
  return j;
}

inline M3 rz(double a) { return Eigen::AngleAxisd(a, V3::UnitZ()).toRotationMatrix(); }
inline M3 ry(double a) { return Eigen::AngleAxisd(a, V3::UnitY()).toRotationMatrix(); }
inline M3 rx(double a) { return Eigen::AngleAxisd(a, V3::UnitX()).toRotationMatrix(); }
/// x = (position, yaw, pitch, roll)
inline M3 rot(const V6& x) { return rz(x(3)) * ry(x(4)) * rx(x(5)); }

inline V6 lengths(const Joints& j, const V6& x) {
  const M3 r = rot(x);
  V6 q;
  for (int i = 0; i < 6; ++i) q(i) = (x.head<3>() + r * j.pp[i] - j.b[i]).norm();
  return q;
}

/// Angular velocity in B from ZYX Euler rates.
inline V3 omega(const V6& x, const V6& xd) {
  return xd(3) * V3::UnitZ() + xd(4) * (rz(x(3)) * V3::UnitY()) +
         xd(5) * (rz(x(3)) * ry(x(4)) * V3::UnitX());
}

/// Its time derivative.
inline V3 omega_dot(const V6& x, const V6& xd, const V6& xdd) {
  const V3 ey = rz(x(3)) * V3::UnitY();
  const V3 ex = rz(x(3)) * ry(x(4)) * V3::UnitX();
  const V3 w1 = xd(3) * V3::UnitZ();
  const V3 w2 = w1 + xd(4) * ey;
  return xdd(3) * V3::UnitZ() + xdd(4) * ey + xd(4) * w1.cross(ey) + xdd(5) * ex +
         xd(5) * w2.cross(ex);
}

/// A smooth general 6-DOF motion around home (pose, Euler rates, Euler accelerations).
struct Sample {
  V6 x, xd, xdd;
};
inline Sample wobble(double t, double scale = 1.0) {
  const double amp[6] = {0.02, -0.015, 0.012, 0.10, -0.08, 0.07};
  const double w[6] = {5.0, 7.0, 3.0, 6.0, 4.0, 8.0};
  const double ph[6] = {0.1, 0.7, 1.3, 0.4, 2.0, 1.1};
  Sample s;
  for (int i = 0; i < 6; ++i) {
    const double a = scale * amp[i];
    s.x(i) = a * std::sin(w[i] * t + ph[i]);
    s.xd(i) = a * w[i] * std::cos(w[i] * t + ph[i]);
    s.xdd(i) = -a * w[i] * w[i] * std::sin(w[i] * t + ph[i]);
  }
  s.x(2) += 0.45;
  return s;
}

/// Lumped machine: platform (mass, CoM in P, inertia about CoM in P) + point masses at the
/// platform joints.
struct Lumped {
  double mp = 4.0;
  V3 c{0, 0, -0.02};
  V3 ic{0.04, 0.04, 0.07};
  double ms = 0.8;
};

inline double kinetic(const Joints& j, const Lumped& m, const V6& x, const V6& xd) {
  const M3 r = rot(x);
  const V3 w = omega(x, xd);
  const V3 vo = xd.head<3>();
  const V3 vc = vo + w.cross(r * m.c);
  const M3 ib = r * m.ic.asDiagonal() * r.transpose();
  double t = 0.5 * m.mp * vc.squaredNorm() + 0.5 * w.dot(ib * w);
  for (int i = 0; i < 6; ++i) t += 0.5 * m.ms * (vo + w.cross(r * j.pp[i])).squaredNorm();
  return t;
}

inline double potential(const Joints& j, const Lumped& m, const V6& x) {
  const M3 r = rot(x);
  double u = m.mp * kG * (x.head<3>() + r * m.c).z();
  for (int i = 0; i < 6; ++i) u += m.ms * kG * (x.head<3>() + r * j.pp[i]).z();
  return u;
}

/// Mass matrix in the pose coordinates by polarisation of the quadratic form T(xdot).
inline M6 mass_x(const Joints& j, const Lumped& m, const V6& x) {
  M6 mm;
  for (int a = 0; a < 6; ++a) {
    for (int b = 0; b < 6; ++b) {
      const V6 ea = V6::Unit(a), eb = V6::Unit(b);
      mm(a, b) = kinetic(j, m, x, ea + eb) - kinetic(j, m, x, ea) - kinetic(j, m, x, eb);
    }
  }
  return mm;
}

/// Actuator forces of the lumped machine for a pose-coordinate motion: Lagrange's equations
/// tau = d/dt(M_x xdot) - dT/dx + dU/dx (central differences), then the virtual work
/// tau = (dq/dx)^T Q.
inline V6 lagrange_forces(const Joints& j, const Lumped& m, const V6& x, const V6& xd,
                          const V6& xdd) {
  const double dt = 1e-5;
  const V6 xp = x + dt * xd + 0.5 * dt * dt * xdd;
  const V6 xm = x - dt * xd + 0.5 * dt * dt * xdd;
  const V6 pp = mass_x(j, m, xp) * (xd + dt * xdd);
  const V6 pm = mass_x(j, m, xm) * (xd - dt * xdd);
  const V6 dpdt = (pp - pm) / (2 * dt);
  V6 dtdx, dudx;
  M6 dqdx;
  const double h = 1e-6;
  for (int i = 0; i < 6; ++i) {
    const V6 e = h * V6::Unit(i);
    dtdx(i) = (kinetic(j, m, x + e, xd) - kinetic(j, m, x - e, xd)) / (2 * h);
    dudx(i) = (potential(j, m, x + e) - potential(j, m, x - e)) / (2 * h);
    dqdx.col(i) = (lengths(j, x + e) - lengths(j, x - e)) / (2 * h);
  }
  const V6 tau = dpdt - dtdx + dudx;
  return dqdx.transpose().lu().solve(tau);
}

}  // namespace hexref

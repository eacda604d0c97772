// The per-joint bound on |tau_float - tau_double| of seed 004's virtual-constraint law (GAC) in
// one cycle, as derived at the top of tests/scalar/vc_scalar_test.cpp (u = 2^-24: the inputs'
// rounding through the kinematics, the pose error, the barrier's gain in psi and the search's
// stop, the damping, gravity over the reach). One definition for the host test and the
// mcu_scalar_vc image, so that both check the same bound.
#pragma once

#include <cmath>

#include "control/virtual_constraint.hpp"
#include "math/quaternion.hpp"
#include "models/lwr4.hpp"
#include "trajectory/phri_tasks.hpp"

namespace mcu_scalar {

inline constexpr double kVcU = 0x1p-24;       ///< float's unit roundoff
inline constexpr double kVcAllowance = 2.0;   ///< for what the first-order terms leave out
inline constexpr double kVcMassTotal = 17.5;  ///< [kg], the link masses of make_lwr4_model()
inline constexpr double kVcReach = 1.305;     ///< [m], sum of the d_i with the cutting tool

/// The bound for one cycle of the double law: its command c, the Jacobian at q, the inputs.
inline models::lwr4::JointVector vc_float_torque_bound(const control::PhriCommand& c,
                                                       const models::lwr4::Jacobian& jac,
                                                       const models::lwr4::JointVector& q,
                                                       const models::lwr4::JointVector& qd,
                                                       const control::VirtualConstraintParams& p) {
  constexpr double u = kVcU;
  const trajectory::phri::DeviationMetric metric(p.r_m, p.theta_m);
  double jq = 0.0;  // sum_i |Jv_i| |q_i|
  double sq = 0.0;  // sum_i |q_i|
  double jqd = 0.0;
  double sqd = 0.0;
  for (int i = 0; i < 7; ++i) {
    jq += jac.col(i).head<3>().norm() * std::fabs(q(i));
    sq += std::fabs(q(i));
    jqd += jac.col(i).norm() * std::fabs(qd(i));
    sqd += std::fabs(qd(i));
  }
  const double dx = (203.0 + 91.0 + 4.0) * u + jq * u;
  const double dth = (144.0 + 452.0 + 16.0) * u + sq * u;
  // e* and g = M6 e* of the double run, by hand.
  math::Vec6 e;
  e.head<3>() = c.x.p - c.x_desired.p;
  e.tail<3>() = math::quat_multiply(c.x.q, math::quat_conjugate(c.x_desired.q)).tail<3>();
  math::Vec6 g;
  g.head<3>() = (2.0 / metric.m_p()) * e.head<3>();
  g.tail<3>() = (1.0 / (2.0 * metric.m_o())) * e.tail<3>();
  const double psi = std::fmin(std::fmax(c.psi, 0.0), p.psi_guard);
  const double t = std::log(1.0 / (1.0 - psi));
  const double jt = 1.0 / (1.0 - psi);
  const double k_gg = p.k * jt * jt * (1.0 + t) * g.squaredNorm();
  const double k_diag = p.k * t * jt * std::fmax(2.0 / metric.m_p(), 1.0 / (4.0 * metric.m_o()));
  const double r_norm = p.k * t * jt * g.norm();
  const double dpsi = 8.0 * u / metric.m_o() + 3.0 * u * psi;
  const double d_r = (k_gg + k_diag) * std::hypot(dx, dth) +
                     p.k * jt * jt * (1.0 + t) * g.norm() * dpsi + 8.0 * u * r_norm;
  const double d_damp = p.d.maxCoeff() * (536.0 * u * sqd + 8.0 * u * jqd);
  const double du = d_r + d_damp;
  const double u_norm = c.u_task.norm();
  models::lwr4::JointVector b;
  for (int i = 0; i < 7; ++i) {
    const double ji = jac.col(i).norm();
    b(i) = 9.3e4 * u + kVcMassTotal * 9.81 * kVcReach * sq * u +
           (536.0 * u + 7.0 * u * ji) * u_norm + ji * du;
  }
  return kVcAllowance * b;
}

}  // namespace mcu_scalar

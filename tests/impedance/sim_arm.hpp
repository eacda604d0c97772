// Test-side closed loop for the seed 002 laws: the true arm is plant::step (plant_sim/mechanics,
// written independently of the firmware model) with seed 002's parameters, 10 kHz RK4, an
// external tip force from a compliant cylinder (circle task) computed here, the control law at
// 1 kHz on encoder-quantised positions and difference-quotient velocities.
#pragma once

#include <cmath>
#include <functional>

#include <Eigen/Core>

#include "plant/arm2.hpp"

namespace imptest {

inline plant::Arm2Params seed002_arm(double extra_m2 = 0.0, bool friction = false) {
  plant::Arm2Params a;
  a.m1 = 3.5;
  a.m2 = 3.5 + extra_m2;
  a.l1 = 0.52;
  a.l2 = 0.52;
  a.lc1 = 0.25;
  a.lc2 = 0.25;
  a.i1 = 1.3;
  a.i2 = 1.9;
  a.g = 9.8;
  a.friction_enabled = friction;
  a.fc = Eigen::Vector2d(1.0, 1.0);
  a.fs = Eigen::Vector2d(1.2, 1.2);
  a.qd_s = Eigen::Vector2d(0.01, 0.01);
  a.sigma = Eigen::Vector2d(0.5, 0.5);
  return a;
}

/// Tip Jacobian of the true arm (own code).
inline Eigen::Matrix2d jac(const plant::Arm2Params& a, const Eigen::Vector2d& q) {
  Eigen::Matrix2d J;
  J << -a.l1 * std::sin(q[0]) - a.l2 * std::sin(q[0] + q[1]), -a.l2 * std::sin(q[0] + q[1]),
      a.l1 * std::cos(q[0]) + a.l2 * std::cos(q[0] + q[1]), a.l2 * std::cos(q[0] + q[1]);
  return J;
}

/// Compliant cylinder of radius r about c: force on the tip, pushing it out, f = K d + D d'.
struct Cylinder {
  Eigen::Vector2d c{0.6, 0.0};
  double r = 0.12;
  double k = 1e4;
  double d = 30.0;
  Eigen::Vector2d force(const Eigen::Vector2d& p, const Eigen::Vector2d& v) const {
    const Eigen::Vector2d rel = p - c;
    const double dist = rel.norm();
    if (dist >= r || dist <= 0.0) return Eigen::Vector2d::Zero();
    const Eigen::Vector2d n = rel / dist;
    const double f = k * (r - dist) - d * n.dot(v);
    return f > 0.0 ? Eigen::Vector2d(f * n) : Eigen::Vector2d::Zero();
  }
};

struct LoopResult {
  double track_mean_deg = 0.0;
  double force_mean_n = 0.0;
  double max_tau = 0.0;
};

/// Runs `law(q_meas, qd_meas, f_meas) -> tau` for `seconds`; errors after `settle` against
/// `ref()` (the law's own reference of the cycle) and the desired force.
template <typename Law, typename Ref>
LoopResult run_loop(const plant::Arm2Params& arm, const Cylinder& cyl, Eigen::Vector2d q0,
                    double seconds, double settle, double f_des, Law&& law, Ref&& ref) {
  plant::Arm2State s;
  s.q = q0;
  const double T = 1e-3;
  const int sub = 10;
  const double res = 2.0 * 3.14159265358979323846 / 1048576.0;
  Eigen::Vector2d q_prev = q0;
  Eigen::Vector2d f_meas = Eigen::Vector2d::Zero();
  LoopResult out;
  int n = 0;
  const int cycles = static_cast<int>(std::lround(seconds / T));
  for (int k = 0; k < cycles; ++k) {
    Eigen::Vector2d qm(std::round(s.q[0] / res) * res, std::round(s.q[1] / res) * res);
    const Eigen::Vector2d qdm =
        k == 0 ? Eigen::Vector2d::Zero() : Eigen::Vector2d((qm - q_prev) / T);
    q_prev = qm;
    const Eigen::Vector2d qd_ref = ref();
    const Eigen::Vector2d p = plant::end_effector_position(arm, s.q);
    const Eigen::Vector2d f_now = cyl.force(p, jac(arm, s.q) * s.qd);
    const Eigen::Vector2d tau = law(qm, qdm, f_meas);
    f_meas = f_now;  // the sensor's frame of this cycle reaches the law in the next one
    if (k * T >= settle) {
      out.track_mean_deg += 57.29577951308232 * (s.q - qd_ref).norm();
      out.force_mean_n += std::fabs(f_now.norm() - f_des);
      ++n;
    }
    out.max_tau = std::max(out.max_tau, tau.cwiseAbs().maxCoeff());
    for (int j = 0; j < sub; ++j) {
      const Eigen::Vector2d pj = plant::end_effector_position(arm, s.q);
      const Eigen::Vector2d f = cyl.force(pj, jac(arm, s.q) * s.qd);
      const Eigen::Vector2d ext = jac(arm, s.q).transpose() * f;
      (void)plant::step(arm, s, tau + ext, T / sub);
    }
  }
  if (n > 0) {
    out.track_mean_deg /= n;
    out.force_mean_n /= n;
  }
  return out;
}

}  // namespace imptest

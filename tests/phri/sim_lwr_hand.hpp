// The LWR4+ guided by a simulated hand along a seed 004 task, for the tests that run the
// virtual-constraint law in closed loop (tests/mcu/golden_gen.cpp records the law's golden
// vectors with it; tests/scalar/vc_scalar_test.cpp runs float beside double on it): the
// firmware's LWR4+ model with the cutting tool, integrated with the law's torque held over the
// control period in explicit Euler substeps, joint damping 2 N m s/rad, and the hand a
// spring-damper on the tool towards a goal that moves along the task and wobbles around it.
#pragma once

#include <Eigen/Cholesky>
#include <cmath>

#include "mcu_golden/golden_cases.hpp"
#include "models/lwr4.hpp"
#include "trajectory/phri_tasks.hpp"

namespace phrisim {

/// The hand's goal: the task's pose at sigma(t), off by a few millimetres and about a degree.
inline math::Pose hand_goal(const trajectory::phri::Task& task, double t) {
  trajectory::phri::TaskParams s = trajectory::phri::TaskParams::Zero();
  s(0) = 0.005 + 0.055 * t;
  math::Pose x = task.pose(s);
  x.p +=
      math::Vec3(0.003 * std::sin(5.3 * t), 0.004 * std::sin(3.1 * t), 0.003 * std::cos(4.0 * t));
  x.q = math::quat_multiply(
      math::quat_exp(math::Vec3(0.02 * std::sin(2.3 * t), 0.015 * std::cos(1.7 * t),
                                0.01 * std::sin(4.1 * t))),
      x.q);
  return x;
}

/// The arm (from the seed's start pose of the cutting experiment, at rest) and the hand.
struct SimLwrHand {
  models::lwr4::Model model = mcu_golden::lwr4_cutting_model();
  models::lwr4::JointVector q = mcu_golden::lwr4_cutting_q0();
  models::lwr4::JointVector qd = models::lwr4::JointVector::Zero();
  models::lwr4::Data d;
  models::lwr4::Jacobian jac;
  models::lwr4::JointMatrix m;

  /// One control period [t0, t0 + period] with the torque tau held (10 substeps).
  void advance(const trajectory::phri::Task& task, double t0, double period,
               const models::lwr4::JointVector& tau) {
    namespace lwr4 = models::lwr4;
    constexpr int kSub = 10;
    const double h = period / kSub;
    for (int sub = 0; sub < kSub; ++sub) {
      const double t = t0 + sub * h;
      lwr4::forward_kinematics(model, d, q);
      lwr4::tool_jacobian(d, jac);
      const math::Pose x = lwr4::tool_pose(d);
      const math::Pose goal = hand_goal(task, t);
      const math::Vec6 v = jac * qd;
      math::Vec6 f;
      f.head<3>() = 400.0 * (goal.p - x.p) - 30.0 * v.head<3>();
      f.tail<3>() = 3.0 * math::quat_log(math::quat_align(
                              math::quat_multiply(goal.q, math::quat_conjugate(x.q)),
                              math::quat_identity())) -
                    0.3 * v.tail<3>();
      const lwr4::JointVector hand = jac.transpose() * f;
      const lwr4::JointVector g = lwr4::gravity_torque(model, d, q);
      lwr4::mass_matrix(model, d, q, m);
      const lwr4::JointVector qdd = m.ldlt().solve(tau + hand - g - 2.0 * qd);
      qd += h * qdd;
      q += h * qd;
    }
  }
};

}  // namespace phrisim

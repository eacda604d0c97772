// Seed 004 control law: the transformed error (13)-(14), the control force (17), psi* dot (12)
// against finite differences, the bounded response when a measurement puts psi* at or beyond 1,
// the redundant-arm form of Remark 3 on the LWR4+ model, the baselines (GC, DC), and a
// task-space closed loop (a free rigid body under the law) pushed away from the task.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <random>

#include "control/phri_baselines.hpp"
#include "control/virtual_constraint.hpp"
#include "models/lwr4.hpp"
#include "phri_test_util.hpp"
#include "trajectory/nearest_pose.hpp"
#include "trajectory/phri_tasks.hpp"

namespace {

using control::JointVector;
using math::Pose;
using math::Quat;
using math::Vec3;
using math::Vec6;
using phri_test::perturb;
using phri_test::random_vec;
namespace tp = trajectory::phri;
namespace lwr4 = models::lwr4;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

JointVector cutting_q0() {
  JointVector q;
  for (int i = 0; i < 7; ++i) q(i) = tp::kCuttingQ0Deg[static_cast<std::size_t>(i)] * kDeg;
  return q;
}

lwr4::Model cutting_model() {
  lwr4::Model m = lwr4::make_lwr4_model();
  m.tool.p = Vec3(0.0, 0.0, tp::kCuttingToolLength);
  return m;
}

TEST(VirtualConstraintLaw, TransformedErrorByHand) {
  // T = ln(1 / (1 - psi)): T(0) = 0, T(1/2) = ln 2, T(3/4) = ln 4; J_T = 1 / (1 - psi).
  EXPECT_EQ(control::transformed_error(0.0), 0.0);
  EXPECT_NEAR(control::transformed_error(0.5), std::log(2.0), 1e-15);
  EXPECT_NEAR(control::transformed_error(0.75), std::log(4.0), 1e-15);
  EXPECT_NEAR(control::transformed_error_gradient(0.5), 2.0, 1e-15);
  EXPECT_NEAR(control::transformed_error_gradient(0.75), 4.0, 1e-15);
  for (double psi = 0.01; psi < 0.99; psi += 0.07) {
    const double h = 1e-7;
    const double fd =
        (control::transformed_error(psi + h) - control::transformed_error(psi - h)) / (2.0 * h);
    EXPECT_NEAR(fd, control::transformed_error_gradient(psi), 1e-6 * fd);
    EXPECT_GT(control::transformed_error(psi + 0.01), control::transformed_error(psi));
  }
}

TEST(VirtualConstraintLaw, ControlForceByHand) {
  const control::VirtualConstraintParams p;  // k = 0.5, r_m = 0.01, theta_m = 5 deg, D = 1.1 I
  const tp::DeviationMetric metric(p.r_m, p.theta_m);
  // Position only: e_p = (5 mm, 0, 0): psi = (0.005 / 0.01)^2 = 0.25, T = ln(4/3),
  // J_T = 4/3, M6 e = 2 / 1e-4 * 0.005 = 100 -> u_x = -0.5 ln(4/3) (4/3) 100 = -19.1788 N.
  Vec6 e = Vec6::Zero();
  e(0) = 0.005;
  const control::ConstraintWrenchResult w =
      control::constraint_wrench(metric, 0.25, e, Vec6::Zero(), p);
  EXPECT_NEAR(w.total(0), -0.5 * std::log(4.0 / 3.0) * (4.0 / 3.0) * 100.0, 1e-12);
  EXPECT_NEAR(w.total(0), -19.1788, 1e-4);
  EXPECT_LT(w.total.tail<5>().norm(), 1e-15);
  EXPECT_FALSE(w.guarded);
  EXPECT_FALSE(w.saturated);
  // Orientation only: 2 deg about z: eps_e = (0, 0, sin 1 deg), psi = (1 - cos 1 deg) / m_o with
  // m_o = 1 - cos 2.5 deg = 9.5178e-4, psi = 0.160021, T = 0.174379, J_T = 1.190506;
  // torque_z = -k T J_T eps / (2 m_o) = -0.95167 N m.
  const double m_o = 1.0 - std::cos(2.5 * kDeg);
  const double psi_o = (1.0 - std::cos(1.0 * kDeg)) / m_o;
  e.setZero();
  e(5) = std::sin(1.0 * kDeg);
  const control::ConstraintWrenchResult wo =
      control::constraint_wrench(metric, psi_o, e, Vec6::Zero(), p);
  const double expect =
      -0.5 * std::log(1.0 / (1.0 - psi_o)) / (1.0 - psi_o) * std::sin(1.0 * kDeg) / (2.0 * m_o);
  EXPECT_NEAR(wo.total(5), expect, 1e-12);
  EXPECT_NEAR(wo.total(5), -0.95167, 1e-5);
  // Damping -D v.
  Vec6 v = Vec6::Zero();
  v(0) = 0.1;
  v(5) = 0.2;
  const control::ConstraintWrenchResult wd =
      control::constraint_wrench(metric, 0.0, Vec6::Zero(), v, p);
  EXPECT_NEAR(wd.total(0), -0.11, 1e-15);
  EXPECT_NEAR(wd.total(5), -0.22, 1e-15);
}

TEST(VirtualConstraintLaw, PsiAtOrBeyondOneGivesABoundedFlaggedWrench) {
  const control::VirtualConstraintParams p;
  const tp::DeviationMetric metric(p.r_m, p.theta_m);
  const double inf = std::numeric_limits<double>::infinity();
  const double psis[] = {0.999, 1.0, 1.0 + 1e-12, 1.5, 1e3, 1e300, inf, NAN};
  Vec6 e_small = Vec6::Zero();
  e_small(1) = 0.01;
  Vec6 e_huge = Vec6::Zero();
  e_huge << 3.0, -2.0, 1.0, 0.7, 0.0, -0.7;
  for (const double psi : psis) {
    for (const Vec6& e : {e_small, e_huge}) {
      const control::ConstraintWrenchResult w =
          control::constraint_wrench(metric, psi, e, Vec6::Constant(0.1), p);
      EXPECT_TRUE(w.total.allFinite()) << psi;
      EXPECT_TRUE(w.guarded) << psi;
      EXPECT_LE(w.restoring.head<3>().norm(), p.max_force + 1e-9);
      EXPECT_LE(w.restoring.tail<3>().norm(), p.max_torque + 1e-9);
      EXPECT_NEAR(w.epsilon, std::log(1000.0), 1e-9);  // T(0.999)
      // Still pointing back towards the nearest pose.
      EXPECT_LT(w.restoring.head<3>().dot(e.head<3>()), 0.0);
    }
  }
  // Just below the guard: not flagged; continuous with the guarded value.
  const control::ConstraintWrenchResult below =
      control::constraint_wrench(metric, 0.999 - 1e-12, e_small, Vec6::Zero(), p);
  const control::ConstraintWrenchResult at =
      control::constraint_wrench(metric, 0.999, e_small, Vec6::Zero(), p);
  EXPECT_FALSE(below.guarded);
  EXPECT_LT((below.total - at.total).norm(), 1e-6 * at.total.norm());
  // Non-finite error vector: no restoring wrench at all.
  const control::ConstraintWrenchResult nan_e =
      control::constraint_wrench(metric, 0.5, Vec6::Constant(NAN), Vec6::Zero(), p);
  EXPECT_TRUE(nan_e.guarded);
  EXPECT_EQ(nan_e.total, Vec6::Zero());
}

/// psi* dot along a moving pose vs eq. (12): v^T M6 e* - zeta, zeta = (x - x_d*)^T M7
/// dx_d/dsigma sigma* dot (M6, M7 by hand from the seed: diag(2/m_p I3, 1/(2 m_o) I3) and
/// diag(2/m_p I3, 1/m_o I4)).
void check_eq12(const tp::Task& task, const tp::DeviationMetric& metric, double alpha,
                std::mt19937& rng, int trials) {
  tp::NearestPoseSettings tight;
  tight.max_iterations = 200;
  tp::TaskPoint scratch;
  const tp::TaskParams window = tp::uniform_window(task, alpha);
  for (int n = 0; n < trials; ++n) {
    tp::TaskParams s_true = tp::TaskParams::Zero();
    for (int i = 0; i < task.dimension(); ++i) {
      const double lo = task.lower()(i);
      const double hi = task.upper()(i);
      s_true(i) =
          std::uniform_real_distribution<double>(lo + 0.2 * (hi - lo), hi - 0.2 * (hi - lo))(rng);
    }
    const Pose x0 = perturb(task.pose(s_true), random_vec(rng, 0.4 * metric.r_m()),
                            random_vec(rng, 0.3 * metric.theta_m()));
    const Vec3 vlin = random_vec(rng, 0.2);
    const Vec3 w = random_vec(rng, 0.5);
    const auto pose_at = [&](double t) {
      Pose x;
      x.p = x0.p + vlin * t;
      x.q = math::quat_multiply(phri_test::rotvec_quat(w * t), x0.q);
      return x;
    };
    const tp::NearestPoseResult r0 =
        tp::nearest_pose(task, metric, x0, s_true, window, tight, scratch);
    const tp::TaskPoint pt = scratch;
    const double h = 1e-6;
    const tp::NearestPoseResult rp =
        tp::nearest_pose(task, metric, pose_at(h), r0.sigma, window, tight, scratch);
    const tp::NearestPoseResult rm =
        tp::nearest_pose(task, metric, pose_at(-h), r0.sigma, window, tight, scratch);
    const double fd = (rp.psi - rm.psi) / (2.0 * h);
    const tp::TaskParams sigma_dot = (rp.sigma - rm.sigma) / (2.0 * h);

    Pose xa = x0;
    xa.q = r0.q_aligned;
    const Vec3 ep = xa.p - pt.pose.p;
    const Vec3 eps = math::quat_error(xa.q, pt.pose.q).tail<3>();
    const double v_m6_e = vlin.dot(ep) * 2.0 / metric.m_p() + w.dot(eps) / (2.0 * metric.m_o());
    math::Vec7 m7dx;
    m7dx.head<3>() = 2.0 / metric.m_p() * ep;
    m7dx.tail<4>() = (xa.q - pt.pose.q) / metric.m_o();
    const double zeta = m7dx.dot(pt.d_sigma * sigma_dot);
    EXPECT_NEAR(fd, v_m6_e - zeta, 1e-5 * (1.0 + std::fabs(fd)));
    EXPECT_GE(zeta, -1e-5 * (1.0 + std::fabs(fd)));
    // The library's M6 e* gives the same first term.
    Vec6 v6;
    v6 << vlin, w;
    EXPECT_NEAR(v6.dot(control::weighted_pose_error(metric, control::pose_error(xa, pt.pose))),
                v_m6_e, 1e-9 * (1.0 + std::fabs(v_m6_e)));

    // With sigma held, d/dt psi(x(t), sigma) = v^T M6 e(x, sigma) exactly (the core of (12)).
    const auto psi_fixed = [&](double t) {
      Pose x = pose_at(t);
      x.q = math::quat_align(x.q, pt.pose.q);
      return metric.psi(x, pt.pose);
    };
    const double fd_fixed = (psi_fixed(h) - psi_fixed(-h)) / (2.0 * h);
    EXPECT_NEAR(fd_fixed, v_m6_e, 1e-5 * (1.0 + std::fabs(fd_fixed)));
  }
}

TEST(VirtualConstraintLaw, PsiStarRateMatchesEq12) {
  std::mt19937 rng(51);
  const tp::CuttingArcTask cut;  // LM
  check_eq12(cut, tp::DeviationMetric(0.01, 5.0 * kDeg), 0.05, rng, 100);
  const tp::FoldingPlaneTask plane;  // closed form
  check_eq12(plane, tp::DeviationMetric(0.005, 3.0 * kDeg), 0.025, rng, 100);
  tp::FoldingArcTask arc;  // LM, coupled
  arc.set_start(
      perturb(plane.pose(tp::TaskParams::Zero()), Vec3(0.0, 0.02, -0.12), Vec3(0.0, 0.0, 0.3)));
  check_eq12(arc, tp::DeviationMetric(0.005, 3.0 * kDeg), 0.025, rng, 100);
}

TEST(VirtualConstraintController, StartsOnTheCuttingTaskAtTheSeedsInitialPose) {
  const lwr4::Model m = cutting_model();
  control::VirtualConstraintController c(m, control::VirtualConstraintParams{});
  const tp::CuttingArcTask cut;
  c.set_task(&cut, tp::TaskParams::Zero());
  const control::PhriCommand& cmd = c.step(cutting_q0(), JointVector::Zero());
  // x0 is x_d(0) to the seed's 4 printed digits (0.1 mm): psi* ~ (1e-4 / 1e-2)^2 = 1e-4.
  EXPECT_LT(cmd.psi, 1e-3);
  EXPECT_LT(cmd.pos_error_m, 2e-4);
  EXPECT_EQ(cmd.flags, control::kPhriOk);
  // At rest on the task the command is the gravity torque (plus a negligible restoring part).
  lwr4::Data d;
  const JointVector g = lwr4::gravity_torque(m, d, cutting_q0());
  EXPECT_LT((cmd.tau - g).norm(), 1e-2);
  EXPECT_LT((cmd.tau_gravity - g).norm(), 1e-12);
}

TEST(VirtualConstraintController, RemarkThreeJointTorqueAndRestoringDirection) {
  const lwr4::Model m = cutting_model();
  control::VirtualConstraintParams p;
  p.d_q = JointVector::Constant(0.3);
  control::VirtualConstraintController c(m, p);
  const tp::CuttingArcTask cut;
  c.set_task(&cut, tp::TaskParams::Zero());
  JointVector q = cutting_q0();
  q(1) += 0.004;
  q(3) -= 0.006;
  JointVector qd = JointVector::Zero();
  qd(0) = 0.05;
  qd(5) = -0.1;
  const control::PhriCommand cmd = c.step(q, qd);
  EXPECT_GT(cmd.psi, 0.05);
  EXPECT_LT(cmd.psi, 0.99);
  // tau = g + J^T u_T - D_q qdot with u_T = restoring - D v (Remark 3).
  lwr4::Data d;
  lwr4::Jacobian jac;
  const JointVector g = lwr4::gravity_torque(m, d, q);
  lwr4::tool_jacobian(d, jac);
  EXPECT_LT((cmd.v - jac * qd).norm(), 1e-12);
  EXPECT_LT((cmd.tau - (g + jac.transpose() * cmd.u_task - 0.3 * qd)).norm(), 1e-9);
  const Vec6 restoring = cmd.u_task + p.d.cwiseProduct(cmd.v);
  const Vec3 back = cmd.x_desired.p - cmd.x.p;
  EXPECT_GT(restoring.head<3>().dot(back), 0.0);  // pulls towards the nearest desired pose
  EXPECT_NEAR(cmd.storage, 0.5 * p.k * cmd.epsilon * cmd.epsilon, 1e-15);
  EXPECT_NEAR(cmd.epsilon, std::log(1.0 / (1.0 - cmd.psi)), 1e-12);
}

TEST(VirtualConstraintController, MeasurementBeyondTheBoundIsBoundedCountedAndFlagged) {
  const lwr4::Model m = cutting_model();
  const control::VirtualConstraintParams p;
  control::VirtualConstraintController c(m, p);
  const tp::CuttingArcTask cut;
  c.set_task(&cut, tp::TaskParams::Zero());
  c.step(cutting_q0(), JointVector::Zero());
  // A glitch: joint 2 reads 3 degrees off (tool ~ 4 cm away: psi* ~ 16).
  JointVector q = cutting_q0();
  q(1) += 3.0 * kDeg;
  const control::PhriCommand bad = c.step(q, JointVector::Zero());
  EXPECT_GT(bad.psi, 1.0);
  EXPECT_TRUE(bad.flags & control::kPhriPsiGuard);
  EXPECT_TRUE(bad.flags & control::kPhriWrenchSaturated);
  EXPECT_TRUE(bad.tau.allFinite());
  EXPECT_LE(bad.u_task.head<3>().norm(), p.max_force + 1e-9);
  EXPECT_EQ(c.counters().psi_guard, 1U);
  EXPECT_EQ(c.counters().wrench_saturated, 1U);
  EXPECT_GT(c.counters().psi_max, 1.0);
  // The torque is bounded by |J^T| times the wrench limits.
  lwr4::Data d;
  lwr4::Jacobian jac;
  const JointVector g = lwr4::gravity_torque(m, d, q);
  lwr4::tool_jacobian(d, jac);
  EXPECT_LE((bad.tau - g).norm(), jac.norm() * (p.max_force + p.max_torque) + 1e-9);
  // Back on the task: the flag clears, the counters keep the event.
  const control::PhriCommand good = c.step(cutting_q0(), JointVector::Zero());
  EXPECT_EQ(good.flags & control::kPhriPsiGuard, 0);
  EXPECT_EQ(c.counters().psi_guard, 1U);
  EXPECT_EQ(c.counters().steps, 3U);
}

TEST(VirtualConstraintController, NonFiniteMeasurements) {
  const lwr4::Model m = cutting_model();
  control::VirtualConstraintController c(m, control::VirtualConstraintParams{});
  const tp::CuttingArcTask cut;
  c.set_task(&cut, tp::TaskParams::Zero());
  const JointVector q0 = cutting_q0();
  const JointVector tau_rest = c.step(q0, JointVector::Zero()).tau;
  const JointVector g = c.command().tau_gravity;
  JointVector q_nan = q0;
  q_nan(2) = NAN;
  const control::PhriCommand a = c.step(q_nan, JointVector::Zero());
  EXPECT_TRUE(a.flags & control::kPhriInvalidInput);
  EXPECT_EQ(a.tau, g);  // the last gravity torque held
  JointVector qd_nan = JointVector::Zero();
  qd_nan(4) = std::numeric_limits<double>::infinity();
  const control::PhriCommand b = c.step(q0, qd_nan);
  EXPECT_TRUE(b.flags & control::kPhriInvalidInput);
  EXPECT_LT((b.tau - tau_rest).norm(), 1e-12);  // qdot taken as zero
  EXPECT_EQ(c.counters().invalid_input, 2U);
}

TEST(VirtualConstraintController, NoTaskIsGravityAndDamping) {
  const lwr4::Model m = cutting_model();
  const control::VirtualConstraintParams p;
  control::VirtualConstraintController c(m, p);
  JointVector qd = JointVector::Zero();
  qd(2) = 0.2;
  const control::PhriCommand cmd = c.step(cutting_q0(), qd);
  EXPECT_TRUE(cmd.flags & control::kPhriNoTask);
  lwr4::Data d;
  lwr4::Jacobian jac;
  const JointVector g = lwr4::gravity_torque(m, d, cutting_q0());
  lwr4::tool_jacobian(d, jac);
  EXPECT_LT((cmd.tau - (g - jac.transpose() * (1.1 * (jac * qd)))).norm(), 1e-12);
}

TEST(VirtualConstraintController, FoldingPhaseSwitchRestartsAtTheCurrentPose) {
  lwr4::Model m = lwr4::make_lwr4_model();
  const auto& o = tp::kFoldingToolOffset;
  m.tool.p = Vec3(o[0], o[1], o[2]);
  control::VirtualConstraintParams p;
  p.r_m = 0.005;
  p.theta_m = 3.0 * kDeg;
  p.alpha = 0.025;
  control::VirtualConstraintController c(m, p);
  tp::FoldingTask fold;
  c.set_task(&fold.active(), tp::TaskParams::Zero());
  JointVector q;
  for (int i = 0; i < 7; ++i) q(i) = tp::kFoldingQ0Deg[static_cast<std::size_t>(i)] * kDeg;
  const control::PhriCommand c1 = c.step(q, JointVector::Zero());
  EXPECT_TRUE(c1.nearest_analytic);
  EXPECT_LT(c1.psi, 0.02);
  // Move along the plane a little, then switch: phase 2 starts where the tool is.
  q(1) += 0.01;
  q(3) -= 0.02;
  const control::PhriCommand c2 = c.step(q, JointVector::Zero());
  const tp::TaskParams s0 = fold.switch_to_rotation(c2.x);
  c.set_task(&fold.active(), s0);
  const control::PhriCommand c3 = c.step(q, JointVector::Zero());
  EXPECT_FALSE(c3.nearest_analytic);
  EXPECT_LT(c3.psi, 1e-12);
  EXPECT_EQ(c3.flags & control::kPhriNearestNotConverged, 0);
}

TEST(DissipativeConstraint, SeedParameterValues) {
  const control::DissipativeConstraintParams p;
  EXPECT_EQ(p.sigma0(0), 4000.0);
  EXPECT_EQ(p.sigma0(3), 3.2);
  EXPECT_EQ(p.sigma1.norm(), 0.0);
  EXPECT_EQ(p.sigma2(2), 7.0);
  EXPECT_EQ(p.sigma2(5), 0.006);
  EXPECT_EQ(p.f_c, 30.0);
  EXPECT_EQ(p.tau_c, 1.6);
  EXPECT_EQ(p.theta, 0.52);
}

TEST(DissipativeConstraint, NeverInjectsEnergy) {
  const control::DissipativeConstraintParams p;
  std::mt19937 rng(52);
  int braking = 0;
  int redirecting = 0;
  for (int n = 0; n < 5000; ++n) {
    Vec6 e;
    e << random_vec(rng, 0.03), random_vec(rng, 0.3);
    Vec6 v;
    v << random_vec(rng, 0.3), random_vec(rng, 1.0);
    const control::DissipativeWrenchResult w = control::dissipative_wrench(p, e, v);
    EXPECT_LE(v.dot(w.total), 1e-12);
    EXPECT_LE(v.dot(w.applied), 1e-12);
    EXPECT_LE(w.fixture.head<3>().norm(), p.f_c + 1e-12);
    EXPECT_LE(w.fixture.tail<3>().norm(), p.tau_c + 1e-12);
    if (v.head<3>().dot(w.applied.head<3>()) < -1e-9) ++braking;
    if (w.applied.head<3>().norm() > 1e-9 &&
        std::fabs(v.head<3>().dot(w.applied.head<3>())) < 1e-12) {
      ++redirecting;
    }
  }
  EXPECT_GT(braking, 100);
  EXPECT_GT(redirecting, 100);
  // At rest: nothing but (zero) damping.
  Vec6 e = Vec6::Zero();
  e(0) = 0.01;
  EXPECT_EQ(control::dissipative_wrench(p, e, Vec6::Zero()).total, Vec6::Zero());
  // Moving straight away from the path at 0.1 m/s with 5 mm error: F_k = -4000 * 0.005 = -20 N
  // along x, all of it opposes the motion; plus -7 * 0.1 = -0.7 N damping.
  e(0) = 0.005;
  Vec6 v = Vec6::Zero();
  v(0) = 0.1;
  EXPECT_NEAR(control::dissipative_wrench(p, e, v).total(0), -20.7, 1e-12);
  // Moving straight towards it: no fixture force, damping only.
  v(0) = -0.1;
  EXPECT_NEAR(control::dissipative_wrench(p, e, v).total(0), 0.7, 1e-12);
  // Moving along the path (orthogonal to the error): redirected with the full 20 N.
  v(0) = 0.0;
  v(1) = 0.1;
  const control::DissipativeWrenchResult w = control::dissipative_wrench(p, e, v);
  EXPECT_NEAR(w.total(0), -20.0, 1e-12);
  EXPECT_NEAR(w.total(1), -0.7, 1e-12);
}

TEST(DissipativeConstraint, ControllerUsesTheNearestPose) {
  const lwr4::Model m = cutting_model();
  control::DissipativeConstraintController c(m, control::DissipativeConstraintParams{});
  const tp::CuttingArcTask cut;
  c.set_task(&cut, tp::TaskParams::Zero());
  JointVector q = cutting_q0();
  q(1) += 0.004;
  const control::PhriCommand at_rest = c.step(q, JointVector::Zero());
  lwr4::Data d;
  lwr4::Jacobian jac;
  const JointVector g = lwr4::gravity_torque(m, d, q);
  lwr4::tool_jacobian(d, jac);
  EXPECT_GT(at_rest.pos_error_m, 1e-3);
  EXPECT_LT((at_rest.tau - g).norm(), 1e-12);  // no force at rest, whatever the error
  JointVector qd = JointVector::Zero();
  qd(1) = 0.1;
  const control::PhriCommand moving = c.step(q, qd);
  EXPECT_LE(moving.v.dot(moving.u_task), 1e-12);
  EXPECT_LT((moving.tau - (g + jac.transpose() * moving.u_task)).norm(), 1e-9);
}

TEST(GravityCompensation, OnlyGravityAndTheLog) {
  const lwr4::Model m = cutting_model();
  control::GravityCompensationParams p;
  p.r_m = 0.01;
  p.theta_m = 5.0 * kDeg;
  p.alpha = 0.05;
  control::GravityCompensationController c(m, p);
  const control::PhriCommand& a = c.step(JointVector::Zero(), JointVector::Constant(0.3));
  EXPECT_LT(a.tau.norm(), 1e-12);  // straight up: no gravity torque (hand check in the model test)
  EXPECT_TRUE(a.flags & control::kPhriNoTask);
  const tp::CuttingArcTask cut;
  c.set_task(&cut, tp::TaskParams::Zero());
  JointVector q = cutting_q0();
  q(1) += 0.004;
  const control::PhriCommand& b = c.step(q, JointVector::Constant(0.3));
  lwr4::Data d;
  EXPECT_LT((b.tau - lwr4::gravity_torque(m, d, q)).norm(), 1e-12);
  EXPECT_GT(b.psi, 0.01);
  EXPECT_EQ(b.u_task, Vec6::Zero());
}

/// A free rigid body (mass 3 kg, spherical inertia 0.05 kg m^2) carrying the tool frame, under
/// the law (17) and a "human" wrench stepped on at t = 0 that pushes away from the cutting arc
/// (along the sphere's radius and about the arc's axis) for push_s seconds. The law runs every
/// `law_period` (its wrench held in between), the body is integrated at 10 kHz (semi-implicit
/// Euler) with its own viscous damping b (joint friction and the hand, seen at the tool).
/// Records psi*, the guard / saturation events and the storage balance
/// V(t) - V(0) - int (F^T v - v^T (D + b) v) dt with V = 1/2 v^T M v + 1/2 k eps^2 (eq. (22)-(23):
/// zero in continuous time, since zeta = 0 at an interior optimum).
struct PushResult {
  double psi_max = 0.0;
  double psi_end = 0.0;
  double balance_max = 0.0;
  double work_in = 0.0;  ///< int max(F^T v, 0) dt, the energy the push put in
  int guard_steps = 0;
  int saturated_steps = 0;
  bool finite = true;
  std::uint16_t last_flags = 0;
};

struct PushSetup {
  double force = 0.0;    ///< [N]
  double torque = 0.0;   ///< [N m]
  double push_s = 1.0;   ///< push duration [s]
  double seconds = 1.0;  ///< run length [s]
  int law_substeps = 1;  ///< law period in 0.1 ms integration steps (10 = 1 kHz)
  double b_lin = 0.0;    ///< body damping [N s/m]
  double b_ang = 0.0;    ///< body damping [N m s/rad]
  double max_force = control::VirtualConstraintParams{}.max_force;
  double max_torque = control::VirtualConstraintParams{}.max_torque;
  double wall_gain = 0.0;  ///< sampled-wall damping gain (0: the seed's law)
};

PushResult push_rigid_body(const PushSetup& su) {
  control::VirtualConstraintParams p;
  p.max_force = su.max_force;
  p.max_torque = su.max_torque;
  const tp::DeviationMetric metric(p.r_m, p.theta_m);
  const tp::CuttingArcTask cut;
  control::NearestPoseTracker tracker;
  tracker.set_task(&cut, tp::TaskParams::Zero());
  const double mass = 3.0;
  const double inertia = 0.05;
  const double dt = 1e-4;
  Vec6 damping;
  damping << p.d.head<3>().array() + su.b_lin, p.d.tail<3>().array() + su.b_ang;
  Pose x = cut.pose(tp::TaskParams::Zero());
  Vec6 v = Vec6::Zero();
  const Vec3 out = (x.p - Vec3(0.0, 0.5585, -0.0869)).normalized();
  Vec6 push;
  push << su.force * out, su.torque * cut.axis();
  PushResult r;
  double v0 = 0.0;
  double work = 0.0;
  Vec6 restoring = Vec6::Zero();
  const int steps = static_cast<int>(su.seconds / dt);
  for (int k = 0; k < steps; ++k) {
    if (k % su.law_substeps == 0) {
      const tp::NearestPoseResult& res = tracker.update(x, metric, p.alpha, p.nearest);
      Pose xa = x;
      xa.q = res.q_aligned;
      const Vec6 e = control::pose_error(xa, tracker.point().pose);
      const control::ConstraintWrenchResult w =
          control::constraint_wrench(metric, res.psi, e, v, p);
      restoring = w.restoring;
      if (su.wall_gain > 0.0) {
        // The body's inverse inertia: A_pp = I3 / m, A_oo = I3 / I.
        restoring += control::sampled_wall_damping(
            control::restoring_stiffness(metric, res.psi, e, p), v, su.wall_gain,
            1e-4 * su.law_substeps, math::Mat3::Identity() / mass,
            math::Mat3::Identity() / inertia);
      }
      r.guard_steps += w.guarded ? 1 : 0;
      r.saturated_steps += w.saturated ? 1 : 0;
      r.last_flags = static_cast<std::uint16_t>((w.guarded ? control::kPhriPsiGuard : 0) |
                                                (w.saturated ? control::kPhriWrenchSaturated : 0));
      r.psi_max = std::max(r.psi_max, res.psi);
      r.psi_end = res.psi;
      r.finite = r.finite && w.total.allFinite() && x.p.allFinite();
      const double storage = 0.5 * mass * v.head<3>().squaredNorm() +
                             0.5 * inertia * v.tail<3>().squaredNorm() +
                             0.5 * p.k * w.epsilon * w.epsilon;
      if (k == 0) v0 = storage;
      r.balance_max = std::max(r.balance_max, storage - v0 - work);
    }
    const Vec6 f = (k * dt < su.push_s) ? push : Vec6::Zero();
    const Vec6 total = restoring - damping.cwiseProduct(v) + f;
    v.head<3>() += dt * total.head<3>() / mass;
    v.tail<3>() += dt * total.tail<3>() / inertia;
    work += dt * (f.dot(v) - v.dot(damping.cwiseProduct(v)));
    r.work_in += dt * std::max(f.dot(v), 0.0);
    x.p += dt * v.head<3>();
    x.q = math::quat_normalized(math::quat_multiply(phri_test::rotvec_quat(dt * v.tail<3>()), x.q));
  }
  return r;
}

TEST(VirtualConstraintClosedLoop, FineSamplingPushedAwayPsiStaysBelowOne) {
  // Theorem 1 in its own setting - fine sampling (law at 10 kHz), no wrench limits, the seed's
  // D only: step pushes of up to 150 N / 7.5 N m keep psi* below 1 with no guard action, and
  // the storage balance (23) holds to the integration error.
  for (const double force : {30.0, 100.0, 150.0}) {
    PushSetup su;
    su.force = force;
    su.torque = 0.05 * force;
    su.seconds = 0.25;
    su.max_force = 1e12;
    su.max_torque = 1e12;
    const PushResult r = push_rigid_body(su);
    std::printf(
        "10 kHz, push %5.0f N, %5.2f N m: psi* max %.3f, balance max %.2e J (push work "
        "%.2e J)\n",
        force, su.torque, r.psi_max, r.balance_max, r.work_in);
    EXPECT_LT(r.psi_max, 1.0);
    EXPECT_EQ(r.guard_steps, 0);
    EXPECT_EQ(r.saturated_steps, 0);
    EXPECT_TRUE(r.finite);
    EXPECT_LE(r.balance_max, 0.01 * r.work_in);
  }
}

TEST(VirtualConstraintClosedLoop, OneKilohertzWithFrictionPushedAwayPsiStaysBelowOne) {
  // At 1 kHz the sampled law is a stiff virtual wall near psi* = 1 and needs damping in the
  // loop (Colgate's b > K T / 2): with joint-friction-like damping at the tool of 30 N s/m and
  // 0.5 N m s/rad, step pushes of up to 100 N / 5 N m keep psi* below 1.
  for (const double force : {30.0, 60.0, 100.0}) {
    PushSetup su;
    su.force = force;
    su.torque = 0.05 * force;
    su.law_substeps = 10;
    su.b_lin = 30.0;
    su.b_ang = 0.5;
    const PushResult r = push_rigid_body(su);
    std::printf(
        "1 kHz, b 30 N s/m, push %5.0f N, %5.2f N m: psi* max %.3f, balance max %.2e J "
        "(push work %.2e J)\n",
        force, su.torque, r.psi_max, r.balance_max, r.work_in);
    EXPECT_LT(r.psi_max, 1.0);
    EXPECT_EQ(r.guard_steps, 0);
    EXPECT_TRUE(r.finite);
  }
}

TEST(VirtualConstraintClosedLoop, PushBeyondWhatTheLawCanHoldStaysBoundedAndFlagged) {
  // The seed's law at 1 kHz, 400 N / 20 N m for 0.3 s: psi* passes 1; the guarded response
  // keeps every command finite and within the limits and flags it. (After the push the body may
  // keep bouncing between the sampled walls: the sampled law alone does not dissipate that
  // energy - see the next test for the damping that does.)
  PushSetup su;
  su.force = 400.0;
  su.torque = 20.0;
  su.push_s = 0.3;
  su.seconds = 1.5;
  su.law_substeps = 10;
  su.b_lin = 30.0;
  su.b_ang = 0.5;
  const PushResult r = push_rigid_body(su);
  std::printf(
      "1 kHz, push 400 N, 20 N m for 0.3 s: psi* max %.3f, guard steps %d, saturated "
      "steps %d, psi* at the end %.2e\n",
      r.psi_max, r.guard_steps, r.saturated_steps, r.psi_end);
  EXPECT_GT(r.psi_max, 1.0);
  EXPECT_GT(r.guard_steps, 0);
  EXPECT_GT(r.saturated_steps, 0);
  EXPECT_TRUE(r.finite);
}

TEST(VirtualConstraintClosedLoop, SampledWallDampingKeepsPsiInsideAtOneKilohertz) {
  // Law at 1 kHz, no friction in the body: the seed's law alone lets a 150 N / 7.5 N m step push
  // through the bound (the sampled wall injects energy); with the sampled-wall damping at the
  // classic level (gain 1) psi* stays below 1 for 150 N and for 250 N / 12.5 N m.
  PushSetup su;
  su.force = 150.0;
  su.torque = 7.5;
  su.seconds = 1.0;
  su.law_substeps = 10;
  const PushResult plain = push_rigid_body(su);
  su.wall_gain = 1.0;
  const PushResult damped = push_rigid_body(su);
  su.force = 250.0;
  su.torque = 12.5;
  const PushResult hard = push_rigid_body(su);
  std::printf(
      "1 kHz, no friction: 150 N psi* max %.3g (seed's law), %.3f (wall damping); 250 N "
      "with wall damping psi* max %.3f\n",
      plain.psi_max, damped.psi_max, hard.psi_max);
  EXPECT_GT(plain.psi_max, 1.0);
  EXPECT_LT(damped.psi_max, 1.0);
  EXPECT_EQ(damped.guard_steps, 0);
  EXPECT_LT(hard.psi_max, 1.0);
  EXPECT_EQ(hard.guard_steps, 0);
  EXPECT_TRUE(hard.finite);
}

TEST(VirtualConstraintLaw, RestoringStiffnessMatchesFiniteDifferences) {
  // K = -d(restoring)/dx with x_d held: position block exactly, orientation block up to the
  // skew part of d eps_e / d phi (1/2 S(eps_e)), small for small errors.
  const control::VirtualConstraintParams p;
  const tp::DeviationMetric metric(p.r_m, p.theta_m);
  std::mt19937 rng(53);
  const tp::CuttingArcTask cut;
  const Pose xd = cut.pose(tp::TaskParams::Zero());
  for (int n = 0; n < 50; ++n) {
    const Pose x = perturb(xd, random_vec(rng, 0.004), random_vec(rng, 0.02));
    const auto restoring = [&](const Pose& y) {
      Pose ya = y;
      ya.q = math::quat_align(y.q, xd.q);
      const Vec6 e = control::pose_error(ya, xd);
      return control::constraint_wrench(metric, metric.psi(ya, xd), e, Vec6::Zero(), p).restoring;
    };
    Pose xa = x;
    xa.q = math::quat_align(x.q, xd.q);
    const Eigen::Matrix<double, 6, 6> k =
        control::restoring_stiffness(metric, metric.psi(xa, xd), control::pose_error(xa, xd), p);
    const double h = 1e-7;
    Eigen::Matrix<double, 6, 6> fd;
    for (int c = 0; c < 6; ++c) {
      Vec3 dp = Vec3::Zero();
      Vec3 dphi = Vec3::Zero();
      if (c < 3) dp(c) = h;
      if (c >= 3) dphi(c - 3) = h;
      fd.col(c) =
          -(restoring(perturb(x, dp, dphi)) - restoring(perturb(x, -dp, -dphi))) / (2.0 * h);
    }
    EXPECT_LT((fd.leftCols<3>() - k.leftCols<3>()).norm(), 1e-5 * k.norm());
    const Eigen::Matrix<double, 3, 3> fd_oo = fd.bottomRightCorner<3, 3>();
    const Eigen::Matrix<double, 3, 3> sym = 0.5 * (fd_oo + fd_oo.transpose());
    EXPECT_LT((sym - k.bottomRightCorner<3, 3>()).norm(), 1e-4 * k.norm());
    // Dissipative: the wall damping never does positive work, and respects its stability cap.
    const Vec6 v = (Vec6() << random_vec(rng, 0.5), random_vec(rng, 2.0)).finished();
    const math::Mat3 a_lin = math::Mat3::Identity() / 3.0;
    const math::Mat3 a_ang = math::Mat3::Identity() / 0.05;
    const Vec6 w = control::sampled_wall_damping(k, v, 1.0, 1e-3, a_lin, a_ang);
    EXPECT_LE(v.dot(w), 1e-12);
    EXPECT_EQ(control::sampled_wall_damping(k, v, 0.0, 1e-3, a_lin, a_ang), Vec6::Zero());
    // The cap: a damping step of 1 ms reduces the speed without reversing it along v.
    Vec6 v_lin = Vec6::Zero();
    v_lin.head<3>() = v.head<3>();
    const Vec6 wl = control::sampled_wall_damping(k, v_lin, 1.0, 1e-3, a_lin, a_ang);
    EXPECT_LE(1e-3 * wl.head<3>().norm() / 3.0, v_lin.head<3>().norm() * (1.0 + 1e-9));
  }
}

TEST(VirtualConstraintController, WallDampingOnlyAddsDissipation) {
  const lwr4::Model m = cutting_model();
  control::VirtualConstraintParams plain_p;
  control::VirtualConstraintParams wall_p;
  wall_p.wall_damping_gain = 1.0;
  control::VirtualConstraintController plain(m, plain_p);
  control::VirtualConstraintController wall(m, wall_p);
  const tp::CuttingArcTask cut;
  plain.set_task(&cut, tp::TaskParams::Zero());
  wall.set_task(&cut, tp::TaskParams::Zero());
  JointVector q = cutting_q0();
  q(1) += 0.005;
  q(3) -= 0.007;
  JointVector qd = JointVector::Zero();
  qd(1) = 0.2;
  qd(3) = -0.1;
  const control::PhriCommand a = plain.step(q, qd);
  const control::PhriCommand b = wall.step(q, qd);
  EXPECT_GT(a.psi, 0.3);
  EXPECT_NEAR(a.psi, b.psi, 1e-15);
  EXPECT_TRUE(b.tau.allFinite());
  const Vec6 extra = b.u_task - a.u_task;
  EXPECT_GT(extra.norm(), 0.0);
  EXPECT_LT(b.v.dot(extra), 0.0);
  // ... and it reaches the joints: tau_wall - tau_plain = J^T (the extra wrench), with the
  // model's own Jacobian, so the extra joint power is negative too.
  lwr4::Data data;
  lwr4::forward_kinematics(m, data, q);
  lwr4::Jacobian jac;
  lwr4::tool_jacobian(data, jac);
  const JointVector dtau = b.tau - a.tau;
  EXPECT_LT((dtau - jac.transpose() * extra).norm(), 1e-9 * (1.0 + dtau.norm()));
  EXPECT_GT(dtau.norm(), 0.0);
  EXPECT_LT(qd.dot(dtau), 0.0);
}

namespace {
/// A clock that advances 250 ns every time it is read.
class StepClock final : public control::PhriClock {
 public:
  std::int64_t now_ns() override { return t_ += 250; }

 private:
  std::int64_t t_ = 0;
};
}  // namespace

TEST(VirtualConstraintController, NearestPoseSearchIsTimedWithTheGivenClock) {
  const lwr4::Model m = cutting_model();
  control::VirtualConstraintController law(m, control::VirtualConstraintParams{});
  const tp::CuttingArcTask cut;
  law.set_task(&cut, tp::TaskParams::Zero());
  EXPECT_EQ(law.step(cutting_q0(), JointVector::Zero()).nearest_ns, 0);  // no clock: 0
  StepClock clock;
  law.set_clock(&clock);
  // Read once before and once after the search: exactly one clock step.
  EXPECT_EQ(law.step(cutting_q0(), JointVector::Zero()).nearest_ns, 250);
  control::GravityCompensationController gc(m, control::GravityCompensationParams{});
  gc.set_task(&cut, tp::TaskParams::Zero());
  gc.set_clock(&clock);
  EXPECT_EQ(gc.step(cutting_q0(), JointVector::Zero()).nearest_ns, 250);
}

}  // namespace

// The firmware's LWR4+ model: forward kinematics at hand-checked configurations and at the
// seed's experiment start poses, the Jacobian against finite differences of the kinematics,
// gravity against the derivative of the potential energy and by hand, the inertia matrix against
// the kinetic energy of the links, joint limits.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <initializer_list>
#include <random>

#include "models/lwr4.hpp"
#include "phri_test_util.hpp"
#include "trajectory/phri_tasks.hpp"

namespace {

using math::Quat;
using math::Vec3;
using models::lwr4::JointVector;
namespace lwr4 = models::lwr4;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

JointVector deg(std::initializer_list<double> v) {
  JointVector q;
  int i = 0;
  for (const double x : v) q(i++) = x * kDeg;
  return q;
}

JointVector random_q(std::mt19937& rng, const lwr4::Model& m) {
  JointVector q;
  for (int i = 0; i < 7; ++i) {
    q(i) = std::uniform_real_distribution<double>(m.q_min(i), m.q_max(i))(rng);
  }
  return q;
}

TEST(Lwr4Model, AllZerosIsStraightUp) {
  // d1 + d3 + d5 + d7 = 0.3105 + 0.4 + 0.39 + 0.078 = 1.1785 m above the base, axes aligned with
  // the base (R_07 = Rx(pi/2) Rx(-pi/2) Rx(-pi/2) Rx(pi/2) Rx(pi/2) Rx(-pi/2) = I).
  const lwr4::Model m = lwr4::make_lwr4_model();
  lwr4::Data d;
  lwr4::forward_kinematics(m, d, JointVector::Zero());
  const math::Pose x = lwr4::flange_pose(d);
  EXPECT_NEAR(x.p.x(), 0.0, 1e-15);
  EXPECT_NEAR(x.p.y(), 0.0, 1e-15);
  EXPECT_NEAR(x.p.z(), 1.1785, 1e-15);
  EXPECT_NEAR(x.q(0), 1.0, 1e-15);
  // Joint 2 and 4 at the heights 0.3105 and 0.7105, joint 6 at 1.1005.
  EXPECT_NEAR(d.o[1].z(), 0.3105, 1e-15);
  EXPECT_NEAR(d.o[3].z(), 0.7105, 1e-15);
  EXPECT_NEAR(d.o[5].z(), 1.1005, 1e-15);
}

TEST(Lwr4Model, HandCheckedBends) {
  const lwr4::Model m = lwr4::make_lwr4_model();
  lwr4::Data d;
  // q2 = 90 deg: joint 2 turns about z1 = -y (base), so the upper arm (0.4 + 0.39 + 0.078 =
  // 0.868 m from joint 2) tips over to -x: flange at (-0.868, 0, 0.3105).
  lwr4::forward_kinematics(m, d, deg({0, 90, 0, 0, 0, 0, 0}));
  EXPECT_LT((lwr4::flange_pose(d).p - Vec3(-0.868, 0.0, 0.3105)).norm(), 1e-14);
  // Then q1 = 90 deg turns it about the vertical: -x -> -y.
  lwr4::forward_kinematics(m, d, deg({90, 90, 0, 0, 0, 0, 0}));
  EXPECT_LT((lwr4::flange_pose(d).p - Vec3(0.0, -0.868, 0.3105)).norm(), 1e-14);
  // q4 = 90 deg: joint 4 (height 0.7105) turns about z3 = +y, the forearm (0.39 + 0.078 m)
  // goes to +x: flange at (0.468, 0, 0.7105).
  lwr4::forward_kinematics(m, d, deg({0, 0, 0, 90, 0, 0, 0}));
  EXPECT_LT((lwr4::flange_pose(d).p - Vec3(0.468, 0.0, 0.7105)).norm(), 1e-14);
  // q1, q3, q5, q7 about the vertical axis at q = 0 do not move the flange point.
  lwr4::forward_kinematics(m, d, deg({30, 0, -50, 0, 70, 0, 10}));
  EXPECT_LT((lwr4::flange_pose(d).p - Vec3(0.0, 0.0, 1.1785)).norm(), 1e-14);
  // ... and turn the flange about z by their sum (30 - 50 + 70 + 10 = 60 deg).
  const Quat q = lwr4::flange_pose(d).q;
  EXPECT_NEAR(q(0), std::cos(30.0 * kDeg), 1e-14);
  EXPECT_NEAR(q(3), std::sin(30.0 * kDeg), 1e-14);
}

TEST(Lwr4Model, ReproducesTheSeedsCuttingStartPose) {
  // Section VI-A: q0 = [90 -45 0 90 0 -45 -35] deg gives x0 = (0, 0.5586, 0.1131) m,
  // Q0 = (-0.0001, 0.8870, -0.4618, 0) at the tool edge; the tool is 0.1265 m along z7.
  lwr4::Model m = lwr4::make_lwr4_model();
  m.tool.p = Vec3(0.0, 0.0, trajectory::phri::kCuttingToolLength);
  lwr4::Data d;
  JointVector q;
  for (int i = 0; i < 7; ++i)
    q(i) = trajectory::phri::kCuttingQ0Deg[static_cast<std::size_t>(i)] * kDeg;
  lwr4::forward_kinematics(m, d, q);
  const math::Pose x = lwr4::tool_pose(d);
  EXPECT_LT((x.p - Vec3(0.0, 0.5586, 0.1131)).norm(), 2e-4);
  const Quat q0 = Quat(-0.0001, 0.8870, -0.4618, 0.0).normalized();
  EXPECT_GT(std::fabs(x.q.dot(q0)), 1.0 - 1e-7);
}

TEST(Lwr4Model, ReproducesTheSeedsFoldingStartPose) {
  // Section VI-B: x0 = (-0.294, 0.6308, 0.167) m, Q_d0 = (0.0607, 0.0073, 0.9846, 0.1631) with
  // q7 read as 52.52 deg and the tool point kFoldingToolOffset in the flange frame.
  lwr4::Model m = lwr4::make_lwr4_model();
  const auto& o = trajectory::phri::kFoldingToolOffset;
  m.tool.p = Vec3(o[0], o[1], o[2]);
  lwr4::Data d;
  JointVector q;
  for (int i = 0; i < 7; ++i)
    q(i) = trajectory::phri::kFoldingQ0Deg[static_cast<std::size_t>(i)] * kDeg;
  lwr4::forward_kinematics(m, d, q);
  const math::Pose x = lwr4::tool_pose(d);
  EXPECT_LT((x.p - Vec3(-0.294, 0.6308, 0.167)).norm(), 2e-4);
  const Quat qd0 = Quat(0.0607, 0.0073, 0.9846, 0.1631).normalized();
  EXPECT_GT(std::fabs(x.q.dot(qd0)), 1.0 - 1e-7);
}

TEST(Lwr4Model, JacobianMatchesFiniteDifferencesOfTheKinematics) {
  lwr4::Model m = lwr4::make_lwr4_model();
  m.tool.p = Vec3(0.03, -0.02, 0.12);
  m.tool.q = phri_test::rotvec_quat(Vec3(0.2, -0.4, 0.9));
  std::mt19937 rng(31);
  lwr4::Data d;
  lwr4::Jacobian jac;
  const double h = 1e-6;
  for (int n = 0; n < 50; ++n) {
    const JointVector q = random_q(rng, m);
    lwr4::forward_kinematics(m, d, q);
    lwr4::tool_jacobian(d, jac);
    for (int i = 0; i < 7; ++i) {
      JointVector qp = q;
      JointVector qm = q;
      qp(i) += h;
      qm(i) -= h;
      lwr4::forward_kinematics(m, d, qp);
      const math::Pose xp = lwr4::tool_pose(d);
      lwr4::forward_kinematics(m, d, qm);
      const math::Pose xm = lwr4::tool_pose(d);
      const Vec3 v = (xp.p - xm.p) / (2.0 * h);
      // World-frame angular velocity from Q(+h) * Q(-h)^-1 = Rot(omega 2h).
      Quat dq = math::quat_multiply(xp.q, math::quat_conjugate(xm.q));
      if (dq(0) < 0.0) dq = -dq;
      const Vec3 w = 2.0 * dq.tail<3>() / (2.0 * h);
      EXPECT_LT((v - jac.block<3, 1>(0, i)).norm(), 1e-8);
      EXPECT_LT((w - jac.block<3, 1>(3, i)).norm(), 1e-8);
    }
  }
}

TEST(Lwr4Model, GravityIsTheGradientOfThePotentialEnergy) {
  lwr4::Model m = lwr4::make_lwr4_model();
  m.payload_mass = 0.8;
  m.payload_com = Vec3(0.01, 0.0, 0.05);
  std::mt19937 rng(32);
  lwr4::Data d;
  const double h = 1e-6;
  for (int n = 0; n < 50; ++n) {
    const JointVector q = random_q(rng, m);
    const JointVector g = lwr4::gravity_torque(m, d, q);
    for (int i = 0; i < 7; ++i) {
      JointVector qp = q;
      JointVector qm = q;
      qp(i) += h;
      qm(i) -= h;
      const double fd =
          (lwr4::potential_energy(m, d, qp) - lwr4::potential_energy(m, d, qm)) / (2.0 * h);
      EXPECT_NEAR(g(i), fd, 1e-7);
    }
  }
}

TEST(Lwr4Model, GravityByHand) {
  const lwr4::Model m = lwr4::make_lwr4_model();
  lwr4::Data d;
  // Straight up: every centre of mass lies on the vertical axis -> no gravity torque.
  EXPECT_LT(lwr4::gravity_torque(m, d, JointVector::Zero()).norm(), 1e-12);
  // q2 = 90 deg, the arm horizontal along -x. Lever arms from joint 2 (metres along the arm):
  // link 2: 0.1, link 3: 0.4 - 0.1 = 0.3, link 4: 0.4 + 0.1 = 0.5, link 5: 0.79 - 0.09 = 0.70,
  // link 6: 0.79 + 0.01 = 0.80, link 7: 0.868 - 0.015 = 0.853.
  // sum m l = 4*0.1 + 3*0.3 + 2.7*0.5 + 1.7*0.7 + 1.8*0.8 + 0.3*0.853 = 5.5359 kg m;
  // turning q2 further lowers the arm, so tau2 = dU/dq2 = -9.81 * 5.5359 = -54.307 N m.
  // Joint 4 (axis +y): lever arms from joint 4: 0.1, 0.30, 0.40, 0.453 for links 4-7:
  // 2.7*0.1 + 1.7*0.3 + 1.8*0.4 + 0.3*0.453 = 1.6359 kg m, raising -> +16.048 N m.
  // Joint 6 (axis -y): 1.8*0.01 + 0.3*0.063 = 0.0369 kg m, lowering -> -0.362 N m.
  const JointVector g = lwr4::gravity_torque(m, d, deg({0, 90, 0, 0, 0, 0, 0}));
  EXPECT_NEAR(g(0), 0.0, 1e-12);
  EXPECT_NEAR(g(1), -9.81 * 5.5359, 1e-9);
  EXPECT_NEAR(g(2), 0.0, 1e-12);
  EXPECT_NEAR(g(3), 9.81 * 1.6359, 1e-9);
  EXPECT_NEAR(g(4), 0.0, 1e-12);
  EXPECT_NEAR(g(5), -9.81 * 0.0369, 1e-9);
  EXPECT_NEAR(g(6), 0.0, 1e-12);
}

TEST(Lwr4Model, MassMatrixGivesTheKineticEnergyOfTheLinks) {
  lwr4::Model m = lwr4::make_lwr4_model();
  m.payload_mass = 0.5;
  m.payload_com = Vec3(0.0, 0.02, 0.04);
  std::mt19937 rng(33);
  lwr4::Data d;
  lwr4::Data dp;
  lwr4::Data dm;
  lwr4::JointMatrix mm;
  const double h = 1e-6;
  for (int n = 0; n < 30; ++n) {
    const JointVector q = random_q(rng, m);
    JointVector qd;
    for (int i = 0; i < 7; ++i) qd(i) = std::uniform_real_distribution<double>(-1.0, 1.0)(rng);
    lwr4::mass_matrix(m, d, q, mm);
    EXPECT_LT((mm - mm.transpose()).norm(), 1e-12);
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<lwr4::JointMatrix>(mm).eigenvalues().minCoeff(), 0.0);
    // Kinetic energy from the links' motion, by finite differences of the link frames.
    lwr4::forward_kinematics(m, dp, q + h * qd);
    lwr4::forward_kinematics(m, dm, q - h * qd);
    lwr4::forward_kinematics(m, d, q);
    double t = 0.0;
    for (std::size_t k = 0; k < 7; ++k) {
      const auto& li = m.links[k];
      const Vec3 cp = dp.o[k + 1] + dp.r[k + 1] * li.com;
      const Vec3 cm = dm.o[k + 1] + dm.r[k + 1] * li.com;
      const Vec3 vc = (cp - cm) / (2.0 * h);
      const math::Mat3 rd = (dp.r[k + 1] - dm.r[k + 1]) / (2.0 * h);
      const math::Mat3 s = rd * d.r[k + 1].transpose();  // S(omega)
      const Vec3 w(s(2, 1), s(0, 2), s(1, 0));
      const math::Mat3 iw = d.r[k + 1] * li.inertia * d.r[k + 1].transpose();
      t += 0.5 * li.mass * vc.squaredNorm() + 0.5 * w.dot(iw * w);
    }
    const Vec3 cp = dp.o[7] + dp.r[7] * m.payload_com;
    const Vec3 cm = dm.o[7] + dm.r[7] * m.payload_com;
    t += 0.5 * m.payload_mass * ((cp - cm) / (2.0 * h)).squaredNorm();
    EXPECT_NEAR(0.5 * qd.dot(mm * qd), t, 1e-7 * (1.0 + t));
  }
}

TEST(Lwr4Model, RotorInertiaAddsToTheDiagonalOnly) {
  lwr4::Model plain = lwr4::make_lwr4_model();
  lwr4::Model rotors = plain;
  rotors.rotor_inertia << 0.3, 0.3, 0.2, 0.2, 0.1, 0.1, 0.06;
  lwr4::Data d;
  lwr4::JointVector q;
  q << 0.3, -0.7, 0.2, 1.1, -0.4, 0.5, 0.9;
  lwr4::JointMatrix a;
  lwr4::JointMatrix b;
  lwr4::mass_matrix(plain, d, q, a);
  lwr4::mass_matrix(rotors, d, q, b);
  lwr4::JointMatrix expected = lwr4::JointMatrix::Zero();
  expected.diagonal() << 0.3, 0.3, 0.2, 0.2, 0.1, 0.1, 0.06;
  EXPECT_LT((b - a - expected).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Lwr4Model, JointLimits) {
  const lwr4::Model m = lwr4::make_lwr4_model();
  EXPECT_NEAR(m.q_max(0), 170.0 * kDeg, 1e-15);
  EXPECT_NEAR(m.q_max(1), 120.0 * kDeg, 1e-15);
  EXPECT_NEAR(m.q_min(5), -120.0 * kDeg, 1e-15);
  EXPECT_NEAR(m.q_min(6), -170.0 * kDeg, 1e-15);
  EXPECT_TRUE(lwr4::within_limits(m, JointVector::Zero()));
  const JointVector out = deg({0, 121, 0, 0, 0, 0, 0});
  EXPECT_FALSE(lwr4::within_limits(m, out));
  const JointVector c = lwr4::clamp_to_limits(m, out);
  EXPECT_NEAR(c(1), 120.0 * kDeg, 1e-15);
  EXPECT_TRUE(lwr4::within_limits(m, c));
  JointVector bad = JointVector::Zero();
  bad(3) = NAN;
  EXPECT_FALSE(lwr4::within_limits(m, bad));
}

}  // namespace

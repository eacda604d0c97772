// Hexapod plant mechanics (plant_sim/hexapod_plant): kinematics against finite differences and
// hand computations, forward kinematics, energy conservation, inverse against forward dynamics,
// static equilibrium at home.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include <Eigen/Eigenvalues>

#include "hexapod_plant/mechanics.hpp"

namespace hp = hexapod_plant;

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

// Contract values, typed in here (not read from the library).
constexpr double kBaseDeg[6] = {-12, 12, 108, 132, 228, 252};
constexpr double kPlatDeg[6] = {-48, 48, 72, 168, 192, 288};

hp::Vec6 pose(double x, double y, double z, double yaw, double pitch, double roll) {
  hp::Vec6 p;
  p << x, y, z, yaw, pitch, roll;
  return p;
}

hp::Params no_friction(bool gravity) {
  hp::Params p;
  p.friction.enabled = false;
  if (!gravity) p.gravity = 0.0;
  return p;
}

}  // namespace

TEST(HexapodKinematics, HomeLengthsByHand) {
  const hp::Hexapod model;
  const hp::PoseKinematics k = model.kinematics(hp::Mat3::Identity(), hp::Vec3(0, 0, 0.45));
  for (int j = 0; j < 6; ++j) {
    const double dx = 0.12 * std::cos(kPlatDeg[j] * kDeg) - 0.30 * std::cos(kBaseDeg[j] * kDeg);
    const double dy = 0.12 * std::sin(kPlatDeg[j] * kDeg) - 0.30 * std::sin(kBaseDeg[j] * kDeg);
    EXPECT_NEAR(k.length[j], std::sqrt(dx * dx + dy * dy + 0.45 * 0.45), 1e-15) << j;
    // By the 3-fold and mirror symmetry all six are equal: 0.498649 m.
    EXPECT_NEAR(k.length[j], 0.498649, 1e-6) << j;
    EXPECT_GT(k.length[j], 0.35);
    EXPECT_LT(k.length[j], 0.65);
  }
}

TEST(HexapodKinematics, JointAnglesReproduceStrutDirection) {
  const hp::Hexapod model;
  const hp::Vec6 x = pose(0.02, -0.015, 0.47, 0.05, -0.04, 0.06);
  const hp::PoseKinematics k = model.kinematics(hp::rotation_zyx(x[3], x[4], x[5]), x.head<3>());
  for (std::size_t j = 0; j < 6; ++j) {
    const double b = kBaseDeg[j] * kDeg;
    const hp::Vec3 a(-std::sin(b), std::cos(b), 0);
    const hp::Vec3 er(std::cos(b), std::sin(b), 0);
    const double al = k.alpha[static_cast<Eigen::Index>(j)];
    const double be = k.beta[static_cast<Eigen::Index>(j)];
    const hp::Vec3 u =
        std::cos(be) * (std::cos(al) * hp::Vec3::UnitZ() + std::sin(al) * er) - std::sin(be) * a;
    EXPECT_LT((u - k.u[j]).norm(), 1e-14);
    EXPECT_NEAR(k.c[j].dot(k.u[j]), 0.0, 1e-14);
    EXPECT_NEAR(k.c[j].dot(a), 0.0, 1e-14);
  }
}

TEST(HexapodKinematics, RatesAgainstFiniteDifferences) {
  const hp::Hexapod model;
  const hp::Vec6 x = pose(0.01, 0.02, 0.44, -0.1, 0.05, 0.08);
  hp::Vec6 v;
  v << 0.3, -0.2, 0.4, 0.7, -0.5, 0.9;
  const hp::Mat3 R = hp::rotation_zyx(x[3], x[4], x[5]);
  const hp::Vec3 r = x.head<3>();
  const double h = 1e-6;
  const hp::Vec3 w = v.tail<3>();
  auto at = [&](double t) {
    const double n = w.norm();
    const hp::Mat3 Rt = Eigen::AngleAxisd(n * t, w / n).toRotationMatrix() * R;
    return model.kinematics(Rt, r + t * v.head<3>());
  };
  const hp::PoseKinematics kp = at(h);
  const hp::PoseKinematics km = at(-h);
  const hp::PoseKinematics k0 = at(0.0);
  const hp::BodyVelocities bv = model.velocities(k0, v);
  for (std::size_t j = 0; j < 6; ++j) {
    const auto ji = static_cast<Eigen::Index>(j);
    EXPECT_NEAR(bv.length_rate[ji], (kp.length[ji] - km.length[ji]) / (2 * h), 1e-8);
    EXPECT_NEAR(bv.alpha_rate[ji], (kp.alpha[ji] - km.alpha[ji]) / (2 * h), 1e-7);
    EXPECT_NEAR(bv.beta_rate[ji], (kp.beta[ji] - km.beta[ji]) / (2 * h), 1e-7);
    // The strut turns with omega_s: du/dt = omega_s x u.
    const hp::Vec3 ud = (kp.u[j] - km.u[j]) / (2 * h);
    EXPECT_LT((bv.w[1 + 2 * j].cross(k0.u[j]) - ud).norm(), 1e-7);
    // Slider CoM velocity against the difference of its position.
    auto slider = [&](const hp::PoseKinematics& k) {
      return hp::Vec3(k.r + k.s[j] - 0.12 * k.u[j]);
    };
    EXPECT_LT((bv.v[2 + 2 * j] - (slider(kp) - slider(km)) / (2 * h)).norm(), 1e-7);
  }
}

TEST(HexapodKinematics, ForwardKinematicsRecoversPose) {
  const hp::Hexapod model;
  const hp::Vec6 x = pose(0.03, -0.02, 0.50, 0.08, -0.06, 0.05);
  const hp::Mat3 Rt = hp::rotation_zyx(x[3], x[4], x[5]);
  const hp::Vec6 L = model.kinematics(Rt, x.head<3>()).length;
  hp::Mat3 R = hp::Mat3::Identity();
  hp::Vec3 r(0, 0, 0.45);
  const int it = model.forward_kinematics(L, R, r);
  ASSERT_GE(it, 1);
  EXPECT_LE(it, 8);
  EXPECT_LT((r - x.head<3>()).norm(), 1e-11);
  EXPECT_LT((R - Rt).norm(), 1e-11);
  const hp::Vec3 e = hp::zyx_from_rotation(R);
  EXPECT_NEAR(e[0], x[3], 1e-11);
  EXPECT_NEAR(e[1], x[4], 1e-11);
  EXPECT_NEAR(e[2], x[5], 1e-11);
}

TEST(HexapodDynamics, MassMatrixSymmetricPositive) {
  const hp::Hexapod model;
  hp::Vec6 v;
  v << 0.1, 0.2, -0.1, 0.3, 0.2, -0.4;
  const hp::Dynamics d =
      model.dynamics(hp::rotation_zyx(0.1, 0.0, -0.05), hp::Vec3(0, 0.01, 0.46), v);
  EXPECT_LT((d.M - d.M.transpose()).norm(), 1e-12 * d.M.norm());
  const Eigen::SelfAdjointEigenSolver<hp::Mat6> es(d.M);
  EXPECT_GT(es.eigenvalues().minCoeff(), 0.0);
  // The kinetic energy 1/2 v^T M v equals the bodies' kinetic energies computed directly.
  const hp::PoseKinematics k =
      model.kinematics(hp::rotation_zyx(0.1, 0.0, -0.05), hp::Vec3(0, 0.01, 0.46));
  const hp::BodyVelocities b = model.velocities(k, v);
  double T = 0.5 * 4.0 * b.v[0].squaredNorm() + 0.5 * b.w[0].dot(k.inertia_p * b.w[0]);
  for (std::size_t j = 0; j < 6; ++j) {
    const hp::Vec3 u = k.u[j];
    const hp::Vec3 w = b.w[1 + 2 * j];
    const double wa = w.dot(u);
    const double wt2 = w.squaredNorm() - wa * wa;
    T += 0.5 * 1.5 * b.v[1 + 2 * j].squaredNorm() + 0.5 * (0.006 * wt2 + 0.0005 * wa * wa);
    T += 0.5 * 0.8 * b.v[2 + 2 * j].squaredNorm() + 0.5 * (0.003 * wt2 + 0.0002 * wa * wa);
  }
  EXPECT_NEAR(0.5 * v.dot(d.M * v), T, 1e-12);
}

TEST(HexapodDynamics, StaticEquilibriumAtHomeByHand) {
  // Virtual work for a vertical displacement dz at home (all six struts alike by symmetry):
  //   6 F dL/dz = g [m_p + 6 (m_st dz_st/dz + m_sl dz_sl/dz)],
  //   L^2 = rho^2 + z^2, dL/dz = z / L, z_st = 0.10 z / L, z_sl = z - 0.12 z / L,
  //   d(z / L)/dz = rho^2 / L^3.
  const double dx = 0.12 * std::cos(-48 * kDeg) - 0.30 * std::cos(-12 * kDeg);
  const double dy = 0.12 * std::sin(-48 * kDeg) - 0.30 * std::sin(-12 * kDeg);
  const double rho2 = dx * dx + dy * dy;
  const double z = 0.45;
  const double L = std::sqrt(rho2 + z * z);
  const double g = 9.81;
  const double dst = 0.10 * rho2 / (L * L * L);
  const double dsl = 1.0 - 0.12 * rho2 / (L * L * L);
  const double F = g * (4.0 + 6.0 * (1.5 * dst + 0.8 * dsl)) / (6.0 * z / L);
  const hp::Vec6 Q = hp::inverse_dynamics(no_friction(true), pose(0, 0, z, 0, 0, 0),
                                          hp::Vec6::Zero(), hp::Vec6::Zero());
  for (int j = 0; j < 6; ++j) EXPECT_NEAR(Q[j], F, 1e-9) << j;
  EXPECT_NEAR(F, 16.162, 0.001);  // the number itself, for the record
  // And the plant does not move with these forces.
  const hp::Hexapod model(no_friction(true));
  const hp::Vec6 acc =
      model.acceleration(hp::Mat3::Identity(), hp::Vec3(0, 0, z), hp::Vec6::Zero(), Q);
  EXPECT_LT(acc.norm(), 1e-9);
}

TEST(HexapodDynamics, EnergyConservedWithoutFrictionAndForce) {
  // No gravity, no force, no friction: free motion, 1/2 v^T M v constant. 2 s in steps of
  // 4e-4 s (16 times the plant's default step: the bound holds with margin even so).
  const hp::Hexapod model(no_friction(false));
  hp::Vec6 v0;
  v0 << 0.01, -0.008, 0.006, 0.05, -0.04, 0.06;
  hp::State s = hp::state_from_pose(pose(0.0, 0.0, 0.45, 0, 0, 0), v0);
  const double E0 = model.kinetic_energy(s.q.toRotationMatrix(), s.r, s.v);
  double max_dev = 0.0;
  for (int i = 0; i < 5000; ++i) {
    hp::step_rk4(model, s, hp::Vec6::Zero(), 4e-4);
    if (i % 125 == 124) {
      const double E = model.kinetic_energy(s.q.toRotationMatrix(), s.r, s.v);
      max_dev = std::max(max_dev, std::abs(E - E0));
    }
  }
  EXPECT_GT(E0, 1e-4);
  std::printf("free motion: E0 %.6g J, max |E - E0| %.3g J over 2 s\n", E0, max_dev);
  EXPECT_LT(max_dev, 1e-8 * E0) << "E0 " << E0;
  EXPECT_GT((s.r - hp::Vec3(0, 0, 0.45)).norm(), 5e-3);  // it did move
}

TEST(HexapodDynamics, EnergyConservedWithGravityAndConstantForces) {
  // Gravity and constant actuator forces Q0 are both conservative: T + V - Q0^T L is constant.
  const hp::Params p = no_friction(true);
  const hp::Hexapod model(p);
  const hp::Vec6 Q0 =
      hp::inverse_dynamics(p, pose(0, 0, 0.45, 0, 0, 0), hp::Vec6::Zero(), hp::Vec6::Zero());
  hp::Vec6 v0;
  v0 << 0.02, 0.01, -0.015, 0.04, 0.05, -0.03;
  hp::State s = hp::state_from_pose(pose(0.0, 0.0, 0.45, 0, 0, 0), v0);
  auto energy = [&](const hp::State& st) {
    const hp::Mat3 R = st.q.toRotationMatrix();
    return model.kinetic_energy(R, st.r, st.v) + model.potential_energy(R, st.r) -
           Q0.dot(model.kinematics(R, st.r).length);
  };
  const double E0 = energy(s);
  const double T0 = model.kinetic_energy(s.q.toRotationMatrix(), s.r, s.v);
  double max_dev = 0.0;
  for (int i = 0; i < 5000; ++i) {
    hp::step_rk4(model, s, Q0, 2e-4);
    if (i % 125 == 124) max_dev = std::max(max_dev, std::abs(energy(s) - E0));
  }
  std::printf("gravity + constant forces: T0 %.6g J, max |E - E0| %.3g J over 1 s\n", T0, max_dev);
  EXPECT_LT(max_dev, 1e-7 * T0) << "T0 " << T0;  // a 1 % error in the bias terms gives 1e-0 T0
}

TEST(HexapodDynamics, InverseDynamicsDrivesTheForwardModelAlongTheTrajectory) {
  // A smooth pose trajectory with analytic twist and twist rate (translation sinusoids plus a
  // rotation about a fixed axis n by theta(t)): its inverse-dynamics forces, fed to the forward
  // model (RK4 with the forces at the stage times), reproduce it.
  const hp::Params p;  // friction on
  const hp::Hexapod model(p);
  const hp::Vec3 n = hp::Vec3(0.3, -0.5, 0.8).normalized();
  const double w1 = 2 * kPi * 5.0;
  auto traj = [&](double t, hp::Mat3& R, hp::Vec3& r, hp::Vec6& v, hp::Vec6& a) {
    r = hp::Vec3(0.01 * std::sin(w1 * t), 0.01 * std::cos(w1 * t) - 0.01,
                 0.45 + 0.005 * std::sin(2 * w1 * t));
    const hp::Vec3 rd(0.01 * w1 * std::cos(w1 * t), -0.01 * w1 * std::sin(w1 * t),
                      0.01 * w1 * std::cos(2 * w1 * t));
    const hp::Vec3 rdd(-0.01 * w1 * w1 * std::sin(w1 * t), -0.01 * w1 * w1 * std::cos(w1 * t),
                       -0.02 * w1 * w1 * std::sin(2 * w1 * t));
    const double th = 0.05 * std::sin(w1 * t);
    R = Eigen::AngleAxisd(th, n).toRotationMatrix();
    v << rd, n * (0.05 * w1 * std::cos(w1 * t));
    a << rdd, n * (-0.05 * w1 * w1 * std::sin(w1 * t));
  };
  hp::Mat3 R;
  hp::Vec3 r;
  hp::Vec6 v;
  hp::Vec6 a;
  // Pointwise: acceleration(x, v, inverse_dynamics(x, v, a)) = a.
  for (double t : {0.0, 0.013, 0.077}) {
    traj(t, R, r, v, a);
    const hp::Vec6 Q = model.inverse_dynamics(R, r, v, a, true);
    EXPECT_LT((model.acceleration(R, r, v, Q) - a).norm(), 1e-8 * a.norm());
  }
  // Along the trajectory: RK4 with the inverse-dynamics forces of each stage time.
  traj(0.0, R, r, v, a);
  hp::State s;
  s.r = r;
  s.q = Eigen::Quaterniond(R);
  s.v = v;
  const double h = 1e-4;
  double peak = 0.0;
  for (int i = 0; i < 2000; ++i) {  // 0.2 s, one period of the slow motion
    // Forces as a function of time only, integrated with the midpoint value (second order in
    // h over the step for the forces; RK4 for the rest).
    const double tm = (i + 0.5) * h;
    traj(tm, R, r, v, a);
    const hp::Vec6 Q = model.inverse_dynamics(R, r, v, a, true);
    peak = std::max(peak, Q.cwiseAbs().maxCoeff());
    hp::step_rk4(model, s, Q, h);
  }
  traj(2000 * h, R, r, v, a);
  EXPECT_LT((s.r - r).norm(), 2e-6);
  EXPECT_LT((s.q.toRotationMatrix() - R).norm(), 2e-4);
  EXPECT_GT(peak, 20.0);
}

TEST(HexapodDynamics, FrictionPowerMatchesJointFriction) {
  // v . (generalised friction) = sum over joints of friction force x joint rate (34).
  const hp::Hexapod model;
  hp::Vec6 v;
  v << 0.2, -0.1, 0.15, 0.4, -0.3, 0.2;
  const hp::Dynamics d =
      model.dynamics(hp::rotation_zyx(0.02, 0.03, -0.01), hp::Vec3(0.005, 0.0, 0.46), v);
  const hp::Friction f;
  double P = 0.0;
  for (int j = 0; j < 6; ++j) {
    const double qd = d.vel.length_rate[j];
    P += (f.f1[static_cast<std::size_t>(j)] * std::tanh(qd / 1e-3) +
          f.f2[static_cast<std::size_t>(j)] * qd) *
         qd;
    P += 0.654 * std::tanh(d.vel.alpha_rate[j] / 1e-2) * d.vel.alpha_rate[j];
    P += 0.675 * std::tanh(d.vel.beta_rate[j] / 1e-2) * d.vel.beta_rate[j];
  }
  EXPECT_NEAR(v.dot(model.friction_generalised(d)), P, 1e-10);
  EXPECT_GT(P, 0.0);
}

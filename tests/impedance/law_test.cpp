// Seed 002 law (21) by hand for one step, and the closed loops on an independently simulated
// arm (sim_arm.hpp: plant_sim/mechanics with seed 002's parameters, 0.4 kg at the tip the
// firmware's model does not know, joint friction, a compliant cylinder of 1e4 N/m and 30 N s/m):
// the proposed law (with and without extremum seeking) against the torque-based baseline, and
// the boundary layer against the printed sgn(z).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "control/impedance/impedance_laws.hpp"
#include "sim_arm.hpp"

using namespace control::impedance;

TEST(ImpedanceLaw, FirstStepOf21ByHand) {
  ImpedanceParams p;
  p.boundary_layer = 0.0;  // the printed sgn(z)
  ImpedanceEsController law(p, ImpedanceEsController::Mode::kFixed);
  const Eigen::Vector2d start(law.reference().fit(0).value(0.0), law.reference().fit(1).value(0.0));
  const Eigen::Vector2d q0 = start + Eigen::Vector2d(0.01, -0.005);
  const Eigen::Vector2d qd(0.2, -0.1);
  law.reset(q0, qd);  // w_hat = 0 at this velocity
  const Eigen::Vector2d q = q0 + Eigen::Vector2d(0.001, -0.002);
  const Eigen::Vector2d tau = law.step(q, qd, 1e-3);

  // By hand: seed 002 parameters, M, C, G of the Lagrange form
  const double m2 = 3.5, d1 = 0.25, d2 = 0.25, l1 = 0.52, I1 = 1.3, I2 = 1.9, m1 = 3.5, g = 9.8;
  const double c2 = std::cos(q[1]), s2 = std::sin(q[1]);
  Eigen::Matrix2d M;
  M << m1 * d1 * d1 + I1 + I2 + m2 * (l1 * l1 + d2 * d2 + 2 * l1 * d2 * c2),
      I2 + m2 * (d2 * d2 + l1 * d2 * c2), I2 + m2 * (d2 * d2 + l1 * d2 * c2), I2 + m2 * d2 * d2;
  const double h = m2 * l1 * d2 * s2;
  Eigen::Matrix2d C;
  C << -h * qd[1], -h * (qd[0] + qd[1]), h * qd[0], 0.0;
  const Eigen::Vector2d G(
      (m1 * d1 + m2 * l1) * g * std::cos(q[0]) + m2 * d2 * g * std::cos(q[0] + q[1]),
      m2 * d2 * g * std::cos(q[0] + q[1]));
  // CPG at t = 0 from q0 at rest, amplitudes 0, phases and frequencies at their targets:
  // q_d = q0, qd_d = 0, qdd_d = g0^2/4 (R0 - q0) + g^2/4 sum_j R_j sin S_j, and with g0 = g and
  // R_j sin S_j = a_j this is g^2/4 (fit(0) - q0)
  ASSERT_EQ(p.cpg_g0, p.cpg_g);
  const Eigen::Vector2d qdd_d = p.cpg_g * p.cpg_g / 4.0 * (start - q0);
  const Eigen::Vector2d e = q - q0;
  const double k_dp = 52.0 / 0.75;
  const Eigen::Vector2d qd_r = -k_dp * e;           // w_hat = 0
  const Eigen::Vector2d qdd_r = qdd_d - k_dp * qd;  // qd_d = 0
  const Eigen::Vector2d z = qd - qd_r;
  const Eigen::Vector2d sgn(z[0] > 0 ? 1.0 : -1.0, z[1] > 0 ? 1.0 : -1.0);
  const Eigen::Vector2d expect = -320.0 * z - 1.1 * sgn + M * qdd_r + C * qd_r + G;
  EXPECT_NEAR(tau[0], expect[0], 1e-9 * (1 + std::fabs(expect[0])));
  EXPECT_NEAR(tau[1], expect[1], 1e-9 * (1 + std::fabs(expect[1])));
  EXPECT_NEAR(law.w_hat().norm(), 0.0, 1e-9);
}

namespace {

struct Outcome {
  imptest::LoopResult r;
  double chatter = 0.0;  ///< mean |tau_k - tau_k-1| [N m]
  double ell = 0.0;
};

Outcome run_law(int which, double force, double boundary_layer = 0.02) {
  ImpedanceParams p;
  p.task.contact_force = force;
  p.boundary_layer = boundary_layer;
  const plant::Arm2Params arm = imptest::seed002_arm(0.4, true);
  const imptest::Cylinder cyl;
  const PathPoint start = task_point(p.task, 0.0);
  Eigen::Vector2d q0;
  inverse_kinematics<double>(p.model, Eigen::Vector2d(start.p + 0.03 * start.n), p.task.elbow, q0);
  ForceMeasurement fm;
  ImpedanceEsController es(
      p, which == 0 ? ImpedanceEsController::Mode::kEs : ImpedanceEsController::Mode::kFixed);
  TorqueImpedanceController tb(p, &fm);
  es.reset(q0, Eigen::Vector2d::Zero());
  tb.reset(q0);
  Outcome o;
  Eigen::Vector2d last = Eigen::Vector2d::Zero();
  int n = 0;
  auto law = [&](const Eigen::Vector2d& q, const Eigen::Vector2d& qd, const Eigen::Vector2d& f) {
    fm.fx = f[0];
    fm.fy = f[1];
    const Eigen::Vector2d tau = which < 2 ? es.step(q, qd, 1e-3) : tb.step(q, qd, 1e-3);
    if (n++ > 1000) o.chatter += (tau - last).norm();
    last = tau;
    return tau;
  };
  auto ref = [&]() { return which < 2 ? es.reference().sample().q : tb.reference().sample().q; };
  o.r = imptest::run_loop(arm, cyl, q0, 4.0, 1.0, force, law, ref);
  o.chatter /= (n - 1001);
  o.ell = es.ell();
  return o;
}

}  // namespace

TEST(ImpedanceLaw, ProposedBeatsTheTorqueBasedBaselineOnTheCircle) {
  for (const double f : {50.0, 100.0, 150.0}) {
    const Outcome es = run_law(0, f), fixed = run_law(1, f), base = run_law(2, f);
    std::printf(
        "F %.0f N: tracking mean [deg] es %.5f fixed %.5f torque %.5f; force error mean [N] "
        "es %.3f fixed %.3f torque %.3f; l_final %.5f\n",
        f, es.r.track_mean_deg, fixed.r.track_mean_deg, base.r.track_mean_deg, es.r.force_mean_n,
        fixed.r.force_mean_n, base.r.force_mean_n, es.ell);
    EXPECT_LT(es.r.track_mean_deg, base.r.track_mean_deg) << f;
    EXPECT_LT(es.r.force_mean_n, base.r.force_mean_n) << f;
    EXPECT_LT(fixed.r.track_mean_deg, base.r.track_mean_deg) << f;
    EXPECT_LT(es.r.max_tau, 399.0) << f;  // never at the effort limit
  }
}

TEST(ImpedanceLaw, BoundaryLayerAgainstSign) {
  // Fixed l: the printed sgn(z) against sat(z / 0.02): same tracking class, less torque chatter.
  const Outcome sat = run_law(1, 100.0, 0.02), sgn = run_law(1, 100.0, 0.0);
  std::printf(
      "boundary layer 0.02 rad/s: tracking %.5f deg, force %.3f N, chatter %.4f N m/cycle; "
      "sgn: tracking %.5f deg, force %.3f N, chatter %.4f N m/cycle\n",
      sat.r.track_mean_deg, sat.r.force_mean_n, sat.chatter, sgn.r.track_mean_deg,
      sgn.r.force_mean_n, sgn.chatter);
  EXPECT_LT(sat.chatter, sgn.chatter);
  EXPECT_LT(sat.r.track_mean_deg, 2.0 * sgn.r.track_mean_deg);
}

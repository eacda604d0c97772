// Seed 003 laws: the observer (16) on known motions (noise-free and noisy position), the
// boundary-layer switching of (37) with its in-layer integral, the P-SM' retuning, the
// feedforward (11) with p_f_bar = p_f_hat / 2 at zero error, s1 - s2 by hand, and the force clamp.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "control/hexapod/hexapod_laws.hpp"
#include "hex_fixtures.hpp"

namespace {

namespace hm = models::hexapod;
using control::hexapod::HexapodController;
using control::hexapod::HexapodTrajectory;
using control::hexapod::Law;
using control::hexapod::LawGains;
using control::hexapod::NominalModel;
using control::hexapod::TaskKind;
using control::hexapod::TaskSpec;
using hm::Vec6;

constexpr double kT = 5e-4;

NominalModel nominal() { return hexfix::test_nominal(); }

/// Runs a law on prescribed measured lengths q(t) and returns what it commands.
struct Driver {
  HexapodController law;
  std::vector<double> q = std::vector<double>(6, 0.0), qd = std::vector<double>(6, 0.0);
  std::vector<double> eff = std::vector<double>(6, 0.0);
  bool fresh[6] = {true, true, true, true, true, true};
  double effort[6] = {}, tel[24] = {};
  std::uint64_t k = 0;

  Driver(Law l, const TaskSpec& s, const LawGains& g = LawGains{})
      : law(l, g, nominal(), HexapodTrajectory(s)) {}
  runtime::ControlInput input() {
    runtime::ControlInput in;
    in.cycle = k;
    in.run_cycle = k;
    in.t_s = static_cast<double>(k) * kT;
    in.period_s = kT;
    in.q = q;
    in.qd = qd;
    in.effort = eff;
    in.fresh = std::span<const bool>(fresh, 6);
    return in;
  }
  void step(const Vec6& qm) {
    for (int j = 0; j < 6; ++j) q[static_cast<std::size_t>(j)] = qm(j);
    const runtime::ControlInput in = input();
    if (k == 0) law.start(in);
    runtime::ControlOutput out{std::span<double>(effort, 6), std::span<double>(tel, 24)};
    law.update(in, out);
    ++k;
  }
};

/// Desired strut lengths and velocities of a task, from the model.
void desired(const TaskSpec& s, double t, Vec6& q, Vec6& qd) {
  const hm::Kinematics kin = hm::make_kinematics(hm::Geometry{});
  hm::Motion m;
  HexapodTrajectory(s).at(t, m);
  hm::Evaluation ev;
  hm::evaluate(kin, m, ev);
  q = ev.q;
  qd = ev.qd;
}

TEST(HexObserver, ConvergesOnAKnownMotionWithoutNoise) {
  // Measured motion = desired circle + a smooth 2 mm excursion in the first 0.1 s (its
  // acceleration is what the observer (16), driven by qddot_a,d, does not know), then constant.
  TaskSpec s;
  s.kind = TaskKind::kCircle;
  Driver d(Law::kPFf, s);
  double err_late = 0.0, err_early = 0.0;
  for (int k = 0; k < 1200; ++k) {
    const double t = k * kT;
    Vec6 q, qd;
    desired(s, t, q, qd);
    const double w = 2 * 3.14159265358979 / 0.1;
    const double dl = t < 0.1 ? 0.001 * (1 - std::cos(w * t)) : 0.0;
    const double dv = t < 0.1 ? 0.001 * w * std::sin(w * t) : 0.0;
    Vec6 off = Vec6::LinSpaced(1.0, 2.0);
    d.step(q + dl * off);
    const double e = (d.law.qhat_dot() - (qd + dv * off)).cwiseAbs().maxCoeff();
    if (t > 0.05 && t < 0.1) err_early = std::max(err_early, e);
    if (t > 0.45) err_late = std::max(err_late, e);
  }
  EXPECT_GT(err_early, 1e-3);  // the excursion is seen
  EXPECT_LT(err_late, 1e-6);   // and the estimate converges to the true velocity
}

TEST(HexObserver, NoisyPositionBeatsTheDifferenceQuotient) {
  // Hall-sensor-like measurement: 5 um Gaussian noise, 1 um quantisation.
  TaskSpec s;
  s.kind = TaskKind::kCircle;
  Driver obs(Law::kPFf, s), diff(Law::kCfFf, s);
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 5e-6);
  double se_obs = 0, se_diff = 0;
  int cnt = 0;
  for (int k = 0; k < 2000; ++k) {
    const double t = k * kT;
    Vec6 q, qd;
    desired(s, t, q, qd);
    Vec6 qm;
    for (int j = 0; j < 6; ++j) qm(j) = std::round((q(j) + n(rng)) * 1e6) / 1e6;
    obs.step(qm);
    diff.step(qm);
    if (t > 0.4) {
      se_obs += (obs.law.qhat_dot() - qd).squaredNorm();
      se_diff += (diff.law.qhat_dot() - qd).squaredNorm();
      ++cnt;
    }
  }
  const double rms_obs = std::sqrt(se_obs / (6 * cnt)), rms_diff = std::sqrt(se_diff / (6 * cnt));
  std::printf("velocity error rms: observer %.4f m/s, difference quotient %.4f m/s\n", rms_obs,
              rms_diff);
  // difference quotient: sqrt(2) * 5e-6 / 5e-4 = 0.014 m/s (plus quantisation)
  EXPECT_GT(rms_diff, 0.012);
  EXPECT_LT(rms_obs, rms_diff / 3);
}

TEST(HexSlidingMode, BoundaryLayerSwitchingAndIntegral) {
  TaskSpec s;
  Driver d(Law::kPSm, s);
  HexapodController& law = d.law;
  const LawGains g;
  hm::FrictionParams y = hm::FrictionParams::Zero();
  // k = 0 outside (|Y| > eps), k = 1 inside, k = 2 exactly at eps (inside), k = 3 negative outside
  y(0) = 0.1;  // eps_1 = 0.06
  y(1) = 0.03;
  y(2) = 0.16;
  y(3) = -0.5;
  law.robust_correction(y, kT);
  EXPECT_DOUBLE_EQ(law.u_f()(0), -6.32);
  EXPECT_DOUBLE_EQ(law.integral()(0), 0.0);  // no integration outside the layer
  EXPECT_DOUBLE_EQ(law.integral()(1), kT * 0.03);
  EXPECT_NEAR(law.u_f()(1), -(7.15 / 0.06) * 0.03 - 0.35 * kT * 0.03, 1e-12);
  EXPECT_NEAR(law.u_f()(2), -99.39 - 49.69 * kT * 0.16, 1e-9);
  EXPECT_DOUBLE_EQ(law.u_f()(3), 74.43);
  EXPECT_EQ(law.layer_mask() & 0xFu, 0b0110u);
  // the held integral comes back when k = 1 re-enters the layer
  y(1) = 1.0;
  law.robust_correction(y, kT);
  EXPECT_DOUBLE_EQ(law.u_f()(1), -7.15);
  EXPECT_DOUBLE_EQ(law.integral()(1), kT * 0.03);
  y(1) = 0.0;
  law.robust_correction(y, kT);
  EXPECT_NEAR(law.u_f()(1), -0.35 * kT * 0.03, 1e-12);
  // continuity at the layer edge without integral: -(rho/eps) eps = -rho
  Driver d2(Law::kPSm, s);
  y.setZero();
  y(5) = 0.16 * (1 - 1e-12);
  d2.law.robust_correction(y, 0.0);
  EXPECT_NEAR(d2.law.u_f()(5), -g.rho[5], 1e-9);
}

TEST(HexSlidingMode, PrimeRetuning) {
  TaskSpec s;
  Driver p(Law::kPSmPrime, s), n(Law::kPSm, s);
  for (std::size_t k = 0; k < 14; ++k) {
    EXPECT_DOUBLE_EQ(p.law.eps()[k], n.law.eps()[k] / 4);
    EXPECT_DOUBLE_EQ(p.law.ki_sm()[k], n.law.ki_sm()[k] * 100);
  }
  EXPECT_DOUBLE_EQ(n.law.ki_sm()[13], 110.78);
  EXPECT_DOUBLE_EQ(n.law.eps()[0], 0.06);
}

TEST(HexLaws, FeedforwardAtZeroErrorAndSigmaByHand) {
  // With the measured lengths on the desired ones from the start, every law commands exactly the
  // desired-dynamics compensation A p_hat + A_f p_hat / 2 (observer error and tracking error 0).
  TaskSpec s;
  s.kind = TaskKind::kCircle;
  const hm::Kinematics kin = hm::make_kinematics(hm::Geometry{});
  const hm::RigidParams p = hm::rigid_parameters(hm::MassModel{}, kin);
  const hm::FrictionParams pf = hm::friction_parameters(hm::FrictionModel{});
  for (Law l : {Law::kCfFf, Law::kPFf, Law::kPSm}) {
    Driver d(l, s);
    double worst = 0.0, peak = 0.0;
    Vec6 q_prev = Vec6::Zero();
    for (int k = 0; k < 600; ++k) {
      const double t = k * kT;
      hm::Motion m;
      HexapodTrajectory(s).at(t, m);
      hm::Evaluation ev;
      hm::evaluate(kin, m, ev);
      d.step(ev.q);
      Vec6 uc = ev.a * p + ev.af * (0.5 * pf);
      // CF-FF: its derivative term acts on the difference quotient of the desired lengths
      if (l == Law::kCfFf && k > 0) uc -= 1000.0 * ((ev.q - q_prev) / kT - ev.qd);
      q_prev = ev.q;
      for (int j = 0; j < 6; ++j) {
        worst = std::max(worst, std::abs(d.effort[j] - uc(j)));
        peak = std::max(peak, std::abs(uc(j)));
      }
    }
    EXPECT_GT(peak, 100.0);
    // exactly: the observer runs in deviation from the desired motion (no integration lag)
    EXPECT_LT(worst, 1e-6) << control::hexapod::to_string(l);
    std::printf("%s: max |u - u_C| at zero error %.3g N (peak u_C %.1f N)\n",
                control::hexapod::to_string(l), worst, peak);
  }
  // s1 - s2 by hand for a static offset: P-FF at rest (hold), q = q_d + 1 mm on strut 1 from the
  // start (observer starts on the measurement): s1 - s2 = Lambda_1 e = 0.042 m/s,
  // u = u_C - K_D 0.042.
  Driver d(Law::kPFf, s);
  Vec6 q, qd;
  desired(s, 0.0, q, qd);
  Vec6 qm = q;
  qm(0) += 0.001;
  d.step(qm);
  EXPECT_NEAR(d.law.sigma()(0), 42 * 0.001, 1e-12);
  EXPECT_NEAR(d.law.sigma()(1), 0.0, 1e-12);
  const double uc0 = d.law.u_c()(0);
  EXPECT_NEAR(d.effort[0], uc0 - 1400 * 0.042, 1e-9);
}

TEST(HexLaws, LatencyCompensationFeedforwardAndPredictionByHand) {
  // latency_periods = 1: at zero error the command is the feedforward of the interval in which it
  // acts, A p_hat + A_f p_f_bar at t + T, and the recorded reference stays q_d(t).
  TaskSpec s;
  s.kind = TaskKind::kCircle;
  const hm::Kinematics kin = hm::make_kinematics(hm::Geometry{});
  const hm::RigidParams p = hm::rigid_parameters(hm::MassModel{}, kin);
  const hm::FrictionParams pf = hm::friction_parameters(hm::FrictionModel{});
  LawGains g;
  g.latency_periods = 1;
  for (Law l : {Law::kPFf, Law::kPSm}) {
    Driver d(l, s, g);
    double worst = 0.0, worst_ref = 0.0;
    for (int k = 0; k < 600; ++k) {
      const double t = k * kT;
      hm::Motion m, m1;
      HexapodTrajectory(s).at(t, m);
      HexapodTrajectory(s).at(t + kT, m1);
      hm::Evaluation ev, ev1;
      hm::evaluate(kin, m, ev);
      hm::evaluate(kin, m1, ev1);
      d.step(ev.q);
      const Vec6 uc = ev1.a * p + ev1.af * (0.5 * pf);
      for (int j = 0; j < 6; ++j) worst = std::max(worst, std::abs(d.effort[j] - uc(j)));
      worst_ref = std::max(worst_ref, (d.law.reference_q() - ev.q).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(worst, 1e-6) << control::hexapod::to_string(l);
    EXPECT_LT(worst_ref, 1e-15) << control::hexapod::to_string(l);
  }
  // The prediction by hand (kModel): P-FF at rest with strut 1 held 1 mm long. Cycle 0: nothing
  // in flight, s1 - s2 = Lambda_1 e, command du = -K_D Lambda_1 e on strut 1. Cycle 1 (the
  // observer error is still 0): the strut acceleration of du by the nominal model, a = M_a^-1 du,
  // with M_a from the regressor's acceleration columns (at rest qddot_a = K vdot exactly); then
  // e_p = e + T^2 / 2 a, edot_p = T a and s1 - s2 = edot_p + Lambda_1 e_p.
  Driver d(Law::kPFf, s, g);
  Vec6 q, qd;
  desired(s, 0.0, q, qd);
  Vec6 qm = q;
  qm(0) += 0.001;
  d.step(qm);
  EXPECT_NEAR(d.law.sigma()(0), 42 * 0.001, 1e-12);
  Vec6 du = Vec6::Zero();
  du(0) = -1400 * 0.042;
  d.step(qm);
  hm::Motion m;
  HexapodTrajectory(s).at(kT, m);  // at rest: the action time's pose is home
  hm::Evaluation ev0;
  hm::evaluate(kin, m, ev0);
  hm::Mat6 ma;
  const hm::Mat6 kinv = ev0.k.inverse();
  for (int j = 0; j < 6; ++j) {
    hm::Motion mj = m;
    mj.a = kinv.col(j);
    hm::Evaluation evj;
    hm::evaluate(kin, mj, evj);
    ma.col(j) = evj.a * p - ev0.a * p;
  }
  const Vec6 a = ma.lu().solve(du);
  Vec6 e = Vec6::Zero();
  e(0) = 0.001;
  const Vec6 sigma = kT * a + 42.0 * (e + 0.5 * kT * kT * a);
  std::printf("prediction by hand: a = %.4f m/s^2 on strut 1, s1 - s2 = %.6f m/s\n", a(0),
              sigma(0));
  EXPECT_LT(a(0), -1.0);  // a real effect: the 58.8 N decelerate strut 1
  for (int j = 0; j < 6; ++j) EXPECT_NEAR(d.law.sigma()(j), sigma(j), 1e-9) << j;
}

TEST(HexLaws, ForceClampAndNonFinite) {
  TaskSpec s;
  LawGains g;
  g.force_limit = 50.0;
  Driver d(Law::kCfFf, s, g);
  Vec6 q, qd;
  desired(s, 0.0, q, qd);
  d.step(q);
  Vec6 qm = q;
  qm(2) += 0.01;  // 380 N of proportional action
  qm(3) = std::nan("");
  d.step(qm);
  EXPECT_DOUBLE_EQ(d.effort[2], -50.0);
  EXPECT_DOUBLE_EQ(d.effort[3], 0.0);
}

}  // namespace

// Closed loop of the seed 003 laws on a simulated hexapod (sim_hexapod.hpp: the rigid model with
// Table 1's true friction, Hall-like noisy and quantised lengths), the feedforward with half the
// friction (p_f_bar = p_f_hat / 2, the paper's robustness experiment). On both motions the
// ordering of Fig. 4 holds: RMS(cf-ff) > RMS(p-ff) > RMS(p-sm); in the offset case every law
// converges and P-SM' converges better than P-SM; the other reading of Table 2's K_I column
// makes P-SM' unstable; with the bus's one-period command latency and no compensation Table 2's
// P-SM oscillates while widened boundary layers restore the ordering; with the laws' latency
// compensation (latency_periods = 1, in-flight commands through the nominal mass matrix) Table
// 2's own boundary layers are stable again.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "control/hexapod/hexapod_laws.hpp"
#include "hex_fixtures.hpp"
#include "sim_hexapod.hpp"

namespace {

namespace hm = models::hexapod;
using control::hexapod::HexapodController;
using control::hexapod::HexapodTrajectory;
using control::hexapod::Law;
using control::hexapod::LawGains;
using control::hexapod::NominalModel;
using control::hexapod::TaskKind;
using control::hexapod::TaskSpec;

constexpr double kT = 5e-4;

struct Result {
  double rms_norm = 0;       ///< RMS of |q - q_d| after settle_s [m]
  double rms_axis[6] = {};   ///< per actuator [m]
  double max_norm_late = 0;  ///< max |q - q_d| in the last 0.2 s [m]
  double peak_force = 0;     ///< [N]
  double observer_rms = 0;   ///< RMS of qhat_dot - qdot_true [m/s]
  double overshoot = 0;      ///< max over struts of the error past zero against its start sign [m]
  bool finite = true;
};

Result run(Law law, TaskKind kind, double duration, double settle_s, double kis_scale = 1.0,
           double eps_scale = 1.0, bool bus_delay = false, int compensate = 0,
           control::hexapod::LatencyPrediction pred = control::hexapod::LatencyPrediction::kModel) {
  TaskSpec spec;
  spec.kind = kind;
  const NominalModel nom = hexfix::test_nominal();
  LawGains gains;
  for (double& k : gains.ki_sm) k *= kis_scale;
  for (double& e : gains.eps) e *= eps_scale;
  gains.latency_periods = compensate;
  gains.latency_prediction = pred;
  HexapodController c(law, gains, nom, HexapodTrajectory(spec));
  hexsim::SimHexapod sim;
  sim.one_cycle_delay = bus_delay;
  double q[6], qd[6] = {}, eff[6] = {}, effort[6] = {}, tel[24] = {};
  bool fresh[6] = {true, true, true, true, true, true};
  Result r;
  double se = 0, se_axis[6] = {}, se_obs = 0;
  hm::Vec6 e0 = hm::Vec6::Zero();
  int n = 0;
  const int cycles = static_cast<int>(duration / kT);
  for (int k = 0; k < cycles; ++k) {
    const hm::Vec6 qm = sim.measure();
    for (int j = 0; j < 6; ++j) q[j] = qm(j);
    runtime::ControlInput in;
    in.cycle = static_cast<std::uint64_t>(k);
    in.run_cycle = in.cycle;
    in.t_s = k * kT;
    in.period_s = kT;
    in.q = std::span<const double>(q, 6);
    in.qd = std::span<const double>(qd, 6);
    in.effort = std::span<const double>(eff, 6);
    in.fresh = std::span<const bool>(fresh, 6);
    if (k == 0) c.start(in);
    runtime::ControlOutput out{std::span<double>(effort, 6), std::span<double>(tel, 24)};
    c.update(in, out);
    // errors of this cycle: true lengths against the law's reference of this cycle
    const hm::Vec6 e = sim.q_true - c.reference_q();
    const double en = e.norm();
    if (!std::isfinite(en)) r.finite = false;
    if (k == 0) e0 = e;
    for (int j = 0; j < 6; ++j) {
      if (std::abs(e0(j)) > 1e-3) r.overshoot = std::max(r.overshoot, e0(j) > 0 ? -e(j) : e(j));
    }
    if (in.t_s >= settle_s) {
      se += en * en;
      for (int j = 0; j < 6; ++j) se_axis[j] += e(j) * e(j);
      se_obs += (c.qhat_dot() - sim.qd_true).squaredNorm() / 6;
      ++n;
    }
    if (in.t_s >= duration - 0.2) r.max_norm_late = std::max(r.max_norm_late, en);
    hm::Vec6 u;
    for (int j = 0; j < 6; ++j) {
      u(j) = effort[j];
      r.peak_force = std::max(r.peak_force, std::abs(effort[j]));
    }
    sim.step(u, kT);
  }
  r.rms_norm = std::sqrt(se / n);
  for (int j = 0; j < 6; ++j) r.rms_axis[j] = std::sqrt(se_axis[j] / n);
  r.observer_rms = std::sqrt(se_obs / n);
  return r;
}

void report(const char* what, Law l, const Result& r) {
  std::printf(
      "%-14s %-10s rms |e| %8.2f um  (per strut %5.1f %5.1f %5.1f %5.1f %5.1f %5.1f um)"
      "  peak force %5.1f N  observer rms %.2e m/s\n",
      what, control::hexapod::to_string(l), r.rms_norm * 1e6, r.rms_axis[0] * 1e6,
      r.rms_axis[1] * 1e6, r.rms_axis[2] * 1e6, r.rms_axis[3] * 1e6, r.rms_axis[4] * 1e6,
      r.rms_axis[5] * 1e6, r.peak_force, r.observer_rms);
}

class HexClosedLoop : public ::testing::TestWithParam<TaskKind> {};

TEST_P(HexClosedLoop, OrderingOfFigure4) {
  const TaskKind kind = GetParam();
  const char* name = kind == TaskKind::kCircle ? "circle" : "square";
  const Result cf = run(Law::kCfFf, kind, 1.2, 0.5);
  const Result pff = run(Law::kPFf, kind, 1.2, 0.5);
  const Result psm = run(Law::kPSm, kind, 1.2, 0.5);
  report(name, Law::kCfFf, cf);
  report(name, Law::kPFf, pff);
  report(name, Law::kPSm, psm);
  ASSERT_TRUE(cf.finite && pff.finite && psm.finite);
  EXPECT_GT(cf.rms_norm, pff.rms_norm);
  EXPECT_GT(pff.rms_norm, psm.rms_norm);
  // a tracking law at all: errors well below the motion's 10 mm scale
  EXPECT_LT(cf.rms_norm, 1e-3);
  // the observer's velocity is better than the difference quotient of CF-FF
  EXPECT_LT(pff.observer_rms, cf.observer_rms);
}

INSTANTIATE_TEST_SUITE_P(Motions, HexClosedLoop,
                         ::testing::Values(TaskKind::kCircle, TaskKind::kSquare));

TEST(HexClosedLoopOffset, PsmPrimeConvergesBetterFromTheOffsetStart) {
  // Section 5.2 / Fig. 8: from a significant initial error (the reference starts 4, 4, 3 mm off
  // home) P-SM overshoots more than its retuning P-SM' (K_I x 100, epsilon / 4). Overshoot: the
  // largest excursion of a strut error past zero against the sign it started with.
  Result r[4];
  const Law laws[4] = {Law::kCfFf, Law::kPFf, Law::kPSm, Law::kPSmPrime};
  for (int i = 0; i < 4; ++i) {
    r[i] = run(laws[i], TaskKind::kSquareOffset, 1.2, 0.6);
    report("square-offset", laws[i], r[i]);
    std::printf("               overshoot %.1f um\n", r[i].overshoot * 1e6);
    EXPECT_TRUE(r[i].finite);
    EXPECT_LT(r[i].max_norm_late, 1e-3) << control::hexapod::to_string(laws[i]);
  }
  // P-SM' converges better (Fig. 8: "lower tracking convergence quality" of P-SM); the overshoot
  // ordering of Fig. 8 is not reproduced here at these speeds (it contains the tracking error of
  // the fast square itself): printed, not asserted.
  EXPECT_GT(r[2].rms_norm, r[3].rms_norm);
  EXPECT_GT(r[1].overshoot, r[2].overshoot);  // the robust term reduces the overshoot of P-FF
}

TEST(HexClosedLoopOffset, Table2KiReadAsThousandsMakesPsmPrimeUnstable) {
  // The gap of Table 2 (see kTable2Ki): with K_I in thousands P-SM tracks the circle very well,
  // but P-SM' (K_I x 100) oscillates at the force limit.
  const Result psm = run(Law::kPSm, TaskKind::kCircle, 1.0, 0.5, 1000.0);
  const Result prime = run(Law::kPSmPrime, TaskKind::kCircle, 1.0, 0.5, 1000.0);
  report("circle K_I e3", Law::kPSm, psm);
  report("circle K_I e3", Law::kPSmPrime, prime);
  EXPECT_LT(psm.rms_norm, 1e-4);
  EXPECT_GT(prime.rms_norm, 1e-3);
  EXPECT_GT(prime.rms_norm, 20 * psm.rms_norm);
}

TEST(HexClosedLoopBus, OnePeriodCommandLatency) {
  // Over the bus a command takes effect one period late (latched at the next SYNC). With that
  // latency Table 2's P-SM oscillates (its in-layer gains rho_k / eps_k on the dry-friction
  // entries, some 600-900 N s/m per strut on top of K_D, lose their phase margin); with epsilon
  // x 6 (the image's default controller.eps_scale = 6) the ordering of Fig. 4 holds again.
  // P-SM' (epsilon / 4 of that) stays unstable with the latency: reported.
  for (const TaskKind kind : {TaskKind::kCircle, TaskKind::kSquare}) {
    const char* name = kind == TaskKind::kCircle ? "circle +T" : "square +T";
    const Result cf = run(Law::kCfFf, kind, 1.2, 0.5, 1.0, 1.0, true);
    const Result pff = run(Law::kPFf, kind, 1.2, 0.5, 1.0, 1.0, true);
    const Result psm1 = run(Law::kPSm, kind, 1.2, 0.5, 1.0, 1.0, true);
    const Result psm2 = run(Law::kPSm, kind, 1.2, 0.5, 1.0, 6.0, true);
    const Result prime2 = run(Law::kPSmPrime, kind, 1.2, 0.5, 1.0, 6.0, true);
    report(name, Law::kCfFf, cf);
    report(name, Law::kPFf, pff);
    report(name, Law::kPSm, psm1);
    report("  eps x6", Law::kPSm, psm2);
    report("  eps x6", Law::kPSmPrime, prime2);
    EXPECT_GT(cf.rms_norm, pff.rms_norm) << name;
    EXPECT_GT(pff.rms_norm, psm2.rms_norm) << name;
    EXPECT_GT(psm1.observer_rms, 2 * psm2.observer_rms) << name;  // the oscillation
    if (kind == TaskKind::kCircle) {
      EXPECT_GT(prime2.rms_norm, 3 * psm2.rms_norm) << name;
    }
  }
}

TEST(HexClosedLoopBus, CompensatedLatencyTable2) {
  // The same one-period latency with the laws' compensation (LawGains::latency_periods = 1, the
  // image's default): the desired motion at the time the command acts and the strut state
  // predicted over the latency. With the in-flight commands through the nominal mass matrix
  // (kModel, the default) Table 2's boundary layers (eps x 1) are stable again and the ordering
  // of Fig. 4 holds; CF-FF and P-FF come within 15 % of their no-latency errors. With the
  // observer's velocity alone (kObserver) P-SM still oscillates: the observer's velocity has no
  // phase lead above its bandwidth (see hexapod_laws.hpp). P-SM' (eps / 4) stays unstable with
  // the latency even compensated: reported.
  using control::hexapod::LatencyPrediction;
  for (const TaskKind kind : {TaskKind::kCircle, TaskKind::kSquare}) {
    const char* name = kind == TaskKind::kCircle ? "circle +T comp" : "square +T comp";
    const Result cf0 = run(Law::kCfFf, kind, 1.2, 0.5);
    const Result pff0 = run(Law::kPFf, kind, 1.2, 0.5);
    const Result psm0 = run(Law::kPSm, kind, 1.2, 0.5);
    const Result cf = run(Law::kCfFf, kind, 1.2, 0.5, 1.0, 1.0, true, 1);
    const Result pff = run(Law::kPFf, kind, 1.2, 0.5, 1.0, 1.0, true, 1);
    const Result psm = run(Law::kPSm, kind, 1.2, 0.5, 1.0, 1.0, true, 1);
    const Result prime = run(Law::kPSmPrime, kind, 1.2, 0.5, 1.0, 1.0, true, 1);
    const Result psm_obs =
        run(Law::kPSm, kind, 1.2, 0.5, 1.0, 1.0, true, 1, LatencyPrediction::kObserver);
    const Result pff_obs =
        run(Law::kPFf, kind, 1.2, 0.5, 1.0, 1.0, true, 1, LatencyPrediction::kObserver);
    report(name, Law::kCfFf, cf);
    report(name, Law::kPFf, pff);
    report(name, Law::kPSm, psm);
    report(name, Law::kPSmPrime, prime);
    report("  kObserver", Law::kPFf, pff_obs);
    report("  kObserver", Law::kPSm, psm_obs);
    std::printf("%s: ratio to no latency cf-ff %.3f p-ff %.3f p-sm %.3f\n", name,
                cf.rms_norm / cf0.rms_norm, pff.rms_norm / pff0.rms_norm,
                psm.rms_norm / psm0.rms_norm);
    EXPECT_GT(cf.rms_norm, pff.rms_norm) << name;
    EXPECT_GT(pff.rms_norm, psm.rms_norm) << name;
    EXPECT_LT(cf.rms_norm, 1.15 * cf0.rms_norm) << name;
    EXPECT_LT(pff.rms_norm, 1.15 * pff0.rms_norm) << name;
    EXPECT_LT(psm.rms_norm, 2.0 * psm0.rms_norm) << name;
    EXPECT_LT(psm.observer_rms, 2.0 * psm0.observer_rms) << name;  // no oscillation
    EXPECT_GT(psm_obs.observer_rms, 10.0 * psm.observer_rms) << name;
    EXPECT_GT(psm_obs.rms_norm, 3.0 * psm.rms_norm) << name;
  }
  // offset: with the compensation P-SM' (eps / 4) oscillates, so Fig. 8's overshoot ordering is
  // not restored in this simulation either (printed)
  for (const Law l : {Law::kPSm, Law::kPSmPrime}) {
    const Result r = run(l, TaskKind::kSquareOffset, 1.2, 0.6, 1.0, 1.0, true, 1);
    report("offset +T comp", l, r);
    std::printf("               overshoot %.1f um\n", r.overshoot * 1e6);
  }
}

}  // namespace

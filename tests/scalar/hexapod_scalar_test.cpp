// Seed 003's hexapod laws in float beside the same laws in double (issue 8, item 3): P-SM and
// CF-FF on the circle (the proposed law and the classic baseline), each instantiation in closed
// loop against its own copy of the hexapod tests' simulated machine (tests/hexapod/sim_hexapod.hpp:
// the firmware's rigid model integrated in the twist, Table 1's true friction with a sharp sign).
// The measurement noise and quantisation of the simulated Hall sensor are switched off here, so
// that the only difference between the runs is the law's scalar type. The nominal model is the
// closed-loop tests' (p_hat of the documented simplification, p_f_bar = p_f_hat / 2).
//
// Bound. u = 2^-24 is float's unit roundoff. To first order the float law differs from the
// double one by the rounding of what it reads: the measured strut lengths, |dq| <= u q_max with
// q_max = 0.56 m (the longest strut on the circle is 0.5075 m, asserted; the IK at home gives
// 0.50 m, StrutLengthScale), times the law's stiffness S_law to a position step:
//   CF-FF: K_P + K_D / T = 38000 + 1000 / 5e-4 = 2.04e6 N/m (the difference quotient amplifies
//     the rounding by 1 / T).
//   P-SM: e enters s1 - s2 with Lambda_1, ehat with L_D - Lambda_2 = l_D ((15)-(16)), so
//     dsigma_i <= (Lambda_1 + l_D) u q_max = 222 u q_max; (15) gives K_D dsigma and (37) inside
//     the layer dF_j = sum_k A_f(j, k) (rho_k / eps_k) sum_i A_f(i, k) dsigma_i (Y_f = A_f^T
//     sigma, (38)), so S_law = (K_D + max_j sum_k |A_f(j, k)| (rho_k / eps_k) sum_i |A_f(i, k)|)
//     222, the sum evaluated on the double run's A_f of the desired motion (the hand estimate
//     with the strut columns alone, (1400 + 880 + 390) 222 = 5.9e5 N/m, is the floor; the passive
//     joints' columns, rho / eps = 105 to 119 over J^T g, make it larger: 1.5 N of bound here).
// The float model's own rounding (IK, K, the regressors, the LU of K^T: 82 u relative in A
// measured, FloatModelBesideDouble) times the feedforward adds c u F_ref with c of order 10,
// F_ref = max |F_double|. Allowance 4 for the law's own states (observer, integrals) as in
// side_by_side_test.cpp. Asserted, the float law fed the double run's measurements (open loop on
// the same inputs), in every cycle away from a switch of the law:
//   max_k |F_f(k) - F_d(k)| <= 4 (S_law q_max + 10 F_ref) u.
// Switches: sgn of the desired strut and passive joint rates in A_f ((33)-(34)) and, for P-SM,
// (37)'s layer edge |Y_f,k| = eps_k. Within kSignBand of one the two scalar types may take
// different branches and the effort jumps by up to sum_k |A_f(j, k)| (2 p_f_bar,k + 2 rho_k);
// such cycles must be under 5% of the run and their difference within that jump plus the bound.
// Measured: P-SM 0.55 N (bound 1.51 N), CF-FF 0.12 N (bound 0.27 N), 54 switch cycles of 2400,
// at most 0.07 of the jump bound there.
// In closed loop (each law against its own machine) a branch taken differently at a switch moves
// the plant, and the true friction's sharp sign amplifies it at the next velocity reversal (the
// double law fed its inputs rounded to float separates from the exact run by 0.47 to 0.63 N and
// 0.7 to 1.2 um as well): there the assertion is the tracking itself, the RMS true error after
// 0.5 s the same within 1% (P-SM 53.598 against 53.599 um, CF-FF 305.54 against 305.55 um) and
// the true error norms apart by at most kClosedLoopError = 10 um in every cycle (measured 1.1
// and 2.7 um; the efforts apart by up to 14 N at the switches).
//
// Float really computes in float: the state accessors of the float instantiation are float
// (static_asserts), and its efforts differ from the double law's on the same inputs by more than
// one float ulp of the run's force scale, which no double evaluation could.
//
// No heap use in the float path: 10,000 update() calls of each float law (P-SM, CF-FF, P-FF)
// with the allocation counters of tests/common on.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <type_traits>

#include "../hexapod/hex_fixtures.hpp"
#include "../hexapod/sim_hexapod.hpp"
#include "alloc_hooks.hpp"
#include "control/hexapod/hexapod_laws.hpp"
#include "control/hexapod/hexapod_trajectory.hpp"
#include "models/hexapod/hexapod_model.hpp"

namespace {

namespace hm = models::hexapod;
using control::hexapod::HexapodController;
using control::hexapod::HexapodControllerT;
using control::hexapod::HexapodTrajectory;
using control::hexapod::Law;
using control::hexapod::LawGains;
using control::hexapod::NominalModel;
using control::hexapod::TaskKind;
using control::hexapod::TaskSpec;

constexpr double kU = 0x1p-24;  // float's unit roundoff
constexpr double kT = 5e-4;     // 2 kHz
constexpr double kQMax = 0.56;  // longest strut on the circle [m] (checked below)
constexpr double kAllowance = 4.0;
constexpr double kSignBand = 1e-4;         // [m/s, rad/s, Y_f's unit], see run()
constexpr double kClosedLoopError = 1e-5;  // [m], see the top of the file
// Stiffness of each law to a step of the measured lengths (derivation at the top) [N/m].
constexpr double kStiffPSm = (1400.0 + 880.0 + 390.0) * (42.0 + 180.0);
constexpr double kStiffCfFf = 38000.0 + 1000.0 / kT;

static_assert(
    std::is_same_v<std::remove_cvref_t<decltype(std::declval<HexapodControllerT<float>>().qhat())>,
                   hm::Vec6T<float>>);
static_assert(
    std::is_same_v<std::remove_cvref_t<decltype(std::declval<HexapodControllerT<float>>().u_c())>,
                   hm::Vec6T<float>>);
static_assert(std::is_same_v<HexapodController, HexapodControllerT<double>>);

NominalModel nominal() { return hexfix::test_nominal(); }

struct Trace {
  // per cycle: efforts, the shadow law's efforts and the true error norm
  std::array<std::array<double, 6>, 2400> f{};
  std::array<std::array<double, 6>, 2400> f_shadow{};
  std::array<bool, 2400> ambiguous{};  ///< a sign of the law is within rounding of a switch
  std::array<double, 2400> jump{};     ///< the largest effort jump such a switch can make [N]
  double se = 0.0;                     ///< sum of |e|^2 after the ramp
  int n = 0;
  std::array<double, 2400> e{};
  std::array<double, hm::kFrictionParams> pf_bar{};
  double stiff_sm = 0.0;  ///< K_D + (37)'s in-layer gain through A_f, max over the run [N s/m]
  double q_max = 0.0;     ///< longest measured strut
  double f_ref = 0.0;     ///< max |F|
};

constexpr int kCycles = 2400;  // 1.2 s: the hold, the 0.3 s ramp and 0.85 s at 8.3 Hz

/// Runs one law in closed loop on the circle; round_inputs: the measured lengths are rounded to
/// float before the law reads them.
template <class Ctrl, class Shadow>
void run(Ctrl& c, Shadow* shadow, bool round_inputs, Trace& tr) {
  hexsim::SimHexapod sim;
  sim.noise_m = 0.0;
  sim.resolution_m = 0.0;
  double q[6], qd[6] = {}, eff[6] = {}, effort[6] = {}, tel[24] = {};
  bool fresh[6] = {true, true, true, true, true, true};
  for (int k = 0; k < kCycles; ++k) {
    const hm::Vec6 qm = sim.measure();
    for (int j = 0; j < 6; ++j) {
      q[j] = round_inputs ? static_cast<double>(static_cast<float>(qm(j))) : qm(j);
      tr.q_max = std::max(tr.q_max, qm(j));
    }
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
    if (shadow != nullptr) {
      // the other instantiation on the very same measurements (open loop): its efforts
      double es[6] = {}, ts[24] = {};
      if (k == 0) shadow->start(in);
      runtime::ControlOutput os{std::span<double>(es, 6), std::span<double>(ts, 24)};
      shadow->update(in, os);
      for (int j = 0; j < 6; ++j)
        tr.f_shadow[static_cast<std::size_t>(k)][static_cast<std::size_t>(j)] = es[j];
    }
    runtime::ControlOutput out{std::span<double>(effort, 6), std::span<double>(tel, 24)};
    c.update(in, out);
    {
      // The law's discontinuities: sgn of the desired strut and passive joint rates in A_f
      // ((33)-(34)) and, for P-SM, (37)'s layer edge |Y_f,k| = eps_k. Within kSignBand of one the
      // two scalar types may take different branches; the jump is then at most
      // sum_k |A_f(j, k)| (2 p_f_bar,k + 2 rho_k) per strut (the sign of p_f_bar's term flips,
      // u_f,k goes from one side to the other).
      const auto& ev = c.desired();
      double m = 1e9;
      for (int j = 0; j < 6; ++j) {
        for (double x : {static_cast<double>(ev.qd(j)), static_cast<double>(ev.alpha_rate(j)),
                         static_cast<double>(ev.beta_rate(j))}) {
          if (x != 0.0) m = std::min(m, std::abs(x));  // exact zeros (at rest) agree
        }
      }
      bool amb = m < kSignBand;
      const bool sm = c.law() == Law::kPSm;
      for (int kk = 0; sm && kk < hm::kFrictionParams; ++kk) {
        const double y = std::abs(static_cast<double>(c.y_f()(kk)));
        if (std::abs(y - c.eps()[static_cast<std::size_t>(kk)]) < kSignBand) amb = true;
      }
      double jmax = 0.0;
      for (int j = 0; j < 6; ++j) {
        double jj = 0.0;
        for (int kk = 0; kk < hm::kFrictionParams; ++kk) {
          const double w = 2.0 * tr.pf_bar[static_cast<std::size_t>(kk)] +
                           (sm ? 2.0 * c.gains().rho[static_cast<std::size_t>(kk)] : 0.0);
          jj += std::abs(static_cast<double>(ev.af(j, kk))) * w;
        }
        jmax = std::max(jmax, jj);
        // (37) inside the layer: dF_j = sum_k A_f(j, k) (rho_k / eps_k) sum_i A_f(i, k) dsigma_i
        double st = c.gains().kd;
        for (int kk = 0; sm && kk < hm::kFrictionParams; ++kk) {
          double col = 0.0;
          for (int i = 0; i < 6; ++i) col += std::abs(static_cast<double>(ev.af(i, kk)));
          st += std::abs(static_cast<double>(ev.af(j, kk))) *
                (c.gains().rho[static_cast<std::size_t>(kk)] /
                 c.eps()[static_cast<std::size_t>(kk)]) *
                col;
        }
        tr.stiff_sm = std::max(tr.stiff_sm, st);
      }
      tr.ambiguous[static_cast<std::size_t>(k)] = amb;
      tr.jump[static_cast<std::size_t>(k)] = jmax;
    }
    hm::Vec6 u;
    for (int j = 0; j < 6; ++j) {
      u(j) = effort[j];
      tr.f[static_cast<std::size_t>(k)][static_cast<std::size_t>(j)] = effort[j];
      tr.f_ref = std::max(tr.f_ref, std::abs(effort[j]));
    }
    hm::Vec6 ref;
    for (int j = 0; j < 6; ++j) ref(j) = static_cast<double>(c.reference_q()(j));
    tr.e[static_cast<std::size_t>(k)] = (sim.q_true - ref).norm();
    if (in.t_s >= 0.5) {
      tr.se += tr.e[static_cast<std::size_t>(k)] * tr.e[static_cast<std::size_t>(k)];
      ++tr.n;
    }
    sim.step(u, kT);
  }
}

struct Diff {
  double df = 0.0;  ///< max |F_a - F_b| [N]
  double de = 0.0;  ///< max | |e_a| - |e_b| | [m]
};

Diff diff(const Trace& a, const Trace& b) {
  Diff d;
  for (std::size_t k = 0; k < kCycles; ++k) {
    for (std::size_t j = 0; j < 6; ++j) d.df = std::max(d.df, std::abs(a.f[k][j] - b.f[k][j]));
    d.de = std::max(d.de, std::abs(a.e[k] - b.e[k]));
  }
  return d;
}

void side_by_side(Law law, double stiffness) {
  const NominalModel nom = nominal();
  const LawGains gains;
  const HexapodTrajectory traj{TaskSpec{}};
  static Trace td, tf, tr;  // large: not on the stack
  td = Trace{};
  for (int kk = 0; kk < hm::kFrictionParams; ++kk)
    td.pf_bar[static_cast<std::size_t>(kk)] = nom.pf_bar(kk);
  tf = Trace{};
  tr = Trace{};
  {
    HexapodController c(law, gains, nom, traj);
    HexapodControllerT<float> shadow(law, gains, nom, traj);
    run(c, &shadow, false, td);
  }
  {
    HexapodControllerT<float> c(law, gains, nom, traj);
    run(c, static_cast<HexapodController*>(nullptr), false, tf);
  }
  {
    HexapodController c(law, gains, nom, traj);
    run(c, static_cast<HexapodController*>(nullptr), true, tr);
  }
  ASSERT_LE(td.q_max, kQMax);
  const Diff fd = diff(tf, td);
  const Diff rd = diff(tr, td);
  // P-SM: the stiffness from the run's own A_f (the derivation's sum, evaluated), if larger
  const double stiff =
      law == Law::kPSm ? std::max(stiffness, td.stiff_sm * (42.0 + 180.0)) : stiffness;
  const double bound_f = kAllowance * (stiff * kQMax + 10.0 * td.f_ref) * kU;
  // float law on the double run's measurements: away from the switches, and at them
  double df_open = 0.0, df_switch_excess = 0.0;
  int n_amb = 0;
  for (std::size_t k = 0; k < kCycles; ++k) {
    double d = 0.0;
    for (std::size_t j = 0; j < 6; ++j) d = std::max(d, std::abs(td.f_shadow[k][j] - td.f[k][j]));
    if (td.ambiguous[k]) {
      ++n_amb;
      df_switch_excess = std::max(df_switch_excess, d / (td.jump[k] + bound_f));
    } else {
      df_open = std::max(df_open, d);
    }
  }
  const double rms_d = std::sqrt(td.se / td.n), rms_f = std::sqrt(tf.se / tf.n);

  std::printf(
      "%-6s F_ref %.1f N  q_max %.4f m\n"
      "  same inputs (open loop):  max|dF| %.3e N (%.0f u F_ref; bound %.3e N)\n"
      "  closed loop, float - double: max|dF| %.3e N  max|d|e|| %.3e m  rms|e| %.3f vs %.3f um\n"
      "  closed loop, rounded-input double - double: max|dF| %.3e N  max|d|e|| %.3e m\n",
      control::hexapod::to_string(law), td.f_ref, td.q_max, df_open, df_open / (kU * td.f_ref),
      bound_f, fd.df, fd.de, rms_f * 1e6, rms_d * 1e6, rd.df, rd.de);
  // float really float: the efforts differ by more than one float ulp of the force scale
  EXPECT_GT(df_open, kU * td.f_ref);
  // the derived first-order bound, on the same inputs
  EXPECT_LE(df_open, bound_f);
  std::printf("  switch cycles %d of %d, largest difference there %.3f of the jump bound\n", n_amb,
              kCycles, df_switch_excess);
  EXPECT_LE(n_amb, kCycles / 20);
  EXPECT_LE(df_switch_excess, 1.0);
  // in closed loop: the same tracking (RMS of the true error after the ramp within 1%) and the
  // true errors apart by at most kClosedLoopError (see the top of the file)
  EXPECT_LE(std::abs(rms_f - rms_d), 0.01 * rms_d);
  EXPECT_LE(fd.de, kClosedLoopError);
}

TEST(HexapodScalar, PSmCircleFloatBesideDouble) { side_by_side(Law::kPSm, kStiffPSm); }

TEST(HexapodScalar, CfFfCircleFloatBesideDouble) { side_by_side(Law::kCfFf, kStiffCfFf); }

TEST(HexapodScalar, StrutLengthScale) {
  // q_max of the bound: independent IK of the home pose, |o + pP_j - b_j| for strut 0 (b at
  // -12 deg on r_b = 0.3, p at -48 deg on r_p = 0.12, z = 0.45), then the circle's 20 mm
  const double pi = 3.14159265358979323846;
  const double bx = 0.3 * std::cos(-12.0 * pi / 180), by = 0.3 * std::sin(-12.0 * pi / 180);
  const double px = 0.12 * std::cos(-48.0 * pi / 180), py = 0.12 * std::sin(-48.0 * pi / 180);
  const double l = std::sqrt((px - bx) * (px - bx) + (py - by) * (py - by) + 0.45 * 0.45);
  EXPECT_NEAR(l, 0.50, 0.01);
  EXPECT_LT(l + 0.02, kQMax);
}

TEST(HexapodScalar, FloatModelBesideDouble) {
  // One model evaluation on the circle at full speed: the float regressors against the double
  // ones, relative to the double's scale; the float evaluation is float (types) and valid.
  const hm::Kinematics kd = hm::make_kinematics(hm::Geometry{});
  const hm::KinematicsT<float> kf = kd.cast<float>();
  const control::hexapod::HexapodTrajectory td{TaskSpec{}};
  const control::hexapod::HexapodTrajectoryT<float> tf{TaskSpec{}};
  double worst_q = 0.0, worst_a = 0.0;
  for (int k = 0; k < 2400; k += 37) {
    hm::Motion md;
    hm::MotionT<float> mf;
    td.at(k * kT, md);
    tf.at(k * kT, mf);
    hm::Evaluation ed;
    hm::EvaluationT<float> ef;
    hm::evaluate(kd, md, ed);
    hm::evaluate(kf, mf, ef);
    ASSERT_TRUE(ed.valid);
    ASSERT_TRUE(ef.valid);
    worst_q = std::max(worst_q, (ef.q.cast<double>() - ed.q).cwiseAbs().maxCoeff());
    worst_a = std::max(
        worst_a, (ef.a.cast<double>() - ed.a).cwiseAbs().maxCoeff() / ed.a.cwiseAbs().maxCoeff());
  }
  std::printf("model: max|dq| %.3e m (%.1f u q_max), max|dA|/|A| %.1f u\n", worst_q,
              worst_q / (kU * kQMax), worst_a / kU);
  // IK: the pose (rounded, u 0.45 m), R pP_j and the norm: a few u q_max; the regressor: the
  // LU of K^T (condition of K^T of order 10 at home) times a few u
  EXPECT_LT(worst_q, 8.0 * kU * kQMax);
  EXPECT_LT(worst_a, 1000.0 * kU);
  EXPECT_GT(worst_a, 0.0);
}

TEST(HexapodScalar, FloatLawsMakeNoHeapAllocation) {
  EXPECT_GE(mc_test::allocations_in([] {
              int* volatile p = new int(7);
              delete p;
            }),
            1U);
  const NominalModel nom = nominal();
  for (Law law : {Law::kPSm, Law::kCfFf, Law::kPFf}) {
    HexapodControllerT<float> c(law, LawGains{}, nom, HexapodTrajectory{TaskSpec{}});
    double q[6], qd[6] = {}, fb[6] = {}, effort[6] = {}, tel[24] = {};
    bool fresh[6] = {true, true, true, true, true, true};
    hm::Evaluation ev;
    runtime::ControlInput in;
    in.q = std::span<const double>(q, 6);
    in.qd = std::span<const double>(qd, 6);
    in.effort = std::span<const double>(fb, 6);
    in.fresh = std::span<const bool>(fresh, 6);
    in.period_s = kT;
    const hm::Kinematics kin = hm::make_kinematics(hm::Geometry{});
    const HexapodTrajectory traj{TaskSpec{}};
    hm::Motion m;
    traj.at(0.0, m);
    hm::evaluate(kin, m, ev);
    for (int j = 0; j < 6; ++j) q[j] = ev.q(j);
    runtime::ControlOutput out{std::span<double>(effort, 6), std::span<double>(tel, 24)};
    c.idle(in, out.telemetry);
    c.start(in);
    double checksum = 0.0;
    const std::uint64_t n = mc_test::allocations_in([&] {
      for (std::uint64_t k = 0; k < 10'000; ++k) {
        in.cycle = k;
        in.run_cycle = k;
        in.t_s = static_cast<double>(k) * kT;
        for (int j = 0; j < 6; ++j) q[j] = ev.q(j) + 1e-4 * std::sin(in.t_s * (j + 1));
        c.update(in, out);
        checksum += effort[0];
      }
    });
    EXPECT_TRUE(std::isfinite(checksum));
    EXPECT_EQ(n, 0U) << control::hexapod::to_string(law);
  }
}

}  // namespace

// Fixed-point observer (16) and K_D (s1 - s2) of seed 003 (fixed_control/hexapod_observer_q.hpp)
// against the double law: by hand on exactly representable values, at saturation, over the
// committed P-SM runs on the circle and the square (golden vectors, also replayed on the MCU
// images), and in closed loop over 1 s of each motion on the hexapod tests' simulated machine,
// where the Q formats' range assumptions are measured (that part is built into its own binary,
// MC_OBSERVER_Q_CLOSED_LOOP, outside the sanitizer pass: about 100 s under ASan). The error bound's
// ingredients (the observer's error system) are checked on their own.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>

#include "../hexapod/sim_hexapod.hpp"
#include "control/hexapod/hexapod_laws.hpp"
#include "fixed_control/hexapod_observer_q.hpp"
#include "golden/hexapod_observer_circle.inc"
#include "golden/hexapod_observer_square.inc"
#include "mcu_golden/golden_cases.hpp"

namespace {

namespace fc = fixed_control;
using Axes = std::array<fc::QLen, fc::kHexapodAxes>;

// seed 003 Table 2 observer and K_D gains, 2 kHz
constexpr double kLd = 180.0;
constexpr double kL1 = 42.0;
constexpr double kL2 = 42.0;
constexpr double kKd = 1400.0;
constexpr double kT = 5e-4;

Axes quantize(const double* x, math::QStatus& st) {
  Axes a{};
  for (int j = 0; j < fc::kHexapodAxes; ++j) a[j] = st.take(fc::QLen::from_double(x[j]));
  return a;
}

TEST(HexapodObserverQ, DyadicCaseMatchesTheRecurrenceExactly) {
  // T = 2^-11 and dyadic lengths: every intermediate value of three steps is exact in double and
  // in the Q formats, so the states must agree bit for bit with the recurrence written out here,
  // and u_a must be the exact value rounded once to Q12.20 (ties away from zero).
  fc::HexapodObserverQ obs;
  ASSERT_EQ(obs.configure(kLd, kL1, kL2, kKd, std::ldexp(1.0, -11)), math::kQOk);
  double q_d[6] = {0.5, 0.25, 0.375, 0.5, 0.5, 0.5};
  double q[6] = {0.5 + std::ldexp(1.0, -10), 0.25 - std::ldexp(3.0, -12), 0.375, 0.5, 0.5, 0.5};
  math::QStatus st;
  ASSERT_EQ(obs.reset(quantize(q, st), quantize(q_d, st)), math::kQOk);
  double dq[6], dz[6];
  for (int j = 0; j < 6; ++j) {
    dq[j] = q[j] - q_d[j];
    dz[j] = 0.0;
  }
  const double t = std::ldexp(1.0, -11);
  for (int k = 0; k < 3; ++k) {
    q[0] += std::ldexp(1.0, -12);
    q[1] += std::ldexp(5.0, -14);
    q_d[2] += std::ldexp(1.0, -9);
    const fc::HexapodObserverStepQ r = obs.step(quantize(q, st), quantize(q_d, st));
    ASSERT_TRUE(st.ok());
    ASSERT_EQ(r.flags, math::kQOk);
    for (int j = 0; j < 6; ++j) {
      const double e = q[j] - q_d[j];
      const double ehat = e - dq[j];
      const double sigma = dz[j] + kLd * ehat + kL1 * e;
      const double u = -kKd * sigma;
      const double u_raw = std::round(std::ldexp(u, 20));  // std::round: ties away from zero
      EXPECT_EQ(r.u_a[j].raw, static_cast<std::int32_t>(u_raw)) << "step " << k << " axis " << j;
      EXPECT_EQ(r.edot_hat[j].to_double(), dz[j] + (kLd + kL2) * ehat);
      dq[j] += t * (dz[j] + (kLd + kL2) * ehat);
      dz[j] += t * (kLd * kL2 * ehat);
      EXPECT_EQ(obs.dq()[j].to_double(), dq[j]) << "step " << k << " axis " << j;
      EXPECT_EQ(obs.dz()[j].to_double(), dz[j]) << "step " << k << " axis " << j;
    }
  }
  // the first step by hand (axis 0): e = 2^-10 + 2^-12, ehat = 2^-12, dz = 0:
  // u_a = -1400 (180 + 42 * 5) / 4096 = -133.30078125 N
  fc::HexapodObserverQ o2;
  (void)o2.configure(kLd, kL1, kL2, kKd, t);
  const double qa[6] = {0.5 + std::ldexp(1.0, -10), 0.5, 0.5, 0.5, 0.5, 0.5};
  const double qb[6] = {0.5 + std::ldexp(5.0, -12), 0.5, 0.5, 0.5, 0.5, 0.5};
  const double qdd[6] = {0.5, 0.5, 0.5, 0.5, 0.5, 0.5};
  (void)o2.reset(quantize(qa, st), quantize(qdd, st));
  EXPECT_EQ(o2.step(quantize(qb, st), quantize(qdd, st)).u_a[0].to_double(), -133.30078125);
}

TEST(HexapodObserverQ, SaturationIsReportedNotSilent) {
  // e = 7.9 m asks for u_a = -1400 * (180 + 42) * 7.9 N, far beyond Q12.20's -2048 N.
  fc::HexapodObserverQ obs;
  (void)obs.configure(kLd, kL1, kL2, kKd, kT);
  const double zero[6] = {};
  double q[6] = {};
  q[3] = 7.9;
  math::QStatus st;
  (void)obs.reset(quantize(zero, st), quantize(zero, st));
  const fc::HexapodObserverStepQ r = obs.step(quantize(q, st), quantize(zero, st));
  EXPECT_TRUE(st.ok());  // the inputs fit Q4.60
  EXPECT_EQ(r.u_a[3], fc::QForce::min());
  EXPECT_NE(r.flags & math::kQSatLow, 0);
  EXPECT_EQ(r.u_a[0].raw, 0);
}

TEST(HexapodObserverQ, ErrorSystemOfTheBound) {
  // The bound's premises: A = [1 - T L_D, T; -T L_P, 1] has the eigenvalues 1 - T l_D and
  // 1 - T Lambda_2 (the Euler images of the continuous poles -l_D, -Lambda_2), and S = sum_j
  // |A^j| is finite; the part of the bound beyond the final rounding is below 1e-9 N.
  Eigen::Matrix2d a;
  a << 1.0 - kT * (kLd + kL2), kT, -kT * kLd * kL2, 1.0;
  const Eigen::EigenSolver<Eigen::Matrix2d> es(a);
  double ev[2] = {es.eigenvalues()(0).real(), es.eigenvalues()(1).real()};
  if (ev[0] > ev[1]) std::swap(ev[0], ev[1]);
  EXPECT_NEAR(ev[0], 1.0 - kT * kLd, 1e-12);
  EXPECT_NEAR(ev[1], 1.0 - kT * kL2, 1e-12);
  EXPECT_NEAR(es.eigenvalues()(0).imag(), 0.0, 1e-12);
  Eigen::Matrix2d s = Eigen::Matrix2d::Zero();
  Eigen::Matrix2d p = Eigen::Matrix2d::Identity();
  for (int j = 0; j < 5000; ++j) {
    s += p.cwiseAbs();
    p = p * a;
  }
  EXPECT_LT(p.cwiseAbs().maxCoeff(), 1e-30);  // converged
  std::printf("S = [%.4g %.4g; %.4g %.4g]\n", s(0, 0), s(0, 1), s(1, 0), s(1, 1));
  const double bound =
      fc::hexapod_observer_q_error_bound(kLd, kL1, kL2, kKd, kT, fc::HexapodObserverRanges{});
  const double rest = bound - std::ldexp(1.0, -21);
  std::printf("bound %.6g N: 2^-21 + %.3g N\n", bound, rest);
  EXPECT_GT(rest, 0.0);
  EXPECT_LT(rest, 1e-9);
  // Its dominant non-rounding term by hand: K_D l_D S00 T L_D |de| with |de| = 2^-60 (the
  // quantized inputs through the observer) must be inside it.
  EXPECT_GT(rest, kKd * kLd * s(0, 0) * kT * (kLd + kL2) * std::ldexp(1.0, -60));
}

struct Ranges {
  double e = 0, ehat = 0, dq = 0, dz = 0, edot = 0, sigma = 0, lp_ehat = 0, u = 0;
  double q_min = 1e9, q_max = 0, qd_d = 0;
};

struct Compared {
  double max_err = 0.0;
  double max_ratio = 0.0;
  std::uint8_t flags = 0;
  std::size_t failures = 0;
};

/// One step of the comparison; updates the ranges from the Q states.
void compare_step(fc::HexapodObserverQ& obs, const double* q, const double* q_d, const double* ref,
                  double bound, Compared& c, Ranges& rg) {
  math::QStatus st;
  const Axes qq = quantize(q, st);
  const Axes qdq = quantize(q_d, st);
  std::array<double, 6> ehat{};
  for (int j = 0; j < 6; ++j)
    ehat[static_cast<std::size_t>(j)] = q[j] - q_d[j] - obs.dq()[j].to_double();
  const fc::HexapodObserverStepQ r = obs.step(qq, qdq);
  c.flags = static_cast<std::uint8_t>(c.flags | st.flags | r.flags);
  for (int j = 0; j < 6; ++j) {
    const double err = std::fabs(r.u_a[j].to_double() - ref[j]);
    if (!(err <= bound)) ++c.failures;
    c.max_err = std::fmax(c.max_err, err);
    c.max_ratio = std::fmax(c.max_ratio, err / bound);
    const double e = q[j] - q_d[j];
    rg.e = std::fmax(rg.e, std::fabs(e));
    rg.ehat = std::fmax(rg.ehat, std::fabs(ehat[static_cast<std::size_t>(j)]));
    rg.dq = std::fmax(rg.dq, std::fabs(obs.dq()[j].to_double()));
    rg.dz = std::fmax(rg.dz, std::fabs(obs.dz()[j].to_double()));
    rg.edot = std::fmax(rg.edot, std::fabs(r.edot_hat[j].to_double()));
    rg.sigma = std::fmax(rg.sigma, std::fabs(r.u_a[j].to_double()) / kKd);
    rg.lp_ehat = std::fmax(rg.lp_ehat, kLd * kL2 * std::fabs(ehat[static_cast<std::size_t>(j)]));
    rg.u = std::fmax(rg.u, std::fabs(r.u_a[j].to_double()));
    rg.q_min = std::fmin(rg.q_min, q[j]);
    rg.q_max = std::fmax(rg.q_max, q[j]);
  }
}

#ifdef MC_OBSERVER_Q_CLOSED_LOOP
void expect_within_ranges(const Ranges& rg, const char* what) {
  std::printf(
      "%s ranges: q %.4f..%.4f m, |e| %.3g, |ehat| %.3g, |dq| %.3g m, |dz| %.3g, |edot_hat| %.3g, "
      "|s1-s2| %.3g m/s, |L_P ehat| %.3g m/s^2, |u_a| %.3g N, |qdot_d| %.3g m/s\n",
      what, rg.q_min, rg.q_max, rg.e, rg.ehat, rg.dq, rg.dz, rg.edot, rg.sigma, rg.lp_ehat, rg.u,
      rg.qd_d);
  // The ranges stated in the header (they choose the formats), with a factor 2 of margin for
  // the deviations, and the maxima the bound assumes.
  const fc::HexapodObserverRanges assumed;
  EXPECT_GT(rg.q_min, 0.47) << what;
  EXPECT_LT(rg.q_max, 0.53) << what;
  EXPECT_LT(rg.e, 2e-4) << what;
  EXPECT_LT(rg.ehat, 1e-4) << what;
  EXPECT_LT(rg.dq, 2e-4) << what;
  EXPECT_LT(rg.dz, 6e-3) << what;
  EXPECT_LT(rg.edot, 0.026) << what;
  EXPECT_LT(rg.sigma, 0.026) << what;
  EXPECT_LT(rg.lp_ehat, 0.8) << what;
  EXPECT_LT(rg.u, 36.0) << what;
  EXPECT_LT(rg.q_max, assumed.q_max);
  EXPECT_LT(rg.e, assumed.e_max);
  EXPECT_LT(rg.edot, assumed.dz_max);
  EXPECT_LT(rg.qd_d, assumed.qd_d_max);
  // and they are real motions, not zeros
  EXPECT_GT(rg.u, 1.0) << what;
  EXPECT_GT(rg.e, 1e-6) << what;
}
#endif

double bound() {
  return fc::hexapod_observer_q_error_bound(kLd, kL1, kL2, kKd, kT, fc::HexapodObserverRanges{});
}

template <std::size_t N>
void replay_vectors(const double (&in)[N * 12], const double (&out)[N * 6], const char* what) {
  fc::HexapodObserverQ obs;
  ASSERT_EQ(obs.configure(kLd, kL1, kL2, kKd, kT), math::kQOk);
  math::QStatus st;
  ASSERT_EQ(obs.reset(quantize(in, st), quantize(in + 6, st)), math::kQOk);
  Compared c;
  Ranges rg;
  const double b = bound();
  for (std::size_t k = 0; k < N; ++k) {
    compare_step(obs, in + 12 * k, in + 12 * k + 6, out + 6 * k, b, c, rg);
  }
  std::printf(
      "%s vectors, %zu steps: max |u_a(Q) - u_a(double)| %.4g N (%.3f of the bound "
      "%.4g N), flags %u\n",
      what, N, c.max_err, c.max_ratio, b, static_cast<unsigned>(c.flags));
  EXPECT_EQ(c.failures, 0U) << what;
  EXPECT_EQ(c.flags, math::kQOk) << what;
  EXPECT_GT(c.max_err, std::ldexp(1.0, -23)) << what << ": the Q12.20 rounding is really there";
}

TEST(HexapodObserverQ, CommittedCircleAndSquareRunsWithinTheBound) {
  namespace v = mcu_golden::vectors;
  static_assert(v::hexapod_observer_circle::kInputs == 12 &&
                v::hexapod_observer_circle::kOutputs == 6);
  replay_vectors<v::hexapod_observer_circle::kSteps>(v::hexapod_observer_circle::kInput,
                                                     v::hexapod_observer_circle::kOutput, "circle");
  replay_vectors<v::hexapod_observer_square::kSteps>(v::hexapod_observer_square::kInput,
                                                     v::hexapod_observer_square::kOutput, "square");
}

#ifdef MC_OBSERVER_Q_CLOSED_LOOP
TEST(HexapodObserverQ, ClosedLoopCircleAndSquareAgainstTheDoubleLaw) {
  // P-SM in closed loop on the simulated hexapod for 1 s of each motion; at every step the Q
  // loop gets the same measured and desired lengths and must give the double law's
  // -K_D (s1 - s2) within the bound, with no flag.
  for (const auto kind :
       {control::hexapod::TaskKind::kCircle, control::hexapod::TaskKind::kSquare}) {
    const char* what = kind == control::hexapod::TaskKind::kCircle ? "circle" : "square";
    control::hexapod::HexapodController law(
        control::hexapod::Law::kPSm, mcu_golden::hexapod_gains(), mcu_golden::hexapod_nominal(),
        control::hexapod::HexapodTrajectory(mcu_golden::hexapod_task(kind)));
    ASSERT_EQ(law.gains().kd, kKd);
    ASSERT_EQ(law.gains().l_d, kLd);
    mcu_golden::HexapodLawStep stepper(law);
    hexsim::SimHexapod sim;
    fc::HexapodObserverQ obs;
    ASSERT_EQ(obs.configure(kLd, kL1, kL2, kKd, kT), math::kQOk);
    Compared c;
    Ranges rg;
    const double b = bound();
    for (std::size_t k = 0; k < 2000; ++k) {
      const models::hexapod::Vec6 qm = sim.measure();
      double in[6], out[6], q_d[6], ref[6];
      for (int j = 0; j < 6; ++j) in[j] = qm(j);
      stepper(k, in, out);
      for (int j = 0; j < 6; ++j) {
        q_d[j] = law.desired().q(j);
        ref[j] = -kKd * law.sigma()(j);
        rg.qd_d = std::fmax(rg.qd_d, std::fabs(law.desired().qd(j)));
      }
      if (k == 0) {
        math::QStatus st;
        ASSERT_EQ(obs.reset(quantize(in, st), quantize(q_d, st)), math::kQOk);
      }
      compare_step(obs, in, q_d, ref, b, c, rg);
      models::hexapod::Vec6 u;
      for (int j = 0; j < 6; ++j) u(j) = out[j];
      sim.step(u, kT);
    }
    std::printf(
        "%s closed loop, 2000 steps: max |u_a(Q) - u_a(double)| %.6g N (%.4f of the "
        "bound; 2^-21 + %.3g N), flags %u\n",
        what, c.max_err, c.max_ratio, c.max_err - std::ldexp(1.0, -21),
        static_cast<unsigned>(c.flags));
    EXPECT_EQ(c.failures, 0U) << what;
    EXPECT_EQ(c.flags, math::kQOk) << what;
    expect_within_ranges(rg, what);
  }
}
#endif

}  // namespace

// Fixed-point tangential PD of seed 000 (fixed_control/tangential_pd_q.hpp) against the double
// law over the recorded Section 5.1 circle run, by hand, at saturation; and the 32-bit fast path
// of math::mul_to against the 128-bit path it replaces for 32-bit operands.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>

#include "fixed_control/tangential_pd_q.hpp"
#include "golden/tangential_pd.inc"
#include "math/fixed_point.hpp"

namespace {

namespace fc = fixed_control;
namespace vec = mcu_golden::vectors::tangential_pd;

fc::TangentialPdGainsQ gains(double kvt, double kpt) {
  fc::TangentialPdGainsQ g;
  g.kvt = fc::QRate::from_double(kvt).value;
  g.kpt = fc::QRate::from_double(kpt).value;
  return g;
}

fc::TangentialPdInputQ quantize(const double* x, math::QStatus& st) {
  fc::TangentialPdInputQ in;
  in.eps_n = st.take(fc::QEps::from_double(x[0]));
  in.eps_t = st.take(fc::QEps::from_double(x[1]));
  in.deps_n = st.take(fc::QRate::from_double(x[2]));
  in.deps_t = st.take(fc::QRate::from_double(x[3]));
  in.gamma_d = st.take(fc::QRate::from_double(x[4]));
  in.gamma_dd = st.take(fc::QRate::from_double(x[5]));
  return in;
}

TEST(TangentialPdQ, HandComputedExactCase) {
  // Inputs exact in their formats: -9 * 0.25 - 20 * 0.5 - 2 (-2)(-0.5) - 4 * 0.5 - 0.5 * 0.125
  // = -2.25 - 10 - 2 - 2 - 0.0625 = -16.3125, exact in Q12.20: no rounding anywhere.
  const double x[6] = {0.125, 0.5, -0.5, 0.25, -2.0, 0.5};
  math::QStatus st;
  const fc::TangentialPdResultQ r = fc::tangential_pd_q(gains(9.0, 20.0), quantize(x, st));
  EXPECT_TRUE(st.ok());
  EXPECT_EQ(r.flags, math::kQOk);
  EXPECT_EQ(r.tau_eps_t.raw, static_cast<std::int32_t>(-16.3125 * 1048576.0));
}

TEST(TangentialPdQ, OneLsbOfRateMovesTheResultByTheGain) {
  // eps_t' one LSB (2^-20) up with K_Vt = 9: the result moves by exactly 9 LSB of Q12.20.
  const double x0[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  const double x1[6] = {0.0, 0.0, 0.0, std::ldexp(1.0, -20), 0.0, 0.0};
  math::QStatus st;
  const auto g = gains(9.0, 20.0);
  const auto r0 = fc::tangential_pd_q(g, quantize(x0, st));
  const auto r1 = fc::tangential_pd_q(g, quantize(x1, st));
  EXPECT_EQ(r0.tau_eps_t.raw, 0);
  EXPECT_EQ(r1.tau_eps_t.raw, -9);
}

TEST(TangentialPdQ, SaturationIsReportedNotSilent) {
  // eps_t' = 2000 1/s with K_Vt = 9 asks for -18000 1/s^2, beyond Q12.20's -2048.
  const double x[6] = {0.0, 0.0, 0.0, 2000.0, 0.0, 0.0};
  math::QStatus st;
  const auto r = fc::tangential_pd_q(gains(9.0, 20.0), quantize(x, st));
  EXPECT_TRUE(st.ok());  // the inputs themselves fit
  EXPECT_EQ(r.tau_eps_t, fc::QEffort::min());
  EXPECT_NE(r.flags & math::kQSatLow, 0);
}

TEST(TangentialPdQ, CircleRunWithinTheStatedBoundAndNoOverflow) {
  double max_err = 0.0;
  double max_ratio = 0.0;
  double max_ref = 0.0;
  std::uint8_t flags = 0;
  const auto g = gains(9.0, 20.0);
  for (std::size_t k = 0; k < vec::kSteps; ++k) {
    const double* x = vec::kInput + k * vec::kInputs;
    // The recorded output is eq. (17) of the recorded inputs (the law computed it).
    const double ref = vec::kOutput[k];
    ASSERT_NEAR(fc::tangential_pd_double(9.0, 20.0, x[0], x[1], x[2], x[3], x[4], x[5]), ref,
                1e-12 * (1.0 + std::fabs(ref)))
        << "step " << k;
    math::QStatus st;
    const auto r = fc::tangential_pd_q(g, quantize(x, st));
    flags = static_cast<std::uint8_t>(flags | st.flags | r.flags);
    const double err = std::fabs(r.tau_eps_t.to_double() - ref);
    const double bound = fc::tangential_pd_q_error_bound(9.0, 20.0, x[0], x[1], x[2], x[4], x[5]);
    ASSERT_LE(err, bound) << "step " << k;
    max_err = std::fmax(max_err, err);
    max_ratio = std::fmax(max_ratio, err / bound);
    max_ref = std::fmax(max_ref, std::fabs(ref));
  }
  std::printf(
      "tangential PD Q vs double over %zu steps: max |err| %.3g 1/s^2 (%.3g of the "
      "per-step bound), max |tau_eps_t| %.3g, flags %u\n",
      vec::kSteps, max_err, max_ratio, max_ref, static_cast<unsigned>(flags));
  EXPECT_EQ(flags, math::kQOk);  // no saturation anywhere on the circle
  EXPECT_LT(max_err, 2e-5);      // the bound stated in the header
  EXPECT_GT(max_err, 1e-7);      // quantization is really there (not a double path)
  EXPECT_GT(max_ref, 10.0);
}

/// mul_to through 64-bit operand formats (the 128-bit path) for the same values.
template <typename R, typename A, typename B>
math::QResult<R> mul_to_wide(A a, B b) {
  using WA = math::Q<std::int64_t, A::kFracBits>;
  using WB = math::Q<std::int64_t, B::kFracBits>;
  return math::mul_to<R>(WA::from_raw(a.raw), WB::from_raw(b.raw));
}

template <typename R, typename A, typename B>
void expect_same_paths(std::int32_t ra, std::int32_t rb) {
  const A a = A::from_raw(ra);
  const B b = B::from_raw(rb);
  const math::QResult<R> fast = math::mul_to<R>(a, b);
  const math::QResult<R> wide = mul_to_wide<R>(a, b);
  ASSERT_EQ(fast.value.raw, wide.value.raw) << ra << " * " << rb;
  ASSERT_EQ(fast.flags, wide.flags) << ra << " * " << rb;
}

TEST(FixedPointMulTo, ThirtyTwoBitFastPathEqualsTheWidePath) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<std::int32_t> any(INT32_MIN, INT32_MAX);
  const std::int32_t edges[] = {
      0, 1, -1, 2, -2, INT32_MAX, INT32_MIN, INT32_MIN + 1, 1 << 20, -(1 << 20), 0x7FFF, -0x8000};
  for (int i = 0; i < 20000; ++i) {
    const std::int32_t a = i < 144 ? edges[i % 12] : any(rng);
    const std::int32_t b = i < 144 ? edges[i / 12] : any(rng);
    expect_same_paths<math::Q<std::int64_t, 44>, math::Q12_20, math::Q8_24>(a, b);  // exact
    expect_same_paths<math::Q12_20, math::Q12_20, math::Q8_24>(a, b);  // rounds, saturates
    expect_same_paths<math::Q16_48, math::Q1_31, math::Q16_16>(a, b);  // shifted up
    expect_same_paths<math::Q<std::int64_t, 62>, math::Q12_20, math::Q12_20>(a, b);
  }
}

TEST(FixedPointMulTo, FastPathRoundsTiesAwayFromZero) {
  // 1 LSB of Q16.16 times 0.5: exactly half an LSB -> 1 LSB; the negative tie -> -1 LSB.
  const auto half = math::Q1_31::from_raw(1 << 30);
  EXPECT_EQ((math::mul_to<math::Q16_16>(math::Q16_16::from_raw(1), half).value.raw), 1);
  EXPECT_EQ((math::mul_to<math::Q16_16>(math::Q16_16::from_raw(-1), half).value.raw), -1);
  // just below half an LSB rounds down
  const auto below = math::Q1_31::from_raw((1 << 30) - 1);
  EXPECT_EQ((math::mul_to<math::Q16_16>(math::Q16_16::from_raw(1), below).value.raw), 0);
}

}  // namespace

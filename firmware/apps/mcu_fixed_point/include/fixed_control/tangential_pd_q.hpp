// Seed 000's tangential PD in fixed point, for FPU-less parts (Cortex-M3): the per-axis inner
// loop of the contour laws that runs on integers only.
//
// seed 000 eq. (17), with the -gamma'' eps_n term of (13) (zero at a constant feed rate), as in
// control::VcsContourController::step():
//   tau_eps_t = -K_Vt eps_t' - K_Pt eps_t - 2 gamma' eps_n' - gamma'^2 eps_t - gamma'' eps_n
//
// Formats (math/fixed_point.hpp):
//   eps_n, eps_t                 Q8.24  (VCS lengths, |eps| < 128, resolution 6.0e-8)
//   eps_n', eps_t', gamma', gamma''  Q12.20 (rates, |.| < 2048, resolution 9.5e-7)
//   K_Vt, K_Pt                   Q12.20 (the paper's 9 and 20 are exact)
//   accumulator                  Q20.44 in 64 bits: every product of a Q12.20 by a Q8.24
//                                (44 fraction bits) or by a Q12.20 (40, shifted up exactly) is
//                                exact, and so is the sum (|sum| < 2^19)
//   tau_eps_t                    Q12.20, rounded once from the accumulator
// gamma'^2 is rounded to Q12.20 first (the only rounding inside the step besides the last one).
//
// Error against the double law with exact inputs (first order; the test checks it per step):
//   |d tau| <= K_Vt q20 + K_Pt q24 + 2 |eps_n'| q20 + 2 |gamma'| q20 + |eps_t| (2 |gamma'| q20
//              + q20) + gamma'^2 q24 + |eps_n| q20 + |gamma''| q24 + q20  (+ second order)
// with q20 = 2^-21 and q24 = 2^-25 the half-LSBs of the input formats (input quantization, the
// rounding of gamma'^2 and of the result). On the Section 5.1 circle (|gamma'| = 2 pi, |eps_t| <
// 0.53, |eps_n'| < 1.2) that is below 2e-5 1/s^2 (tests/mcu/tangential_pd_q_test.cpp).
// Every operation saturates and reports it: the step's flags are the sticky QStatus of the chain.
#pragma once

#include <cstdint>

#include "math/fixed_point.hpp"

namespace fixed_control {

using QEps = math::Q8_24;
using QRate = math::Q12_20;
using QAcc = math::Q<std::int64_t, 44>;
using QEffort = math::Q12_20;

struct TangentialPdGainsQ {
  QRate kvt{};  ///< K_Vt [1/s]
  QRate kpt{};  ///< K_Pt [1/s^2]
};

struct TangentialPdInputQ {
  QEps eps_n{};
  QEps eps_t{};
  QRate deps_n{};
  QRate deps_t{};
  QRate gamma_d{};   ///< gamma' [rad/s]
  QRate gamma_dd{};  ///< gamma'' [rad/s^2]
};

struct TangentialPdResultQ {
  QEffort tau_eps_t{};              ///< [1/s^2]
  std::uint8_t flags = math::kQOk;  ///< math::QFlag bits of the whole step
};

/// seed 000 eq. (17) (+ the -gamma'' eps_n of (13)) in fixed point.
[[nodiscard]] inline TangentialPdResultQ tangential_pd_q(const TangentialPdGainsQ& g,
                                                         const TangentialPdInputQ& in) {
  math::QStatus st;
  const QRate gd2 = st.take(math::mul(in.gamma_d, in.gamma_d));                 // gamma'^2, rounded
  const QRate two_gd = st.take(math::add(in.gamma_d, in.gamma_d));              // 2 gamma', exact
  QAcc acc = st.take(math::mul_to<QAcc>(g.kvt, in.deps_t));                     // K_Vt eps_t'
  acc = st.take(math::add(acc, st.take(math::mul_to<QAcc>(g.kpt, in.eps_t))));  // K_Pt eps_t
  acc = st.take(math::add(acc, st.take(math::mul_to<QAcc>(two_gd, in.deps_n))));
  acc = st.take(math::add(acc, st.take(math::mul_to<QAcc>(gd2, in.eps_t))));
  acc = st.take(math::add(acc, st.take(math::mul_to<QAcc>(in.gamma_dd, in.eps_n))));
  TangentialPdResultQ r;
  r.tau_eps_t = st.take(math::q_cast<QEffort>(st.take(math::neg(acc))));
  r.flags = st.flags;
  return r;
}

/// The same law in double (the reference; also what an FPU-less part runs in software).
[[nodiscard]] inline double tangential_pd_double(double kvt, double kpt, double eps_n, double eps_t,
                                                 double deps_n, double deps_t, double gd,
                                                 double gdd) {
  return -kvt * deps_t - kpt * eps_t - 2.0 * gd * deps_n - gd * gd * eps_t - gdd * eps_n;
}

/// The first-order error bound of the header for one step (inputs in double) [1/s^2].
[[nodiscard]] inline double tangential_pd_q_error_bound(double kvt, double kpt, double eps_n,
                                                        double eps_t, double deps_n, double gd,
                                                        double gdd) {
  const double q20 = math::pow2(-21);
  const double q24 = math::pow2(-25);
  auto a = [](double v) { return v < 0.0 ? -v : v; };
  const double first = kvt * q20 + kpt * q24 + 2.0 * a(deps_n) * q20 + 2.0 * a(gd) * q20 +
                       a(eps_t) * (2.0 * a(gd) * q20 + q20) + gd * gd * q24 + a(eps_n) * q20 +
                       a(gdd) * q24 + q20;
  // second-order products of two half-LSBs, and the double reference's own rounding
  const double second = 8.0 * q20 * q20 + 1e-14 * (1.0 + kvt + kpt + gd * gd);
  return first + second;
}

}  // namespace fixed_control

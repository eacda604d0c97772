// Seed 003's per-axis inner loop in fixed point, for FPU-less parts (Cortex-M3): the
// Berghuis-Nijmeijer velocity observer (16) and the K_D (s1 - s2) term of (15)/(36), as
// control::hexapod::HexapodController integrates them (hexapod_laws.hpp, latency_periods = 0, the
// seed's convention): in deviation from the desired motion, per strut,
//   e    = q_a - q_a,d                      (measured minus desired length)
//   ehat = e - dq                           (= q_a - qhat_a; dq = qhat_a - q_a,d)
//   s1 - s2 = dz + l_D ehat + Lambda_1 e    (dz = z - qdot_a,d; the law's qhat_dot - qdot_d +
//                                            Lambda_1 e - Lambda_2 ehat with L_D = l_D + Lambda_2)
//   u_a  = -K_D (s1 - s2)                   (15)
//   dq  += T (dz + L_D ehat),  dz += T L_P ehat,  L_P = l_D Lambda_2   (16), explicit Euler
// started with dq = e(0), dz = 0 (HexapodController::start()). The feedforward u_C and the P-SM
// correction stay outside: they are functions of the desired motion only.
//
// Formats (math/fixed_point.hpp), from the signal ranges of the seed's circle and square (P-SM in
// closed loop on the tests' simulated hexapod, 1 s each, measured by
// tests/mcu/hexapod_observer_q_test.cpp): strut lengths 0.48-0.52 m; |e| and |dq| below 1e-4 m,
// |ehat| below 5e-5 m; |dz| below 3e-3 m/s, |dz + L_D ehat| and |s1 - s2| below 0.013 m/s;
// |L_P ehat| below 0.4 m/s^2; |u_a| below 18 N; |qdot_a,d| below 0.3 m/s.
//   q_a, q_a,d, e, ehat, dq   Q4.60  in 64 bits (|.| < 8 m, LSB 8.7e-19 m). The bus's Q8.24
//                             lengths are exact in it; e and ehat are exact differences.
//   dz, s1 - s2 and products  Q8.56  in 64 bits (|.| < 128 m/s, LSB 1.4e-17 m/s)
//   L_P ehat                  Q16.48 in 64 bits (|.| < 32768 m/s^2)
//   l_D, Lambda_1, L_D, L_P, K_D  Q16.16 (the seed's 180, 42, 222, 7560 1/s^(1,2) and 1400 N s/m
//                             are exact; |.| < 32768)
//   T                         Q2.62  in 64 bits (5e-4 s to 2^-63 relative to 2e-16)
//   u_a                       Q12.20 (|.| < 2048 N, LSB 9.5e-7 N: the bus's force format)
// Headroom over the measured ranges: 15x for the lengths, 110x for u_a (the drives' limit of
// 300 N fits as well), 1e4 and more for the deviations, velocities and L_P ehat. Saturation
// would need a fault, and every operation flags it (QStatus: the step's flags are the sticky OR).
//
// Error against the double law (derived here, checked numerically by the test):
// - the only rounding that matters is the last one, of u_a to Q12.20: at most 2^-21 N = 4.77e-7 N;
// - everything else is far below 1e-9 N. The roundings inside the step are 2^-57 m/s (L_D ehat,
//   l_D ehat, Lambda_1 e), 2^-49 m/s^2 (L_P ehat), 2^-57 / 2^-61 (the two Euler increments), the
//   inputs' quantization 2^-61 m each and T's 2^-63 relative; the double law's own roundings are
//   at most a few ulp of its operands (qhat = q_a,d + dq rounds to 2^-54 m at 0.5 m, the
//   velocity sums to 2^-53 |qdot_a,d|). These local errors d_k (per step, bounded by the ranges
//   above) drive the observer's error system E_k+1 = A E_k + d_k, A = [1 - T L_D, T; -T L_P, 1]
//   (eigenvalues 1 - T l_D = 0.91 and 1 - T Lambda_2 = 0.979), so |E_k| <= S max|d| with S =
//   sum_j |A^j| (elementwise) and the output error is K_D (|E_dz| + l_D |E_dq| + (l_D +
//   Lambda_1) |de| + local roundings). hexapod_observer_q_error_bound() evaluates this for signal
//   maxima with margin (HexapodObserverRanges: 1 m, 1e-3 m, 1 m/s, 0.5 m/s); with the seed's
//   gains the part beyond 2^-21 N is 2.2e-10 N (S = [14.6 0.26; 2000 58.7]).
#pragma once

#include <array>
#include <cstdint>

#include "math/fixed_point.hpp"

namespace fixed_control {

using QLen = math::Q<std::int64_t, 60>;     ///< Q4.60 [m]
using QVel = math::Q<std::int64_t, 56>;     ///< Q8.56 [m/s]
using QAccel = math::Q<std::int64_t, 48>;   ///< Q16.48 [m/s^2]
using QGain = math::Q16_16;                 ///< [1/s], [1/s^2], [N s/m]
using QPeriod = math::Q<std::int64_t, 62>;  ///< Q2.62 [s]
using QForce = math::Q12_20;                ///< [N]

inline constexpr int kHexapodAxes = 6;

/// The observer's and K_D's gains in Q (HexapodObserverQ::configure converts them).
struct HexapodObserverGainsQ {
  QGain l_d{};      ///< l_D [1/s]
  QGain lambda1{};  ///< Lambda_1 [1/s]
  QGain ld_obs{};   ///< L_D = l_D + Lambda_2 [1/s]
  QGain lp_obs{};   ///< L_P = l_D Lambda_2 [1/s^2]
  QGain neg_kd{};   ///< -K_D [N s/m]
  QPeriod t{};      ///< T [s]
};

/// One step's results for the six struts.
struct HexapodObserverStepQ {
  std::array<QForce, kHexapodAxes> u_a{};     ///< -K_D (s1 - s2) [N]
  std::array<QVel, kHexapodAxes> edot_hat{};  ///< qhat_dot - qdot_a,d [m/s]
  std::uint8_t flags = math::kQOk;            ///< math::QFlag bits of the whole step
};

/// Observer (16) and K_D (s1 - s2) of the six struts in fixed point.
class HexapodObserverQ {
 public:
  /// Gains in double (converted once, flags of the conversion returned; the seed's are exact
  /// except T).
  std::uint8_t configure(double l_d, double lambda1, double lambda2, double kd, double period_s) {
    math::QStatus st;
    g_.l_d = st.take(QGain::from_double(l_d));
    g_.lambda1 = st.take(QGain::from_double(lambda1));
    g_.ld_obs = st.take(QGain::from_double(l_d + lambda2));
    g_.lp_obs = st.take(QGain::from_double(l_d * lambda2));
    g_.neg_kd = st.take(QGain::from_double(-kd));
    g_.t = st.take(QPeriod::from_double(period_s));
    return st.flags;
  }
  [[nodiscard]] const HexapodObserverGainsQ& gains() const { return g_; }

  /// HexapodController::start(): qhat = q_a (dq = e), z = qdot_a,d (dz = 0).
  std::uint8_t reset(const std::array<QLen, kHexapodAxes>& q,
                     const std::array<QLen, kHexapodAxes>& q_d) {
    math::QStatus st;
    for (int j = 0; j < kHexapodAxes; ++j) {
      dq_[j] = st.take(math::sub(q[j], q_d[j]));
      dz_[j] = QVel::zero();
    }
    return st.flags;
  }

  /// One period: the outputs from the state, then the state advanced (as the double law).
  HexapodObserverStepQ step(const std::array<QLen, kHexapodAxes>& q,
                            const std::array<QLen, kHexapodAxes>& q_d) {
    HexapodObserverStepQ r;
    math::QStatus st;
    for (int j = 0; j < kHexapodAxes; ++j) {
      const QLen e = st.take(math::sub(q[j], q_d[j]));                    // exact
      const QLen ehat = st.take(math::sub(e, dq_[j]));                    // exact
      const QVel ld_ehat = st.take(math::mul_to<QVel>(g_.ld_obs, ehat));  // L_D ehat
      const QVel edot_hat = st.take(math::add(dz_[j], ld_ehat));          // exact
      const QVel l_ehat = st.take(math::mul_to<QVel>(g_.l_d, ehat));      // l_D ehat
      const QVel l1_e = st.take(math::mul_to<QVel>(g_.lambda1, e));       // Lambda_1 e
      const QVel sigma = st.take(math::add(st.take(math::add(dz_[j], l_ehat)), l1_e));  // s1 - s2
      r.u_a[j] = st.take(math::mul_to<QForce>(g_.neg_kd, sigma));                       // (15)
      r.edot_hat[j] = edot_hat;
      // (16), explicit Euler in deviation coordinates
      const QAccel lp_ehat = st.take(math::mul_to<QAccel>(g_.lp_obs, ehat));  // L_P ehat
      dq_[j] = st.take(math::add(dq_[j], st.take(math::mul_to<QLen>(g_.t, edot_hat))));
      dz_[j] = st.take(math::add(dz_[j], st.take(math::mul_to<QVel>(g_.t, lp_ehat))));
    }
    r.flags = st.flags;
    return r;
  }

  [[nodiscard]] const std::array<QLen, kHexapodAxes>& dq() const { return dq_; }
  [[nodiscard]] const std::array<QVel, kHexapodAxes>& dz() const { return dz_; }

 private:
  HexapodObserverGainsQ g_{};
  std::array<QLen, kHexapodAxes> dq_{};
  std::array<QVel, kHexapodAxes> dz_{};
};

/// Signal maxima the bound assumes (the ranges of the header, with margin).
struct HexapodObserverRanges {
  double q_max = 1.0;     ///< |q_a|, |q_a,d| [m]
  double e_max = 1e-3;    ///< |e|, |dq|, |ehat| [m]
  double qd_d_max = 1.0;  ///< |qdot_a,d| [m/s]
  double dz_max = 0.5;    ///< |dz|, |dz + L_D ehat|, |s1 - s2| [m/s]
};

/// The error bound of the header: |u_a(Q) - u_a(double)| per step, every step [N].
[[nodiscard]] constexpr double hexapod_observer_q_error_bound(double l_d, double lambda1,
                                                              double lambda2, double kd,
                                                              double period_s,
                                                              const HexapodObserverRanges& r) {
  const double ld_obs = l_d + lambda2;
  const double lp_obs = l_d * lambda2;
  const double t = period_s;
  const double u53 = math::pow2(-53);  // unit roundoff of double
  // input quantization of q_a and q_a,d to Q4.60, and T's
  const double de = 2.0 * math::pow2(-61);
  const double dt = math::pow2(-63);
  // local errors per step of the two state updates (fixed point + double), before A
  const double d_dq = t * ld_obs * de                          // quantized e through ehat
                      + t * math::pow2(-57) + math::pow2(-61)  // L_D ehat, T x, Q roundings
                      + dt * r.dz_max                          // T's quantization
                      + t * ld_obs * u53 * r.q_max             // double's qhat = q_d + dq
                      + 4.0 * u53 * (t * r.dz_max + r.e_max);  // double's sums and products
  const double d_dz = t * lp_obs * de + t * math::pow2(-49) + math::pow2(-57) +
                      dt * lp_obs * r.e_max + t * lp_obs * u53 * r.q_max +
                      4.0 * u53 * (t * lp_obs * r.e_max + r.dz_max);
  // S = sum_j |A^j| (elementwise), A = [1 - T L_D, T; -T L_P, 1]
  double s00 = 0, s01 = 0, s10 = 0, s11 = 0;
  double p00 = 1, p01 = 0, p10 = 0, p11 = 1;  // A^j
  const double a00 = 1.0 - t * ld_obs, a01 = t, a10 = -t * lp_obs, a11 = 1.0;
  auto mag = [](double v) { return v < 0.0 ? -v : v; };
  for (int j = 0; j < 20000; ++j) {
    s00 += mag(p00);
    s01 += mag(p01);
    s10 += mag(p10);
    s11 += mag(p11);
    const double n00 = p00 * a00 + p01 * a10, n01 = p00 * a01 + p01 * a11;
    const double n10 = p10 * a00 + p11 * a10, n11 = p10 * a01 + p11 * a11;
    p00 = n00;
    p01 = n01;
    p10 = n10;
    p11 = n11;
  }
  const double e_dq = s00 * d_dq + s01 * d_dz;
  const double e_dz = s10 * d_dq + s11 * d_dz;
  // the output: sigma's error, then K_D and the final rounding
  const double d_sigma = e_dz + l_d * (de + e_dq) + lambda1 * de  // propagated and input errors
                         + 2.0 * math::pow2(-57)                  // l_D ehat, Lambda_1 e (Q)
                         + l_d * u53 * r.q_max                    // double's ehat
                         + 6.0 * u53 * (r.qd_d_max + 2.0 * r.dz_max);  // double's velocity sums
  return math::pow2(-21) + kd * d_sigma + 2.0 * u53 * kd * r.dz_max;
}

}  // namespace fixed_control

// Seed 002's CPG reference generator, eqs. (2)-(13), for one joint.
//
// Fourier fit of a raw periodic joint trajectory q_i0 (11)-(13), w1 = 2 pi / T:
//   a_j = 2/T int_0^T q_i0 cos(j w1 t) dt,  b_j = 2/T int_0^T q_i0 sin(j w1 t) dt,
//   a_0 = 2/T int_0^T q_i0 dt,
// evaluated with the rectangle rule on K equally spaced samples of one period (exact for the
// harmonics below K/2). Targets of the oscillators (7)-(10):
//   Omega_j = j w1,  R_j = sqrt(a_j^2 + b_j^2),  S_j = atan2(a_j, b_j),  R_0 = a_0 / 2.
// Two readings of the print: (8) as arctan(a_j / b_j) loses the quadrant, atan2 keeps it (so that
// R_j sin(j w1 t + S_j) = a_j cos(j w1 t) + b_j sin(j w1 t)); and (13) as printed gives twice the
// mean of q_i0, so (10) R_0 = a_0 would double the offset: the constant term of the series is
// a_0 / 2.
//
// Oscillators (3)-(6): as printed, w_j' = g_j [g_j/4 (Omega_j - w_j) - w_j] has its equilibrium
// at w_j = Omega_j g_j / (4 + g_j), not at Omega_j; the form of [39] (and of the amplitude
// oscillators of Ijspeert's CPGs it comes from) is second order,
//   x'' = g [ g/4 (X - x) - x' ]   for x in {w_j, s_j, r_j} with X in {Omega_j, S_j, R_j},
//   r_0'' = g_0 [ g_0/4 (R_0 - r_0) - r_0' ],
// critically damped with a double pole at -g/2, so x converges to X without overshoot as
// (X - x(t)) = (X - x0)(1 + g t / 2) exp(-g t / 2) from rest. That is what is implemented
// (semi-implicit Euler per control period). The output is (2),
//   q_d = r_0 + sum_j r_j sin(w_j t + s_j),
// with t the time since reset(); its first and second derivatives follow from the states by the
// chain rule (psi_j = w_j t + s_j, psi' = w' t + w + s', psi'' = w'' t + 2 w' + s'').
// The time t is kept in double whatever S (the runtime's time is double): summed in float, the
// 1 ms steps would round by up to half an ulp of t each (0.42 ulp = 0.4 us per step between 8 and
// 16 s), a phase drift of some 3 ms of time per 8 s; t is rounded to S only where psi is formed.
// In a scalar type other than double the phase is also reduced: w_j t grows without bound (12 pi
// t for the 12th harmonic of a 2 s period), and a float psi of a few hundred rad has lost its
// fraction of a radian to rounding (ulp(377) = 3e-5 rad at 10 s, growing with t) and sends
// sin/cos into their slow argument reduction (on the M4F's libm past 201 rad, after 5.3 s: the
// float step's cost rose from 10.6e3 to 69e3 instructions over 16 s). With Omega_j = j w1,
//   psi_j = j theta + (w_j - Omega_j) t + s_j,   theta = w1 t mod 2 pi,
// which is the same phase in exact arithmetic; theta is kept in double (summed per step, wrapped)
// and rounded to S once, and w_j - Omega_j (the state's deviation e, see CpgState) is exactly 0
// from the start at reset's omega_ratio = 1 and decays to 0 otherwise. The double instantiation
// forms psi as printed (bit-identical to the untemplated law).
#pragma once

#include <cmath>
#include <cstddef>
#include <limits>
#include <span>
#include <type_traits>

namespace control::impedance {

template <typename S, std::size_t MaxHarmonics>
struct FourierFit {
  std::size_t harmonics = 0;
  S period = S(1);
  S a0 = S(0);  ///< as (13): twice the mean
  S a[MaxHarmonics] = {};
  S b[MaxHarmonics] = {};

  [[nodiscard]] S omega1() const { return S(2) * S(3.14159265358979323846) / period; }
  [[nodiscard]] S amplitude(std::size_t j) const { return std::hypot(a[j - 1], b[j - 1]); }  // (9)
  [[nodiscard]] S phase(std::size_t j) const { return std::atan2(a[j - 1], b[j - 1]); }      // (8)
  /// The truncated series at time t.
  [[nodiscard]] S value(S t) const {
    S v = a0 / S(2);
    for (std::size_t j = 1; j <= harmonics; ++j) {
      const S x = static_cast<S>(j) * omega1() * t;
      v += a[j - 1] * std::cos(x) + b[j - 1] * std::sin(x);
    }
    return v;
  }
};

/// (11)-(13) on samples[k] = q_i0(k T / K), k = 0..K-1.
template <typename S, std::size_t MaxHarmonics>
FourierFit<S, MaxHarmonics> fourier_fit(std::span<const S> samples, S period,
                                        std::size_t harmonics) {
  FourierFit<S, MaxHarmonics> f;
  f.period = period;
  f.harmonics = harmonics < MaxHarmonics ? harmonics : MaxHarmonics;
  const std::size_t n = samples.size();
  if (n == 0) return f;
  const S w1 = f.omega1();
  const S dt = period / static_cast<S>(n);
  S sum = S(0);
  for (std::size_t k = 0; k < n; ++k) sum += samples[k];
  f.a0 = S(2) / period * sum * dt;  // (13)
  for (std::size_t j = 1; j <= f.harmonics; ++j) {
    S ca = S(0), sb = S(0);
    for (std::size_t k = 0; k < n; ++k) {
      const S x = static_cast<S>(j) * w1 * static_cast<S>(k) * dt;
      ca += samples[k] * std::cos(x);
      sb += samples[k] * std::sin(x);
    }
    f.a[j - 1] = S(2) / period * ca * dt;  // (11)
    f.b[j - 1] = S(2) / period * sb * dt;  // (12)
  }
  return f;
}

/// One critically damped convergence state x'' = g (g/4 (X - x) - x').
/// In a scalar type other than double the state is integrated as its deviation e = x - X from
/// the target (x = X + e): the same recursion in exact arithmetic, but x itself, summed in float,
/// stalls once dt |x'| is below half an ulp of x, up to 2 ulp(x) / (g dt) = 100 ulp from X at
/// g = 20 1/s and 1 ms (with x' stuck at g/4 (X - x)), while e decays to 0 without a floor. The
/// double instantiation integrates x as printed (bit-identical to the untemplated law).
template <typename S>
struct CpgState {
  S x = S(0);
  S xd = S(0);
  S e = S(0);  ///< x - X (the non-double types' integrated state)
  /// At x0 at rest, converging to `target`.
  [[nodiscard]] static CpgState start(S x0, S target) { return CpgState{x0, S(0), x0 - target}; }
  [[nodiscard]] S accel(S target, S g) const {
    if constexpr (std::is_same_v<S, double>) {
      return g * (g / S(4) * (target - x) - xd);
    } else {
      return g * (g / S(4) * (-e) - xd);
    }
  }
  void step(S target, S g, S dt) {
    xd += dt * accel(target, g);
    if constexpr (std::is_same_v<S, double>) {
      x += dt * xd;
    } else {
      e += dt * xd;
      // Converged: once e and x' are below 2^20 times the smallest normal number (1.2e-32 in
      // float) they are set to 0. Left alone they decay into the subnormal range, where the
      // steps dt x' and dt g x' round to 0 and the pair stays there for good: every later
      // operation on them is subnormal (on the x86 host that alone made the float step 1.8
      // times slower from 7 s on).
      if (std::fabs(e) < kSnap && std::fabs(xd) < kSnap) {
        e = S(0);
        xd = S(0);
      }
      x = target + e;
    }
  }

 private:
  static constexpr S kSnap = std::numeric_limits<S>::min() * S(1048576);
};

template <typename S>
struct CpgOutput {
  S q = S(0);
  S qd = S(0);
  S qdd = S(0);
};

template <typename S, std::size_t MaxHarmonics>
class Cpg {
 public:
  /// Targets from the fit; gains g_j (all harmonics) and g_0.
  void configure(const FourierFit<S, MaxHarmonics>& fit, S g, S g0) {
    n_ = fit.harmonics;
    g_ = g;
    g0_ = g0;
    omega1_ = kTwoPi / static_cast<double>(fit.period);
    r0_target_ = fit.a0 / S(2);  // (10) with the constant term of the series (see top)
    for (std::size_t j = 1; j <= n_; ++j) {
      omega_target_[j - 1] = static_cast<S>(j) * fit.omega1();  // (7)
      s_target_[j - 1] = fit.phase(j);                          // (8)
      r_target_[j - 1] = fit.amplitude(j);                      // (9)
    }
  }

  /// Start values: offset r_0 = q0, amplitudes 0, phases at their targets, frequencies at
  /// omega_ratio * Omega_j; every rate zero; t = 0.
  void reset(S q0, S omega_ratio = S(1)) {
    t_ = 0.0;
    theta_ = 0.0;
    r0_ = CpgState<S>::start(q0, r0_target_);
    for (std::size_t j = 0; j < n_; ++j) {
      r_[j] = CpgState<S>::start(S(0), r_target_[j]);
      s_[j] = CpgState<S>::start(s_target_[j], s_target_[j]);
      w_[j] = CpgState<S>::start(omega_ratio * omega_target_[j], omega_target_[j]);
    }
  }

  /// Output (2) at the current time (before step()).
  [[nodiscard]] CpgOutput<S> output() const {
    CpgOutput<S> o;
    o.q = r0_.x;
    o.qd = r0_.xd;
    o.qdd = r0_.accel(r0_target_, g0_);
    const S t = static_cast<S>(t_);
    const S theta = static_cast<S>(theta_);
    for (std::size_t j = 0; j < n_; ++j) {
      const S wdd = w_[j].accel(omega_target_[j], g_);
      const S sdd = s_[j].accel(s_target_[j], g_);
      const S rdd = r_[j].accel(r_target_[j], g_);
      S psi;
      if constexpr (std::is_same_v<S, double>) {
        psi = w_[j].x * t + s_[j].x;
      } else {
        psi = static_cast<S>(j + 1) * theta + w_[j].e * t + s_[j].x;
      }
      const S psid = w_[j].xd * t + w_[j].x + s_[j].xd;
      const S psidd = wdd * t + S(2) * w_[j].xd + sdd;
      const S sp = std::sin(psi), cp = std::cos(psi);
      o.q += r_[j].x * sp;  // (2)
      o.qd += r_[j].xd * sp + r_[j].x * psid * cp;
      o.qdd += rdd * sp + S(2) * r_[j].xd * psid * cp + r_[j].x * psidd * cp -
               r_[j].x * psid * psid * sp;
    }
    return o;
  }

  /// Advance (3)-(6) by dt [s] (the states in S, the time in double).
  void step(double period) {
    const S dt = static_cast<S>(period);
    r0_.step(r0_target_, g0_, dt);  // (6)
    for (std::size_t j = 0; j < n_; ++j) {
      w_[j].step(omega_target_[j], g_, dt);  // (3)
      s_[j].step(s_target_[j], g_, dt);      // (4)
      r_[j].step(r_target_[j], g_, dt);      // (5)
    }
    t_ += period;
    if constexpr (!std::is_same_v<S, double>) {
      theta_ += omega1_ * period;
      if (theta_ >= kTwoPi) theta_ -= kTwoPi;
    }
  }

  [[nodiscard]] std::size_t harmonics() const { return n_; }
  [[nodiscard]] double time() const { return t_; }
  [[nodiscard]] S offset() const { return r0_.x; }
  [[nodiscard]] S amplitude(std::size_t j) const { return r_[j - 1].x; }
  [[nodiscard]] S phase(std::size_t j) const { return s_[j - 1].x; }
  [[nodiscard]] S frequency(std::size_t j) const { return w_[j - 1].x; }
  [[nodiscard]] S offset_target() const { return r0_target_; }
  [[nodiscard]] S amplitude_target(std::size_t j) const { return r_target_[j - 1]; }
  [[nodiscard]] S phase_target(std::size_t j) const { return s_target_[j - 1]; }
  [[nodiscard]] S frequency_target(std::size_t j) const { return omega_target_[j - 1]; }

 private:
  std::size_t n_ = 0;
  S g_ = S(10);
  S g0_ = S(10);
  static constexpr double kTwoPi = 6.283185307179586;
  double t_ = 0.0;
  double theta_ = 0.0;   ///< w1 t mod 2 pi (the reduced phase of the non-double types)
  double omega1_ = 0.0;  ///< w1 = 2 pi / T [rad/s]
  S r0_target_ = S(0);
  S omega_target_[MaxHarmonics] = {};
  S s_target_[MaxHarmonics] = {};
  S r_target_[MaxHarmonics] = {};
  CpgState<S> r0_{};
  CpgState<S> w_[MaxHarmonics] = {};
  CpgState<S> s_[MaxHarmonics] = {};
  CpgState<S> r_[MaxHarmonics] = {};
};

}  // namespace control::impedance

// Seed 002 Section 2.2: the cost J (14) over a sliding window, the force weight (15) and the
// extremum-seeking loop that tunes the observer gain l (Lambda = l I).
//
// Cost (14): J = lambda/T sum_i (q_di - q_i)^2 + (1 - lambda)/T (sum_k s_k^2 + alpha sum_i w_e,i^2)
//   over the m samples of a window of length T. The sums are read as Riemann sums (each sample
//   weighted by the sample time, so J is a time mean and does not scale with the sample rate):
//   J = lambda mean |q_d - q|^2 + (1 - lambda) (mean s^2 + alpha mean |w_e|^2),
//   with the joint error in degrees, s_k in N and w_e in N m (the units of the paper's tables).
//   The window slides by one sample per control cycle (ring buffer of the per-sample terms).
//
// Force weight (15): w_force = c1 tanh(-sum_k s_k^2 / l1 + l2) + c2, the sum read as the same
//   window mean of s_k^2 [N^2] (l1 in N^2).
//
// Extremum seeking (Section 2.2), per control period dt (explicit Euler; the paper's
// "l = l_pre + l'" is this update with the step written into the gain):
//   applied gain    l(t) = l_hat + a sin(w t)           (probe d(t) = a sin(w t))
//   high pass       eta' = w_h (J - eta)
//   demodulation    xi'  = -w_l xi + w_l (J - eta) a sin(w t - phi)
//   integrator      l_hat' = k xi
// For a slowly varying J(l), xi averages to (a^2 / 2) G cos(theta - phi) dJ/dl, G and theta the
// gain and phase lag with which J follows the probe: the loop descends the cost only with k < 0
// (the paper leaves the sign of k open; a positive k climbs to a maximum). The paper demodulates
// with the probe itself (phi = 0, the default); a cost measured over a window of m samples (14)
// lags the probe by theta = w (m - 1) dt / 2 (the moving mean's delay), which at the image's 5 Hz
// probe and 0.1 s window is nearly a quarter period: cos(theta) = 0.016, the gradient all but
// vanishes. phi = theta restores it (tests/impedance/es_test.cpp). l_hat is kept in [l_min, l_max]
// (the observer's Euler step needs l > dt / (2 lambda_min(M)), see disturbance_observer.hpp).
// As in cpg.hpp the time t of the probe is kept in double whatever S (a float sum of 1 ms steps
// drifts by some 0.4 us per step past 8 s); it is rounded to S where w t is formed. In a scalar
// type other than double the probe's phase w t is reduced mod 2 pi in double (summed per step) and
// rounded to S once, as the CPG's (cpg.hpp: a float w t of hundreds of rad loses its fraction and
// slows sin's argument reduction); the double instantiation forms w t as printed.
#pragma once

#include <cmath>
#include <cstddef>
#include <type_traits>

namespace control::impedance {

template <typename S, std::size_t Capacity>
class CostWindow {
 public:
  struct Terms {
    S e2 = S(0);  ///< |q_d - q|^2 [deg^2]
    S s2 = S(0);  ///< s_k^2 [N^2]
    S w2 = S(0);  ///< |w_e|^2 [(N m)^2]
  };

  void configure(std::size_t samples, S lambda, S alpha) {
    m_ = samples < 1 ? 1 : (samples > Capacity ? Capacity : samples);
    lambda_ = lambda;
    alpha_ = alpha;
    reset();
  }
  void reset() {
    count_ = 0;
    head_ = 0;
    since_resum_ = 0;
    sum_ = Terms{};
  }

  void add(const Terms& t) {
    if (count_ == m_) {
      const Terms& old = buf_[head_];
      sum_.e2 -= old.e2;
      sum_.s2 -= old.s2;
      sum_.w2 -= old.w2;
    } else {
      ++count_;
    }
    buf_[head_] = t;
    head_ = (head_ + 1) % m_;
    sum_.e2 += t.e2;
    sum_.s2 += t.s2;
    sum_.w2 += t.w2;
    if (++since_resum_ >= m_) resum();  // bounded rounding drift of the running sums
  }

  /// Window means.
  [[nodiscard]] Terms mean() const {
    Terms r;
    if (count_ == 0) return r;
    const S n = static_cast<S>(count_);
    r.e2 = sum_.e2 / n;
    r.s2 = sum_.s2 / n;
    r.w2 = sum_.w2 / n;
    return r;
  }
  /// (14) over the window.
  [[nodiscard]] S cost() const {
    const Terms r = mean();
    return lambda_ * r.e2 + (S(1) - lambda_) * (r.s2 + alpha_ * r.w2);
  }
  [[nodiscard]] std::size_t count() const { return count_; }
  [[nodiscard]] std::size_t samples() const { return m_; }

 private:
  void resum() {
    since_resum_ = 0;
    Terms s;
    for (std::size_t i = 0; i < count_; ++i) {
      s.e2 += buf_[i].e2;
      s.s2 += buf_[i].s2;
      s.w2 += buf_[i].w2;
    }
    sum_ = s;
  }

  Terms buf_[Capacity] = {};
  Terms sum_{};
  std::size_t m_ = 1;
  std::size_t count_ = 0;
  std::size_t head_ = 0;
  std::size_t since_resum_ = 0;
  S lambda_ = S(0.5);
  S alpha_ = S(0);
};

/// (15).
template <typename S>
struct ForceWeight {
  S c1 = S(1);
  S c2 = S(2);
  S l1 = S(1);
  S l2 = S(0);
  [[nodiscard]] S operator()(S mean_s2) const {
    return c1 * std::tanh(-mean_s2 / l1 + l2) + c2;  // (15)
  }
};

template <typename S>
struct EsParams {
  S a = S(0.1);      ///< probe amplitude (units of l)
  S omega = S(10);   ///< probe frequency [rad/s]
  S omega_h = S(1);  ///< high-pass corner [rad/s]
  S omega_l = S(5);  ///< demodulation low-pass corner [rad/s]
  S k = S(-1);       ///< integrator gain (< 0 descends J)
  S ell_min = S(0);  ///< bounds of l_hat
  S ell_max = S(1e9);
  S phase = S(0);  ///< phi: demodulation phase lag [rad] (0: the paper's a sin(w t))
};

template <typename S>
class ExtremumSeeking {
 public:
  void configure(const EsParams<S>& p) { p_ = p; }
  /// l_hat = ell0, t = 0; eta starts at J0 (no initial high-pass transient), xi at 0.
  void reset(S ell0, S j0) {
    ell_hat_ = clamp(ell0);
    eta_ = j0;
    xi_ = S(0);
    t_ = 0.0;
    theta_ = 0.0;
  }
  /// The gain to apply now: l_hat + a sin(w t), inside the bounds.
  [[nodiscard]] S applied() const { return clamp(ell_hat_ + p_.a * std::sin(probe_phase())); }
  /// One period [s] with the cost J measured under applied().
  void step(S J, double period) {
    const S dt = static_cast<S>(period);
    const S demod = std::sin(probe_phase() - p_.phase);
    const S hp = J - eta_;                                             // J - eta
    eta_ += dt * p_.omega_h * hp;                                      // eta'
    xi_ += dt * (-p_.omega_l * xi_ + p_.omega_l * hp * p_.a * demod);  // xi'
    ell_hat_ = clamp(ell_hat_ + dt * p_.k * xi_);                      // l_hat' = k xi
    t_ += period;
    if constexpr (!std::is_same_v<S, double>) {
      theta_ += static_cast<double>(p_.omega) * period;
      if (theta_ >= kTwoPi) theta_ -= kTwoPi;
    }
  }
  [[nodiscard]] S ell_hat() const { return ell_hat_; }
  [[nodiscard]] S eta() const { return eta_; }
  [[nodiscard]] S xi() const { return xi_; }
  [[nodiscard]] const EsParams<S>& params() const { return p_; }

 private:
  static constexpr double kTwoPi = 6.283185307179586;
  /// w t of the probe: as printed in double, reduced mod 2 pi otherwise.
  [[nodiscard]] S probe_phase() const {
    if constexpr (std::is_same_v<S, double>) {
      return p_.omega * t_;
    } else {
      return static_cast<S>(theta_);
    }
  }
  [[nodiscard]] S clamp(S v) const {
    return v < p_.ell_min ? p_.ell_min : (v > p_.ell_max ? p_.ell_max : v);
  }
  EsParams<S> p_{};
  S ell_hat_ = S(1);
  S eta_ = S(0);
  S xi_ = S(0);
  double t_ = 0.0;
  double theta_ = 0.0;  ///< w t mod 2 pi (the reduced phase of the non-double types)
};

}  // namespace control::impedance

// Seed 002's model-based disturbance observer, (18)-(19), for M qdd + C qd + G = tau + w_e:
//   y'    = -B y - B [ -C qd - G + tau + p ]
//   w_hat = y + p,   B = Lambda^-1 M^-1,  p = Lambda^-1 qd,  Lambda = l I.
// The control torque tau is not in the printed (18); without it the estimate would converge to
// w_e + tau instead of w_e. Derivation: p' = Lambda^-1 qdd = B (tau + w_e - C qd - G), so with
// the y' above w_hat' = y' + p' = B (w_e - w_hat), i.e. the error w~ = w_hat - w_e obeys (20),
//   w~' = -B w~ - w_e'.
// (tests/impedance/observer_test.cpp checks both the printed and the corrected form.)
// Consequences used by the tests: for a constant w_e the error decays as exp(-B t) (at a fixed
// pose, by the eigenvalues of M^-1 / l); for a slowly varying w_e it lags by w~ = -B^-1 w_e' =
// -l M w_e'. l has the units s / (kg m^2) (Lambda^-1 qd is a torque).
//
// Discretisation: explicit Euler of y over the control period with the state, model terms and
// applied torque of the previous sample. Per step the error of the mode of M with eigenvalue
// lambda is multiplied by 1 - dt / (l lambda): stable while dt / (l lambda_min(M)) < 2 (l above
// 5.6e-4 on seed 002's arm at 1 kHz, lambda_min 0.88 .. 1.0 kg m^2 on the contact tasks), free
// of sign alternation for l >= dt / lambda_min(M) (the contact scenarios' rule for l0,
// tests/impedance/observer_test.cpp). With the torque the drives report (not the command, which
// acts one period later) the estimate does not feed back on itself: over the bus the closed loop
// tracks better the smaller l down to 7e-4 and diverges at 6e-4.
// When l changes between samples (extremum seeking), y is re-based so that w_hat stays
// continuous (y = w_hat - qd / l_new): (18) is written for a constant Lambda.
#pragma once

#include <Eigen/Core>

#include "control/impedance/arm2_dynamics.hpp"

namespace control::impedance {

template <typename S>
class DisturbanceObserver {
 public:
  /// Start with the estimate w0 at velocity qd and gain ell.
  void reset(const Vec2<S>& qd, S ell, const Vec2<S>& w0 = Vec2<S>::Zero()) {
    ell_ = ell;
    y_ = w0 - qd / ell_;
  }
  /// Change l, keeping the estimate at velocity qd.
  void set_gain(S ell, const Vec2<S>& qd) {
    const Vec2<S> w = estimate(qd);
    ell_ = ell;
    y_ = w - qd / ell_;
  }
  /// One Euler step of (18)-(19) with the previous sample's model terms, velocity and torque.
  /// `with_tau = false` is the printed form (for the tests).
  void step(const Mat2<S>& M, const Mat2<S>& C, const Vec2<S>& G, const Vec2<S>& qd,
            const Vec2<S>& tau, S dt, bool with_tau = true) {
    Mat2<S> Minv;
    if (!inverse2<S>(M, Minv)) return;
    const Mat2<S> B = Minv / ell_;  // (19)
    const Vec2<S> p = qd / ell_;    // (19)
    Vec2<S> u = -C * qd - G + p;
    if (with_tau) u += tau;
    y_ += dt * (-B * y_ - B * u);  // (18)
  }
  /// w_hat = y + p at velocity qd (18).
  [[nodiscard]] Vec2<S> estimate(const Vec2<S>& qd) const { return y_ + qd / ell_; }
  [[nodiscard]] S gain() const { return ell_; }
  [[nodiscard]] const Vec2<S>& y() const { return y_; }

 private:
  S ell_ = S(1);
  Vec2<S> y_ = Vec2<S>::Zero();
};

}  // namespace control::impedance

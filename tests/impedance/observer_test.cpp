// Seed 002 disturbance observer (18)-(19) on an independently simulated arm (plant_sim/mechanics,
// RK4 at 10 kHz, friction off, the firmware model's parameters exact): the estimate of a
// constant external torque converges at the rate (20) predicts, w~(t) = exp(-B t) w~(0) with
// B = M^-1 / l at the held pose; a slowly varying torque is tracked with the lag -l M w_e' that
// (20) gives in steady state; and the printed (18) without tau converges to w_e + tau instead.
#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include <Eigen/Eigenvalues>

#include "control/impedance/disturbance_observer.hpp"
#include "sim_arm.hpp"

using namespace control::impedance;

namespace {

struct Hold {
  plant::Arm2Params arm = imptest::seed002_arm();
  Arm2Model<double> model{};
  Eigen::Vector2d q0{-0.4, -1.6};
  double ell = 0.02;
  double T = 1e-3;
};

/// Runs the held arm under the external torque w(t) for `seconds`; calls check(t, w_hat, w).
template <typename W, typename Check>
void run(const Hold& h, bool with_tau, double seconds, W&& w_of_t, Check&& check) {
  plant::Arm2State s;
  s.q = h.q0;
  DisturbanceObserver<double> obs;
  obs.reset(s.qd, h.ell);
  Eigen::Vector2d q_prev = s.q, qd_prev = s.qd, tau_prev = Eigen::Vector2d::Zero();
  const int n = static_cast<int>(std::lround(seconds / h.T));
  double t = 0.0;
  for (int k = 0; k < n; ++k) {
    if (k > 0) {
      obs.step(mass_matrix(h.model, q_prev), coriolis_matrix(h.model, q_prev, qd_prev),
               gravity(h.model, q_prev), qd_prev, tau_prev, h.T, with_tau);
    }
    const Eigen::Vector2d w_hat = obs.estimate(s.qd);
    check(t, w_hat, w_of_t(t), s.q, tau_prev);
    // PD hold with the plant's own gravity (not the observer's model)
    const Eigen::Vector2d tau = plant::gravity(h.arm, s.q) + 5000.0 * (h.q0 - s.q) - 300.0 * s.qd;
    q_prev = s.q;
    qd_prev = s.qd;
    tau_prev = tau;
    for (int j = 0; j < 10; ++j) {
      (void)plant::step(h.arm, s, tau + w_of_t(t + j * h.T / 10), h.T / 10);
    }
    t += h.T;
  }
}

}  // namespace

TEST(ImpedanceObserver, ConstantTorqueConvergesAtTheRateOf20) {
  Hold h;
  const Eigen::Vector2d w(8.0, -5.0);
  // B at the held pose, from the plant's mass matrix (independent of the firmware model code)
  const Eigen::Matrix2d B = plant::mass_matrix(h.arm, h.q0).inverse() / h.ell;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(B);
  const Eigen::Vector2d lam = eig.eigenvalues();
  const Eigen::Matrix2d V = eig.eigenvectors();
  const Eigen::Vector2d e0 = -w;  // the estimate starts at 0
  int checked = 0;
  run(
      h, true, 0.6, [&](double) { return w; },
      [&](double t, const Eigen::Vector2d& w_hat, const Eigen::Vector2d& wt, const Eigen::Vector2d&,
          const Eigen::Vector2d&) {
        if (t < 0.0105 || std::fmod(t + 1e-9, 0.05) > 1e-3) return;
        // exp(-B t) e0 with the eigen decomposition of the symmetric B
        const Eigen::Vector2d c = V.transpose() * e0;
        const Eigen::Vector2d pred =
            V * Eigen::Vector2d(std::exp(-lam[0] * t) * c[0], std::exp(-lam[1] * t) * c[1]);
        const Eigen::Vector2d err = w_hat - wt;
        // Euler at dt lambda_max = 0.07 and the one-sample delay of the discrete observer
        EXPECT_NEAR(err[0], pred[0], 0.03 * e0.norm() + 0.05 * pred.norm()) << t;
        EXPECT_NEAR(err[1], pred[1], 0.03 * e0.norm() + 0.05 * pred.norm()) << t;
        ++checked;
      });
  EXPECT_GE(checked, 10);
  // the slow mode really is slow and the fast one fast: the test covers both time scales
  EXPECT_LT(lam[0] * 0.05, 1.0);
  EXPECT_GT(lam[1] * 0.05, 1.0);
}

TEST(ImpedanceObserver, SlowlyVaryingTorqueLagsByEllMWdot) {
  Hold h;
  auto w = [](double t) {
    return Eigen::Vector2d(10.0 * std::sin(2.0 * t), 6.0 * std::cos(1.5 * t));
  };
  auto wd = [](double t) {
    return Eigen::Vector2d(20.0 * std::cos(2.0 * t), -9.0 * std::sin(1.5 * t));
  };
  auto wdd = [](double t) {
    return Eigen::Vector2d(-40.0 * std::sin(2.0 * t), -13.5 * std::cos(1.5 * t));
  };
  double worst = 0.0;
  double lag_size = 0.0;
  run(h, true, 4.0, w,
      [&](double t, const Eigen::Vector2d& w_hat, const Eigen::Vector2d& wt,
          const Eigen::Vector2d& q, const Eigen::Vector2d&) {
        if (t < 1.0) return;
        // steady state of (20) at a (nearly) fixed pose: w~ = -B^-1 w_e' + B^-2 w_e'' - ...
        // = -l M w_e' + l^2 M^2 w_e''
        const Eigen::Matrix2d lM = h.ell * plant::mass_matrix(h.arm, q);
        const Eigen::Vector2d lag = -lM * wd(t) + lM * lM * wdd(t);
        const Eigen::Vector2d err = w_hat - wt;
        worst = std::max(worst, (err - lag).norm());
        lag_size = std::max(lag_size, lag.norm());
      });
  // the lag itself is some 2 N m (its second-order part some 0.4 N m); the third-order term
  // l^3 M^3 w_e''' (|l M| up to 0.1 s, |w_e'''| up to 80 N m/s^3: 0.08 N m) and the discrete
  // sample delay (0.5e-3 s * 20 N m/s = 0.01 N m) leave less than 0.2 N m
  EXPECT_GT(lag_size, 1.0);
  EXPECT_LT(worst, 0.2);
}

TEST(ImpedanceObserver, PrintedFormWithoutTauConvergesToTheWrongValue) {
  Hold h;
  const Eigen::Vector2d w(8.0, -5.0);
  Eigen::Vector2d last_err = Eigen::Vector2d::Zero();
  double last_miss = 0.0;
  run(
      h, false, 0.8, [&](double) { return w; },
      [&](double, const Eigen::Vector2d& w_hat, const Eigen::Vector2d& wt, const Eigen::Vector2d&,
          const Eigen::Vector2d& tau) {
        last_err = w_hat - (wt + tau);  // w_e + tau of the hold
        last_miss = (w_hat - wt).norm();
      });
  // the printed observer estimates w_e + tau (the hold torque is gravity minus w_e, some 30 N m)
  EXPECT_LT(last_err.norm(), 0.5);
  EXPECT_GT(last_miss, 10.0);
}

// The rule behind the scenarios' observer gain l0 = dt / min lambda_min(M) (tools/hil_lib/
// scenarios/arm2_impedance.py): with the arm at rest under a constant external torque, the
// explicit step of (18)-(19) multiplies the error (20) along each eigenvector of M (eigenvalue
// lambda) by 1 - dt / (l lambda) per period. For l above dt / lambda_min the stiff mode's error
// keeps its sign and shrinks every step; between dt / (2 lambda_min) and dt / lambda_min it
// alternates sign; below dt / (2 lambda_min) it grows. lambda_min from the closed form of the
// symmetric 2x2 eigenvalue of the plant's mass matrix (not the firmware's model code).
TEST(ImpedanceObserver, EulerStepOfTheStiffModeByTheGainRule) {
  const plant::Arm2Params arm = imptest::seed002_arm();
  const Arm2Model<double> model{};
  const Eigen::Vector2d q(-0.3, -2.1);  // a pose of the triangle task (q2 about -2.1 rad)
  const Eigen::Matrix2d M = plant::mass_matrix(arm, q);
  const double tr = M(0, 0) + M(1, 1);
  const double det = M(0, 0) * M(1, 1) - M(0, 1) * M(1, 0);
  const double lam_min = tr / 2.0 - std::sqrt(tr * tr / 4.0 - det);
  const double lam_max = tr / 2.0 + std::sqrt(tr * tr / 4.0 - det);
  // eigenvector of lambda_min: (M01, lambda_min - M00), normalised
  Eigen::Vector2d v(M(0, 1), lam_min - M(0, 0));
  v.normalize();
  EXPECT_GT(lam_max / lam_min, 4.0);  // the modes are far apart: the rule is set by the stiff one
  const double dt = 1e-3;
  const Eigen::Vector2d w_e(6.0, -4.0);
  const Eigen::Vector2d G = gravity(model, q);
  const Eigen::Vector2d zero = Eigen::Vector2d::Zero();
  // at rest: M 0 + C 0 + G = tau + w_e, so the drives hold with tau = G - w_e
  auto stiff_errors = [&](double ell, int steps) {
    DisturbanceObserver<double> obs;
    obs.reset(zero, ell);
    double e[8] = {};
    for (int k = 0; k < steps; ++k) {
      obs.step(M, Eigen::Matrix2d::Zero(), G, zero, G - w_e, dt);
      e[k] = v.dot(obs.estimate(zero) - w_e);
    }
    return std::to_array(e);
  };
  const double ell_rule = dt / lam_min;
  // 8 steps: the decaying errors stay far above the rounding (0.048^8 |e0|, some 1e-10 N m)
  const auto above = stiff_errors(1.05 * ell_rule, 8);
  const auto between = stiff_errors(0.8 * ell_rule, 8);
  const auto below = stiff_errors(0.45 * ell_rule, 8);
  const double e0 = -v.dot(w_e);
  ASSERT_GT(std::fabs(e0), 1.0);
  for (int k = 0; k < 8; ++k) {
    // factor 1 - dt / (l lambda_min) per step: 0.048, -0.25, -1.22
    EXPECT_NEAR(above[k], e0 * std::pow(1.0 - 1.0 / 1.05, k + 1), 1e-12 * std::fabs(e0)) << k;
    EXPECT_GT(above[k] * e0, 0.0) << k;
    if (k > 0) {
      EXPECT_LT(between[k] * between[k - 1], 0.0) << k;
      EXPECT_LT(std::fabs(between[k]), std::fabs(between[k - 1])) << k;
      EXPECT_LT(below[k] * below[k - 1], 0.0) << k;
      EXPECT_GT(std::fabs(below[k]), std::fabs(below[k - 1])) << k;
    }
  }
}

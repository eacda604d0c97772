// Seed 002 Section 2.2 extremum seeking: on a known quadratic cost J(l) = c (l - l*)^2 + J0 the
// loop finds l*; with a positive integrator gain it climbs away (the sign the paper leaves open);
// the windowed cost (14) and the force weight (15) by hand.
#include <gtest/gtest.h>

#include <cmath>

#include "control/impedance/extremum_seeking.hpp"

using namespace control::impedance;

namespace {
EsParams<double> params(double k) {
  EsParams<double> p;
  p.a = 0.05;
  p.omega = 10.0;
  p.omega_h = 1.0;
  p.omega_l = 2.0;
  p.k = k;
  p.ell_min = -10.0;
  p.ell_max = 10.0;
  return p;
}
double cost(double l) { return 3.0 * (l - 0.7) * (l - 0.7) + 2.0; }
}  // namespace

TEST(ImpedanceEs, FindsTheMinimumOfAQuadraticCost) {
  for (const double l0 : {0.1, 1.5}) {
    ExtremumSeeking<double> es;
    es.configure(params(-20.0));
    es.reset(l0, cost(l0));
    const double dt = 1e-3;
    for (int k = 0; k < 200000; ++k) es.step(cost(es.applied()), dt);
    // residual: the probe's bias is zero for a quadratic; what is left is the ripple of xi
    EXPECT_NEAR(es.ell_hat(), 0.7, 0.01) << l0;
  }
}

TEST(ImpedanceEs, GradientEstimateIsASquaredOverTwoTimesTheSlope) {
  // at a fixed l_hat (k = 0) xi averages to (a^2 / 2) dJ/dl = (a^2 / 2) 6 (l - 0.7)
  ExtremumSeeking<double> es;
  es.configure(params(0.0));
  es.reset(1.2, cost(1.2));
  const double dt = 1e-4;
  double sum = 0.0;
  int n = 0;
  const int steps = 400000;
  for (int k = 0; k < steps; ++k) {
    es.step(cost(es.applied()), dt);
    if (k >= steps / 2) {
      sum += es.xi();
      ++n;
    }
  }
  EXPECT_NEAR(sum / n, 0.05 * 0.05 / 2.0 * 6.0 * 0.5, 0.05 * 0.05 / 2.0 * 6.0 * 0.5 * 0.05);
}

TEST(ImpedanceEs, PositiveGainClimbsAway) {
  ExtremumSeeking<double> es;
  es.configure(params(20.0));
  es.reset(0.6, cost(0.6));
  for (int k = 0; k < 100000; ++k) es.step(cost(es.applied()), 1e-3);
  EXPECT_GT(std::fabs(es.ell_hat() - 0.7), 1.0);  // it left the minimum (and ran into a bound)
}

TEST(ImpedanceEs, BoundsHold) {
  ExtremumSeeking<double> es;
  EsParams<double> p = params(-20.0);
  p.ell_min = 0.9;
  p.ell_max = 2.0;
  es.configure(p);
  es.reset(1.5, cost(1.5));
  for (int k = 0; k < 100000; ++k) es.step(cost(es.applied()), 1e-3);
  EXPECT_NEAR(es.ell_hat(), 0.9, 1e-12);  // the minimum lies below the bound
  EXPECT_GE(es.applied(), 0.9);
}

TEST(ImpedanceEs, WindowedCostAndForceWeightByHand) {
  CostWindow<double, 8> w;
  w.configure(4, 0.25, 0.5);
  for (int k = 1; k <= 6; ++k) {
    w.add({static_cast<double>(k), 10.0 * k, 100.0 * k});
  }
  // the last four samples: 3..6 -> means 4.5, 45, 450
  EXPECT_DOUBLE_EQ(w.mean().e2, 4.5);
  EXPECT_NEAR(w.cost(), 0.25 * 4.5 + 0.75 * (45.0 + 0.5 * 450.0), 1e-12);
  const ForceWeight<double> fw{2.0, 5.0, 100.0, 1.0};
  EXPECT_NEAR(fw(50.0), 2.0 * std::tanh(0.5) + 5.0, 1e-15);
  EXPECT_LT(fw(400.0), fw(50.0));  // a stronger contact lowers the weight: more compliance
}

namespace {
/// The mean of xi at a fixed l_hat = 1.2 (k = 0) on the quadratic cost seen through the moving
/// mean of the last m = 101 samples (the window of (14) at 1 kHz: a delay of 50 ms), with the
/// probe at 5 Hz (a quarter period of delay) and the demodulation phase phi.
double windowed_gradient(double phi) {
  EsParams<double> p = params(0.0);
  p.omega = 2.0 * 3.14159265358979323846 * 5.0;
  p.phase = phi;
  ExtremumSeeking<double> es;
  es.configure(p);
  CostWindow<double, 128> w;
  w.configure(101, 1.0, 0.0);
  es.reset(1.2, cost(1.2));
  for (int k = 0; k < 101; ++k) w.add({cost(1.2), 0.0, 0.0});
  double sum = 0.0;
  int n = 0;
  const int steps = 200000;
  for (int k = 0; k < steps; ++k) {
    w.add({cost(es.applied()), 0.0, 0.0});
    es.step(w.cost(), 1e-3);
    if (k >= steps / 2) {
      sum += es.xi();
      ++n;
    }
  }
  return sum / n;
}
}  // namespace

// A windowed cost lags the probe by the window's delay theta = w (m - 1) dt / 2; demodulated with
// the probe itself (the paper's form) the gradient is multiplied by cos(theta), here cos(pi / 2):
// gone. With phi = theta it is back at (a^2 / 2) G dJ/dl, G = sin(w m dt / 2) / (m sin(w dt / 2))
// the moving mean's gain at w (0.630).
TEST(ImpedanceEs, WindowDelayNeedsTheDemodulationPhase) {
  const double w = 2.0 * 3.14159265358979323846 * 5.0;
  const double theta = w * 100 * 1e-3 / 2.0;
  ASSERT_NEAR(theta, 3.14159265358979323846 / 2.0, 1e-12);
  const double gain = std::sin(w * 101 * 1e-3 / 2.0) / (101 * std::sin(w * 1e-3 / 2.0));
  const double expected = 0.05 * 0.05 / 2.0 * gain * 6.0 * (1.2 - 0.7);
  EXPECT_NEAR(gain, 0.630, 0.001);
  EXPECT_NEAR(windowed_gradient(theta), expected, 0.05 * expected);
  EXPECT_LT(std::fabs(windowed_gradient(0.0)), 0.05 * expected);
}

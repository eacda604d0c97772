// Seed 002 CPG (2)-(13): the Fourier fit of a known trigonometric polynomial, the convergence of
// the oscillator states to their targets at the rate of the critically damped form, and the CPG
// output converging to the Fourier fit of a given periodic trajectory (the IK of the circle task).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "control/impedance/cpg.hpp"
#include "control/impedance/impedance_laws.hpp"

using control::impedance::Cpg;
using control::impedance::fourier_fit;
using control::impedance::FourierFit;

namespace {
constexpr double kPi = 3.14159265358979323846;
}

TEST(ImpedanceCpg, FourierFitOfAKnownSeries) {
  // q(t) = 0.3 + 0.2 cos(w t) - 0.1 sin(w t) + 0.05 sin(3 w t + 0.4), T = 2 s
  const double T = 2.0, w = 2.0 * kPi / T;
  std::vector<double> s(256);
  for (std::size_t k = 0; k < s.size(); ++k) {
    const double t = T * static_cast<double>(k) / 256.0;
    s[k] = 0.3 + 0.2 * std::cos(w * t) - 0.1 * std::sin(w * t) + 0.05 * std::sin(3 * w * t + 0.4);
  }
  const auto f = fourier_fit<double, 8>(s, T, 5);
  EXPECT_NEAR(f.a0, 0.6, 1e-12);  // (13) as printed: twice the mean
  EXPECT_NEAR(f.a[0], 0.2, 1e-12);
  EXPECT_NEAR(f.b[0], -0.1, 1e-12);
  // 0.05 sin(3wt + 0.4) = 0.05 sin 0.4 cos 3wt + 0.05 cos 0.4 sin 3wt
  EXPECT_NEAR(f.a[2], 0.05 * std::sin(0.4), 1e-12);
  EXPECT_NEAR(f.b[2], 0.05 * std::cos(0.4), 1e-12);
  EXPECT_NEAR(f.amplitude(3), 0.05, 1e-12);  // (9)
  EXPECT_NEAR(f.phase(3), 0.4, 1e-12);       // (8) with atan2
  // first harmonic: a = 0.2, b = -0.1 -> R sin(wt + S) with S in the second quadrant
  EXPECT_NEAR(f.phase(1), std::atan2(0.2, -0.1), 1e-12);
  EXPECT_GT(f.phase(1), kPi / 2);  // arctan(a / b) of the print would give -1.107 (wrong sign)
  EXPECT_NEAR(f.value(0.37),
              0.3 + 0.2 * std::cos(w * 0.37) - 0.1 * std::sin(w * 0.37) +
                  0.05 * std::sin(3 * w * 0.37 + 0.4),
              1e-12);
}

TEST(ImpedanceCpg, PrintedFirstOrderFormHasTheWrongEquilibrium) {
  // (3) as printed: w' = g (g/4 (W - w) - w): equilibrium w* = W g / (4 + g), not W.
  const double g = 12.0, W = 3.0;
  double w = 0.0;
  for (int k = 0; k < 20000; ++k) w += 1e-4 * g * (g / 4.0 * (W - w) - w);
  EXPECT_NEAR(w, W * g / (4.0 + g), 1e-9);
  EXPECT_GT(std::fabs(w - W), 0.5);
}

TEST(ImpedanceCpg, StatesConvergeAtTheCriticallyDampedRate) {
  // x'' = g (g/4 (X - x) - x') from rest: X - x(t) = (X - x0)(1 + g t / 2) exp(-g t / 2)
  const double T = 2.0, w = 2.0 * kPi / T;
  std::vector<double> s(512);
  for (std::size_t k = 0; k < s.size(); ++k) {
    const double t = T * static_cast<double>(k) / 512.0;
    s[k] = 0.5 + 0.4 * std::sin(w * t + 0.3);
  }
  const auto f = fourier_fit<double, 4>(s, T, 3);
  Cpg<double, 4> cpg;
  const double g = 12.0;
  cpg.configure(f, g, g);
  cpg.reset(-0.2, 0.8);  // offset from -0.2, frequencies from 0.8 of their targets
  const double dt = 1e-4;
  for (int k = 1; k <= 10000; ++k) {
    cpg.step(dt);
    const double t = k * dt;
    if (k % 2500 == 0) {
      const double env = (1.0 + g * t / 2.0) * std::exp(-g * t / 2.0);
      EXPECT_NEAR(cpg.offset(), 0.5 + (-0.2 - 0.5) * env, 2e-3 * 0.7) << t;
      EXPECT_NEAR(cpg.amplitude(1), 0.4 * (1.0 - env), 2e-3 * 0.4) << t;
      EXPECT_NEAR(cpg.frequency(1), w + (0.8 * w - w) * env, 2e-3 * w) << t;
    }
  }
  EXPECT_NEAR(cpg.phase(1), 0.3, 1e-6);
}

TEST(ImpedanceCpg, OutputConvergesToTheFourierFitOfTheCircleTask) {
  // The raw joint trajectory of the circle task (independent IK below), its fit, and the CPG
  // started from another pose: after 3 s the CPG output is the fit.
  control::impedance::ImpedanceParams p;
  p.harmonics = 12;
  control::impedance::TaskReference ref(p);
  ASSERT_TRUE(ref.reachable());
  // Independent check of the raw trajectory at u = 0.25: the tip on the circle of radius
  // R - F/K at angle pi + pi/2 about c, joint angles by the law of cosines.
  const double r = p.task.size - p.task.contact_force / p.task.stiffness;
  const double x = p.task.center[0], y = p.task.center[1] - r;
  const double c2 = (x * x + y * y - 2 * 0.52 * 0.52) / (2 * 0.52 * 0.52);
  const double q2 = -std::acos(c2);
  const double q1 = std::atan2(y, x) - std::atan2(0.52 * std::sin(q2), 0.52 + 0.52 * std::cos(q2));
  EXPECT_NEAR(ref.fit(0).value(0.25 * p.task.period_s), q1, 1e-4);
  EXPECT_NEAR(ref.fit(1).value(0.25 * p.task.period_s), q2, 1e-4);

  ref.reset(Eigen::Vector2d(0.1, -1.0));
  const double dt = 1e-3;
  for (int k = 0; k < 3000; ++k) ref.step(dt);
  for (int k = 0; k < 2000; ++k) {
    const double t = ref.cpg(0).time();
    const auto smp = ref.sample();
    ASSERT_NEAR(smp.q[0], ref.fit(0).value(t), 1e-5) << t;
    ASSERT_NEAR(smp.q[1], ref.fit(1).value(t), 1e-5) << t;
    ref.step(dt);
  }
}

// The plant's compliant surfaces (plant_sim/arm2_plant/contact_surface.hpp) at points whose depth
// and normal follow from the geometry by hand, the firmware's task paths lying at the depth
// F_d / K of those surfaces (two independent codes agreeing), and the force-sensor frame.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "contact_surface.hpp"
#include "control/impedance/impedance_laws.hpp"
#include "control/impedance/task_path.hpp"
#include "force_sensor_frame.hpp"

using arm2_plant::ContactConfig;

namespace {
ContactConfig surface(int shape) {
  ContactConfig c;
  c.shape = shape;
  c.center = Eigen::Vector2d(0.6, shape == 3 ? -0.3 : 0.0);
  c.size = shape == 1 ? 0.12 : (shape == 2 ? 0.12 : 0.03);
  c.corner_radius = 0.05;
  c.wavelength = 0.25;
  return c;
}
}  // namespace

TEST(ImpedanceContact, DepthAndNormalByHand) {
  double d = 0.0;
  Eigen::Vector2d n;
  // cylinder: 1 cm inside at the left
  ASSERT_TRUE(arm2_plant::penetration(surface(1), Eigen::Vector2d(0.49, 0.0), d, n));
  EXPECT_NEAR(d, 0.01, 1e-12);
  EXPECT_NEAR(n[0], -1.0, 1e-12);
  EXPECT_FALSE(arm2_plant::penetration(surface(1), Eigen::Vector2d(0.47, 0.0), d, n));
  // rounded triangle: below the bottom edge (at y = -R/2 = -0.06) grown by 0.05: surface at
  // y = -0.11; a point at y = -0.10 is 1 cm deep, normal down
  ASSERT_TRUE(arm2_plant::penetration(surface(2), Eigen::Vector2d(0.6, -0.10), d, n));
  EXPECT_NEAR(d, 0.01, 1e-12);
  EXPECT_NEAR(n[1], -1.0, 1e-12);
  // beside the vertex at 330 degrees, 0.045 from it along the bisector: 5 mm deep
  const Eigen::Vector2d v(0.6 + 0.12 * std::cos(-(3.14159265358979323846 / 6.0)),
                          0.12 * std::sin(-(3.14159265358979323846 / 6.0)));
  const Eigen::Vector2d out(std::cos(-(3.14159265358979323846 / 6.0)),
                            std::sin(-(3.14159265358979323846 / 6.0)));
  ASSERT_TRUE(arm2_plant::penetration(surface(2), Eigen::Vector2d(v + 0.045 * out), d, n));
  EXPECT_NEAR(d, 0.005, 1e-12);
  EXPECT_NEAR(n.dot(out), 1.0, 1e-12);
  // sine floor at a crest (x = cx + lambda / 4: y = cy + A): 1 cm below it, normal up
  ASSERT_TRUE(arm2_plant::penetration(surface(3), Eigen::Vector2d(0.6 + 0.0625, -0.28), d, n));
  EXPECT_NEAR(d, 0.01, 1e-9);
  EXPECT_NEAR(n[1], 1.0, 1e-9);
  // force: K d, no adhesion when pulling out fast
  ContactConfig c = surface(1);
  const auto f = arm2_plant::contact_force(c, Eigen::Vector2d(0.49, 0.0), Eigen::Vector2d::Zero());
  EXPECT_NEAR(f.normal, 100.0, 1e-9);
  EXPECT_NEAR(f.f[0], -100.0, 1e-9);
  const auto g =
      arm2_plant::contact_force(c, Eigen::Vector2d(0.49, 0.0), Eigen::Vector2d(-10.0, 0.0));
  EXPECT_EQ(g.normal, 0.0);
}

TEST(ImpedanceContact, TaskPathsLieAtTheDepthOfTheDesiredForce) {
  for (int shape = 1; shape <= 3; ++shape) {
    control::impedance::TaskGeometry g;
    g.shape = static_cast<control::impedance::TaskShape>(shape);
    const ContactConfig c = surface(shape);
    g.center = c.center;
    g.size = c.size;
    g.corner_radius = c.corner_radius;
    g.wavelength = c.wavelength;
    g.travel = 0.12;
    g.stiffness = 1e4;
    g.contact_force = 150.0;
    for (int k = 0; k < 200; ++k) {
      const auto pt = control::impedance::task_point(g, k / 200.0);
      double d = 0.0;
      Eigen::Vector2d n;
      ASSERT_TRUE(arm2_plant::penetration(c, pt.p, d, n)) << shape << " " << k;
      EXPECT_NEAR(d, 0.015, 1e-9) << shape << " " << k;
      EXPECT_NEAR(n.dot(pt.n), 1.0, 1e-9) << shape << " " << k;
    }
  }
}

namespace {
/// The force that tracking the truncated series (11)-(13) of the path's joint trajectory exactly
/// would add: K |d - F_d / K| with d the depth of the fitted tip point in the plant's surface
/// (the plant's geometry, its own code), the maximum over 2048 instants of one period.
double fit_residual_max_N(int shape, double fd, std::size_t harmonics) {
  namespace ci = control::impedance;
  const ContactConfig c = surface(shape);
  ci::TaskGeometry g;
  g.shape = static_cast<ci::TaskShape>(shape);
  g.center = c.center;
  g.size = c.size;
  g.corner_radius = c.corner_radius;
  g.wavelength = c.wavelength;
  g.travel = 0.12;
  g.stiffness = 1e4;
  g.contact_force = fd;
  g.period_s = 2.0;
  const ci::Arm2Model<double> m{};
  double q1[ci::kRawSamples];
  double q2[ci::kRawSamples];
  EXPECT_TRUE(ci::raw_joint_trajectory(m, g, q1, q2));
  const auto f1 = ci::fourier_fit<double, ci::kMaxHarmonics>(q1, g.period_s, harmonics);
  const auto f2 = ci::fourier_fit<double, ci::kMaxHarmonics>(q2, g.period_s, harmonics);
  double worst = 0.0;
  for (int k = 0; k < 2048; ++k) {
    const double t = g.period_s * k / 2048.0;
    const double a = f1.value(t), b = f2.value(t);
    const Eigen::Vector2d tip(0.52 * std::cos(a) + 0.52 * std::cos(a + b),
                              0.52 * std::sin(a) + 0.52 * std::sin(a + b));
    double d = 0.0;
    Eigen::Vector2d n;
    if (!arm2_plant::penetration(c, tip, d, n)) d = 0.0;
    worst = std::max(worst, 1e4 * std::fabs(d - fd / 1e4));
  }
  return worst;
}
}  // namespace

// The scenarios' harmonic counts (tools/hil_lib/scenarios/arm2_impedance.py): the smallest N
// whose fit residual stays within the force sensor's noise (0.3 N) at 50 and 150 N. The rounded
// triangle needs 48 (its curvature jumps at the corners: some 1.2 N at N = 24, 0.4 N at 40), the
// sine floor 12, the circle fewer than 8.
TEST(ImpedanceContact, HarmonicCountsFromTheFitResidual) {
  for (const double fd : {50.0, 150.0}) {
    EXPECT_LT(fit_residual_max_N(2, fd, 48), 0.3) << fd;
    EXPECT_GT(fit_residual_max_N(2, fd, 40), 0.3) << fd;
    EXPECT_GT(fit_residual_max_N(2, fd, 24), 1.0) << fd;
    EXPECT_LT(fit_residual_max_N(3, fd, 12), 0.3) << fd;
    EXPECT_LT(fit_residual_max_N(1, fd, 8), 0.01) << fd;
  }
  EXPECT_GT(fit_residual_max_N(3, 150.0, 8), 0.3);
}

TEST(ImpedanceContact, ForceSensorFrameRoundTripAndRejects) {
  force_sensor::Reading r;
  r.fx = -123.4;
  r.fy = 56.78;
  r.contact = true;
  r.counter = 7;
  hal::CanFrame f;
  force_sensor::encode(r, f);
  EXPECT_EQ(f.id, 0x1A0U);
  EXPECT_EQ(f.len, 8);
  // -123.4 N = -3948.8 counts -> -3949 = 0xF093 little-endian
  EXPECT_EQ(f.data[2], 0x93);
  EXPECT_EQ(f.data[3], 0xF0);
  force_sensor::Reading back;
  ASSERT_EQ(force_sensor::decode(f, 6, back), force_sensor::Decode::kOk);
  EXPECT_NEAR(back.fx, -3949.0 / 32.0, 1e-12);
  EXPECT_NEAR(back.fy, std::round(56.78 * 32.0) / 32.0, 1e-12);
  EXPECT_TRUE(back.contact);
  EXPECT_EQ(force_sensor::decode(f, 7, back), force_sensor::Decode::kRepeated);
  hal::CanFrame bad = f;
  bad.data[4] ^= 0x01;
  EXPECT_EQ(force_sensor::decode(bad, -1, back), force_sensor::Decode::kBadCrc);
  r.fx = 5000.0;  // beyond +-1024 N: saturated and flagged
  force_sensor::encode(r, f);
  ASSERT_EQ(force_sensor::decode(f, -1, back), force_sensor::Decode::kOk);
  EXPECT_TRUE(back.saturated);
  EXPECT_NEAR(back.fx, 32767.0 / 32.0, 1e-12);
}

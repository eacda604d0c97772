// The firmware's LWR4+ model against Orocos KDL on the same chain (lwr4_kdl_chain.hpp): tool
// pose, Jacobian, gravity torques and joint-space inertia agree to rounding at the arm straight
// up, at hand-picked bends and at seeded random configurations within the joint limits; the same
// with a tool transform, a payload and rotor inertias, which exercise the conventions (tool
// frame, payload frame, the joint inertia on the diagonal of M) that the bare arm leaves at zero.
#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <vector>

#include "lwr4_kdl_chain.hpp"
#include "models/lwr4.hpp"

namespace {

namespace lwr4 = models::lwr4;
using lwr4::JointVector;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

// Both sides are exact formulas in double on numbers of order 1 (gravity torques up to some
// 60 N m): the differences are rounding, some 1e-15 to 1e-13.
constexpr double kTolPose = 1e-12;      // m, and rotation matrix elements
constexpr double kTolJacobian = 1e-12;  // m/rad, and 1
constexpr double kTolGravity = 1e-10;   // N m
constexpr double kTolMass = 1e-12;      // kg m^2

std::vector<JointVector> configurations(const lwr4::Model& m) {
  std::vector<JointVector> qs;
  qs.push_back(JointVector::Zero());
  JointVector q;
  q << 0.0, 90.0, 0.0, 0.0, 0.0, 0.0, 0.0;
  qs.push_back(q * kDeg);
  q << 30.0, -45.0, 60.0, 90.0, -20.0, 45.0, 10.0;
  qs.push_back(q * kDeg);
  q << -170.0, 120.0, 170.0, -120.0, 170.0, 120.0, -170.0;
  qs.push_back(q * kDeg);
  for (const JointVector& r : lwr4_kdl::seeded_configurations(m, 8, 20240611U)) qs.push_back(r);
  return qs;
}

void expect_agreement(const lwr4::Model& m) {
  lwr4::Data d;
  lwr4_kdl::Lwr4Kdl k(m);
  const std::vector<JointVector> qs = configurations(m);
  for (std::size_t n = 0; n < qs.size(); ++n) {
    const lwr4_kdl::Difference diff = lwr4_kdl::compare(m, d, k, qs[n]);
    SCOPED_TRACE(::testing::Message() << "configuration " << n);
    EXPECT_EQ(diff.status, 0);
    EXPECT_LT(diff.position, kTolPose);
    EXPECT_LT(diff.rotation, kTolPose);
    EXPECT_LT(diff.jacobian, kTolJacobian);
    EXPECT_LT(diff.gravity, kTolGravity);
    EXPECT_LT(diff.mass, kTolMass);
  }
}

TEST(Lwr4AgainstKdl, BareArmAgrees) { expect_agreement(lwr4::make_lwr4_model()); }

TEST(Lwr4AgainstKdl, ToolPayloadAndRotorInertiaAgree) {
  lwr4::Model m = lwr4::make_lwr4_model();
  // A tool 0.1265 m out along the flange axis, tilted 30 deg about the flange x axis and offset
  // sideways; a 1.5 kg payload off the flange axis; the drives' reflected rotor inertias.
  m.tool.p = math::Vec3(0.02, -0.01, 0.1265);
  m.tool.q = math::Quat(std::cos(15.0 * kDeg), std::sin(15.0 * kDeg), 0.0, 0.0);
  m.payload_mass = 1.5;
  m.payload_com = math::Vec3(0.01, 0.03, 0.06);
  m.rotor_inertia << 0.4, 0.4, 0.25, 0.25, 0.12, 0.12, 0.08;
  expect_agreement(m);
}

TEST(Lwr4AgainstKdl, GravityVectorIsTheModels) {
  // A tilted base (gravity with a horizontal part) reaches KDL's solver as the Model's vector.
  lwr4::Model m = lwr4::make_lwr4_model();
  m.gravity = math::Vec3(2.0, -1.0, -9.5);
  expect_agreement(m);
}

}  // namespace

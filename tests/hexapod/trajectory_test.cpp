// Seed 003 desired motions: geometry of the circle and the square, start at home at rest,
// velocity and acceleration against finite differences of the position, corners at rest, the
// offset start, and the peak actuator force and speed of the default speeds from the model
// (rigid lumped model with Table 1's friction: the forces a perfect feedforward would command).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "control/hexapod/hexapod_trajectory.hpp"

namespace {

namespace hm = models::hexapod;
using control::hexapod::HexapodTrajectory;
using control::hexapod::TaskKind;
using control::hexapod::TaskSpec;
using hm::Vec3;

constexpr double kPi = 3.14159265358979323846;

void check_derivatives(const HexapodTrajectory& tr, double t) {
  const double h = 1e-6;
  hm::Motion mp, m0, mm;
  tr.at(t + h, mp);
  tr.at(t, m0);
  tr.at(t - h, mm);
  const Vec3 v_fd = (mp.x.o - mm.x.o) / (2 * h);
  const Vec3 a_fd = (mp.v.head<3>() - mm.v.head<3>()) / (2 * h);
  EXPECT_LT((m0.v.head<3>() - v_fd).norm(), 1e-6) << t;
  EXPECT_LT((m0.a.head<3>() - a_fd).norm(), 1e-4 * (1 + a_fd.norm())) << t;
  EXPECT_EQ(m0.v.tail<3>().norm(), 0.0);
  EXPECT_TRUE(m0.x.r.isIdentity(0.0));
}

struct Peaks {
  double force = 0, speed = 0, cart_speed = 0;
};
Peaks peaks(const HexapodTrajectory& tr, double duration) {
  const hm::Kinematics kin = hm::make_kinematics(hm::Geometry{});
  const hm::RigidParams p = hm::rigid_parameters(hm::MassModel{}, kin);
  const hm::FrictionParams pf = hm::friction_parameters(hm::FrictionModel{});
  Peaks out;
  hm::Motion m;
  hm::Evaluation ev;
  for (double t = 0; t < duration; t += 5e-4) {
    tr.at(t, m);
    hm::evaluate(kin, m, ev);
    out.force = std::max(out.force, (ev.a * p + ev.af * pf).cwiseAbs().maxCoeff());
    out.speed = std::max(out.speed, ev.qd.cwiseAbs().maxCoeff());
    out.cart_speed = std::max(out.cart_speed, m.v.head<3>().norm());
  }
  return out;
}

TEST(HexTrajectory, CircleGeometrySpeedAndStart) {
  TaskSpec s;
  s.kind = TaskKind::kCircle;
  const HexapodTrajectory tr(s);
  hm::Motion m;
  tr.at(0.0, m);
  EXPECT_LT((m.x.o - Vec3(0, 0, 0.45)).norm(), 1e-15);
  EXPECT_EQ(m.v.norm(), 0.0);
  const Vec3 centre(-0.01, 0, 0.45);
  for (double t = 0.0; t < 1.0; t += 0.0137) {
    tr.at(t, m);
    EXPECT_NEAR((m.x.o - centre).norm(), 0.01, 1e-12);
    check_derivatives(tr, t);
  }
  // full speed after the hold and the ramp: r * 2 pi f, centripetal r (2 pi f)^2
  tr.at(s.hold_s + s.ramp_s + 0.1, m);
  const double w = 2 * kPi * 8.3;
  EXPECT_NEAR(m.v.head<3>().norm(), 0.01 * w, 1e-12);
  EXPECT_NEAR(m.a.head<3>().norm(), 0.01 * w * w, 1e-9);
  EXPECT_NEAR(m.x.o.z(), 0.45, 1e-15);
}

TEST(HexTrajectory, SquareCornersAtRestAndOffset) {
  TaskSpec s;
  s.kind = TaskKind::kSquare;
  const HexapodTrajectory tr(s);
  const Vec3 home(0, 0, 0.45);
  const Vec3 corners[5] = {home, home + Vec3(0.028, 0, 0), home + Vec3(0.028, 0.028, 0),
                           home + Vec3(0, 0.028, 0), home};
  hm::Motion m;
  for (int c = 0; c <= 8; ++c) {
    tr.at(s.hold_s + c * s.square_edge_time_s, m);
    EXPECT_LT((m.x.o - corners[c % 4]).norm(), 1e-12) << c;
    EXPECT_LT(m.v.norm(), 1e-12) << c;
    EXPECT_LT(m.a.norm(), 1e-9) << c;
  }
  // mid-edge: half way, peak speed 2 a / T
  tr.at(s.hold_s + 0.5 * s.square_edge_time_s, m);
  EXPECT_LT((m.x.o - (home + Vec3(0.014, 0, 0))).norm(), 1e-12);
  EXPECT_NEAR(m.v.x(), 2 * 0.028 / s.square_edge_time_s, 1e-12);
  for (double t = 0.0; t < 0.6; t += 0.0071) check_derivatives(tr, t);

  TaskSpec so = s;
  so.kind = TaskKind::kSquareOffset;
  const HexapodTrajectory tro(so);
  hm::Motion mo;
  for (double t = 0.0; t < 0.6; t += 0.01) {
    tr.at(t, m);
    tro.at(t, mo);
    EXPECT_LT((mo.x.o - m.x.o - so.offset).norm(), 1e-15);
  }
}

TEST(HexTrajectory, PeakActuatorForceAndSpeedOfTheDefaultSpeeds) {
  TaskSpec c;
  c.kind = TaskKind::kCircle;
  const Peaks pc = peaks(HexapodTrajectory(c), 1.5);
  TaskSpec q;
  q.kind = TaskKind::kSquare;
  const Peaks ps = peaks(HexapodTrajectory(q), 1.5);
  std::printf("circle %.1f Hz: peak force %.1f N, peak strut speed %.3f m/s (Cartesian %.3f)\n",
              c.circle_frequency_hz, pc.force, pc.speed, pc.cart_speed);
  std::printf(
      "square %.3f s per edge: peak force %.1f N, peak strut speed %.3f m/s (Cartesian "
      "%.3f)\n",
      q.square_edge_time_s, ps.force, ps.speed, ps.cart_speed);
  // The speeds are chosen so that the plant's inverse dynamics with the contract's real struts
  // and Table 1's friction peaks at about the seed's 230 N on both motions (circle 8.3 Hz:
  // 230 N, square 0.08 s per edge: 231 N, tests/hexapod/plant_agreement_test.cpp); the
  // firmware's lumped model is within a few newtons of that.
  EXPECT_GT(pc.force, 215.0);
  EXPECT_LT(pc.force, 245.0);
  // The square has the same force budget: 1.5 m/s strut speed on a 28 mm edge would need some
  // 10 kN with this mass model (README).
  EXPECT_GT(ps.force, 215.0);
  EXPECT_LT(ps.force, 245.0);
  EXPECT_GT(ps.speed, 0.25);
}

}  // namespace

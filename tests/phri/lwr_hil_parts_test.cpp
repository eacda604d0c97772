// Parts of the seed 004 HIL set-up below the system tests: the F/T sensor frame and the tap
// that takes it off the bus (firmware/apps/lwr), and the plant's mechanics, hand and sphere
// (plant_sim/lwr_plant). Expected values by hand or from first principles (energy, the
// gradient of the potential), never from the code under test.
#include <gtest/gtest.h>

#include <cmath>
#include <deque>

#include "human_model.hpp"
#include "lwr/ft_frame.hpp"
#include "lwr_dynamics.hpp"
#include "lwr_firmware.hpp"

namespace {

// ---- F/T frame -----------------------------------------------------------------------------

TEST(LwrFtFrame, RoundTripQuantisesToTheDocumentedFormats) {
  lwr::FtWrench w;
  w.force[0] = 12.3456;  // 12.3456 * 4096 = 50567.58 -> 50568 counts
  w.force[1] = -0.5;     // -2048 counts: bytes 00 F8 FF
  w.force[2] = 0.0;
  w.torque[0] = 1.25;     // 1.25 * 65536 = 81920 counts exactly
  w.torque[1] = -3.0e-6;  // -0.197 counts -> 0
  w.torque[2] = 100.0;    // 6553600 counts, inside the 24-bit range
  protocol::E2eProtector prot = lwr::make_ft_protector();
  hal::CanFrame f;
  EXPECT_TRUE(lwr::encode_ft_wrench(w, prot, f));
  EXPECT_EQ(f.id, 0x3A0U);
  EXPECT_EQ(f.len, 24);
  EXPECT_TRUE(f.fd());
  EXPECT_TRUE(f.brs());
  EXPECT_EQ(f.data[7], 0x00);  // Fy at bytes 7..9
  EXPECT_EQ(f.data[8], 0xF8);
  EXPECT_EQ(f.data[9], 0xFF);
  EXPECT_EQ(f.data[3], 0);  // no flags
  protocol::E2eChecker chk = lwr::make_ft_checker();
  lwr::FtWrench r;
  ASSERT_EQ(lwr::decode_ft_wrench(f, chk, r), lwr::FtDecode::kOk);
  EXPECT_DOUBLE_EQ(r.force[0], 50568.0 / 4096.0);
  EXPECT_DOUBLE_EQ(r.force[1], -0.5);
  EXPECT_DOUBLE_EQ(r.force[2], 0.0);
  EXPECT_DOUBLE_EQ(r.torque[0], 1.25);
  EXPECT_DOUBLE_EQ(r.torque[1], 0.0);
  EXPECT_DOUBLE_EQ(r.torque[2], 100.0);
}

TEST(LwrFtFrame, SaturationIsFlaggedAndBadFramesAreRejected) {
  lwr::FtWrench w;
  w.force[2] = 3000.0;  // beyond [-2048, 2048) N
  protocol::E2eProtector prot = lwr::make_ft_protector();
  hal::CanFrame f;
  EXPECT_FALSE(lwr::encode_ft_wrench(w, prot, f));
  EXPECT_EQ(f.data[3] & lwr::kFtSaturated, lwr::kFtSaturated);
  protocol::E2eChecker chk = lwr::make_ft_checker();
  lwr::FtWrench r;
  ASSERT_EQ(lwr::decode_ft_wrench(f, chk, r), lwr::FtDecode::kOk);
  EXPECT_DOUBLE_EQ(r.force[2], 8388607.0 / 4096.0);  // the largest code

  hal::CanFrame g;
  (void)lwr::encode_ft_wrench(lwr::FtWrench{}, prot, g);
  hal::CanFrame bad = g;
  bad.data[10] ^= 0x01;  // payload changed: CRC fails
  EXPECT_EQ(lwr::decode_ft_wrench(bad, chk, r), lwr::FtDecode::kE2e);
  hal::CanFrame reserved = g;
  reserved.data[3] |= 0x80;
  EXPECT_EQ(lwr::decode_ft_wrench(reserved, chk, r), lwr::FtDecode::kBadFormat);
  hal::CanFrame classic = g;
  classic.flags = 0;
  EXPECT_EQ(lwr::decode_ft_wrench(classic, chk, r), lwr::FtDecode::kBadFormat);
  EXPECT_EQ(lwr::decode_ft_wrench(g, chk, r), lwr::FtDecode::kOk);
  EXPECT_EQ(lwr::decode_ft_wrench(g, chk, r), lwr::FtDecode::kE2e);  // repeated counter
}

/// A bus with a queue of frames to receive.
class QueueBus final : public hal::CanBus {
 public:
  std::deque<hal::CanFrame> rx;
  hal::CanStatus send(const hal::CanFrame&) override { return hal::CanStatus::kOk; }
  hal::CanStatus receive(hal::CanFrame& out, std::int64_t timeout_ns) override {
    if (rx.empty()) return timeout_ns == 0 ? hal::CanStatus::kWouldBlock : hal::CanStatus::kTimeout;
    out = rx.front();
    rx.pop_front();
    return hal::CanStatus::kOk;
  }
  hal::CanStatus set_filters(std::span<const hal::CanFilter>) override {
    return hal::CanStatus::kOk;
  }
  [[nodiscard]] bool fd_enabled() const override { return true; }
  [[nodiscard]] hal::CanCounters counters() const override { return {}; }
  [[nodiscard]] hal::CanBitTiming bit_timing() const override { return {}; }
  [[nodiscard]] const char* name() const override { return "queue"; }
};

TEST(LwrFtTap, TakesTheSensorFramesAndHandsOnTheRest) {
  QueueBus inner;
  lwr::FtTapBus tap(inner);
  protocol::E2eProtector prot = lwr::make_ft_protector();
  lwr::FtWrench w;
  w.force[0] = 2.0;
  hal::CanFrame ft;
  (void)lwr::encode_ft_wrench(w, prot, ft);
  hal::CanFrame other;
  other.id = 0x381;
  other.len = 20;
  inner.rx = {ft, other};
  hal::CanFrame got;
  ASSERT_EQ(tap.receive(got, 1'000'000), hal::CanStatus::kOk);
  EXPECT_EQ(got.id, 0x381U);
  EXPECT_DOUBLE_EQ(tap.wrench().force[0], 2.0);
  EXPECT_EQ(tap.accepted(), 1U);
  // Only a sensor frame queued: taken, and the wait ends as a timeout (the caller waits again).
  w.force[0] = -1.0;
  (void)lwr::encode_ft_wrench(w, prot, ft);
  inner.rx = {ft};
  EXPECT_EQ(tap.receive(got, 1'000'000), hal::CanStatus::kTimeout);
  EXPECT_DOUBLE_EQ(tap.wrench().force[0], -1.0);
  inner.rx = {ft};  // the same counter again: rejected, the last wrench kept
  EXPECT_EQ(tap.receive(got, 0), hal::CanStatus::kWouldBlock);
  EXPECT_EQ(tap.rejected(), 1U);
  EXPECT_EQ(tap.accepted(), 2U);
}

// ---- plant mechanics -----------------------------------------------------------------------

lwr_plant::Vec7 pose_a() {
  lwr_plant::Vec7 q;
  q << 0.4, -0.6, 0.3, 1.2, -0.5, 0.7, -0.2;
  return q;
}

TEST(LwrPlantMechanics, GravityTorqueIsTheGradientOfThePotentialEnergy) {
  lwr_plant::ArmParams p = lwr_plant::ArmParams::lwr4();
  p.tool_mass = 0.4;
  lwr_plant::LwrArm arm(p);
  const lwr_plant::Vec7 q = pose_a();
  const lwr_plant::Vec7 g = arm.gravity_torque(q);
  for (int i = 0; i < lwr_plant::kJoints; ++i) {
    const double h = 1e-6;
    lwr_plant::Vec7 a = q;
    lwr_plant::Vec7 b = q;
    a(i) += h;
    b(i) -= h;
    const double grad = (arm.potential_energy(a) - arm.potential_energy(b)) / (2 * h);
    EXPECT_NEAR(g(i), grad, 1e-6 * (1.0 + std::abs(grad))) << "joint " << i + 1;
  }
  // Straight up (q = 0) no joint carries a gravity load.
  EXPECT_LT(arm.gravity_torque(lwr_plant::Vec7::Zero()).norm(), 1e-9);
}

TEST(LwrPlantMechanics, EnergyBalanceOfTheIntegrator) {
  lwr_plant::ArmParams p = lwr_plant::ArmParams::lwr4();
  p.friction = false;
  lwr_plant::LwrArm arm(p);
  lwr_plant::ArmState s;
  s.q = pose_a();
  const double e0 = arm.kinetic_energy(s) + arm.potential_energy(s.q);
  lwr_plant::ArmWork w;
  lwr_plant::Vec7 tau;
  tau << 1.0, -2.0, 0.5, 3.0, -0.2, 0.1, 0.05;  // held motor torques
  lwr_plant::Vec7 hand = lwr_plant::Vec7::Zero();
  hand(3) = 0.7;
  for (int k = 0; k < 3000; ++k) {  // 0.3 s at 10 kHz: the arm falls and swings
    arm.step(s, tau, hand, lwr_plant::Vec7::Zero(), 1e-4, w);
  }
  const double e1 = arm.kinetic_energy(s) + arm.potential_energy(s.q);
  EXPECT_GT(arm.kinetic_energy(s), 1.0);  // it moved
  EXPECT_NEAR(e1 - e0, w.motor + w.hand - w.loss, 1e-6 * (1.0 + std::abs(e1 - e0)));
  EXPECT_DOUBLE_EQ(w.loss, 0.0);
  // With friction the loss is positive and the balance still closes.
  p.friction = true;
  lwr_plant::LwrArm rough(p);
  lwr_plant::ArmState r;
  r.q = pose_a();
  lwr_plant::ArmWork wr;
  const double r0 = rough.kinetic_energy(r) + rough.potential_energy(r.q);
  for (int k = 0; k < 3000; ++k) rough.step(r, tau, hand, lwr_plant::Vec7::Zero(), 1e-4, wr);
  const double r1 = rough.kinetic_energy(r) + rough.potential_energy(r.q);
  EXPECT_GT(wr.loss, 0.0);
  EXPECT_NEAR(r1 - r0, wr.motor + wr.hand - wr.loss, 1e-5 * (1.0 + std::abs(r1 - r0)));
}

TEST(LwrPlantMechanics, SeedStartPoseOfTheCuttingTask) {
  lwr_plant::ArmParams p = lwr_plant::ArmParams::lwr4();
  lwr_plant::LwrArm arm(p);
  lwr_plant::Vec7 q;
  const double d = std::acos(-1.0) / 180.0;
  q << 90 * d, -45 * d, 0, 90 * d, 0, -45 * d, -35 * d;
  Eigen::Vector3d pos;
  Eigen::Quaterniond r;
  arm.tool_pose(q, pos, r);
  // x_0 of Section VI-A: (0, 0.5586, 0.1131) m, Q_0 = (-0.0001, 0.8870, -0.4618, 0) up to sign.
  EXPECT_NEAR(pos.x(), 0.0, 2e-4);
  EXPECT_NEAR(pos.y(), 0.5586, 2e-4);
  EXPECT_NEAR(pos.z(), 0.1131, 2e-4);
  const double dot = std::abs(r.w() * -0.0001 + r.x() * 0.8870 + r.y() * -0.4618 + r.z() * 0.0);
  EXPECT_NEAR(dot, 1.0, 1e-4);
}

TEST(LwrPlantHand, MinimumJerkAndTheSphereByHand) {
  EXPECT_DOUBLE_EQ(lwr_plant::minimum_jerk(0.0, 1.0, 2.0), 0.0);
  EXPECT_DOUBLE_EQ(lwr_plant::minimum_jerk(2.0, 1.0, 2.0), 0.5);  // u = 1/2: 10/8 - 15/16 + 6/32
  EXPECT_DOUBLE_EQ(lwr_plant::minimum_jerk(5.0, 1.0, 2.0), 1.0);
  lwr_plant::SphereParams s;
  double e = -1.0;
  const Eigen::Vector3d inside = s.centre + Eigen::Vector3d(0.0, 0.0, 0.195);  // 5 mm deep
  const Eigen::Vector3d f = lwr_plant::sphere_force(s, inside, &e);
  EXPECT_NEAR(f.z(), 2000.0 * 0.005, 1e-9);
  EXPECT_NEAR(f.head<2>().norm(), 0.0, 1e-12);
  EXPECT_NEAR(e, 0.5 * 2000.0 * 0.005 * 0.005, 1e-12);
  EXPECT_EQ(lwr_plant::sphere_force(s, s.centre + Eigen::Vector3d(0.0, 0.21, 0.0), &e),
            Eigen::Vector3d::Zero());
  EXPECT_EQ(e, 0.0);
}

TEST(LwrPlantHand, WrenchIsBoundedAndThePushOffReachesTheLimit) {
  lwr_plant::HumanParams h;
  h.push_start_s = 1.0;
  h.push_s = 0.5;
  const lwr_plant::TaskGeometry g;
  lwr_plant::HumanHand hand(h, g, 7);
  const Eigen::Vector3d p = g.p_c + g.r * g.v1;
  const Eigen::Quaterniond r = g.q_start.normalized();
  double max_f = 0.0;
  double max_m = 0.0;
  for (int k = 0; k < 20000; ++k) {  // 2 s at 10 kHz, the tool held still at x_0
    const double t = k * 1e-4;
    hand.update(t, 1e-4, p, r, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
    max_f = std::max(max_f, hand.force().norm());
    max_m = std::max(max_m, hand.torque().norm());
    if (t > 1.1 && t < 1.5) {
      EXPECT_TRUE(hand.pushing());
      EXPECT_NEAR(hand.force().norm(), h.max_force, 1e-9);
      EXPECT_NEAR(hand.torque().norm(), h.max_torque, 1e-9);
      // away from the task: along the arc's normal k = v1 x v2 (lateral), either sense
      const Eigen::Vector3d axis = g.v1.cross(g.v2).normalized();
      EXPECT_GT(std::abs(hand.force().normalized().dot(axis)), 0.9);
    }
  }
  EXPECT_LE(max_f, h.max_force + 1e-12);
  EXPECT_LE(max_m, h.max_torque + 1e-12);
  // The seed fixes the person: the same seed gives the same wrench, another seed another.
  lwr_plant::HumanHand a(h, g, 3);
  lwr_plant::HumanHand b(h, g, 3);
  lwr_plant::HumanHand c(h, g, 4);
  for (int k = 0; k < 100; ++k) {
    a.update(k * 1e-4, 1e-4, p, r, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
    b.update(k * 1e-4, 1e-4, p, r, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
    c.update(k * 1e-4, 1e-4, p, r, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  }
  EXPECT_EQ(a.force(), b.force());
  EXPECT_NE(a.force(), c.force());
}

}  // namespace

// The arm2-plant process driven by the scripted controller of plant_harness.hpp (fork/exec, the
// user-space bus, the protocol codecs by hand), then its ground-truth CSV and stats JSON. What
// every plant process does (boot-up and NMT, the clean stop, reproducibility with the seed,
// SIGTERM, the firmware's leaving, heartbeat pacing, bad parameters and wrong buses) is in
// test_plant_processes.cpp, for the arm2 plant as for the others.
//
// Covered here: lockstep stepping (one period of physics per SYNC, rows = cycles) against a
// hand-computed initial acceleration; CST latching in the ground truth; torque saturation and
// the exact first-order torque response; encoder quantisation of the fed-back position and the
// velocity quotient; the watchdog (fault, torque off, EMCY); a vanished firmware in lockstep;
// real time on the controller's SYNC and the fault when SYNC stops; the timing model with
// virtual time.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <numbers>
#include <string>
#include <thread>
#include <vector>

#include "plant_harness.hpp"

namespace {

using namespace plant_test;

constexpr double kPi = std::numbers::pi;
constexpr double kT = 0.001;  // default period

const PlantKind kArm2{"arm2", ARM2_PLANT_BIN, 2, "clock=virtual", false, kT};

// ------------------------------------------------------------------------------------------

TEST(Arm2PlantProcess, LockstepIntegratesOnePeriodPerSync) {
  PlantRun run(kArm2);
  // Frictionless arm released from rest stretched out horizontally, drives never enabled.
  run.start({"plant.friction=0", "plant.q1_0=0", "plant.q2_0=0"});
  run.ctrl().nmt(co::NmtCommand::kStart);
  constexpr int kCycles = 8;
  for (int k = 0; k < kCycles; ++k) {
    Cycle c;
    ASSERT_TRUE(run.ctrl().next_cycle(c, true)) << run.stderr_text();
    run.ctrl().command(1, protocol::kCwCmdDisableVoltage, 0.0);
    run.ctrl().command(2, protocol::kCwCmdDisableVoltage, 0.0);
  }
  Cycle last;
  ASSERT_TRUE(run.ctrl().next_cycle(last, true));
  ASSERT_EQ(run.stop(), 0) << run.stderr_text();
  const Csv csv = run.csv();
  ASSERT_EQ(csv.rows.size(), static_cast<std::size_t>(kCycles + 1));
  EXPECT_EQ(json_number(run.stats(), "cycles"), kCycles + 1.0);

  // Initial acceleration at q = (0, 0), qd = 0, by hand (uniform rods, seed 000 masses):
  //   M11 = m1 lc1^2 + I1 + m2 (l1^2 + lc2^2 + 2 l1 lc2) + I2, M12 = m2 (lc2^2 + l1 lc2) + I2,
  //   M22 = m2 lc2^2 + I2, G1 = (m1 lc1 + m2 l1) g + m2 lc2 g, G2 = m2 lc2 g, M qdd = -G.
  const double m1 = 8.344, m2 = 0.348, l1 = 0.25, l2 = 0.21, g = 9.81;
  const double lc1 = l1 / 2, lc2 = l2 / 2, i1 = m1 * l1 * l1 / 12, i2 = m2 * l2 * l2 / 12;
  const double a11 = m1 * lc1 * lc1 + i1 + m2 * (l1 * l1 + lc2 * lc2 + 2 * l1 * lc2) + i2;
  const double a12 = m2 * (lc2 * lc2 + l1 * lc2) + i2;
  const double a22 = m2 * lc2 * lc2 + i2;
  const double g1 = (m1 * lc1 + m2 * l1) * g + m2 * lc2 * g, g2 = m2 * lc2 * g;
  const double det = a11 * a22 - a12 * a12;
  const double qdd1 = (-a22 * g1 + a12 * g2) / det;
  const double qdd2 = (a12 * g1 - a11 * g2) / det;
  // At rest in a position where G and M are stationary (cos at 0) the motion is
  // q(t) = q0 + qdd t^2 / 2 to fourth order in t: row k must be at t = k T exactly - a plant
  // that integrated two periods per SYNC would be 4x off at row 1.
  for (int k = 0; k <= kCycles; ++k) {
    const double t = k * kT;
    EXPECT_EQ(csv.at(k, "cycle"), k);
    EXPECT_NEAR(csv.at(k, "t_s"), t, 1e-15);
    EXPECT_NEAR(csv.at(k, "q1"), 0.5 * qdd1 * t * t, 1e-5 * std::fabs(qdd1) * t * t + 1e-15) << k;
    EXPECT_NEAR(csv.at(k, "q2"), 0.5 * qdd2 * t * t, 1e-5 * std::fabs(qdd1) * t * t + 1e-15) << k;
    EXPECT_NEAR(csv.at(k, "qd1"), qdd1 * t, 1e-5 * std::fabs(qdd1) * t + 1e-15) << k;
    EXPECT_EQ(csv.at(k, "tau1_applied"), 0.0);
    EXPECT_EQ(csv.at(k, "state1"), 1.0);  // switch on disabled
  }
  // End effector: x = l1 c1 + l2 c12, y = l1 s1 + l2 s12 (at q = 0: (0.46, 0)).
  EXPECT_NEAR(csv.at(0, "x_ee"), l1 + l2, 1e-12);
  EXPECT_NEAR(csv.at(0, "y_ee"), 0.0, 1e-12);
}

TEST(Arm2PlantProcess, CstLatchingSaturationAndTorqueResponse) {
  PlantRun run(kArm2);
  run.start({"drive.effort_limit=20", "drive.torque_time_constant_s=0.0005"});
  std::vector<Cycle> seen;
  run.enable(seen);
  // Commands per cycle after the enable sequence (axis 1; axis 2 gets 0.25 throughout). All
  // values are exact in Q12.20. 30 is above the limit of 20.
  const double e1[] = {1.5, -0.75, 30.0, -2.0, 0.0, 4.25};
  std::vector<Cycle> fbs;
  for (const double e : e1) {
    Cycle c;
    ASSERT_TRUE(run.ctrl().next_cycle(c, true)) << run.stderr_text();
    fbs.push_back(c);
    run.ctrl().command(1, protocol::kCwCmdEnableOperation, e);
    run.ctrl().command(2, protocol::kCwCmdEnableOperation, 0.25);
  }
  Cycle c;
  ASSERT_TRUE(run.ctrl().next_cycle(c, true));
  fbs.push_back(c);
  ASSERT_EQ(run.stop(), 0) << run.stderr_text();
  const Csv csv = run.csv();
  // Cycles 0..2: enable sequence; enabled at the latch of SYNC 3 (row 3), with the enable
  // command's effort 0. The command sent after SYNC 3 + j is applied from row 4 + j.
  ASSERT_EQ(csv.rows.size(), 3U + std::size(e1) + 1U);
  EXPECT_EQ(csv.at(2, "state1"), 3.0);  // switched on
  EXPECT_EQ(csv.at(3, "state1"), 4.0);  // operation enabled
  EXPECT_EQ(csv.at(3, "tau1_applied"), 0.0);
  for (std::size_t j = 0; j < std::size(e1); ++j) {
    const double expect = std::fmax(-20.0, std::fmin(20.0, e1[j]));
    EXPECT_EQ(csv.at(4 + j, "tau1_applied"), expect) << j;
    EXPECT_EQ(csv.at(4 + j, "tau2_applied"), 0.25) << j;
    // the row before still has the previous setpoint: nothing is applied before its SYNC
    if (j > 0) {
      EXPECT_EQ(csv.at(3 + j, "tau1_applied"), std::fmax(-20.0, std::fmin(20.0, e1[j - 1])));
    }
  }
  // Saturation is flagged in the feedback after the SYNC that latched it (fbs[j] followed
  // SYNC 3 + j; 30 was sent after SYNC 5 and latched at SYNC 6: fbs[3]).
  EXPECT_TRUE(fbs[3].fb[0].flags.effort_limited);
  EXPECT_NE(fbs[3].fb[0].statusword & protocol::kSwInternalLimitActive, 0U);
  EXPECT_FALSE(fbs[2].fb[0].flags.effort_limited);
  EXPECT_FALSE(fbs[4].fb[0].flags.effort_limited);
  // First-order response, exact over a period with the setpoint held:
  //   tau(t + T) = u + (tau(t) - u) exp(-T / Tc), exp(-1 ms / 0.5 ms) = exp(-2).
  const double a = std::exp(-2.0);
  EXPECT_EQ(csv.at(4, "tau1_actual"), 0.0);  // nothing acted before row 4
  // From rest: after one period 1.5 (1 - e^-2) = 1.297005...
  EXPECT_NEAR(csv.at(5, "tau1_actual"), 1.5 * (1.0 - a), 1e-10);
  for (std::size_t k = 4; k + 1 < csv.rows.size(); ++k) {
    const double u = csv.at(k, "tau1_applied");
    const double expect = u + (csv.at(k, "tau1_actual") - u) * a;
    EXPECT_NEAR(csv.at(k + 1, "tau1_actual"), expect, 1e-9) << k;
    EXPECT_LE(std::fabs(csv.at(k + 1, "tau1_actual")), 20.0);
  }
  // The feedback's effort is the actual torque at the SYNC (Q12.4 on the bus: 1/16 N m).
  // fbs[j] followed SYNC 3 + j (row 3 + j).
  for (std::size_t j = 0; j < fbs.size(); ++j) {
    EXPECT_NEAR(fbs[j].fb2[0].effort, csv.at(3 + j, "tau1_actual"), 1.0 / 32 + 1e-12) << j;
  }
}

TEST(Arm2PlantProcess, EncoderQuantisationAndVelocityQuotient) {
  PlantRun run(kArm2);
  // 2^12 counts per revolution: 2 pi / 4096 = 1.534e-3 rad per count; a swinging arm.
  run.start({"drive.encoder_bits=12", "plant.friction=0", "plant.q1_0=0.3", "plant.q2_0=0.2"});
  run.ctrl().nmt(co::NmtCommand::kStart);
  std::vector<Cycle> fbs;
  for (int k = 0; k < 60; ++k) {
    Cycle c;
    ASSERT_TRUE(run.ctrl().next_cycle(c, true)) << run.stderr_text();
    fbs.push_back(c);
    run.ctrl().command(1, 0, 0.0);
    run.ctrl().command(2, 0, 0.0);
  }
  Cycle c;
  ASSERT_TRUE(run.ctrl().next_cycle(c, true));
  fbs.push_back(c);
  ASSERT_EQ(run.stop(), 0) << run.stderr_text();
  const Csv csv = run.csv();
  ASSERT_EQ(csv.rows.size(), fbs.size());
  const double res = 2.0 * kPi / 4096.0;
  const double q824 = std::ldexp(1.0, -25);  // half an LSB of the Q8.24 bus format
  for (std::size_t k = 0; k < fbs.size(); ++k) {
    for (int i = 0; i < 2; ++i) {
      const double fb = fbs[k].fb[i].position;
      const double counts = std::round(fb / res);
      EXPECT_NEAR(fb, counts * res, q824 + 1e-12) << k << " " << i;  // a whole number of counts
      const double truth = csv.at(k, i == 0 ? "q1" : "q2");
      EXPECT_LE(std::fabs(counts * res - truth), res / 2 + 1e-9) << k << " " << i;  // nearest
      // velocity: difference of two readings over T (0 in the first cycle); Q12.20 on the bus
      const double v =
          k == 0 ? 0.0 : (counts - std::round(fbs[k - 1].fb[i].position / res)) * res / kT;
      EXPECT_NEAR(fbs[k].fb2[i].velocity, v, std::ldexp(1.0, -21) + 1e-9) << k << " " << i;
    }
  }
  // the arm did move through several counts (the check above is not vacuous)
  EXPECT_GT(std::fabs(fbs.back().fb[0].position - fbs.front().fb[0].position), 5 * res);
}

TEST(Arm2PlantProcess, WatchdogFaultsTorqueOffAndEmcy) {
  PlantRun run(kArm2);
  // 3 cycles without a command; a short wall-clock guard so that the missing command of each
  // cycle is given up on quickly.
  run.start({"drive.watchdog_cycles=3", "plant.lockstep_guard_s=0.25"});
  std::vector<Cycle> seen;
  run.enable(seen);
  // From SYNC 3 on, axis 1 gets no command; axis 2 keeps getting 0.5.
  std::vector<Cycle> fbs;
  for (int k = 3; k <= 6; ++k) {
    Cycle c;
    ASSERT_TRUE(run.ctrl().next_cycle(c, true)) << run.stderr_text();
    fbs.push_back(c);
    run.ctrl().command(2, protocol::kCwCmdEnableOperation, 0.5);
  }
  Cycle c7;
  ASSERT_TRUE(run.ctrl().next_cycle(c7, true));
  const int rc = run.stop();  // in place of the commands of cycle 7
  EXPECT_EQ(rc, 1) << run.stderr_text();
  // Misses at the latches of SYNC 4, 5, 6: the watchdog fires at 6 (3 cycles): EMCY 0x8130,
  // reason "no valid command", detail 3, sent before SYNC 6.
  EXPECT_TRUE(fbs[2].emcy[0].empty());
  ASSERT_EQ(fbs[3].emcy[0].size(), 1U);
  EXPECT_EQ(fbs[3].emcy[0][0].code(), co::EmcyCode::kCommandTimeout);
  EXPECT_EQ(fbs[3].emcy[0][0].reason, static_cast<std::uint8_t>(co::EmcyReason::kNoValidCommand));
  EXPECT_EQ(fbs[3].emcy[0][0].detail, 3U);
  EXPECT_TRUE(fbs[3].emcy[1].empty());
  // The fault event (13) comes before the state machine update of the same latch, which is the
  // first update in Fault reaction active: with fault_reaction_cycles = 1 it ends the reaction
  // (14) at once, so the statusword after the latch shows Fault.
  EXPECT_EQ(state_of(fbs[3], 0), static_cast<std::uint8_t>(protocol::Cia402State::kFault));
  EXPECT_EQ(state_of(c7, 0), static_cast<std::uint8_t>(protocol::Cia402State::kFault));
  EXPECT_EQ(state_of(c7, 1), static_cast<std::uint8_t>(protocol::Cia402State::kOperationEnabled));
  const Csv csv = run.csv();
  ASSERT_EQ(csv.rows.size(), 8U);
  EXPECT_EQ(csv.at(5, "state1"), 4.0);
  EXPECT_EQ(csv.at(6, "state1"), 7.0);  // fault
  EXPECT_EQ(csv.at(7, "state1"), 7.0);
  EXPECT_EQ(csv.at(6, "tau1_applied"), 0.0);  // torque off at the fault
  EXPECT_EQ(csv.at(7, "tau2_applied"), 0.5);  // the other drive goes on
  EXPECT_EQ(csv.at(7, "state2"), 4.0);
  const std::string stats = run.stats();
  EXPECT_EQ(json_status(stats).rfind("fault: watchdog: drive 1", 0), 0U) << stats;
  EXPECT_EQ(json_number(stats, "watchdog_faults"), 1.0);
  EXPECT_EQ(json_number(stats, "emcy_sent"), 1.0);
  EXPECT_EQ(json_number(stats, "missed_command_cycles"), 4.0);  // latches 4, 5, 6, 7
  EXPECT_NE(run.stderr_text().find("lockstep_guard_s"), std::string::npos);
}

TEST(Arm2PlantProcess, LockstepFirmwareGoneFaultsDrivesAndEnds) {
  PlantRun run(kArm2);
  run.start({"drive.watchdog_cycles=3", "plant.lockstep_guard_s=0.05"});
  std::vector<Cycle> seen;
  run.enable(seen);
  Cycle c;
  ASSERT_TRUE(run.ctrl().next_cycle(c, true));  // SYNC 3: both enabled
  run.ctrl().command(1, protocol::kCwCmdEnableOperation, 1.0);
  run.ctrl().command(2, protocol::kCwCmdEnableOperation, 0.5);
  // From SYNC 4 on the controller is silent, as if its process had died. Waits 4, 5, 6 see no
  // frame at all; the latches 5, 6, 7 miss; the watchdogs (3 cycles) fire at 7, and the plant
  // ends there.
  EXPECT_EQ(run.proc().wait(30.0), 1);
  const std::string stats = run.stats();
  EXPECT_EQ(json_status(stats).rfind("fault: no frame from the firmware for 3 cycles", 0), 0U)
      << stats;
  EXPECT_EQ(json_number(stats, "watchdog_faults"), 2.0);
  EXPECT_EQ(json_number(stats, "emcy_sent"), 2.0);
  const Csv csv = run.csv();
  ASSERT_EQ(csv.rows.size(), 8U);
  EXPECT_EQ(csv.at(4, "tau1_applied"), 1.0);  // the last command
  // a latch without a command keeps the state but applies no torque (DriveNode::latch())
  EXPECT_EQ(csv.at(6, "tau1_applied"), 0.0);
  EXPECT_EQ(csv.at(6, "state1"), 4.0);
  for (const char* col : {"tau1_applied", "tau2_applied"}) EXPECT_EQ(csv.at(7, col), 0.0);
  for (const char* col : {"state1", "state2"}) EXPECT_EQ(csv.at(7, col), 7.0);
  int emcy = 0;
  hal::CanFrame f;
  protocol::RejectCounters rj{};
  while (run.ctrl().bus().receive(f, 0) == hal::CanStatus::kOk) {
    const auto k = protocol::classify(f);
    co::Emcy e;
    if (k.kind == FrameKind::kEmcy && protocol::accepted(co::decode_emcy(f, k.node, e, rj))) {
      EXPECT_EQ(e.code(), co::EmcyCode::kCommandTimeout);
      EXPECT_EQ(e.detail, 3U);
      ++emcy;
    }
  }
  EXPECT_EQ(emcy, 2);
}

TEST(Arm2PlantProcess, RealtimeFollowsSyncAndFaultsWhenSyncStops) {
  PlantRun run(kArm2, "", false);  // real clock
  hal_linux::PosixClock clock;
  // 200 periods without SYNC is the fault: far beyond any scheduling hiccup of the test.
  run.start({"drive.watchdog_cycles=200"}, 1, "realtime");
  run.ctrl().nmt(co::NmtCommand::kStart);
  co::SyncCounter counter;
  std::vector<std::int64_t> before, after;
  const std::uint16_t seq[] = {protocol::kCwCmdShutdown, protocol::kCwCmdSwitchOn,
                               protocol::kCwCmdEnableOperation};
  constexpr int kSyncs = 20;
  for (int k = 0; k < kSyncs; ++k) {
    hal::CanFrame f;
    ASSERT_TRUE(co::encode_sync(co::Sync{counter.next()}, f).ok());
    before.push_back(clock.now_ns());
    ASSERT_EQ(run.ctrl().bus().send(f), hal::CanStatus::kOk);
    after.push_back(clock.now_ns());
    Cycle c;
    ASSERT_TRUE(run.ctrl().next_cycle(c, true, 10.0, true)) << run.stderr_text();
    const std::uint16_t cw = k < 3 ? seq[k] : protocol::kCwCmdEnableOperation;
    run.ctrl().command(1, cw, 0.0);
    run.ctrl().command(2, cw, 0.0);
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_EQ(run.proc().wait(30.0), 1);
  const std::string stats = run.stats();
  EXPECT_EQ(json_status(stats).rfind("fault: no SYNC from the firmware for 200 periods", 0), 0U)
      << stats;
  EXPECT_EQ(json_number(stats, "watchdog_faults"), 2.0);
  const Csv csv = run.csv();
  ASSERT_EQ(csv.rows.size(), static_cast<std::size_t>(kSyncs));
  for (int k = 0; k < kSyncs; ++k) {
    EXPECT_EQ(csv.at(k, "cycle"), k);
    // t_s is the SYNC's receive time stamp since the first one: within the send brackets
    const double lo = static_cast<double>(before[k] - after[0]) * 1e-9;
    const double hi = static_cast<double>(after[k] - before[0]) * 1e-9;
    EXPECT_GE(csv.at(k, "t_s"), lo - 1e-9) << k;
    EXPECT_LE(csv.at(k, "t_s"), hi + 1e-9) << k;
  }
  EXPECT_EQ(csv.at(kSyncs - 1, "state1"), 4.0);  // enabled until the SYNCs stopped
}

/// A closed loop on the measured state (so position noise reaches the mechanics); returns the
/// ground-truth CSV text.
std::string closed_loop_run(std::uint64_t seed, const std::string& bus_options, bool fd,
                            std::vector<std::int64_t>* sync_times = nullptr) {
  PlantRun run(kArm2, bus_options, fd);
  std::vector<std::string> sets{"drive.position_noise_rad=0.001"};
  if (fd) sets.push_back("drive.fd_feedback=1");
  run.start(sets, seed);
  std::vector<Cycle> seen;
  run.enable(seen);
  for (int k = 0; k < 150; ++k) {
    Cycle c;
    EXPECT_TRUE(run.ctrl().next_cycle(c, true)) << run.stderr_text();
    if (sync_times != nullptr) sync_times->push_back(c.sync_time_ns);
    // PD towards q = (-1.2, 0.3) plus a rough gravity term
    const double q1 = c.fb[0].position, q2 = c.fb[1].position;
    const double u1 = 30.0 * (-1.2 - q1) - 0.5 * c.fb2[0].velocity + 11.0 * std::cos(q1);
    const double u2 = 5.0 * (0.3 - q2) - 0.05 * c.fb2[1].velocity + 0.36 * std::cos(q1 + q2);
    run.ctrl().command(1, protocol::kCwCmdEnableOperation, u1);
    run.ctrl().command(2, protocol::kCwCmdEnableOperation, u2);
  }
  Cycle c;
  EXPECT_TRUE(run.ctrl().next_cycle(c, true));
  EXPECT_EQ(run.stop(), 0) << run.stderr_text();
  EXPECT_EQ(json_number(run.stats(), "missed_command_cycles"), 0.0) << run.stderr_text();
  return run.log_text();
}

TEST(Arm2PlantProcess, TimingModelOnVirtualClockIsDeterministic) {
  // Frames take bus time (1 Mbit/s arbitration, 5 Mbit/s FD data phase): the plant steps the
  // virtual time to each delivery. FD feedback keeps a cycle's traffic within the deadline.
  std::vector<std::int64_t> t1, t2;
  const std::string a = closed_loop_run(3, "clock=virtual,timing=1", true, &t1);
  const std::string b = closed_loop_run(3, "clock=virtual,timing=1", true, &t2);
  EXPECT_EQ(a, b);
  ASSERT_EQ(t1.size(), 150U);
  EXPECT_EQ(t1, t2);
  // SYNC k starts on a free bus at t_0 + (k + 3) T (3 enable cycles before): its deliveries are
  // exactly one period apart.
  for (std::size_t k = 1; k < t1.size(); ++k) EXPECT_EQ(t1[k] - t1[k - 1], 1'000'000) << k;
}

}  // namespace

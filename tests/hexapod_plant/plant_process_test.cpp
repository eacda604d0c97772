// The hexapod-plant process driven by the scripted controller of
// tests/plant_process/plant_harness.hpp (fork/exec, the user-space bus, the protocol codecs by
// hand, six nodes, FD feedback), then its ground-truth CSV and stats JSON. What every plant
// process does (boot-up and NMT, the clean stop, reproducibility with the seed, SIGTERM, the
// firmware's leaving, heartbeat pacing, bad parameters and wrong buses) is in
// tests/plant_process/test_plant_processes.cpp, for the hexapod as for the others.
//
// Covered here: lockstep rows = cycles; the platform held at home by the hand-computed static
// forces (and falling without them, ending with the stroke fault); CST latching and the force
// limit in the ground truth; Hall-sensor quantisation and noise of the fed-back lengths, the
// velocity field as their difference quotient; the seed 003 schedule on the timed bus;
// unreachable initial poses refused.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "../plant_process/plant_harness.hpp"

namespace {

using namespace plant_test;

constexpr double kPi = std::numbers::pi;
constexpr double kT = 0.0005;  // default period

const PlantKind kHexapod{"hexapod", HEXAPOD_PLANT_BIN, 6, "fd=1,clock=virtual", true, kT};

// Static force of every strut at home, by virtual work (see the mechanics test for the
// derivation): F = g [m_p + 6 (m_st 0.10 rho^2 / L^3 + m_sl (1 - 0.12 rho^2 / L^3))] / (6 z / L).
double home_force() {
  constexpr double kDeg = kPi / 180.0;
  const double dx = 0.12 * std::cos(-48 * kDeg) - 0.30 * std::cos(-12 * kDeg);
  const double dy = 0.12 * std::sin(-48 * kDeg) - 0.30 * std::sin(-12 * kDeg);
  const double rho2 = dx * dx + dy * dy, z = 0.45, L = std::sqrt(rho2 + z * z);
  const double L3 = L * L * L;
  return 9.81 * (4.0 + 6.0 * (1.5 * 0.10 * rho2 / L3 + 0.8 * (1.0 - 0.12 * rho2 / L3))) /
         (6.0 * z / L);
}

/// Runs `cycles` enabled cycles with force `f(k, axis)`; returns the cycles seen.
template <class F>
std::vector<Cycle> drive(PlantRun& run, int cycles, F f) {
  std::vector<Cycle> seen;
  for (int k = 0; k < cycles; ++k) {
    Cycle c;
    if (!run.ctrl().next_cycle(c, true)) {
      ADD_FAILURE() << "cycle " << k << ": " << run.stderr_text();
      break;
    }
    seen.push_back(c);
    for (std::uint8_t n = 1; n <= 6; ++n) {
      run.ctrl().command(n, protocol::kCwCmdEnableOperation, f(k, n - 1));
    }
  }
  return seen;
}

}  // namespace

TEST(HexapodPlantProcess, HeldAtHomeByTheStaticForces) {
  PlantRun run(kHexapod);
  run.start({});
  std::vector<Cycle> seen;
  run.enable(seen);
  const double F = home_force();  // 16.162 N
  // Commands are Q12.20 on the bus: F rounded to 2^-20 N.
  const double Fq = std::round(F * 1048576.0) / 1048576.0;
  const int kCycles = 400;  // 0.2 s
  const std::vector<Cycle> fbs = drive(run, kCycles, [&](int, int) { return F; });
  Cycle last;
  ASSERT_TRUE(run.ctrl().next_cycle(last, true));
  ASSERT_EQ(run.stop(), 0) << run.stderr_text();
  const Csv csv = run.csv();
  ASSERT_EQ(csv.rows.size(), 3U + kCycles + 1U);
  EXPECT_EQ(json_status(run.stats()), "ok");
  EXPECT_EQ(json_number(run.stats(), "cycles"), 3.0 + kCycles + 1.0);
  for (std::size_t k = 0; k < csv.rows.size(); ++k) {
    EXPECT_NEAR(csv.at(k, "t_s"), static_cast<double>(k) * kT, 1e-15);
    EXPECT_NEAR(csv.at(k, "x"), 0.0, 5e-6) << k;
    EXPECT_NEAR(csv.at(k, "y"), 0.0, 5e-6) << k;
    // Until the drives are enabled (rows 0..3, 2 ms) the platform sinks a little: the
    // smoothed dry friction does not hold it; then the static forces stop it.
    EXPECT_NEAR(csv.at(k, "z"), 0.45, 3e-5) << k;
  }
  const std::size_t end = csv.rows.size() - 1;
  EXPECT_LT(std::abs(csv.at(end, "vz")), 1e-6);
  EXPECT_LT(std::abs(csv.at(end, "z") - csv.at(end - 100, "z")), 1e-6);
  for (int j = 0; j < 6; ++j) {
    EXPECT_EQ(state_of(fbs.at(0), j),
              static_cast<std::uint8_t>(protocol::Cia402State::kOperationEnabled));
  }
  // Enabled at the latch of SYNC 3 with the enable command's 0 N, then F from row 4 on.
  EXPECT_EQ(csv.at(3, "F1_applied"), 0.0);
  EXPECT_EQ(csv.at(3, "state1"), 4.0);  // operation enabled
  double noise2 = 0.0;
  int n = 0;
  for (std::size_t k = 4; k < csv.rows.size(); ++k) {
    for (int j = 1; j <= 6; ++j) {
      const std::string s = std::to_string(j);
      EXPECT_NEAR(csv.at(k, "F" + s + "_applied"), Fq, 1e-9);  // printed with %.12g
      const double meas = csv.at(k, "q" + s + "_meas");
      // quantised to 1 um
      EXPECT_NEAR(meas * 1e6, std::round(meas * 1e6), 1e-6) << k;
      const double e = meas - csv.at(k, "q" + s);
      noise2 += e * e;
      ++n;
      // velocity field = difference quotient of the readings
      EXPECT_NEAR(csv.at(k, "qd" + s + "_meas"), (meas - csv.at(k - 1, "q" + s + "_meas")) / kT,
                  1e-6);
    }
  }
  // Gaussian noise of 5 um std plus uniform quantisation of 1 um (std 0.29 um): 5.008 um.
  const double std_meas = std::sqrt(noise2 / n);
  EXPECT_GT(std_meas, 4.6e-6);
  EXPECT_LT(std_meas, 5.4e-6);
  // What the controller received is the ground truth's reading (Q8.24: 6e-8 m resolution).
  const Cycle& c = fbs.at(100);
  const std::size_t row = 3 + 100;  // 3 enable cycles, then cycle k of drive() is row 3 + k
  for (int j = 0; j < 6; ++j) {
    EXPECT_NEAR(c.fb[j].position, csv.at(row, "q" + std::to_string(j + 1) + "_meas"), 1e-7);
  }
}

TEST(HexapodPlantProcess, ForceLimitAndFallWithoutForceEndsInStrokeFault) {
  PlantRun run(kHexapod);
  run.start({"drive.effort_limit=230"});
  std::vector<Cycle> seen;
  run.enable(seen);
  // One cycle at 1000 N on strut 1 (limited to 230 N), then no force at all: the platform
  // falls until a strut leaves its stroke (0.35 m), a fault that ends the run.
  (void)drive(run, 2, [](int k, int j) { return k == 0 && j == 0 ? 1000.0 : 0.0; });
  for (int k = 0; k < 4000; ++k) {
    Cycle c;
    if (!run.ctrl().next_cycle(c, true, 0.5)) break;
    for (std::uint8_t n = 1; n <= 6; ++n) {
      run.ctrl().command(n, protocol::kCwCmdEnableOperation, 0.0);
    }
  }
  EXPECT_EQ(run.proc().wait(30.0), 1) << run.stderr_text();
  const std::string st = run.stats();
  EXPECT_NE(json_status(st).find("outside its stroke"), std::string::npos) << st;
  EXPECT_EQ(json_number(st, "peak_force_N"), 230.0);
  const Csv csv = run.csv();
  EXPECT_EQ(csv.at(4, "F1_applied"), 230.0);
  EXPECT_EQ(csv.at(4, "F2_applied"), 0.0);
  // It fell: the last row (the run ends with the fault) has the platform far below home, one
  // strut just below 0.35 m and every drive in fault (7).
  const std::size_t last = csv.rows.size() - 1;
  EXPECT_LT(csv.at(last, "z"), 0.40);
  EXPECT_GT(last, 100U);
  EXPECT_LT(last, 2000U);
  double shortest = 1.0;
  for (int j = 1; j <= 6; ++j) {
    shortest = std::min(shortest, csv.at(last, "q" + std::to_string(j)));
    EXPECT_EQ(csv.at(last, "state" + std::to_string(j)), 7.0);
  }
  EXPECT_LT(shortest, 0.35);
  EXPECT_GT(shortest, 0.34);
}

TEST(HexapodPlantProcess, ScheduleFitsTheCycleOnTheTimedBus) {
  // The seed 003 schedule (README): one CAN FD bus, 1 Mbit/s nominal, 16 Mbit/s data, SYNC +
  // six FeedbackFd + one PackedCommand per 0.5 ms, with the user-space bus's timing model on a
  // virtual clock. Worst-case frame times of tools/bus-schedule at these rates: SYNC 65 us,
  // FeedbackFd 47.938 us, PackedCommand 75.438 us: the command is on the bus by
  // 65 + 6 x 47.938 + 75.438 = 428.1 us after SYNC (plus at most one heartbeat's 65 us of
  // blocking), inside the 0.5 ms cycle: no command may be missed or late.
  PlantRun run(kHexapod, "fd=1,timing=1,bitrate=1000000,dbitrate=16000000,clock=virtual", true);
  run.start({"plant.command_deadline_s=0.00048"});
  run.ctrl().nmt(co::NmtCommand::kStart);
  const std::uint16_t seq[] = {protocol::kCwCmdShutdown, protocol::kCwCmdSwitchOn,
                               protocol::kCwCmdEnableOperation};
  const double zero[6] = {0, 0, 0, 0, 0, 0};
  const double F = home_force();
  const double hold[6] = {F, F, F, F, F, F};
  std::vector<std::int64_t> syncs;
  std::int64_t worst_fb = 0;
  constexpr int kCycles = 600;  // 0.3 s, three heartbeat rounds
  for (int k = 0; k < kCycles; ++k) {
    Cycle c;
    ASSERT_TRUE(run.ctrl().next_cycle(c, true)) << k << run.stderr_text();
    syncs.push_back(c.sync_time_ns);
    worst_fb = std::max(worst_fb, run.ctrl().last_feedback_ns() - c.sync_time_ns);
    run.ctrl().packed(k < 3 ? seq[k] : protocol::kCwCmdEnableOperation, k < 3 ? zero : hold);
  }
  Cycle c;
  ASSERT_TRUE(run.ctrl().next_cycle(c, true));
  ASSERT_EQ(run.stop(), 0) << run.stderr_text();
  const std::string st = run.stats();
  EXPECT_EQ(json_status(st), "ok") << st;
  EXPECT_EQ(json_number(st, "missed_command_cycles"), 0.0);
  EXPECT_EQ(run.stderr_text().find("after the virtual deadline"), std::string::npos)
      << run.stderr_text();
  EXPECT_NE(run.stderr_text().find("0 with a missed command (0 late"), std::string::npos);
  // SYNC every 500 us of bus time, never blocked: the plant paces the drives' heartbeats to one
  // per cycle, sent after the command (428 + 65 = 493 us < 500 us).
  for (std::size_t k = 1; k < syncs.size(); ++k) {
    EXPECT_EQ(syncs[k], syncs[0] + static_cast<std::int64_t>(k) * 500'000) << k;
  }
  // The last feedback frame ends 65 + 6 x 47.938 = 352.6 us after the start of SYNC; time stamps
  // are the ends of the frames, so 6 x 47.938 = 287.6 us after the SYNC's, in every cycle.
  EXPECT_GE(worst_fb, 287'000);
  EXPECT_LE(worst_fb, 287'700);
  // The platform was held (the commands arrived every cycle).
  const Csv csv = run.csv();
  EXPECT_NEAR(csv.at(csv.rows.size() - 1, "z"), 0.45, 3e-5);
}

// The rest of the parameter checks: test_plant_processes.cpp.
TEST(HexapodPlantProcess, UnreachableInitialPoseRefused) {
  std::string out, err;
  // A pose the struts cannot reach (all of them shorter than 0.35 m), refused before the bus.
  EXPECT_EQ(run_plant(kHexapod.binary,
                      {"--check-params", "--set", "plant.z_home=0.3", "--set", "plant.r_p=0.28"},
                      &out, &err),
            2);
  EXPECT_NE(err.find("outside the stroke"), std::string::npos) << err;
  EXPECT_EQ(run_plant(kHexapod.binary, {"--check-params", "--set", "plant.dz0=-0.05"}, &out, &err),
            0)
      << err;
}

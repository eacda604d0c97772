// What every plant process does (plant_sim/process: arm2-plant, lwr-plant, hexapod-plant), one
// test per behaviour parametrised over the three, against the scripted controller of
// plant_harness.hpp.
//
// Covered: boot-up of every node, NMT reset communication, lockstep rows = cycles, the clean stop
// by NMT, the progress lines; the same seed gives the same ground truth and another seed another
// one (position noise, the hand); SIGTERM; the end when the firmware leaves the bus (ok with the
// drives disabled, a fault with one enabled), also where its last NMT stop is lost on the timed
// bus; heartbeat pacing (one heartbeat per cycle after the commands; all at once without it);
// bad parameters and wrong buses refused before the bus is opened.
#include <gtest/gtest.h>

#include <cmath>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include "plant_harness.hpp"

namespace {

using namespace plant_test;

/// A closed loop on the measured state (so that position noise reaches the mechanics): the
/// effort of `axis` in enabled cycle k.
using EffortLaw = double (*)(const Cycle& c, int k, int axis);

// PD towards q = (-1.2, 0.3) plus a rough gravity term.
double arm2_law(const Cycle& c, int, int axis) {
  const double q1 = c.fb[0].position, q2 = c.fb[1].position;
  if (axis == 0) return 30.0 * (-1.2 - q1) - 0.5 * c.fb2[0].velocity + 11.0 * std::cos(q1);
  return 5.0 * (0.3 - q2) - 0.05 * c.fb2[1].velocity + 0.36 * std::cos(q1 + q2);
}
// Joint damping on the measured velocity (the arm sags under gravity, the hand pulls).
double lwr_law(const Cycle& c, int, int axis) { return -5.0 * c.fb2[axis].velocity; }
// Near the static forces at home (16.162 N per strut), slowly rising.
double hexapod_law(const Cycle&, int k, int axis) { return 16.0 + 0.1 * axis + 0.01 * k; }

struct Kind {
  PlantKind plant;
  EffortLaw law;
  std::vector<std::string> seed_sets;   ///< for the seed test (noise on)
  std::string out_of_range;             ///< a --set with a value out of range
  std::string out_of_range_key;         ///< its key (named in the message)
  std::vector<std::string> valid_sets;  ///< --check-params accepts them silently
  std::vector<std::string> listed;      ///< texts --list-params prints
  bool paced_by_default;                ///< heartbeat pacing without drive.heartbeat_pacing
};

const Kind kKinds[] = {
    {{"arm2", ARM2_PLANT_BIN, 2, "clock=virtual", false, 0.001},
     arm2_law,
     {"drive.position_noise_rad=0.001"},
     "drive.encoder_bits=40",
     "drive.encoder_bits",
     {"plant.m2=0.5", "drive.effort_limit=5"},
     {"drive.torque_time_constant_s", "range [8, 30] integer", "drive.heartbeat_pacing"},
     false},
    {{"lwr", LWR_PLANT_BIN, 7, "fd=1,clock=virtual", true, 0.001},
     lwr_law,
     {"drive.position_noise_rad=0.001"},
     "human.max_force=5000",
     "human.max_force",
     {"human.push_start_s=2", "drive.effort_limit_wrist=20"},
     {"human.push_start_s", "ft.noise_force", "drive.heartbeat_pacing"},
     false},
    {{"hexapod", HEXAPOD_PLANT_BIN, 6, "fd=1,clock=virtual", true, 0.0005},
     hexapod_law,
     {},
     "drive.position_noise_m=1",
     "drive.position_noise_m",
     {"plant.m_p=5", "drive.effort_limit=250"},
     {"plant.f2_6", "drive.position_resolution_m"},
     true},
};

void PrintTo(const Kind& k, std::ostream* os) { *os << k.plant.name; }

class PlantProcesses : public ::testing::TestWithParam<Kind> {
 protected:
  const Kind& kind() const { return GetParam(); }
  const PlantKind& plant() const { return GetParam().plant; }
  int axes() const { return plant().axes; }
};

/// Enable, `cycles` cycles of the kind's law, NMT stop; returns the ground-truth text.
std::string closed_loop_run(const Kind& kind, std::uint64_t seed, int cycles) {
  PlantRun run(kind.plant);
  run.start(kind.seed_sets, seed);
  std::vector<Cycle> seen;
  run.enable(seen);
  for (int k = 0; k < cycles; ++k) {
    Cycle c;
    EXPECT_TRUE(run.ctrl().next_cycle(c, true)) << run.stderr_text();
    for (int j = 0; j < kind.plant.axes; ++j) {
      run.ctrl().command(static_cast<std::uint8_t>(j + 1), protocol::kCwCmdEnableOperation,
                         kind.law(c, k, j));
    }
  }
  Cycle c;
  EXPECT_TRUE(run.ctrl().next_cycle(c, true));
  EXPECT_EQ(run.stop(), 0) << run.stderr_text();
  EXPECT_EQ(json_number(run.stats(), "missed_command_cycles"), 0.0) << run.stderr_text();
  return run.log_text();
}

TEST_P(PlantProcesses, BootUpNmtAndCleanStop) {
  PlantRun run(plant());
  run.start({});
  // Pre-operational: boot-up again on reset communication, and no SYNC before NMT start.
  run.ctrl().nmt(co::NmtCommand::kResetCommunication);
  ASSERT_TRUE(run.ctrl().wait_bootups(10.0));
  EXPECT_EQ(run.ctrl().early_syncs(), 0);
  run.ctrl().nmt(co::NmtCommand::kStart);
  Cycle c;
  for (int k = 0; k < 5; ++k) {
    ASSERT_TRUE(run.ctrl().next_cycle(c, true)) << run.stderr_text();
    EXPECT_EQ(c.index, static_cast<std::uint64_t>(k));
    // after power on the drives wait in Switch on disabled
    for (int j = 0; j < axes(); ++j) {
      EXPECT_EQ(state_of(c, j),
                static_cast<std::uint8_t>(protocol::Cia402State::kSwitchOnDisabled));
    }
    run.ctrl().command_all(protocol::kCwCmdDisableVoltage, 0.0);
  }
  ASSERT_TRUE(run.ctrl().next_cycle(c, true));
  EXPECT_EQ(run.stop(), 0) << run.stderr_text();
  const std::string stats = run.stats();
  EXPECT_EQ(json_status(stats), "ok") << stats;
  EXPECT_EQ(json_number(stats, "cycles"), 6.0);  // SYNCs 0..5
  EXPECT_EQ(json_number(stats, "missed_command_cycles"), 0.0);
  EXPECT_EQ(json_number(stats, "watchdog_faults"), 0.0);
  const Csv csv = run.csv();
  ASSERT_EQ(csv.rows.size(), 6U);
  for (std::size_t k = 0; k < csv.rows.size(); ++k) {
    EXPECT_EQ(csv.at(k, "cycle"), static_cast<double>(k));
    EXPECT_NEAR(csv.at(k, "t_s"), static_cast<double>(k) * plant().period_s, 1e-15);
  }
  EXPECT_NE(run.stderr_text().find("every drive stopped by NMT after 6 cycles"), std::string::npos)
      << run.stderr_text();
  // progress lines only, the last one at the end
  const std::string out = run.stdout_text();
  EXPECT_EQ(out.rfind("progress 0.000 10.000\n", 0), 0U) << out;
  std::istringstream lines(out);
  std::string line;
  while (std::getline(lines, line)) EXPECT_EQ(line.rfind("progress ", 0), 0U) << line;
}

TEST_P(PlantProcesses, SameSeedSameGroundTruthOtherSeedDiffers) {
  const std::string a = closed_loop_run(kind(), 7, 150);
  const std::string b = closed_loop_run(kind(), 7, 150);
  const std::string c = closed_loop_run(kind(), 8, 150);
  ASSERT_GT(a.size(), 1000U);
  EXPECT_EQ(a, b) << "same seed, different ground truth";
  EXPECT_NE(a, c) << "the seed does not reach the ground truth";
}

TEST_P(PlantProcesses, SigtermEndsCleanlyWithStatsAndLog) {
  PlantRun run(plant());
  run.start({});
  run.ctrl().nmt(co::NmtCommand::kStart);
  for (int k = 0; k < 4; ++k) {
    Cycle c;
    ASSERT_TRUE(run.ctrl().next_cycle(c, true));
    run.ctrl().command_all(0, 0.0);
  }
  Cycle c;
  ASSERT_TRUE(run.ctrl().next_cycle(c, true));
  run.proc().signal(SIGTERM);  // while the plant waits for the commands of cycle 4
  EXPECT_EQ(run.proc().wait(30.0), 1);
  const std::string stats = run.stats();
  EXPECT_EQ(json_status(stats), "fault: stopped by signal") << stats;
  EXPECT_EQ(json_number(stats, "cycles"), 5.0);
  EXPECT_EQ(run.csv().rows.size(), 5U);
}

// The firmware's process ends without NMT stop (it left the bus): with every drive disabled the
// plant ends there, status ok, instead of waiting drive.watchdog_cycles guards (here 10 x 30 s,
// far beyond the wait below).
TEST_P(PlantProcesses, FirmwareLeavingWithDrivesDisabledEndsTheRun) {
  PlantRun run(plant());
  run.start({"plant.lockstep_guard_s=30"});
  run.ctrl().nmt(co::NmtCommand::kStart);
  for (int k = 0; k < 3; ++k) {
    Cycle c;
    ASSERT_TRUE(run.ctrl().next_cycle(c, true)) << run.stderr_text();
    run.ctrl().command_all(protocol::kCwCmdDisableVoltage, 0.0);
  }
  Cycle c;
  ASSERT_TRUE(run.ctrl().next_cycle(c, true));
  run.ctrl().leave();  // in place of the commands of cycle 3
  EXPECT_EQ(run.proc().wait(25.0), 0) << run.stderr_text();
  const std::string stats = run.stats();
  EXPECT_EQ(json_status(stats), "ok") << stats;
  EXPECT_EQ(json_number(stats, "cycles"), 4.0);
  EXPECT_EQ(json_number(stats, "watchdog_faults"), 0.0);
  EXPECT_EQ(run.csv().rows.size(), 4U);
  EXPECT_NE(run.stderr_text().find("the firmware left the bus after cycle 3 with every drive "
                                   "disabled"),
            std::string::npos)
      << run.stderr_text();
}

TEST_P(PlantProcesses, FirmwareLeavingWithDrivesEnabledIsAFault) {
  PlantRun run(plant());
  run.start({"plant.lockstep_guard_s=30"});
  std::vector<Cycle> seen;
  run.enable(seen);
  Cycle c;
  ASSERT_TRUE(run.ctrl().next_cycle(c, true)) << run.stderr_text();
  for (int j = 0; j < axes(); ++j) {
    EXPECT_EQ(state_of(c, j), static_cast<std::uint8_t>(protocol::Cia402State::kOperationEnabled));
  }
  run.ctrl().leave();
  EXPECT_EQ(run.proc().wait(25.0), 1) << run.stderr_text();
  const std::string stats = run.stats();
  EXPECT_EQ(json_status(stats),
            "fault: the firmware left the bus (cycle 3) with drives still enabled")
      << stats;
  EXPECT_EQ(run.csv().rows.size(), 4U);
}

// The known case: on the bus with the timing model the firmware's last NMT stop is still on its
// way (it takes bus time) when the firmware leaves, and the bus discards it. Whichever of the two
// happens (the stop delivered, or lost with the firmware), the run ends at once with status ok.
// The cycle's traffic must fit in the period: one packed command on CAN FD (seven or six
// classical commands take 0.9 or 0.8 ms at 1 Mbit/s), the heartbeats paced.
TEST_P(PlantProcesses, LostNmtStopOnTheTimedBusEndsCleanly) {
  PlantRun run(plant(), std::string(plant().bus_options) + ",timing=1,dbitrate=16000000",
               plant().fd_feedback);
  std::vector<std::string> sets{"plant.lockstep_guard_s=30"};
  if (!kind().paced_by_default) sets.emplace_back("drive.heartbeat_pacing=1");
  run.start(sets);
  run.ctrl().nmt(co::NmtCommand::kStart);
  const double zero[kMaxAxes] = {};
  for (int k = 0; k < 3; ++k) {
    Cycle c;
    ASSERT_TRUE(run.ctrl().next_cycle(c, true)) << run.stderr_text();
    if (plant().fd_feedback) {
      run.ctrl().packed(protocol::kCwCmdDisableVoltage, zero);
    } else {
      run.ctrl().command_all(protocol::kCwCmdDisableVoltage, 0.0);
    }
  }
  Cycle c;
  ASSERT_TRUE(run.ctrl().next_cycle(c, true));
  run.ctrl().nmt(co::NmtCommand::kStop);
  run.ctrl().leave();
  EXPECT_EQ(run.proc().wait(25.0), 0) << run.stderr_text();
  EXPECT_EQ(json_status(run.stats()), "ok") << run.stats();
  EXPECT_EQ(run.csv().rows.size(), 4U);
}

// Heartbeats (every 100 ms, all drives due in the same cycle): with pacing one per cycle after
// the commands once cycling, every drive's in turn; without it all in one cycle.
TEST_P(PlantProcesses, HeartbeatPacing) {
  for (const bool pacing : {false, true}) {
    if (!pacing && kind().paced_by_default) continue;  // the hexapod always paces
    PlantRun run(plant());
    std::vector<std::string> sets;
    if (pacing && !kind().paced_by_default) sets.emplace_back("drive.heartbeat_pacing=1");
    run.start(sets);
    run.ctrl().nmt(co::NmtCommand::kStart);
    // 0.25 s of cycling: the heartbeat rounds at 0.1 and 0.2 s.
    const int cycles = static_cast<int>(std::lround(0.25 / plant().period_s));
    int most = 0, total = 0, rounds_cycles = 0;
    for (int k = 0; k < cycles; ++k) {
      Cycle c;
      ASSERT_TRUE(run.ctrl().next_cycle(c, true)) << k << run.stderr_text();
      most = std::max(most, c.heartbeats);
      total += c.heartbeats;
      if (c.heartbeats > 0) ++rounds_cycles;
      run.ctrl().command_all(protocol::kCwCmdDisableVoltage, 0.0);
    }
    Cycle c;
    ASSERT_TRUE(run.ctrl().next_cycle(c, true));
    ASSERT_EQ(run.stop(), 0) << run.stderr_text();
    // Rounds at 0.1 and 0.2 s of the plant's time: every drive's heartbeat in each.
    EXPECT_EQ(total, 2 * axes()) << (pacing ? "paced" : "not paced");
    if (pacing) {
      EXPECT_EQ(most, 1);
      EXPECT_EQ(rounds_cycles, 2 * axes());
    } else {
      EXPECT_EQ(most, axes());
      EXPECT_EQ(rounds_cycles, 2);
    }
  }
}

TEST_P(PlantProcesses, BadParametersRefusedBeforeTheBusIsOpened) {
  const std::string bin = plant().binary;
  // A controller already on the bus would see the plant's boot-up if the plant got that far.
  PlantRun run(plant());
  ASSERT_TRUE(run.ctrl().ok());
  std::string out, err;
  EXPECT_EQ(run_plant(bin, {"--bus", run.uri(), "--set", "no.such.key=1"}, &out, &err), 2);
  EXPECT_NE(err.find("no.such.key"), std::string::npos) << err;
  EXPECT_EQ(run_plant(bin, {"--bus", run.uri(), "--set", kind().out_of_range}, &out, &err), 2);
  EXPECT_NE(err.find(kind().out_of_range_key), std::string::npos) << err;
  EXPECT_EQ(
      run_plant(bin,
                {"--bus", run.uri(), "--set", "plant.period_s=0.0005", "--set", "plant.dt=0.001"},
                &out, &err),
      2);
  EXPECT_NE(err.find("plant.dt"), std::string::npos) << err;
  EXPECT_EQ(run.ctrl().count_frames(0.1), 0) << "the plant got onto the bus";
  // --check-params: silent success, the same refusal otherwise
  EXPECT_EQ(run_plant(bin, {"--check-params"}, &out, &err), 0) << err;
  std::vector<std::string> args{"--check-params"};
  for (const auto& s : kind().valid_sets) {
    args.push_back("--set");
    args.push_back(s);
  }
  EXPECT_EQ(run_plant(bin, args, &out, &err), 0) << err;
  EXPECT_EQ(out, "");
  EXPECT_EQ(err, "");
  // the deadline follows a changed period unless it is given (0.8 T), and must fit in it
  EXPECT_EQ(run_plant(bin, {"--check-params", "--set", "plant.period_s=0.0005"}, &out, &err), 0)
      << err;
  EXPECT_EQ(run_plant(bin,
                      {"--check-params", "--set", "plant.period_s=0.0005", "--set",
                       "plant.command_deadline_s=0.0006"},
                      &out, &err),
            2);
  EXPECT_NE(err.find("plant.command_deadline_s"), std::string::npos) << err;
  EXPECT_EQ(run_plant(bin, {"--check-params", "--set", "task.q1_center=1"}, &out, &err), 2);
  EXPECT_NE(err.find("task.q1_center"), std::string::npos) << err;
  // bad options, named
  EXPECT_EQ(run_plant(bin, {"--mode", "sometimes"}, &out, &err), 2);
  EXPECT_NE(err.find("--mode takes lockstep or realtime"), std::string::npos) << err;
  EXPECT_EQ(run_plant(bin, {"--seed", "-1"}, &out, &err), 2);
  EXPECT_NE(err.find("--seed"), std::string::npos) << err;
  // the parameter table names every key with its range
  EXPECT_EQ(run_plant(bin, {"--list-params"}, &out, &err), 0);
  for (const auto& text : kind().listed) EXPECT_NE(out.find(text), std::string::npos) << text;
}

TEST_P(PlantProcesses, LockstepRefusesARealClockBus) {
  const std::string bin = plant().binary;
  std::string out, err;
  EXPECT_EQ(run_plant(bin,
                      {"--bus", "sim:pp-real-" + std::to_string(::getpid()) + ",fd=1", "--mode",
                       "lockstep"},
                      &out, &err),
            2);
  EXPECT_NE(err.find("virtual"), std::string::npos) << err;
  EXPECT_EQ(run_plant(bin,
                      {"--bus", "sim:pp-virt-" + std::to_string(::getpid()) + ",fd=1,clock=virtual",
                       "--mode", "realtime"},
                      &out, &err),
            2);
  EXPECT_NE(err.find("real clock"), std::string::npos) << err;
}

INSTANTIATE_TEST_SUITE_P(All, PlantProcesses, ::testing::ValuesIn(kKinds),
                         [](const ::testing::TestParamInfo<Kind>& i) {
                           return std::string(i.param.plant.name);
                         });

}  // namespace

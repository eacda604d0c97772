// The command line every plant process shares:
//
//   NAME [--bus URI] [--mode lockstep|realtime] [--duration S] [--seed N] [--log FILE]
//        [--stats FILE] [--progress] [--set KEY=VALUE]... [--list-params] [--check-params]
//        [--log-level LEVEL]
//
// Everything given is checked before anything starts: an unknown option, an unknown --set key,
// a value out of range or parameters that contradict each other (plant.dt > plant.period_s,
// plant.command_deadline_s > plant.period_s; a deadline not given is 0.8 plant.period_s, so
// setting only the period keeps it consistent; and the robot's own checks) make the process exit
// with status 2 naming the problem, before the bus is opened. --check-params stops after these
// checks (no output, status 0 when everything is valid). --list-params prints the parameter
// table.
//
// Bus: lockstep needs a bus whose clock the plant drives: sim:NAME,clock=virtual (with or
// without timing=1), or SocketCAN (lockstep on the wall clock: the ground truth is reproducible,
// the frame time stamps are not). A lockstep run on a sim bus with the real clock is refused
// (status 2), and so is a real-time run on a virtual-clock bus (nobody would advance its time).
//
// Files: --log FILE the ground truth (CSV, one row per control cycle; the columns are the
// robot's), --stats FILE a flat JSON object at exit: status ("ok" or "fault: <reason>"),
// cycles, watchdog_faults, emcy_sent, commands_rejected, missed_command_cycles, then the robot's
// keys. --progress: "progress <t_s> <duration_s>" on stdout about 20 times a second of wall time
// and once at the end; the first line (t_s = 0) is printed once the plant is on the bus and has
// sent its boot-up messages, so a runner can start the firmware after it. Nothing else goes to
// stdout; the log goes to stderr.
//
// Exit status: 0 the run ended normally; 1 a fault (the reason is in the stats and on stderr);
// 2 bad command line or parameters; 3 the bus could not be opened.
//
// Use in main(): parse(), fill() the robot's Config from the values (value()), the robot's own
// checks (error()), `if (check_only()) return 0;`, then run().
#pragma once

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "hal/log.hpp"
#include "hal/platform.hpp"
#include "hal_linux/bus_factory.hpp"
#include "hal_linux/params.hpp"
#include "plant_process/cycle_loop.hpp"

namespace plant_process {

/// The rows of the keys every plant has (CommandLine::fill() reads them), with the process's
/// defaults; the tables place them where they list them.
namespace params {
constexpr hal::ParamSpec dt(double default_s) {
  return {"plant.dt",
          "s",
          default_s,
          1e-6,
          1e-3,
          false,
          "largest integration step (RK4; the period is split into equal steps)"};
}
constexpr hal::ParamSpec period(double default_s) {
  return {"plant.period_s", "s", default_s, 1e-4, 0.1, false, "control period T (SYNC period)"};
}
constexpr hal::ParamSpec command_deadline(double default_s) {
  return {"plant.command_deadline_s",
          "s",
          default_s,
          0.0,
          0.1,
          false,
          "lockstep, timing model on: commands on the bus later than this after SYNC are late "
          "(default 0.8 T)"};
}
constexpr hal::ParamSpec lockstep_guard() {
  return {"plant.lockstep_guard_s",
          "s",
          2.0,
          0.001,
          3600.0,
          false,
          "lockstep: wall-clock wait for the commands of a cycle before it counts as missed"};
}
constexpr hal::ParamSpec boot_guard() {
  return {"plant.boot_guard_s",
          "s",
          10.0,
          0.01,
          3600.0,
          false,
          "wall-clock wait for NMT start (and in real time for the first SYNC after it)"};
}
constexpr hal::ParamSpec watchdog_cycles() {
  return {"drive.watchdog_cycles",
          "count",
          10,
          1,
          100000,
          true,
          "cycles without a valid command before an enabled drive faults"};
}
constexpr hal::ParamSpec quick_stop_cycles() {
  return {"drive.quick_stop_cycles", "count", 10, 0, 100000, true, "quick stop ramp length"};
}
constexpr hal::ParamSpec fd_feedback(bool on) {
  return {"drive.fd_feedback",
          "bool",
          on ? 1.0 : 0.0,
          0,
          1,
          true,
          "1: one CAN FD feedback frame per drive (0x380+n) instead of two classical ones"};
}
/// LoopConfig::heartbeat_pacing as a key (CommandLine::fill() reads it where the table has it).
constexpr hal::ParamSpec heartbeat_pacing() {
  return {"drive.heartbeat_pacing",
          "bool",
          0,
          0,
          1,
          true,
          "1: once cycling, the drives' heartbeats one per cycle after the commands (not all at "
          "once)"};
}
}  // namespace params

/// The process: its name (message prefix, log name) and parameter table.
struct ProcessSpec {
  const char* name;                        ///< "arm2-plant"
  std::span<const hal::ParamSpec> params;  ///< the --set keys with defaults and ranges
  const char* seed_help;                   ///< --help's text for --seed
};

class CommandLine {
 public:
  explicit CommandLine(ProcessSpec spec) : spec_(spec) {}

  /// Parses argv and the --set values, checks plant.dt and plant.command_deadline_s against
  /// plant.period_s (keys every plant has). Returns -1 when the process goes on, else its exit
  /// status (0 after --help or --list-params, 2 on an error, which is printed).
  int parse(int argc, char** argv);

  /// The value of `key` (a key of the table).
  [[nodiscard]] double value(const char* key) const;
  /// plant.command_deadline_s as given, or 0.8 plant.period_s when not given.
  [[nodiscard]] double command_deadline_s() const { return deadline_; }
  [[nodiscard]] bool check_only() const { return check_; }
  [[nodiscard]] bool lockstep() const { return mode_ == "lockstep"; }

  /// The command line and the shared keys into `c` (plant.dt, plant.period_s,
  /// plant.command_deadline_s, plant.lockstep_guard_s, plant.boot_guard_s,
  /// drive.watchdog_cycles, drive.quick_stop_cycles, drive.fd_feedback and, where the table has
  /// it, drive.heartbeat_pacing).
  void fill(LoopConfig& c) const;

  /// "NAME: <message>" on stderr; returns 2 (for `return cli.error(...)`).
  int error(const char* fmt, ...) const __attribute__((format(printf, 2, 3)));

  /// What run() hands to the process body.
  struct Session {
    hal_linux::BusSelection& bus;
    hal::LogSink& log;
    std::FILE* ground_truth;  ///< null without --log
    const std::atomic<bool>& stop;
  };

  /// Checks the bus URI against the mode, opens the files and the bus (and checks what `auto`
  /// opened), installs SIGINT/SIGTERM, runs `body`, closes the ground truth and writes the stats
  /// (the common keys of `stats`, then `extra_json()`: ", \"key\": value" pairs). Returns the
  /// body's exit status, or 2/3 when nothing could start.
  int run(const std::function<int(Session&)>& body, const Stats& stats,
          const std::function<std::string()>& extra_json) const;

 private:
  void usage(std::FILE* out) const;

  ProcessSpec spec_;
  std::string bus_uri_ = "auto";
  std::string mode_ = "lockstep";
  std::string log_path_;
  std::string stats_path_;
  std::vector<std::string> sets_;
  double duration_ = 5.0;
  std::uint64_t seed_ = 0;
  bool progress_ = false;
  bool check_ = false;
  hal::LogLevel level_ = hal::LogLevel::kInfo;
  hal_linux::ParamValues pv_;
  double deadline_ = 0.0;
};

/// JSON string literal of `s` (quotes, backslashes and control characters escaped).
[[nodiscard]] std::string json_string(const std::string& s);

}  // namespace plant_process

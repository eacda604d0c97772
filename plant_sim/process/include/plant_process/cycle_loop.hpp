// The cycle of a plant process, shared by arm2-plant, lwr-plant and hexapod-plant: the drives
// (plant::DriveNode) on one bus, in lockstep (the plant is the time master and SYNC producer) or
// in real time (the firmware is the SYNC producer), with the robot's mechanics and sensors behind
// the small interface Robot below (one object per process; its hooks run once per cycle or once
// per integration step and must not allocate).
//
// Cycle k (both modes), at time t_k:
//   1. the mechanics have been integrated up to t_k with the efforts latched at t_k-1;
//   2. latch(): the command accepted since the previous latch becomes the effort setpoint for
//      [t_k, t_k+1) (saturated to the drive's effort limit), watchdog, state machine;
//   3. sample: the robot's position sensors (Robot::read_positions: noise, quantisation),
//      velocity = difference quotient of the readings over the interval since the previous
//      sample (0 for the first), the drive's actual effort (Robot::actual_effort); the robot's
//      other sensors and one ground-truth row (Robot::sampled: true state at t_k, setpoints
//      latched at t_k, CiA 402 states after the latch);
//   4. SYNC (lockstep only), the robot's own sensor frames (Robot::publish) and the drives'
//      feedback (statusword after the latch, sampled position and velocity, actual effort);
//   5. lockstep: wait for the commands (see below); then integrate [t_k, t_k+1).
//      real time: wait for the next SYNC; integrate from the previous SYNC's receive time to
//      this one's (measured), then continue at 2. With LoopConfig::integrate_ahead the nominal
//      period is integrated right after the feedback of SYNC k instead (its effort is latched
//      then) and at SYNC k+1 only what the measured interval has beyond it (a SYNC that came
//      early leaves the plant ahead: carried over and taken off the next period): the
//      feedback then leaves without the integration's compute time.
//
// Lockstep waiting (plant.command_deadline_s, plant.lockstep_guard_s):
//   The wait ends as soon as every axis in NMT Operational has a valid command. On a sim bus
//   with the timing model on and clock=virtual, frames take bus time: while frames are on their
//   way the plant steps the bus's virtual time to next_delivery_ns() - to delivery instants
//   only, and never past t_k+1; while nothing is on the bus (the firmware is computing, which
//   takes no virtual time) it waits in wall time. If the next delivery lies beyond t_k+1 the
//   wait ends: whatever the firmware still sends queues behind that frame and cannot arrive
//   before SYNC k+1 either. The virtual deadline t_k + command_deadline_s classifies: commands
//   on the bus only after it are late (counted, logged); arriving before t_k+1 they are still
//   latched at SYNC k+1, as a CST drive latches whatever it has at SYNC, later ones count for
//   the next cycle. (Ending the wait at the deadline itself would make the run depend on
//   scheduling: a command the firmware queues just then would start either before or after
//   the step to t_k+1.) With the timing model off frames arrive at once, so only the
//   wall-clock guard applies: after lockstep_guard_s the cycle goes on without the missing
//   commands (a missed command for the watchdog), and the plant logs it.
//   The plant's own heartbeats are queued after the wait, for the same reason; with
//   LoopConfig::heartbeat_pacing they are held once cycling and released one per cycle, after
//   the cycle's commands (HeartbeatPacer in cycle_loop.cpp): the drives' heartbeats all fall
//   due in the same cycle, and sent together they may not fit in the slack of a cycle.
//   Reproducibility needs the firmware to send everything of a cycle before its last command
//   (in particular NMT stop: before, or in place of, the commands), and, with the timing model,
//   a cycle's traffic that fits in the period.
//
// Time base: lockstep t_k = t_0 + k T on the bus's virtual clock (t_0: the first multiple of T
// at or after the virtual time when NMT start arrived, 0 with the timing model off); the
// ground truth's t_s = k T. On SocketCAN (no virtual clock) lockstep still works, cycle by
// cycle as fast as the firmware answers, but the frame time stamps (and so a bus log) are wall
// clock: the ground truth is reproducible, the bus log is not. Real time: t_k is the receive time
// stamp of SYNC k (CLOCK_MONOTONIC), t_s = t_k - t_0 measured.
//
// End of the run:
//   - every node Stopped by NMT (after NMT start was seen): status ok;
//   - t_k - t_0 reached --duration + 2 s (virtual time in lockstep, wall time in real time):
//     status ok;
//   - lockstep on the user-space bus, with LoopConfig::end_on_departure: a node left the bus while
//     the plant waits for commands and nothing it queued is left to deliver (the firmware's
//     process ended without stopping every node by NMT): with every drive disabled the end of the
//     run (status ok), with a drive still enabled a fault;
//   - the robot ends it (Robot::ended(), e.g. the hexapod's stroke fault);
//   - faults (status "fault: <reason>", exit status 1): no NMT start within plant.boot_guard_s;
//     a drive watchdog fault (the run goes on until one of the ends above, the first reason is
//     kept); lockstep: drive.watchdog_cycles consecutive cycles in which no frame at all
//     arrived within the guard (the firmware is gone; the drives' watchdogs have fired);
//     real time: no SYNC for drive.watchdog_cycles periods while a node is Operational (the
//     enabled drives fault with EMCY 0x8130, then the plant ends); SIGINT/SIGTERM.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <span>
#include <string>

#include "hal/can.hpp"
#include "hal/log.hpp"
#include "hal_linux/bus_factory.hpp"
#include "plant/drive_node.hpp"
#include "protocol/frames.hpp"

namespace plant_process {

inline constexpr std::size_t kMaxAxes = protocol::kMaxNodes;

/// What every plant process is configured with (command line and the plant.* / drive.* keys the
/// three share). A robot's Config derives from it.
struct LoopConfig {
  bool lockstep = true;
  double duration_s = 5.0;
  std::uint64_t seed = 0;
  bool progress = false;

  double dt = 1e-4;        ///< largest integration step [s]
  double period_s = 1e-3;  ///< control period T [s]
  double command_deadline_s = 8e-4;
  double lockstep_guard_s = 2.0;
  double boot_guard_s = 10.0;

  std::uint32_t watchdog_cycles = 10;
  std::uint32_t quick_stop_cycles = 10;
  bool fd_feedback = false;
  std::int64_t heartbeat_period_ns = 100'000'000;
  /// Hold the drives' heartbeats once cycling, release one per cycle after the commands.
  bool heartbeat_pacing = false;
  /// Lockstep on the user-space bus: end the run when a node leaves the bus while the plant waits
  /// for commands (see "End of the run" above).
  bool end_on_departure = false;
  /// Real time: integrate the period ahead right after the feedback (see the top of the file).
  bool integrate_ahead = false;
};

/// The statistics every plant process reports (--stats); a robot's Stats derives from it.
struct Stats {
  std::string status = "ok";
  std::uint64_t cycles = 0;
  std::uint64_t watchdog_faults = 0;
  std::uint64_t emcy_sent = 0;
  std::uint64_t commands_rejected = 0;
  std::uint64_t missed_command_cycles = 0;
  /// Where the wall time of a lockstep run went, seconds summed over the cycles (the plant is the
  /// time master: its cycle is the run's critical path). cycling: from the first cycle to the
  /// end of the last; integrate: the mechanics; sample: latch, sensors and the ground-truth row;
  /// publish: SYNC, sensor and feedback frames; wait_bus: the bus calls while it waits for the
  /// commands (draining, stepping the virtual time); wait_idle: waiting on the bus in between
  /// (the firmware computing, the hand-over to and from it).
  struct LockstepWall {
    double cycling = 0.0;
    double integrate = 0.0;
    double sample = 0.0;
    double publish = 0.0;
    double wait_bus = 0.0;
    double wait_idle = 0.0;
  } lockstep_wall;
  double simulated_s = 0.0;  ///< cycles x period
  double cpu_s = 0.0;        ///< the plant thread's CPU time over the whole process life
};

/// The drives' signals of the current cycle, one entry per axis.
struct DriveSignals {
  std::array<double, kMaxAxes> setpoint{};  ///< efforts latched for the current interval
  std::array<double, kMaxAxes> actual{};    ///< actual efforts at the last sample
  std::array<double, kMaxAxes> position{};  ///< sensor readings at the last sample
  std::array<double, kMaxAxes> velocity{};  ///< difference quotient of the readings
};

class Loop;

/// The robot-specific part of a plant process: mechanics, sensors, the drive set, the ground
/// truth's columns. Called from the loop's thread only; nothing here may allocate per cycle.
class Robot {
 public:
  virtual ~Robot() = default;

  /// The drives on the bus (node ids, effort limits, watchdog; heartbeat period and feedback
  /// format are the loop's). Called once, before the loop starts.
  virtual void configure_drives(plant::DriveNodeConfig& drives) const = 0;
  /// What powers on, for the first log line ("drives 1 and 2").
  [[nodiscard]] virtual const char* devices() const = 0;
  /// The ground-truth CSV header line (without newline).
  [[nodiscard]] virtual const char* header() const = 0;
  /// Why the plant cannot run on `bus` (text into `why`); false when it can. Checked after
  /// power-on (the plant then ends with status 2).
  virtual bool refuses(const hal::CanBus& bus, char* why, std::size_t size) const {
    (void)bus, (void)why, (void)size;
    return false;
  }
  /// Integrate the mechanics by `steps` equal steps of `h` [s] with the setpoints
  /// loop.signals().setpoint.
  virtual void integrate(Loop& loop, long long steps, double h) = 0;
  /// After the latch: the effort acting on axis `axis` now (the drive's response).
  [[nodiscard]] virtual double actual_effort(std::size_t axis) const = 0;
  /// After the latch, per axis, with the latched setpoint (statistics).
  virtual void latched(const plant::DriveNode& node, std::size_t axis, double setpoint) {
    (void)node, (void)axis, (void)setpoint;
  }
  /// The position sensors' readings at t_k (noise, quantisation), one per axis.
  virtual void read_positions(std::span<double> readings) = 0;
  /// The rest of the sample (other sensors, statistics) and the ground-truth row (`gt` null:
  /// no ground truth).
  virtual void sampled(Loop& loop, std::uint64_t cycle, double t_s, std::FILE* gt) = 0;
  /// The robot's own sensor frames, sent after SYNC and before the drives' feedback.
  virtual void publish(hal::CanBus& bus) { (void)bus; }
  /// What ends the run now (e.g. "the stroke fault"), or null.
  [[nodiscard]] virtual const char* ended() const { return nullptr; }
  /// At the end of the run: the robot's statistics.
  virtual void finish(const Loop& loop) { (void)loop; }
  /// Appended to the summary line of the end (", 7005 F/T frames ..."), may be empty.
  virtual void summary_tail(char* buf, std::size_t size) const {
    if (size > 0) buf[0] = '\0';
  }
  /// The tail of drive `axis`'s line at the end (after "drive n: STATE, NMT STATE").
  virtual void drive_tail(std::size_t axis, const DriveSignals& signals, char* buf,
                          std::size_t size) const = 0;
};

/// Appends `count` axes (nodes first_node, first_node + 1, ...) with `effort_limit` and the
/// loop's watchdog and quick stop to `drives` (for Robot::configure_drives()).
void add_axes(plant::DriveNodeConfig& drives, const LoopConfig& config, std::size_t count,
              double effort_limit, std::uint8_t first_node = 1);

/// One plant process life on an open bus. `ground_truth` (may be null) gets the CSV header and
/// one row per cycle. Returns the process exit status (0 ok, 1 fault, 2 the robot refused the
/// bus); `stats` is filled in every case.
int run(const LoopConfig& config, Robot& robot, hal_linux::BusSelection& bus, hal::LogSink& log,
        std::FILE* ground_truth, const std::atomic<bool>& stop, Stats& stats);

/// What a robot sees of the loop.
class Loop {
 public:
  virtual ~Loop() = default;
  [[nodiscard]] virtual const LoopConfig& config() const = 0;
  [[nodiscard]] virtual const DriveSignals& signals() const = 0;
  [[nodiscard]] virtual plant::DriveNode& node() = 0;
  [[nodiscard]] virtual const plant::DriveNode& node() const = 0;
  /// t_s of the current cycle.
  [[nodiscard]] virtual double t_s() const = 0;
  /// A fault: logged, the first one becomes the status.
  __attribute__((format(printf, 2, 3))) virtual void fault(const char* fmt, ...) = 0;
  __attribute__((format(printf, 2, 3))) virtual void info(const char* fmt, ...) = 0;
};

}  // namespace plant_process

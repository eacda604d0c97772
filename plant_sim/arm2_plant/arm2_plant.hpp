// The arm2 plant process: the drives (nodes 1 and 2) and the mechanics of the vertical 2-link
// arm of seed 000 on one bus, in lockstep (the plant is the time master and SYNC producer) or in
// real time (the firmware is the SYNC producer). See arm2_plant_main.cpp for the command line,
// the parameters and the files; this header is the run itself.
//
// Per joint the drive is plant::DriveNode (NMT slave, CiA 402 state machine in CST, E2E checks,
// effort limit, watchdog with EMCY, latching at SYNC) followed by a first-order torque response
// (drive_model.hpp) acting on the mechanics (plant/arm2.hpp, RK4 with stick-slip friction), and
// an encoder with 2^bits counts per revolution and optional seeded Gaussian noise.
//
// Cycle k (both modes), at time t_k:
//   1. the mechanics have been integrated up to t_k with the torque latched at t_k-1;
//   2. latch(): the command accepted since the previous latch becomes the torque setpoint for
//      [t_k, t_k+1) (saturated to drive.effort_limit), watchdog, state machine;
//   3. sample: encoder reading of q(t_k) (+ noise), velocity = difference quotient of the
//      readings over the interval since the previous sample, actual torque tau(t_k); one
//      ground-truth row (true state at t_k, setpoints latched at t_k, actual torques at t_k,
//      CiA 402 states after the latch);
//   4. SYNC (lockstep only) and the feedback frames (statusword after the latch, sampled state,
//      actual torque);
//   5. lockstep: wait for the commands (see below); then integrate [t_k, t_k+1).
//      real time: wait for the next SYNC; integrate from the previous SYNC's receive time to
//      this one's (measured), then continue at 2.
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
//   The plant's own heartbeats are queued after the wait, for the same reason.
//   Reproducibility needs the firmware to send everything of a cycle before its last command
//   (in particular NMT stop: before, or in place of, the commands), to have its frames on the
//   bus before it leaves it (a leaving node's frames that have not won the bus are lost), and,
//   with the timing model, a cycle's traffic that fits in the period.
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
//   - faults (status "fault: <reason>", exit status 1): no NMT start within plant.boot_guard_s;
//     a drive watchdog fault (the run goes on until one of the ends above, the first reason is
//     kept); lockstep: drive.watchdog_cycles consecutive cycles in which no frame at all
//     arrived within the guard (the firmware is gone; the drives' watchdogs have fired);
//     real time: no SYNC for drive.watchdog_cycles periods while a node is Operational (the
//     enabled drives fault with EMCY 0x8130, then the plant ends); SIGINT/SIGTERM.
#pragma once

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <string>

#include <Eigen/Core>

#include "contact_surface.hpp"
#include "hal/log.hpp"
#include "hal_linux/bus_factory.hpp"
#include "plant/arm2.hpp"

namespace arm2_plant {

struct Config {
  bool lockstep = true;
  double duration_s = 5.0;
  std::uint64_t seed = 0;
  bool progress = false;

  plant::Arm2Params arm{};
  Eigen::Vector2d q0{-1.5707963267948966, 0.0};
  double dt = 1e-4;        ///< largest integration step [s]
  double period_s = 1e-3;  ///< control period T [s]
  double command_deadline_s = 8e-4;
  double lockstep_guard_s = 2.0;
  double boot_guard_s = 10.0;

  double effort_limit = 20.0;            ///< N m
  double torque_time_constant_s = 5e-4;  ///< s (0: ideal)
  int encoder_bits = 20;
  double position_noise_rad = 0.0;
  std::uint32_t watchdog_cycles = 10;
  std::uint32_t quick_stop_cycles = 10;
  bool fd_feedback = false;
  std::int64_t heartbeat_period_ns = 100'000'000;

  /// Compliant surface and force-sensor node (contact_surface.hpp, force_sensor_frame.hpp);
  /// shape 0 (the default): no contact, no sensor frame, the ground truth as without it.
  ContactConfig contact{};
};

struct Stats {
  std::string status = "ok";
  std::uint64_t cycles = 0;
  std::uint64_t watchdog_faults = 0;
  std::uint64_t emcy_sent = 0;
  std::uint64_t commands_rejected = 0;
  std::uint64_t missed_command_cycles = 0;
  double energy_final_j = 0.0;
};

/// Runs one plant process life on an open bus. `ground_truth` (may be null) gets the CSV header
/// and one row per cycle. Returns the process exit status (0 ok, 1 fault); `stats` is filled
/// in every case.
int run(const Config& config, hal_linux::BusSelection& bus, hal::LogSink& log,
        std::FILE* ground_truth, const std::atomic<bool>& stop, Stats& stats);

/// The ground-truth CSV header line (without newline); with the contact on, the columns
/// fx,fy,fn,depth,fs_x,fs_y follow (force on the tip, its normal part, penetration depth, the
/// sensor's reading sent this cycle).
[[nodiscard]] const char* ground_truth_header();
[[nodiscard]] const char* ground_truth_contact_columns();

}  // namespace arm2_plant

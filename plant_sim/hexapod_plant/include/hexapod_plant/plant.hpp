// The hexapod plant process (seed 003): six drives (CANopen nodes 1..6, CiA 402 cyclic
// synchronous torque mode with the "torque" fields carrying strut force [N] and the positions
// strut length [m]) and the mechanics of the 6-UPS hexapod (mechanics.hpp, GEOMETRY.md) on one
// bus, in lockstep (the plant is the time master and SYNC producer) or in real time (the firmware
// is the SYNC producer). The cycle, the lockstep waiting, the time base and the end of the run are
// those of every plant process (plant_sim/process, plant_process/cycle_loop.hpp), with the
// heartbeats paced to one per cycle, the end of a lockstep run when the firmware leaves the bus,
// and the integration ahead in real time:
//
// Cycle k (both modes), at time t_k:
//   1. the mechanics have been integrated up to t_k with the forces latched at t_k-1;
//   2. latch(): the command accepted since the previous latch becomes the force setpoint for
//      [t_k, t_k+1) (saturated to drive.effort_limit), watchdog, state machine;
//   3. sample: Hall-sensor reading of every strut length (true length + seeded Gaussian noise,
//      quantised), velocity = difference quotient of the readings (the drive has no velocity
//      sensor), actual force; one ground-truth row;
//   4. SYNC (lockstep only) and the feedback frames;
//   5. lockstep: wait for the commands; then integrate [t_k, t_k+1) (RK4, plant.dt).
//      real time: integrate one nominal period at once (the force of [t_k, t_k+1) is latched
//      at t_k), then wait for the next SYNC; there integrate what the measured interval has
//      beyond that (a SYNC that came early leaves the plant ahead: carried over and taken off
//      the next period), then continue at 2. So the feedback leaves right after SYNC, without
//      the integration's compute time (20 RK4 steps of the 13 bodies, a few hundred us).
// A strut outside its stroke [plant.stroke_min, plant.stroke_max] (or a non-finite state) is a
// fault: every drive faults (torque off, EMCY), the mechanics are frozen and the run ends.
#pragma once

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <string>

#include <Eigen/Core>

#include "hal/log.hpp"
#include "hal_linux/bus_factory.hpp"
#include "hexapod_plant/mechanics.hpp"
#include "plant_process/cycle_loop.hpp"

namespace hexapod_plant {

/// The cycle's settings (plant_process::LoopConfig) and the hexapod's.
struct Config : plant_process::LoopConfig {
  Config() {
    dt = 2.5e-5;
    period_s = 5e-4;
    command_deadline_s = 4e-4;
    fd_feedback = true;
    heartbeat_pacing = true;
    end_on_departure = true;
    integrate_ahead = true;
  }

  Params model{};
  Vec6 x0 = (Vec6() << 0.0, 0.0, 0.45, 0.0, 0.0, 0.0).finished();  ///< initial pose, at rest

  double effort_limit = 300.0;          ///< N
  double force_time_constant_s = 1e-4;  ///< s (0: ideal)
  double position_noise_m = 5e-6;       ///< std of the Hall-sensor noise [m]
  double position_resolution_m = 1e-6;  ///< quantisation step [m] (0: none)
};

struct Stats : plant_process::Stats {
  std::uint64_t effort_limited_cycles = 0;  ///< drive-cycles with the force limit active
  double energy_final_j = 0.0;
  double peak_force_n = 0.0;    ///< largest |force| applied by a drive
  double peak_speed_mps = 0.0;  ///< largest |strut speed| (true) at a sample
};

/// Runs one plant process life on an open bus. `ground_truth` (may be null) gets the CSV header
/// and one row per cycle. Returns the process exit status (0 ok, 1 fault); `stats` is filled
/// in every case.
int run(const Config& config, hal_linux::BusSelection& bus, hal::LogSink& log,
        std::FILE* ground_truth, const std::atomic<bool>& stop, Stats& stats);

/// The ground-truth CSV header line (without newline).
[[nodiscard]] const char* ground_truth_header();

}  // namespace hexapod_plant

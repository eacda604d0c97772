// The arm2 plant process: the drives (nodes 1 and 2) and the mechanics of the vertical 2-link
// arm of seed 000 on one bus, in lockstep (the plant is the time master and SYNC producer) or in
// real time (the firmware is the SYNC producer). See arm2_plant_main.cpp for the command line,
// the parameters and the files; the cycle, the lockstep waiting, the time base and the end of
// the run are those of every plant process (plant_sim/process, plant_process/cycle_loop.hpp);
// this header is the arm's part of it.
//
// Per joint the drive is plant::DriveNode (NMT slave, CiA 402 state machine in CST, E2E checks,
// effort limit, watchdog with EMCY, latching at SYNC) followed by a first-order torque response
// (drive_model.hpp) acting on the mechanics (plant/arm2.hpp, RK4 with stick-slip friction), and
// an encoder with 2^bits counts per revolution and optional seeded Gaussian noise. The sample of
// cycle k: encoder reading of q(t_k) (+ noise), velocity = difference quotient of the readings
// over the interval since the previous sample, actual torque tau(t_k); one ground-truth row
// (true state at t_k, setpoints latched at t_k, actual torques at t_k, CiA 402 states after the
// latch). With plant.contact the force sensor's frame goes out after SYNC, before the feedback.
// A lockstep run on the user-space bus also ends when the firmware leaves it (with the timing
// model its last NMT stop may not win the bus before it leaves): status ok with both drives
// disabled, a fault otherwise (LoopConfig::end_on_departure).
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
#include "plant_process/cycle_loop.hpp"

namespace arm2_plant {

/// The cycle's settings (lockstep, period, deadlines, watchdog, ...: plant_process::LoopConfig)
/// and the arm's.
struct Config : plant_process::LoopConfig {
  Config() { end_on_departure = true; }

  plant::Arm2Params arm{};
  Eigen::Vector2d q0{-1.5707963267948966, 0.0};

  double effort_limit = 20.0;            ///< N m
  double torque_time_constant_s = 5e-4;  ///< s (0: ideal)
  int encoder_bits = 20;
  double position_noise_rad = 0.0;

  /// Compliant surface and force-sensor node (contact_surface.hpp, force_sensor_frame.hpp);
  /// shape 0 (the default): no contact, no sensor frame, the ground truth as without it.
  ContactConfig contact{};
};

struct Stats : plant_process::Stats {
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

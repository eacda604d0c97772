// The LWR4+ plant process of seed 004: seven CiA 402 torque drives (nodes 1..7, plant::
// DriveNode), the arm's mechanics on Orocos KDL (lwr_dynamics.hpp), the simulated human hand
// and the cutting task's virtual sphere (human_model.hpp), and a force/torque sensor node that
// sends the hand's wrench once per cycle (firmware/apps/lwr/include/lwr/ft_frame.hpp), on one
// bus, in lockstep (the plant is the time master and SYNC producer) or in real time.
//
// The cycle is every plant process's (plant_sim/process, plant_process/cycle_loop.hpp describes
// it in full: latch at SYNC, sample, SYNC, feedback, wait for the commands with the same lockstep
// rules, integrate the period), with 7 axes, the drive's first-order torque response and encoder of
// plant_sim/arm2_plant/drive_model.hpp, and these additions:
//   - sample: the F/T sensor reads the hand's wrench at t_k plus seeded Gaussian noise
//     (ft.noise_force, ft.noise_torque; std per component), encodes it in the FtWrench frame
//     (Q12.12 N, Q8.16 N m, saturation flagged) and sends it right after SYNC, before the drive
//     feedback: the firmware has it when its feedback of cycle k is complete;
//   - integrate: the period in equal steps of at most plant.dt (default 0.1 ms: 10 kHz); at the
//     start of each step the hand's wrench and the sphere's force are evaluated from the state
//     and held over the step (RK4 inside).
// The F/T frame is a CAN FD frame: on a classical bus the plant refuses to start (status 2).
//
// Ground truth: one row per cycle (columns in lwr_plant_main.cpp).
#pragma once

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <string>

#include "hal/log.hpp"
#include "hal_linux/bus_factory.hpp"
#include "human_model.hpp"
#include "lwr_dynamics.hpp"
#include "plant_process/cycle_loop.hpp"

namespace lwr_plant {

/// The cycle's settings (plant_process::LoopConfig) and the LWR's.
struct Config : plant_process::LoopConfig {
  Config() {
    fd_feedback = true;
    end_on_departure = true;
  }

  ArmParams arm = ArmParams::lwr4();
  Vec7 q0 = Vec7::Zero();

  HumanParams human{};
  SphereParams sphere{};
  TaskGeometry geometry{};
  double ft_noise_force = 0.05;    ///< N
  double ft_noise_torque = 0.002;  ///< N m
  double ft_range_force = 500.0;   ///< overload flag above this |F| [N]

  double effort_limit = 176.0;         ///< N m (joints 1, 2; others below)
  double effort_limit_wrist = 38.0;    ///< N m (joints 6, 7)
  double effort_limit_middle = 100.0;  ///< N m (joints 3, 4, 5)
  double torque_time_constant_s = 0.0;
  int encoder_bits = 20;
  double position_noise_rad = 0.0;
};

struct Stats : plant_process::Stats {
  std::uint64_t ft_frames = 0;
  std::uint64_t ft_saturated = 0;
  std::uint64_t hand_saturated_cycles = 0;
  std::uint64_t limit_cycles = 0;
  double energy_final_j = 0.0;
  double energy_balance_error_j = 0.0;  ///< max |T + U + U_s - E0 - W_motor - W_hand + W_loss|
  double hand_energy_abs_j = 0.0;       ///< int |v^T F_hand| dt
  double max_hand_force_n = 0.0;
};

int run(const Config& config, hal_linux::BusSelection& bus, hal::LogSink& log,
        std::FILE* ground_truth, const std::atomic<bool>& stop, Stats& stats);

[[nodiscard]] const char* ground_truth_header();

}  // namespace lwr_plant

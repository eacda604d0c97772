// lwr-plant: the plant simulator process of seed 004's KUKA LWR4+ - its seven drives (CANopen
// nodes 1..7, CiA 402 cyclic synchronous torque), its mechanics (Orocos KDL, 10 kHz), a simulated
// human hand on the tool, the cutting task's virtual sphere and a force/torque sensor node - on
// one bus (lwr_plant.hpp describes the cycle).
//
//   lwr-plant [--bus URI] [--mode lockstep|realtime] [--duration S] [--seed N] [--log FILE]
//             [--stats FILE] [--progress] [--set KEY=VALUE]... [--list-params]
//             [--check-params] [--log-level LEVEL]
//
// Options, parameter checks, bus rules and exit status as every plant process (plant_sim/process,
// plant_process/command_line.hpp); the keys are plant.* (mechanics, task, sphere), drive.*, human.*
// (the hand, human_model.hpp) and ft.* (the F/T sensor). --seed seeds the hand (wobble phases and
// axis, force noise), the F/T sensor noise and the encoders' noise.
//
// Ground truth (--log), one row per control cycle at t_k:
//   cycle, t_s; q1..q7 [rad], qd1..qd7 [rad/s] (true joint state); tau1..7_applied [N m] (the
//   drives' setpoints latched at t_k for [t_k, t_k+1), after the effort limits); x, y, z [m] and
//   qw, qx, qy, qz (tool centre point pose, base frame, the plant's own kinematics); vx..wz (its
//   twist, m/s and rad/s); fh_x..mh_z (the hand's true wrench on the tool at the last
//   integration step, N and N m about the tool centre point, base frame); hand_saturated (its
//   force or torque limit bound), pushing (push-off active); target_x..z (the hand's target
//   point); fs_x..z (the sphere's force on the tool); kinetic_J (1/2 qd^T M qd), potential_J
//   (gravity, base at zero height), sphere_J (1/2 K_s depth^2); w_motor_J, w_hand_J,
//   w_sphere_J, w_loss_J (work of the motors, the hand, the sphere, and the work absorbed by
//   friction and limit stops, since power-on); hand_energy_abs_J (int |v^T F_hand| dt);
//   limits (joints past a limit, bit i = joint i+1); drives_enabled (drives in Operation
//   enabled). Numbers with %.12g; bit-for-bit reproducible in lockstep.
// Heartbeats: every drive one every 100 ms, all seven due in the same cycle (7 x 65 us at
// 1 Mbit/s on top of the cycle's traffic); drive.heartbeat_pacing=1 releases them one per cycle
// after the commands once cycling (plant_process::LoopConfig::heartbeat_pacing).
// Stats (--stats): the arm2-plant keys plus ft_frames, ft_saturated, hand_saturated_cycles,
//   limit_cycles, energy_balance_error_J (largest |T + U + U_s - E0 - W_motor - W_hand + W_loss|
//   over the rows: the integrator's energy error), hand_energy_abs_J, max_hand_force_N.
#include <cinttypes>
#include <cstdio>
#include <numbers>
#include <string>

#include "lwr_plant.hpp"
#include "plant_process/command_line.hpp"

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// Defaults: the cutting set-up of seed 004 (the scenarios set the folding values).
const hal::ParamSpec kParams[] = {
    {"plant.task", "1", 0, 0, 1, true, "task of the hand: 0 cutting, 1 folding"},
    {"plant.sphere", "bool", 1, 0, 1, true, "virtual sphere of the cutting task on (1) or off"},
    {"plant.sphere_stiffness", "N/m", 2000.0, 0.0, 1e6, false, "sphere stiffness along its radius"},
    {"plant.q1_0", "rad", 90.0 * kDeg, -3.0, 3.0, false, "initial angle, joint 1"},
    {"plant.q2_0", "rad", -45.0 * kDeg, -3.0, 3.0, false, "initial angle, joint 2"},
    {"plant.q3_0", "rad", 0.0, -3.0, 3.0, false, "initial angle, joint 3"},
    {"plant.q4_0", "rad", 90.0 * kDeg, -3.0, 3.0, false, "initial angle, joint 4"},
    {"plant.q5_0", "rad", 0.0, -3.0, 3.0, false, "initial angle, joint 5"},
    {"plant.q6_0", "rad", -45.0 * kDeg, -3.0, 3.0, false, "initial angle, joint 6"},
    {"plant.q7_0", "rad", -35.0 * kDeg, -3.0, 3.0, false, "initial angle, joint 7"},
    {"plant.tool_x", "m", 0.0, -1.0, 1.0, false, "tool centre point in the flange frame, x"},
    {"plant.tool_y", "m", 0.0, -1.0, 1.0, false, "tool centre point in the flange frame, y"},
    {"plant.tool_z", "m", 0.1265, -1.0, 1.0, false, "tool centre point in the flange frame, z"},
    {"plant.tool_mass", "kg", 0.0, 0.0, 20.0, false, "point mass at the tool centre point"},
    {"plant.armature_scale", "1", 1.0, 0.0, 100.0, false,
     "factor on the drives' reflected rotor inertias (lwr_dynamics.hpp)"},
    {"plant.friction", "bool", 1, 0, 1, true, "joint friction on (1) or off (0)"},
    {"plant.friction_scale", "1", 1.0, 0.0, 100.0, false,
     "factor on the viscous and Coulomb friction of every joint (lwr_dynamics.hpp)"},
    {"plant.friction_vel", "rad/s", 0.02, 1e-4, 10.0, false, "tanh smoothing of Coulomb friction"},
    plant_process::params::dt(1e-4),
    plant_process::params::period(0.001),
    plant_process::params::command_deadline(0.0008),
    plant_process::params::lockstep_guard(),
    plant_process::params::boot_guard(),
    {"drive.effort_limit", "N*m", 176.0, 0.0, 1000.0, false, "torque limit, joints 1 and 2"},
    {"drive.effort_limit_middle", "N*m", 100.0, 0.0, 1000.0, false, "torque limit, joints 3, 4, 5"},
    {"drive.effort_limit_wrist", "N*m", 38.0, 0.0, 1000.0, false, "torque limit, joints 6, 7"},
    {"drive.torque_time_constant_s", "s", 0.0, 0.0, 1.0, false,
     "first-order torque response time constant (0: ideal)"},
    {"drive.encoder_bits", "count", 20, 8, 30, true,
     "encoder resolution: 2^bits counts per revolution"},
    {"drive.position_noise_rad", "rad", 0.0, 0.0, 1.0, false,
     "std of the seeded Gaussian noise on the measured position"},
    plant_process::params::watchdog_cycles(),
    plant_process::params::quick_stop_cycles(),
    plant_process::params::fd_feedback(true),
    plant_process::params::heartbeat_pacing(),
    {"ft.noise_force", "N", 0.05, 0.0, 100.0, false, "F/T sensor noise std per force component"},
    {"ft.noise_torque", "N*m", 0.002, 0.0, 10.0, false,
     "F/T sensor noise std per torque component"},
    {"ft.range_force", "N", 500.0, 1.0, 2000.0, false, "overload flag above this force norm"},
    {"human.stiffness", "N/m", 400.0, 0.0, 1e5, false, "hand spring K_p toward its target"},
    {"human.damping", "N*s/m", 40.0, 0.0, 1e4, false, "hand damping D_p"},
    {"human.rot_stiffness", "N*m/rad", 4.0, 0.0, 1e4, false, "hand rotational spring K_r"},
    {"human.rot_damping", "N*m*s/rad", 0.3, 0.0, 1e3, false, "hand rotational damping D_r"},
    {"human.max_force", "N", 40.0, 0.0, 1000.0, false, "largest hand force (norm)"},
    {"human.max_torque", "N*m", 4.0, 0.0, 100.0, false, "largest hand torque (norm)"},
    {"human.noise_force", "N", 1.0, 0.0, 100.0, false, "hand force noise std per component"},
    {"human.noise_torque", "N*m", 0.05, 0.0, 10.0, false, "hand torque noise std per component"},
    {"human.noise_hz", "Hz", 8.0, 0.01, 1000.0, false, "low-pass corner of the hand noise"},
    {"human.wobble_m", "m", 0.012, 0.0, 1.0, false, "amplitude of the hand's off-task offset"},
    {"human.wobble_rad", "rad", 0.15, 0.0, 3.0, false, "amplitude of the hand's off-task turn"},
    {"human.wobble_hz", "Hz", 0.4, 0.0, 100.0, false, "frequency of the wobble"},
    {"human.start_s", "s", 0.5, 0.0, 3600.0, false, "start of the hand's motion along the task"},
    {"human.move_s", "s", 5.0, 0.01, 3600.0, false, "duration of that motion (minimum jerk)"},
    {"human.depth_m", "m", 0.01, -0.2, 0.2, false,
     "cutting: depth of the hand's target below the sphere surface"},
    {"human.fold_s1", "1", 0.03, -2.0, 2.0, false, "folding phase 1 goal along v"},
    {"human.fold_s2", "m", 0.06, -1.0, 1.0, false, "folding phase 1 goal along the contact line"},
    {"human.fold_s3", "rad", 0.3, -3.2, 3.2, false, "folding phase 1 goal about the normal"},
    {"human.phase2_s", "s", 4.5, 0.0, 3600.0, false,
     "folding: start of the rotation about the contact line"},
    {"human.move2_s", "s", 3.0, 0.01, 3600.0, false, "duration of the rotation"},
    {"human.fold_rad", "rad", -0.8, -3.2, 3.2, false, "rotation about the contact line"},
    {"human.push_start_s", "s", -1.0, -1.0, 3600.0, false,
     "push-off: the hand pushes away from the task with its largest force (< 0: never)"},
    {"human.push_s", "s", 1.0, 0.0, 3600.0, false, "push-off duration"},
};

}  // namespace

int main(int argc, char** argv) {
  plant_process::CommandLine cli(
      {"lwr-plant", kParams, "seed of the hand, the F/T noise and the position noise (default 0)"});
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  if (cli.check_only()) return 0;
  auto p = [&](const char* key) { return cli.value(key); };

  lwr_plant::Config cfg;
  cli.fill(cfg);
  const auto task = static_cast<int>(p("plant.task"));
  cfg.arm.tool = Eigen::Vector3d(p("plant.tool_x"), p("plant.tool_y"), p("plant.tool_z"));
  cfg.arm.tool_mass = p("plant.tool_mass");
  cfg.arm.armature *= p("plant.armature_scale");
  cfg.arm.friction = p("plant.friction") != 0.0;
  cfg.arm.viscous *= p("plant.friction_scale");
  cfg.arm.coulomb *= p("plant.friction_scale");
  cfg.arm.friction_vel = p("plant.friction_vel");
  const char* const q0_keys[] = {"plant.q1_0", "plant.q2_0", "plant.q3_0", "plant.q4_0",
                                 "plant.q5_0", "plant.q6_0", "plant.q7_0"};
  for (int i = 0; i < lwr_plant::kJoints; ++i) cfg.q0(i) = p(q0_keys[i]);
  cfg.sphere.enabled = task == 0 && p("plant.sphere") != 0.0;
  cfg.sphere.stiffness = p("plant.sphere_stiffness");
  cfg.sphere.centre = cfg.geometry.p_c;
  cfg.sphere.radius = cfg.geometry.r;
  cfg.ft_noise_force = p("ft.noise_force");
  cfg.ft_noise_torque = p("ft.noise_torque");
  cfg.ft_range_force = p("ft.range_force");
  lwr_plant::HumanParams& h = cfg.human;
  h.task = task == 0 ? lwr_plant::TaskKind::kCutting : lwr_plant::TaskKind::kFolding;
  h.stiffness = p("human.stiffness");
  h.damping = p("human.damping");
  h.rot_stiffness = p("human.rot_stiffness");
  h.rot_damping = p("human.rot_damping");
  h.max_force = p("human.max_force");
  h.max_torque = p("human.max_torque");
  h.noise_force = p("human.noise_force");
  h.noise_torque = p("human.noise_torque");
  h.noise_hz = p("human.noise_hz");
  h.wobble_m = p("human.wobble_m");
  h.wobble_rad = p("human.wobble_rad");
  h.wobble_hz = p("human.wobble_hz");
  h.start_s = p("human.start_s");
  h.move_s = p("human.move_s");
  h.depth_m = p("human.depth_m");
  h.fold_s1 = p("human.fold_s1");
  h.fold_s2 = p("human.fold_s2");
  h.fold_s3 = p("human.fold_s3");
  h.phase2_s = p("human.phase2_s");
  h.move2_s = p("human.move2_s");
  h.fold_rad = p("human.fold_rad");
  h.push_start_s = p("human.push_start_s");
  h.push_s = p("human.push_s");
  cfg.effort_limit = p("drive.effort_limit");
  cfg.effort_limit_middle = p("drive.effort_limit_middle");
  cfg.effort_limit_wrist = p("drive.effort_limit_wrist");
  cfg.torque_time_constant_s = p("drive.torque_time_constant_s");
  cfg.encoder_bits = static_cast<int>(p("drive.encoder_bits"));
  cfg.position_noise_rad = p("drive.position_noise_rad");

  lwr_plant::Stats stats;
  return cli.run(
      [&](plant_process::CommandLine::Session& s) {
        return lwr_plant::run(cfg, s.bus, s.log, s.ground_truth, s.stop, stats);
      },
      stats,
      [&] {
        auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
        char b[512];
        std::snprintf(b, sizeof b,
                      ", \"energy_J_final\": %.12g, \"ft_frames\": %llu, \"ft_saturated\": %llu, "
                      "\"hand_saturated_cycles\": %llu, \"limit_cycles\": %llu, "
                      "\"energy_balance_error_J\": %.6g, \"hand_energy_abs_J\": %.9g, "
                      "\"max_hand_force_N\": %.9g",
                      stats.energy_final_j, u(stats.ft_frames), u(stats.ft_saturated),
                      u(stats.hand_saturated_cycles), u(stats.limit_cycles),
                      stats.energy_balance_error_j, stats.hand_energy_abs_j,
                      stats.max_hand_force_n);
        return std::string(b);
      });
}

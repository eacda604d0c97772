// hexapod-plant: the plant simulator process of the seed 003 hexapod - its six drives (CANopen
// nodes 1..6, CiA 402 cyclic synchronous torque mode carrying strut forces [N] and strut lengths
// [m]) and its mechanics (mechanics.hpp, GEOMETRY.md) - on one bus.
//
//   hexapod-plant [--bus URI] [--mode lockstep|realtime] [--duration S] [--seed N] [--log FILE]
//                 [--stats FILE] [--progress] [--set KEY=VALUE]... [--list-params]
//                 [--check-params] [--log-level LEVEL]
//
// The command line, the checks (status 2 before the bus is opened), the bus/mode rules, the
// progress lines and the exit statuses are those of every plant process (plant_sim/process,
// plant_process/command_line.hpp).
//
// Files:
//   --log FILE    ground truth, one row per control cycle at t_k, columns
//                 cycle,t_s, x,y,z,yaw,pitch,roll (true pose, ZYX), vx,vy,vz,wx,wy,wz (twist in
//                 B), q1..q6 (true strut lengths [m]), qd1..qd6 (true strut speeds [m/s]),
//                 q1_meas..q6_meas (Hall-sensor readings sent in the feedback), qd1_meas..qd6_meas
//                 (their difference quotient, the feedback's velocity field), F1_applied..
//                 F6_applied (force setpoint latched at t_k after the limit [N]), F1_actual..
//                 F6_actual (force acting at t_k), alpha1..6, beta1..6 (universal joint angles
//                 [rad], GEOMETRY.md), x_fk,y_fk,z_fk (forward kinematics of the measured
//                 lengths), state1..state6 (protocol::Cia402State numbers after the latch).
//   --stats FILE  JSON at exit: status, cycles, watchdog_faults, emcy_sent, commands_rejected,
//                 missed_command_cycles, effort_limited_cycles, energy_J_final (kinetic +
//                 potential, zero at the base plane), peak_force_N, peak_speed_mps.
//
// Sensors: Hall sensor = true length + Gaussian noise (drive.position_noise_m, std::mt19937_64
// seeded with --seed, struts 1..6 each cycle) quantised to drive.position_resolution_m; no
// velocity sensor: the velocity field is the difference quotient of two readings.
#include <cstdio>
#include <string>

#include "hexapod_plant/plant.hpp"
#include "plant_process/command_line.hpp"

namespace {

// Defaults: the hexapod contract (GEOMETRY.md) and Table 1 of seed 003.
const hal::ParamSpec kParams[] = {
    // Geometry (contract names).
    {"plant.r_b", "m", 0.30, 0.05, 2.0, false, "radius of the base joints"},
    {"plant.r_p", "m", 0.12, 0.02, 2.0, false, "radius of the platform joints"},
    {"plant.z_home", "m", 0.45, 0.1, 2.0, false, "home height of the platform frame"},
    {"plant.b_angle1_deg", "deg", -12, -360, 360, false, "base joint angle, strut 1"},
    {"plant.b_angle2_deg", "deg", 12, -360, 360, false, "base joint angle, strut 2"},
    {"plant.b_angle3_deg", "deg", 108, -360, 360, false, "base joint angle, strut 3"},
    {"plant.b_angle4_deg", "deg", 132, -360, 360, false, "base joint angle, strut 4"},
    {"plant.b_angle5_deg", "deg", 228, -360, 360, false, "base joint angle, strut 5"},
    {"plant.b_angle6_deg", "deg", 252, -360, 360, false, "base joint angle, strut 6"},
    {"plant.p_angle1_deg", "deg", -48, -360, 360, false, "platform joint angle, strut 1"},
    {"plant.p_angle2_deg", "deg", 48, -360, 360, false, "platform joint angle, strut 2"},
    {"plant.p_angle3_deg", "deg", 72, -360, 360, false, "platform joint angle, strut 3"},
    {"plant.p_angle4_deg", "deg", 168, -360, 360, false, "platform joint angle, strut 4"},
    {"plant.p_angle5_deg", "deg", 192, -360, 360, false, "platform joint angle, strut 5"},
    {"plant.p_angle6_deg", "deg", 288, -360, 360, false, "platform joint angle, strut 6"},
    {"plant.stroke_min", "m", 0.35, 0.0, 5.0, false, "shortest strut (fault below)"},
    {"plant.stroke_max", "m", 0.65, 0.0, 5.0, false, "longest strut (fault above)"},
    // Mass model (contract values).
    {"plant.m_p", "kg", 4.0, 0.0, 1000.0, false, "platform mass"},
    {"plant.com_pz", "m", -0.02, -1.0, 1.0, false, "platform centre of mass, z in P"},
    {"plant.ixx_p", "kg*m^2", 0.04, 0.0, 100.0, false, "platform inertia about its CoM, x of P"},
    {"plant.iyy_p", "kg*m^2", 0.04, 0.0, 100.0, false, "platform inertia about its CoM, y of P"},
    {"plant.izz_p", "kg*m^2", 0.07, 0.0, 100.0, false, "platform inertia about its CoM, z of P"},
    {"plant.m_stator", "kg", 1.5, 0.0, 100.0, false,
     "stator mass (turns with the universal joint)"},
    {"plant.stator_com", "m", 0.10, 0.0, 1.0, false,
     "stator CoM from the base joint along the strut"},
    {"plant.stator_it", "kg*m^2", 0.006, 0.0, 10.0, false, "stator transverse inertia (CoM)"},
    {"plant.stator_ia", "kg*m^2", 0.0005, 0.0, 10.0, false, "stator axial inertia"},
    {"plant.m_slider", "kg", 0.8, 0.0, 100.0, false, "slider mass (the actuator's moving part)"},
    {"plant.slider_com", "m", 0.12, 0.0, 1.0, false, "slider CoM short of the platform joint"},
    {"plant.slider_it", "kg*m^2", 0.003, 0.0, 10.0, false, "slider transverse inertia (CoM)"},
    {"plant.slider_ia", "kg*m^2", 0.0002, 0.0, 10.0, false, "slider axial inertia"},
    // Friction (33)-(34), Table 1.
    {"plant.friction", "bool", 1, 0, 1, true, "friction (33)-(34) on (1) or off (0)"},
    {"plant.f1_alpha", "N*m", 0.654, 0.0, 100.0, false, "dry friction of every alpha joint"},
    {"plant.f1_beta", "N*m", 0.675, 0.0, 100.0, false, "dry friction of every beta joint"},
    {"plant.f1_1", "N", 8.148, 0.0, 1000.0, false, "dry friction, actuator 1"},
    {"plant.f1_2", "N", 5.288, 0.0, 1000.0, false, "dry friction, actuator 2"},
    {"plant.f1_3", "N", 16.574, 0.0, 1000.0, false, "dry friction, actuator 3"},
    {"plant.f1_4", "N", 7.743, 0.0, 1000.0, false, "dry friction, actuator 4"},
    {"plant.f1_5", "N", 6.295, 0.0, 1000.0, false, "dry friction, actuator 5"},
    {"plant.f1_6", "N", 9.525, 0.0, 1000.0, false, "dry friction, actuator 6"},
    {"plant.f2_1", "N*s/m", 18.774, 0.0, 10000.0, false, "viscous friction, actuator 1"},
    {"plant.f2_2", "N*s/m", 16.092, 0.0, 10000.0, false, "viscous friction, actuator 2"},
    {"plant.f2_3", "N*s/m", 4.428, 0.0, 10000.0, false, "viscous friction, actuator 3"},
    {"plant.f2_4", "N*s/m", 17.444, 0.0, 10000.0, false, "viscous friction, actuator 4"},
    {"plant.f2_5", "N*s/m", 17.915, 0.0, 10000.0, false, "viscous friction, actuator 5"},
    {"plant.f2_6", "N*s/m", 3.454, 0.0, 10000.0, false, "viscous friction, actuator 6"},
    {"plant.sgn_width_mps", "m/s", 1e-3, 1e-6, 1.0, false,
     "actuators: sgn(v) smoothed as tanh(v / width)"},
    {"plant.sgn_width_radps", "rad/s", 1e-2, 1e-6, 10.0, false,
     "passive joints: sgn(w) smoothed as tanh(w / width)"},
    // Initial pose, relative to home, at rest.
    {"plant.dx0", "m", 0.0, -0.1, 0.1, false, "initial platform x offset from home"},
    {"plant.dy0", "m", 0.0, -0.1, 0.1, false, "initial platform y offset from home"},
    {"plant.dz0", "m", 0.0, -0.1, 0.1, false, "initial platform z offset from home"},
    {"plant.dyaw0", "rad", 0.0, -0.5, 0.5, false, "initial yaw"},
    {"plant.dpitch0", "rad", 0.0, -0.5, 0.5, false, "initial pitch"},
    {"plant.droll0", "rad", 0.0, -0.5, 0.5, false, "initial roll"},
    // Integration and timing.
    plant_process::params::dt(2.5e-5),
    plant_process::params::period(0.0005),
    plant_process::params::command_deadline(0.0004),
    plant_process::params::lockstep_guard(),
    plant_process::params::boot_guard(),
    // Drives.
    {"drive.effort_limit", "N", 300.0, 0.0, 10000.0, false,
     "force limit of each drive (contract 230 N peak, raised to 300 N: feedback headroom)"},
    {"drive.force_time_constant_s", "s", 1e-4, 0.0, 1.0, false,
     "first-order force response time constant (0: ideal)"},
    {"drive.position_noise_m", "m", 5e-6, 0.0, 0.01, false,
     "std of the seeded Gaussian noise of the Hall sensors"},
    {"drive.position_resolution_m", "m", 1e-6, 0.0, 0.001, false,
     "Hall-sensor quantisation step (0: none)"},
    plant_process::params::watchdog_cycles(),
    plant_process::params::quick_stop_cycles(),
    plant_process::params::fd_feedback(true),
};

}  // namespace

int main(int argc, char** argv) {
  plant_process::CommandLine cli(
      {"hexapod-plant", kParams, "seed of the position noise (default 0)"});
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  auto p = [&](const char* key) { return cli.value(key); };

  hexapod_plant::Config cfg;
  cli.fill(cfg);
  {
    hexapod_plant::Params& m = cfg.model;
    m.geometry.r_b = p("plant.r_b");
    m.geometry.r_p = p("plant.r_p");
    m.geometry.z_home = p("plant.z_home");
    for (int j = 0; j < 6; ++j) {
      const auto js = static_cast<std::size_t>(j);
      const std::string n = std::to_string(j + 1);
      m.geometry.b_angle_deg[js] = p(("plant.b_angle" + n + "_deg").c_str());
      m.geometry.p_angle_deg[js] = p(("plant.p_angle" + n + "_deg").c_str());
      m.friction.f1[js] = p(("plant.f1_" + n).c_str());
      m.friction.f2[js] = p(("plant.f2_" + n).c_str());
    }
    m.geometry.stroke_min = p("plant.stroke_min");
    m.geometry.stroke_max = p("plant.stroke_max");
    m.mass.m_p = p("plant.m_p");
    m.mass.com_p = hexapod_plant::Vec3(0.0, 0.0, p("plant.com_pz"));
    m.mass.inertia_p = hexapod_plant::Vec3(p("plant.ixx_p"), p("plant.iyy_p"), p("plant.izz_p"));
    m.mass.m_stator = p("plant.m_stator");
    m.mass.stator_com = p("plant.stator_com");
    m.mass.stator_it = p("plant.stator_it");
    m.mass.stator_ia = p("plant.stator_ia");
    m.mass.m_slider = p("plant.m_slider");
    m.mass.slider_com = p("plant.slider_com");
    m.mass.slider_it = p("plant.slider_it");
    m.mass.slider_ia = p("plant.slider_ia");
    m.friction.enabled = p("plant.friction") != 0.0;
    m.friction.f1_alpha = p("plant.f1_alpha");
    m.friction.f1_beta = p("plant.f1_beta");
    m.friction.width_lin = p("plant.sgn_width_mps");
    m.friction.width_ang = p("plant.sgn_width_radps");
  }
  cfg.x0 << p("plant.dx0"), p("plant.dy0"), p("plant.z_home") + p("plant.dz0"), p("plant.dyaw0"),
      p("plant.dpitch0"), p("plant.droll0");
  cfg.effort_limit = p("drive.effort_limit");
  cfg.force_time_constant_s = p("drive.force_time_constant_s");
  cfg.position_noise_m = p("drive.position_noise_m");
  cfg.position_resolution_m = p("drive.position_resolution_m");
  {
    // The initial pose must be one the struts can reach.
    const hexapod_plant::Hexapod model(cfg.model);
    const hexapod_plant::State s0 = hexapod_plant::state_from_pose(cfg.x0);
    const hexapod_plant::Vec6 L = model.kinematics(s0.q.toRotationMatrix(), s0.r).length;
    for (int j = 0; j < 6; ++j) {
      if (!(L[j] >= cfg.model.geometry.stroke_min && L[j] <= cfg.model.geometry.stroke_max)) {
        return cli.error("the initial pose puts strut %d at %.4f m, outside the stroke [%g, %g] m",
                         j + 1, L[j], cfg.model.geometry.stroke_min, cfg.model.geometry.stroke_max);
      }
    }
  }
  if (cli.check_only()) return 0;

  hexapod_plant::Stats stats;
  return cli.run(
      [&](plant_process::CommandLine::Session& s) {
        return hexapod_plant::run(cfg, s.bus, s.log, s.ground_truth, s.stop, stats);
      },
      stats,
      [&] {
        char b[256];
        std::snprintf(b, sizeof b,
                      ", \"effort_limited_cycles\": %llu, \"energy_J_final\": %.12g, "
                      "\"peak_force_N\": %.12g, \"peak_speed_mps\": %.12g",
                      static_cast<unsigned long long>(stats.effort_limited_cycles),
                      stats.energy_final_j, stats.peak_force_n, stats.peak_speed_mps);
        return std::string(b);
      });
}

// arm2-plant: the plant simulator process of the vertical 2-link arm (seed 000) - its two drives
// (CANopen nodes 1 and 2, CiA 402 cyclic synchronous torque) and its mechanics - on one bus.
//
//   arm2-plant [--bus URI] [--mode lockstep|realtime] [--duration S] [--seed N] [--log FILE]
//              [--stats FILE] [--progress] [--set KEY=VALUE]... [--list-params]
//              [--check-params] [--log-level LEVEL]
//
// The command line, the checks (status 2 before the bus is opened), the bus/mode rules, the
// progress lines and the exit statuses are those of every plant process
// (plant_sim/process, plant_process/command_line.hpp).
//
// Files:
//   --log FILE    ground truth, one row per control cycle at t_k (after the integration of the
//                 previous interval), columns
//                 cycle,t_s,q1,q2,qd1,qd2,tau1_applied,tau2_applied,tau1_actual,tau2_actual,
//                 x_ee,y_ee,state1,state2
//                 and, with plant.contact != 0 only, fx,fy,fn,depth,fs_x,fs_y
//                 q, qd: true joint state [rad, rad/s]; tau_applied: the drive's torque setpoint
//                 latched at t_k for [t_k, t_k+1) after the effort limit (0 with torque off);
//                 tau_actual: the torque acting at t_k (output of the first-order response);
//                 x_ee, y_ee: tip of link 2 [m]; state: protocol::Cia402State number after the
//                 latch (0 not ready to switch on, 1 switch on disabled, 2 ready to switch on,
//                 3 switched on, 4 operation enabled, 5 quick stop active, 6 fault reaction
//                 active, 7 fault). Numbers with %.12g. Bit-for-bit reproducible in lockstep.
//   --stats FILE  JSON at exit: {"status": "ok" | "fault: <reason>", "cycles", "watchdog_faults",
//                 "emcy_sent", "commands_rejected", "missed_command_cycles", "energy_J_final"}
//                 (missed_command_cycles: cycles in which a drive in NMT Operational latched
//                 without a valid command; energy_J_final: kinetic + potential energy of the
//                 final state, potential zero at the height of the base).
//   --progress    "progress <t_s> <duration_s>" on stdout about 20 times a second of wall time
//                 and once at the end; the first line (t_s = 0) is printed once the plant is on
//                 the bus and has sent its boot-up messages, so a runner can start the firmware
//                 after it. Nothing else goes to stdout; the log goes to stderr.
//
// Sensors (documented choices):
//   - encoder: 2^drive.encoder_bits counts per revolution (default 2^20 = 1048576, i.e.
//     5.99e-6 rad per count), the position rounded to the nearest count (drive_model.hpp);
//   - noise: drive.position_noise_rad is the standard deviation of Gaussian noise added to the
//     angle before the quantisation, drawn from std::mt19937_64 seeded with --seed (axis 1 then
//     axis 2 each cycle; none drawn when the std is 0), so runs are reproducible;
//   - velocity: difference quotient of two consecutive encoder readings over the time between
//     them (lockstep: exactly plant.period_s; real time: the measured SYNC interval); 0 in the
//     first cycle;
//   - effort in the feedback: the actual torque tau_actual.
//   - force sensor (plant.contact != 0 only): the force on the tip of the compliant surface
//     (contact_surface.hpp) at t_k plus optional seeded Gaussian noise (its own generator,
//     seeded from --seed, so the position noise draws are the same as without it), sent as the
//     frame of firmware/apps/arm2_impedance/force_sensor_frame.hpp (id 0x1A0) after SYNC and
//     before the drives' feedback.
// Heartbeats: every drive produces one every 100 ms on the plant's time base; both fall due in
// the same cycle. With drive.heartbeat_pacing=1 they are held once cycling and released one per
// cycle after the commands (plant_process::LoopConfig::heartbeat_pacing), so a heartbeat cycle
// carries one heartbeat instead of two (a heartbeat then lags its due time by at most a cycle).
//
// Exit status: 0 the run ended normally (every drive stopped by NMT, or the duration ran out);
// 1 a fault (the reason is in the stats and on stderr); 2 bad command line or parameters;
// 3 the bus could not be opened.
#include <cstdio>
#include <numbers>
#include <string>

#include "arm2_plant.hpp"
#include "plant_process/command_line.hpp"

namespace {

constexpr double kPi = std::numbers::pi;

// Defaults: seed 000's true plant (plant::Arm2Params) and the drive values of the contract.
const hal::ParamSpec kParams[] = {
    {"plant.m1", "kg", 8.344, 0.01, 1000.0, false, "mass of link 1 (uniform rod)"},
    {"plant.m2", "kg", 0.348, 0.01, 1000.0, false, "mass of link 2 (uniform rod)"},
    {"plant.l1", "m", 0.25, 0.01, 10.0, false, "length of link 1"},
    {"plant.l2", "m", 0.21, 0.01, 10.0, false, "length of link 2"},
    {"plant.friction", "bool", 1, 0, 1, true, "joint friction of eq. (38) on (1) or off (0)"},
    {"plant.fc1", "N*m", 0.025, 0.0, 100.0, false, "Coulomb friction level, joint 1"},
    {"plant.fc2", "N*m", 0.02, 0.0, 100.0, false, "Coulomb friction level, joint 2"},
    {"plant.fs1", "N*m", 0.04, 0.0, 100.0, false, "static (breakaway) friction level, joint 1"},
    {"plant.fs2", "N*m", 0.035, 0.0, 100.0, false, "static (breakaway) friction level, joint 2"},
    {"plant.qds", "rad/s", 0.001, 0.0, 100.0, false,
     "Stribeck velocity of both joints (0: no Stribeck curve)"},
    {"plant.sigma1", "N*m*s/rad", 0.005, 0.0, 100.0, false, "viscous friction, joint 1"},
    {"plant.sigma2", "N*m*s/rad", 0.004, 0.0, 100.0, false, "viscous friction, joint 2"},
    {"plant.q1_0", "rad", -kPi / 2, -10.0, 10.0, false,
     "initial angle of link 1 from the horizontal (-pi/2: hanging down)"},
    {"plant.q2_0", "rad", 0.0, -10.0, 10.0, false, "initial angle of link 2 relative to link 1"},
    plant_process::params::dt(1e-4),
    plant_process::params::period(0.001),
    plant_process::params::command_deadline(0.0008),
    plant_process::params::lockstep_guard(),
    plant_process::params::boot_guard(),
    {"drive.effort_limit", "N*m", 20.0, 0.0, 1000.0, false, "torque limit of each drive"},
    {"drive.torque_time_constant_s", "s", 0.0005, 0.0, 1.0, false,
     "first-order torque response time constant (0: ideal)"},
    {"drive.encoder_bits", "count", 20, 8, 30, true,
     "encoder resolution: 2^bits counts per revolution"},
    {"drive.position_noise_rad", "rad", 0.0, 0.0, 1.0, false,
     "std of the seeded Gaussian noise on the measured position"},
    plant_process::params::watchdog_cycles(),
    plant_process::params::quick_stop_cycles(),
    plant_process::params::fd_feedback(false),
    plant_process::params::heartbeat_pacing(),
    // Links that are not uniform rods (seed 002's arm); 0 keeps the uniform-rod value.
    {"plant.lc1", "m", 0.0, 0.0, 10.0, false,
     "joint 1 to the centre of mass of link 1 (0: l1 / 2, uniform rod)"},
    {"plant.lc2", "m", 0.0, 0.0, 10.0, false,
     "joint 2 to the centre of mass of link 2 (0: l2 / 2, uniform rod)"},
    {"plant.i1", "kg*m^2", 0.0, 0.0, 1000.0, false,
     "inertia of link 1 about its centre of mass (0: m1 l1^2 / 12, uniform rod)"},
    {"plant.i2", "kg*m^2", 0.0, 0.0, 1000.0, false,
     "inertia of link 2 about its centre of mass (0: m2 l2^2 / 12, uniform rod)"},
    {"plant.g", "m/s^2", 9.81, 0.0, 100.0, false, "gravity"},
    // Compliant surface at the tip and the force-sensor node (seed 002 scenarios).
    {"plant.contact", "1", 0, 0, 3, true,
     "compliant surface: 0 none (no sensor frame), 1 cylinder, 2 triangular prism, 3 sine floor"},
    {"plant.contact.cx", "m", 0.6, -10.0, 10.0, false, "surface centre x (sine: phase origin)"},
    {"plant.contact.cy", "m", 0.0, -10.0, 10.0, false, "surface centre y (sine: mean height)"},
    {"plant.contact.size", "m", 0.12, 0.001, 10.0, false,
     "cylinder radius, core triangle circumradius or sine amplitude"},
    {"plant.contact.wavelength", "m", 0.25, 0.001, 100.0, false, "wavelength of the sine floor"},
    {"plant.contact.corner_radius", "m", 0.03, 0.0, 10.0, false,
     "rounding radius of the triangular prism's edges"},
    {"plant.contact.stiffness", "N/m", 1e4, 0.0, 1e8, false, "surface stiffness K"},
    {"plant.contact.damping", "N*s/m", 30.0, 0.0, 1e6, false, "surface damping D"},
    {"plant.contact.friction", "1", 0.0, 0.0, 2.0, false,
     "sliding friction coefficient at the tip"},
    {"plant.contact.sensor_noise_N", "N", 0.0, 0.0, 100.0, false,
     "std of the force sensor's Gaussian noise per component (seeded with --seed)"},
};

}  // namespace

int main(int argc, char** argv) {
  plant_process::CommandLine cli({"arm2-plant", kParams, "seed of the position noise (default 0)"});
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  if (cli.check_only()) return 0;
  auto p = [&](const char* key) { return cli.value(key); };

  arm2_plant::Config cfg;
  cli.fill(cfg);
  cfg.arm =
      plant::Arm2Params::uniform_rods(p("plant.m1"), p("plant.m2"), p("plant.l1"), p("plant.l2"));
  if (p("plant.lc1") > 0.0) cfg.arm.lc1 = p("plant.lc1");
  if (p("plant.lc2") > 0.0) cfg.arm.lc2 = p("plant.lc2");
  if (p("plant.i1") > 0.0) cfg.arm.i1 = p("plant.i1");
  if (p("plant.i2") > 0.0) cfg.arm.i2 = p("plant.i2");
  cfg.arm.g = p("plant.g");
  cfg.contact.shape = static_cast<int>(p("plant.contact"));
  cfg.contact.center = Eigen::Vector2d(p("plant.contact.cx"), p("plant.contact.cy"));
  cfg.contact.size = p("plant.contact.size");
  cfg.contact.wavelength = p("plant.contact.wavelength");
  cfg.contact.corner_radius = p("plant.contact.corner_radius");
  cfg.contact.stiffness = p("plant.contact.stiffness");
  cfg.contact.damping = p("plant.contact.damping");
  cfg.contact.friction = p("plant.contact.friction");
  cfg.contact.sensor_noise_n = p("plant.contact.sensor_noise_N");
  cfg.arm.friction_enabled = p("plant.friction") != 0.0;
  cfg.arm.fc = Eigen::Vector2d(p("plant.fc1"), p("plant.fc2"));
  cfg.arm.fs = Eigen::Vector2d(p("plant.fs1"), p("plant.fs2"));
  cfg.arm.qd_s = Eigen::Vector2d(p("plant.qds"), p("plant.qds"));
  cfg.arm.sigma = Eigen::Vector2d(p("plant.sigma1"), p("plant.sigma2"));
  cfg.q0 = Eigen::Vector2d(p("plant.q1_0"), p("plant.q2_0"));
  cfg.effort_limit = p("drive.effort_limit");
  cfg.torque_time_constant_s = p("drive.torque_time_constant_s");
  cfg.encoder_bits = static_cast<int>(p("drive.encoder_bits"));
  cfg.position_noise_rad = p("drive.position_noise_rad");

  arm2_plant::Stats stats;
  return cli.run(
      [&](plant_process::CommandLine::Session& s) {
        return arm2_plant::run(cfg, s.bus, s.log, s.ground_truth, s.stop, stats);
      },
      stats,
      [&] {
        char b[64];
        std::snprintf(b, sizeof b, ", \"energy_J_final\": %.12g", stats.energy_final_j);
        return std::string(b);
      });
}

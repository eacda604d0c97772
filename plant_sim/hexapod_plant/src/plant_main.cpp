// hexapod-plant: the plant simulator process of the seed 003 hexapod - its six drives (CANopen
// nodes 1..6, CiA 402 cyclic synchronous torque mode carrying strut forces [N] and strut lengths
// [m]) and its mechanics (mechanics.hpp, GEOMETRY.md) - on one bus.
//
//   hexapod-plant [--bus URI] [--mode lockstep|realtime] [--duration S] [--seed N] [--log FILE]
//                 [--stats FILE] [--progress] [--set KEY=VALUE]... [--list-params]
//                 [--check-params] [--log-level LEVEL]
//
// The command line, the checks (status 2 before the bus is opened), the bus/mode rules, the
// progress lines and the exit statuses are those of arm2-plant (plant_sim/arm2_plant).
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
#include <signal.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <numbers>
#include <string>
#include <vector>

#include "hal/platform.hpp"
#include "hal_linux/bus_factory.hpp"
#include "hal_linux/params.hpp"
#include "hal_linux/stderr_log.hpp"
#include "hexapod_plant/plant.hpp"

namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }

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
    {"plant.dt", "s", 2.5e-5, 1e-6, 1e-3, false,
     "largest integration step (RK4; the period is split into equal steps)"},
    {"plant.period_s", "s", 0.0005, 1e-4, 0.1, false, "control period T (SYNC period)"},
    {"plant.command_deadline_s", "s", 0.0004, 0.0, 0.1, false,
     "lockstep, timing model on: commands on the bus later than this after SYNC are late "
     "(default 0.8 T)"},
    {"plant.lockstep_guard_s", "s", 2.0, 0.001, 3600.0, false,
     "lockstep: wall-clock wait for the commands of a cycle before it counts as missed"},
    {"plant.boot_guard_s", "s", 10.0, 0.01, 3600.0, false,
     "wall-clock wait for NMT start (and in real time for the first SYNC after it)"},
    // Drives.
    {"drive.effort_limit", "N", 300.0, 0.0, 10000.0, false,
     "force limit of each drive (contract 230 N peak, raised to 300 N: feedback headroom)"},
    {"drive.force_time_constant_s", "s", 1e-4, 0.0, 1.0, false,
     "first-order force response time constant (0: ideal)"},
    {"drive.position_noise_m", "m", 5e-6, 0.0, 0.01, false,
     "std of the seeded Gaussian noise of the Hall sensors"},
    {"drive.position_resolution_m", "m", 1e-6, 0.0, 0.001, false,
     "Hall-sensor quantisation step (0: none)"},
    {"drive.watchdog_cycles", "count", 10, 1, 100000, true,
     "cycles without a valid command before an enabled drive faults"},
    {"drive.quick_stop_cycles", "count", 10, 0, 100000, true, "quick stop ramp length"},
    {"drive.fd_feedback", "bool", 1, 0, 1, true,
     "1: one CAN FD feedback frame per drive (0x380+n) instead of two classical ones"},
};

void usage(FILE* out) {
  std::fprintf(out,
               "usage: hexapod-plant [--bus URI] [--mode lockstep|realtime] [--duration S] "
               "[--seed N]\n"
               "                  [--log FILE] [--stats FILE] [--progress] [--set KEY=VALUE]...\n"
               "                  [--list-params] [--check-params] [--log-level LEVEL]\n"
               "  --bus URI        %s\n"
               "  --mode M         lockstep (default: the plant is the time master) or realtime\n"
               "  --duration S     run length in seconds (default 5); the plant stops at S + 2 s\n"
               "  --seed N         seed of the position noise (default 0)\n"
               "  --log FILE       ground-truth CSV, one row per control cycle\n"
               "  --stats FILE     JSON statistics written at exit\n"
               "  --progress       'progress <t_s> <duration_s>' lines on stdout\n"
               "  --set KEY=VALUE  override a parameter (see --list-params)\n"
               "  --check-params   validate the --set values and exit (status 0: all valid)\n",
               hal_linux::bus_uri_help());
}

bool parse_u64(const char* text, std::uint64_t* out) {
  if (text == nullptr || *text < '0' || *text > '9') return false;
  errno = 0;
  char* end = nullptr;
  const unsigned long long v = std::strtoull(text, &end, 10);
  if (errno != 0 || *end != '\0') return false;
  *out = v;
  return true;
}

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", static_cast<unsigned>(c));
      out += b;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

bool write_stats(std::FILE* f, const hexapod_plant::Stats& s) {
  std::fprintf(f,
               "{\"status\": %s, \"cycles\": %llu, \"watchdog_faults\": %llu, \"emcy_sent\": %llu, "
               "\"commands_rejected\": %llu, \"missed_command_cycles\": %llu, "
               "\"effort_limited_cycles\": %llu, \"energy_J_final\": %.12g, "
               "\"peak_force_N\": %.12g, \"peak_speed_mps\": %.12g}\n",
               json_string(s.status).c_str(), static_cast<unsigned long long>(s.cycles),
               static_cast<unsigned long long>(s.watchdog_faults),
               static_cast<unsigned long long>(s.emcy_sent),
               static_cast<unsigned long long>(s.commands_rejected),
               static_cast<unsigned long long>(s.missed_command_cycles),
               static_cast<unsigned long long>(s.effort_limited_cycles), s.energy_final_j,
               s.peak_force_n, s.peak_speed_mps);
  return std::fclose(f) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string bus_uri = "auto";
  std::string mode = "lockstep";
  std::string log_path;
  std::string stats_path;
  std::vector<std::string> sets;
  double duration = 5.0;
  std::uint64_t seed = 0;
  bool progress = false;
  bool list = false;
  bool check = false;
  hal::LogLevel level = hal::LogLevel::kInfo;

  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      usage(stdout);
      return 0;
    }
    if (a == "--progress") {
      progress = true;
      continue;
    }
    if (a == "--list-params") {
      list = true;
      continue;
    }
    if (a == "--check-params") {
      check = true;
      continue;
    }
    const bool takes_value = a == "--bus" || a == "--mode" || a == "--duration" || a == "--seed" ||
                             a == "--log" || a == "--stats" || a == "--set" || a == "--log-level";
    if (!takes_value) {
      std::fprintf(stderr, "hexapod-plant: unknown argument '%s' (see --help)\n", a.c_str());
      return 2;
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr, "hexapod-plant: %s needs a value\n", a.c_str());
      return 2;
    }
    const char* v = argv[++i];
    if (a == "--bus") {
      bus_uri = v;
    } else if (a == "--mode") {
      mode = v;
      if (mode != "lockstep" && mode != "realtime") {
        std::fprintf(stderr, "hexapod-plant: --mode takes lockstep or realtime, not '%s'\n", v);
        return 2;
      }
    } else if (a == "--duration") {
      if (!hal_linux::parse_number(v, &duration) || !(duration > 0.0) || duration > 1e6) {
        std::fprintf(stderr, "hexapod-plant: --duration takes seconds in (0, 1e6], not '%s'\n", v);
        return 2;
      }
    } else if (a == "--seed") {
      if (!parse_u64(v, &seed)) {
        std::fprintf(stderr, "hexapod-plant: --seed takes an unsigned 64-bit integer, not '%s'\n",
                     v);
        return 2;
      }
    } else if (a == "--log") {
      log_path = v;
    } else if (a == "--stats") {
      stats_path = v;
    } else if (a == "--set") {
      sets.emplace_back(v);
    } else if (a == "--log-level") {
      if (!hal_linux::parse_log_level(v, &level)) {
        std::fprintf(stderr,
                     "hexapod-plant: unknown log level '%s' (debug, info, warning, error)\n", v);
        return 2;
      }
    }
  }

  if (list) {
    std::fputs(hal_linux::format_param_table(kParams).c_str(), stdout);
    return 0;
  }
  hal_linux::ParamValues pv;
  std::string error;
  if (!hal_linux::apply_param_overrides(kParams, sets, &pv, &error)) {
    std::fprintf(stderr, "hexapod-plant: %s\n", error.c_str());
    return 2;
  }
  auto p = [&](const char* key) {
    return pv.values[static_cast<std::size_t>(hal::find_param(kParams, key))];
  };
  if (p("plant.dt") > p("plant.period_s")) {
    std::fprintf(stderr,
                 "hexapod-plant: parameter 'plant.dt' = %g is larger than plant.period_s = %g\n",
                 p("plant.dt"), p("plant.period_s"));
    return 2;
  }
  // Not given: 0.8 of the period (the default value is 0.8 of the default period).
  const bool deadline_given =
      pv.overridden[static_cast<std::size_t>(hal::find_param(kParams, "plant.command_deadline_s"))];
  const double deadline =
      deadline_given ? p("plant.command_deadline_s") : 0.8 * p("plant.period_s");
  if (deadline > p("plant.period_s")) {
    std::fprintf(stderr,
                 "hexapod-plant: parameter 'plant.command_deadline_s' = %g is larger than "
                 "plant.period_s = %g\n",
                 p("plant.command_deadline_s"), p("plant.period_s"));
    return 2;
  }

  hexapod_plant::Config cfg;
  cfg.lockstep = mode == "lockstep";
  cfg.duration_s = duration;
  cfg.seed = seed;
  cfg.progress = progress;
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
  cfg.dt = p("plant.dt");
  cfg.period_s = p("plant.period_s");
  cfg.command_deadline_s = deadline;
  cfg.lockstep_guard_s = p("plant.lockstep_guard_s");
  cfg.boot_guard_s = p("plant.boot_guard_s");
  cfg.effort_limit = p("drive.effort_limit");
  cfg.force_time_constant_s = p("drive.force_time_constant_s");
  cfg.position_noise_m = p("drive.position_noise_m");
  cfg.position_resolution_m = p("drive.position_resolution_m");
  cfg.watchdog_cycles = static_cast<std::uint32_t>(p("drive.watchdog_cycles"));
  cfg.quick_stop_cycles = static_cast<std::uint32_t>(p("drive.quick_stop_cycles"));
  cfg.fd_feedback = p("drive.fd_feedback") != 0.0;
  {
    // The initial pose must be one the struts can reach.
    const hexapod_plant::Hexapod model(cfg.model);
    const hexapod_plant::State s0 = hexapod_plant::state_from_pose(cfg.x0);
    const hexapod_plant::Vec6 L = model.kinematics(s0.q.toRotationMatrix(), s0.r).length;
    for (int j = 0; j < 6; ++j) {
      if (!(L[j] >= cfg.model.geometry.stroke_min && L[j] <= cfg.model.geometry.stroke_max)) {
        std::fprintf(stderr,
                     "hexapod-plant: the initial pose puts strut %d at %.4f m, outside the stroke "
                     "[%g, %g] m\n",
                     j + 1, L[j], cfg.model.geometry.stroke_min, cfg.model.geometry.stroke_max);
        return 2;
      }
    }
  }
  if (check) return 0;

  // The bus URI's clock against the mode, before anything is opened.
  hal_linux::BusUri uri;
  if (!hal_linux::parse_bus_uri(bus_uri, &uri, &error)) {
    std::fprintf(stderr, "hexapod-plant: %s\n", error.c_str());
    return 2;
  }
  if (uri.kind == hal_linux::BusKind::kSim && cfg.lockstep && !uri.sim.virtual_time) {
    std::fprintf(stderr,
                 "hexapod-plant: lockstep needs a bus with a virtual clock the plant can drive: "
                 "'%s' has the real clock (use sim:NAME,clock=virtual, or --mode realtime)\n",
                 bus_uri.c_str());
    return 2;
  }
  if (uri.kind == hal_linux::BusKind::kSim && !cfg.lockstep && uri.sim.virtual_time) {
    std::fprintf(stderr,
                 "hexapod-plant: realtime needs a bus on the real clock: '%s' has clock=virtual, "
                 "which only a lockstep time master advances\n",
                 bus_uri.c_str());
    return 2;
  }

  std::FILE* gt = nullptr;
  std::vector<char> gt_buffer;
  if (!log_path.empty()) {
    gt = std::fopen(log_path.c_str(), "w");
    if (gt == nullptr) {
      std::fprintf(stderr, "hexapod-plant: cannot write --log '%s': %s\n", log_path.c_str(),
                   std::strerror(errno));
      return 2;
    }
    gt_buffer.resize(1U << 20);  // once: the rows never make stdio allocate
    std::setvbuf(gt, gt_buffer.data(), _IOFBF, gt_buffer.size());
  }
  std::FILE* stats_file = nullptr;
  if (!stats_path.empty()) {
    stats_file = std::fopen(stats_path.c_str(), "w");
    if (stats_file == nullptr) {
      std::fprintf(stderr, "hexapod-plant: cannot write --stats '%s': %s\n", stats_path.c_str(),
                   std::strerror(errno));
      if (gt != nullptr) std::fclose(gt);
      return 2;
    }
  }

  hal_linux::StderrLogSink log("hexapod-plant", level);
  hal_linux::BusSelection sel;
  if (!hal_linux::open_bus(bus_uri, &sel, &error)) {
    std::fprintf(stderr, "hexapod-plant: cannot open bus '%s': %s\n", bus_uri.c_str(),
                 error.c_str());
    if (gt != nullptr) std::fclose(gt);
    if (stats_file != nullptr) std::fclose(stats_file);
    return 3;
  }
  // --bus auto resolves only now; the same checks on what was opened.
  const bool virt = sel.sim != nullptr && sel.sim->virtual_time();
  const char* refuse = nullptr;
  if (cfg.lockstep && sel.sim != nullptr && !virt) {
    refuse = "lockstep needs a virtual-clock sim bus (sim:NAME,clock=virtual) or SocketCAN";
  } else if (!cfg.lockstep && virt) {
    refuse = "realtime needs a bus on the real clock";
  }
  if (refuse != nullptr) {
    std::fprintf(stderr, "hexapod-plant: %s; '%s' opened %s\n", refuse, bus_uri.c_str(),
                 sel.uri.c_str());
    if (gt != nullptr) std::fclose(gt);
    if (stats_file != nullptr) std::fclose(stats_file);
    return 2;
  }

  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  hexapod_plant::Stats stats;
  const int rc = hexapod_plant::run(cfg, sel, log, gt, g_stop, stats);
  if (gt != nullptr && std::fclose(gt) != 0) {
    std::fprintf(stderr, "hexapod-plant: writing --log '%s' failed\n", log_path.c_str());
  }
  if (stats_file != nullptr && !write_stats(stats_file, stats)) {
    std::fprintf(stderr, "hexapod-plant: writing --stats '%s' failed\n", stats_path.c_str());
  }
  return rc;
}

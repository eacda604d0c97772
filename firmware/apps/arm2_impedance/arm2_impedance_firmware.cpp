// Firmware image `arm2-impedance-firmware`: seed 002's 2-joint arm pressing on a compliant
// surface, on two CiA 402 torque drives (nodes 1 and 2) and a force-sensor node (frame 0x1A0,
// force_sensor_frame.hpp). The cyclic executive (runtime::CyclicExecutive) boots and enables
// the drives and runs the law chosen by controller.law:
//   0 impedance-es      seed 002's law (21) with the observer (18)-(19) and extremum seeking
//   1 impedance-fixed   the same with extremum seeking off (l = controller.ell0)
//   2 torque-impedance  torque-based impedance on the measured contact force (baseline)
// The reference is the CPG (2)-(13) on the task (task.*: circle, triangle or sine surface,
// desired force task.contact_force_N). Only the baseline reads the force sensor; the tap on the
// bus (ForceTap) keeps the sensor's frames out of the executive in every case.
// Exit status 0 only for a clean run.
#include "arm2_impedance_firmware.hpp"

#include "runtime/image_params.hpp"

#include <numbers>

namespace arm2_impedance {

namespace {

constexpr double kPi = std::numbers::pi;

// Defaults: Case 1 (circle) in the units of control/impedance/impedance_laws.hpp; the scenarios
// set the other cases' gains.
constexpr runtime::RuntimeParamDefaults kRuntime{.flight_recorder_cycles =
                                                     static_cast<double>(kFlightRecorderCycles)};

constexpr hal::ParamSpec kOwnParams[] = {
    {"controller.law", "1", 0, 0, 2, true,
     "0 impedance-es (seed 002), 1 impedance-fixed (no extremum seeking), 2 torque-impedance"},
    {"controller.model.m1", "kg", 3.5, 0.01, 100, false, "nominal mass of link 1 (seed 002)"},
    {"controller.model.m2", "kg", 3.5, 0.01, 100, false, "nominal mass of link 2"},
    {"controller.model.d1", "m", 0.25, 0.0, 10, false, "joint 1 to centre of mass of link 1"},
    {"controller.model.d2", "m", 0.25, 0.0, 10, false, "joint 2 to centre of mass of link 2"},
    {"controller.model.i1", "kg*m^2", 1.3, 0.0, 100, false, "inertia of link 1"},
    {"controller.model.i2", "kg*m^2", 1.9, 0.0, 100, false, "inertia of link 2"},
    {"controller.model.l1", "m", 0.52, 0.01, 10, false, "length of link 1"},
    {"controller.model.l2", "m", 0.52, 0.01, 10, false, "length of link 2"},
    {"controller.model.g", "m/s^2", 9.8, 0.0, 100, false, "gravity of the model"},
    {"controller.kz", "N*m*s/rad", 320, 0, 1e6, false, "K_z of (21) (both joints)"},
    {"controller.kg", "N*m", 1.1, 0, 1e4, false, "k_g of (21)"},
    {"controller.boundary_layer", "rad/s", 0.02, 0, 100, false,
     "phi of sat(z / phi) in place of sgn(z) (0: the printed sgn)"},
    {"controller.pd", "1", 52, 0.001, 1e6, false, "P_d of (16)-(17) (both joints)"},
    {"controller.dd", "1", 0.75, 0.001, 1e6, false, "D_d of (16)-(17) (both joints)"},
    {"controller.c1", "1", 1e5, 0, 1e9, false, "c1 of the force weight (15)"},
    {"controller.c2", "1", 2e5, 0.001, 1e9, false, "c2 of (15)"},
    {"controller.fw_l1", "N^2", 1e4, 1e-6, 1e12, false, "l1 of (15)"},
    {"controller.fw_l2", "1", 1.0, -100, 100, false, "l2 of (15)"},
    {"controller.ell0", "s/(kg*m^2)", 0.0015, 1e-5, 10, false, "initial observer gain l"},
    {"controller.es.a", "s/(kg*m^2)", 1e-4, 0, 10, false, "ES probe amplitude a"},
    {"controller.es.omega", "rad/s", 31.4159, 0, 1e4, false, "ES probe frequency"},
    {"controller.es.omega_h", "rad/s", 5, 0, 1e4, false, "ES high-pass corner"},
    {"controller.es.omega_l", "rad/s", 10, 0, 1e4, false, "ES demodulation low-pass corner"},
    {"controller.es.k", "1", -1000, -1e9, 1e9, false, "ES integrator gain (< 0 descends J)"},
    {"controller.es.phase", "rad", 0, -10, 10, false,
     "ES demodulation phase lag phi: a sin(w t - phi) (0: the probe itself, as printed)"},
    {"controller.es.ell_min", "s/(kg*m^2)", 1e-3, 1e-6, 10, false, "lower bound of l"},
    {"controller.es.ell_max", "s/(kg*m^2)", 0.02, 1e-6, 10, false, "upper bound of l"},
    {"controller.es.start_s", "s", 1.0, 0, 1e6, false,
     "extremum seeking starts this long after the start of RUN"},
    {"controller.cost.window", "count", 100, 1, 2048, true, "samples of the window of (14)"},
    {"controller.cost.lambda", "1", 0.99999, 0, 1, false, "lambda of (14)"},
    {"controller.cost.alpha", "1", 0, 0, 1e6, false, "alpha of (14)"},
    {"controller.cpg.g", "1/s", 20, 0.01, 1e4, false, "CPG convergence gains g_j = g_0"},
    {"controller.cpg.harmonics", "count", 12, 1, 64, true, "oscillators N of (2)"},
    {"controller.effort_limit", "N*m", 400, 0, 2000, false, "torque clamp of the laws"},
    {"task.shape", "1", 1, 1, 3, true, "1 circle (cylinder), 2 triangle (prism), 3 sine floor"},
    {"task.cx", "m", 0.6, -10, 10, false, "surface centre x"},
    {"task.cy", "m", 0.0, -10, 10, false, "surface centre y"},
    {"task.size", "m", 0.12, 0.001, 10, false,
     "radius, core triangle circumradius or sine amplitude"},
    {"task.wavelength", "m", 0.25, 0.001, 100, false, "wavelength of the sine floor"},
    {"task.corner_radius", "m", 0.03, 0, 10, false,
     "triangle: rounding radius of the prism's edges (more than F_d / task.stiffness)"},
    {"task.travel", "m", 0.12, 0, 10, false, "sine task: x sweep amplitude"},
    {"task.period_s", "s", 2.0, 0.1, 1000, false, "one lap or sweep of the path"},
    {"task.stiffness", "N/m", 1e4, 1, 1e9, false, "the firmware's value of the surface stiffness"},
    {"task.contact_force_N", "N", 100, 0, 1000, false, "desired contact force F_d"},
    {"task.elbow", "1", -1, -1, 1, true, "sign of q2 in the inverse kinematics (-1 or 1)"},
};

constexpr auto kParams = runtime::join_params(runtime::runtime_param_specs(kRuntime), kOwnParams);

double flight_storage[kFlightRecorderCycles * kRecordColumns];

}  // namespace

std::span<const hal::ParamSpec> param_specs() { return kParams; }

runtime::ExecutiveConfig executive_config(const hal::Platform& p) {
  return runtime::executive_config_from_params(p, 2);
}

control::impedance::ImpedanceParams law_params(const hal::Platform& p) {
  using namespace control::impedance;
  ImpedanceParams r;
  r.model.m1 = p.param("controller.model.m1");
  r.model.m2 = p.param("controller.model.m2");
  r.model.d1 = p.param("controller.model.d1");
  r.model.d2 = p.param("controller.model.d2");
  r.model.i1 = p.param("controller.model.i1");
  r.model.i2 = p.param("controller.model.i2");
  r.model.l1 = p.param("controller.model.l1");
  r.model.l2 = p.param("controller.model.l2");
  r.model.g = p.param("controller.model.g");
  r.task.shape = static_cast<TaskShape>(static_cast<int>(p.param("task.shape")));
  r.task.center = Eigen::Vector2d(p.param("task.cx"), p.param("task.cy"));
  r.task.size = p.param("task.size");
  r.task.wavelength = p.param("task.wavelength");
  r.task.corner_radius = p.param("task.corner_radius");
  r.task.travel = p.param("task.travel");
  r.task.period_s = p.param("task.period_s");
  r.task.stiffness = p.param("task.stiffness");
  r.task.contact_force = p.param("task.contact_force_N");
  r.task.elbow = p.param("task.elbow") < 0.0 ? -1 : 1;
  r.harmonics = static_cast<std::size_t>(p.param("controller.cpg.harmonics"));
  r.cpg_g = p.param("controller.cpg.g");
  r.cpg_g0 = r.cpg_g;
  r.kz = Eigen::Vector2d::Constant(p.param("controller.kz"));
  r.kg = p.param("controller.kg");
  r.boundary_layer = p.param("controller.boundary_layer");
  r.pd = Eigen::Vector2d::Constant(p.param("controller.pd"));
  r.dd = Eigen::Vector2d::Constant(p.param("controller.dd"));
  r.force_weight = ForceWeight<double>{p.param("controller.c1"), p.param("controller.c2"),
                                       p.param("controller.fw_l1"), p.param("controller.fw_l2")};
  r.ell0 = p.param("controller.ell0");
  r.es.a = p.param("controller.es.a");
  r.es.omega = p.param("controller.es.omega");
  r.es.omega_h = p.param("controller.es.omega_h");
  r.es.omega_l = p.param("controller.es.omega_l");
  r.es.k = p.param("controller.es.k");
  r.es.phase = p.param("controller.es.phase");
  r.es.ell_min = p.param("controller.es.ell_min");
  r.es.ell_max = p.param("controller.es.ell_max");
  r.es_start_s = p.param("controller.es.start_s");
  r.cost_window = static_cast<std::size_t>(p.param("controller.cost.window"));
  r.cost_lambda = p.param("controller.cost.lambda");
  r.cost_alpha = p.param("controller.cost.alpha");
  r.effort_limit = p.param("controller.effort_limit");
  return r;
}

hal::CanStatus ForceTap::receive(hal::CanFrame& out, std::int64_t timeout_ns) {
  const hal::CanStatus st = inner_.receive(out, timeout_ns);
  if (st != hal::CanStatus::kOk || out.id != force_sensor::kCanId || out.extended()) return st;
  force_sensor::Reading r;
  if (force_sensor::decode(out, last_counter_, r) == force_sensor::Decode::kOk) {
    last_counter_ = r.counter;
    out_.fx = r.fx;
    out_.fy = r.fy;
    ++out_.frames;
    ++accepted_;
  } else {
    ++rejected_;
  }
  // Not the executive's: every caller waits on until its own deadline.
  return hal::CanStatus::kWouldBlock;
}

Arm2ImpedanceImage::Arm2ImpedanceImage(hal::Platform& platform, std::span<double> flight_storage)
    : outer_(platform),
      tap_(platform.bus, force_),
      platform_{tap_,
                platform.clock,
                platform.log,
                platform.param_specs,
                platform.param_values,
                platform.stop_requested,
                platform.record,
                platform.stats},
      params_(law_params(platform)),
      es_(params_, control::impedance::ImpedanceEsController::Mode::kEs),
      fixed_(params_, control::impedance::ImpedanceEsController::Mode::kFixed),
      torque_(params_, &force_),
      law_(static_cast<Law>(static_cast<int>(platform.param("controller.law")))),
      executive_(platform_, executive_config(platform), select(law_), flight_storage) {}

runtime::ControlLaw& Arm2ImpedanceImage::select(Law law) {
  switch (law) {
    case Law::kImpedanceFixed: return fixed_;
    case Law::kTorqueImpedance: return torque_;
    case Law::kImpedanceEs: break;
  }
  return es_;
}

int Arm2ImpedanceImage::run() {
  if (!es_.reference().reachable()) {
    const char* m = "task: a point of the path is out of the arm's reach";
    outer_.log.write(hal::LogLevel::kError, m, __builtin_strlen(m));
    return 1;
  }
  const int rc = executive_.run();
  if (outer_.stats != nullptr) {
    outer_.stats->integer("force_sensor_frames", static_cast<std::int64_t>(tap_.accepted()));
    outer_.stats->integer("force_sensor_rejected", static_cast<std::int64_t>(tap_.rejected()));
  }
  return rc;
}

}  // namespace arm2_impedance

std::span<const hal::ParamSpec> app_param_specs() { return arm2_impedance::param_specs(); }

int app_main(hal::Platform& platform) {
  static arm2_impedance::Arm2ImpedanceImage image(platform, arm2_impedance::flight_storage);
  return image.run();
}

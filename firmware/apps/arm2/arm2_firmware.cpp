// Firmware image `arm2-firmware`: the vertical 2-link arm of seed 000 on two CiA 402 torque
// drives (nodes 1 and 2). The cyclic executive (runtime::CyclicExecutive) boots and enables the
// drives and runs the law chosen by controller.law on the task chosen by task.kind:
//   0 pd-gravity       control::JointPdGravityController, joint PD + gravity compensation from
//                      the nominal model, tracking a quintic blend from the measured start pose
//                      into a joint sinusoid (task.kind 0)
//   1 contour-index    control::ContourIndexController, seed 000 eq. (6)-(34) on a contour
//   2 computed-torque  control::ComputedTorqueController, joint-space computed torque on the
//                      inverse kinematics (39) of the contour
//   3 tn-normal        control::TnNormalController, the same VCS law regulating eps_n
// Contours (task.kind 1 circle, 2 ellipse) follow seed 000 eq. (4); the defaults are the values of
// Section 5 (circle: kappa = 0.1 m; ellipse: beta = pi/3, kappa = (0.15, 0.1) m; both centred at
// (0.21, 0.15) m at f = 1 Hz; k = 10, K_Vt = 9, K_Pt = 20, xi_hat(0) = 12, Psi = 100, rho =
// 0.0025, m^1 = 7.8 kg, m^2 = 0.37 kg). Every law lives in the image (static storage, no heap);
// the executive gets the selected one. Exit status 0 only for a clean run; 2 when the law does
// not fit the task (nothing sent on the bus).
//
// Parameter prefixes: runtime.* (the executive; runtime.mode and runtime.run_cycles are set by
// the HIL runner), controller.* (law, gains and the nominal model), task.* (the reference).
#include "arm2_firmware.hpp"

#include "runtime/image_params.hpp"

#include <cstdint>

namespace arm2 {

namespace {

constexpr double kPi = 3.14159265358979323846;

constexpr runtime::RuntimeParamDefaults kRuntime{.flight_recorder_cycles =
                                                     static_cast<double>(kFlightRecorderCycles)};

constexpr hal::ParamSpec kOwnParams[] = {
    {"controller.kp1", "N*m/rad", 150, 0, 100'000, false, "proportional gain, joint 1"},
    {"controller.kp2", "N*m/rad", 15, 0, 100'000, false, "proportional gain, joint 2"},
    {"controller.kd1", "N*m*s/rad", 10, 0, 10'000, false, "derivative gain, joint 1"},
    {"controller.kd2", "N*m*s/rad", 0.5, 0, 10'000, false, "derivative gain, joint 2"},
    {"controller.gravity_comp", "bool", 1, 0, 1, true,
     "1: add the model's gravity torque G(q) (seed 000 Appendix)"},
    {"controller.model.m1", "kg", 7.8, 0.01, 100, false, "nominal mass of link 1 (seed 000)"},
    {"controller.model.m2", "kg", 0.37, 0.01, 100, false, "nominal mass of link 2 (seed 000)"},
    {"controller.model.l1", "m", 0.25, 0.01, 10, false, "link 1 length of the model"},
    {"controller.model.l2", "m", 0.21, 0.01, 10, false, "link 2 length of the model"},
    {"controller.law", "1", 0, 0, 3, true,
     "control law: 0 pd-gravity, 1 contour-index, 2 computed-torque, 3 tn-normal (1-3 need "
     "task.kind 1 or 2, 0 needs task.kind 0)"},
    {"controller.effort_limit_nm", "N*m", 50, 0.1, 1000, false,
     "contour laws: each joint torque is clamped to +- this (a guard, not in seed 000)"},
    {"controller.min_jacobian_det_m2", "m^2", 1e-3, 1e-6, 0.1, false,
     "contour laws: J^-1 uses |det J| at least this (l1 l2 sin q2)"},
    {"controller.elbow", "1", 0, -1, 1, true,
     "contour laws: elbow of the inverse kinematics (39), +1 or -1 (0: sign of q2 at start)"},
    {"controller.vcs.k1", "1/s", 10, 0.01, 1000, false, "k1 of seed 000 eq. (20) (k of Section 5)"},
    {"controller.vcs.k2", "1/s", 10, 0.01, 1000, false, "k2 of seed 000 eq. (24)"},
    {"controller.vcs.k3", "1/s", 10, 0.01, 1000, false, "k3 of seed 000 eq. (28), (33)"},
    {"controller.vcs.kvt", "1/s", 9, 0, 1000, false, "K_Vt of seed 000 eq. (17)"},
    {"controller.vcs.kpt", "1/s^2", 20, 0, 100'000, false, "K_Pt of seed 000 eq. (17)"},
    {"controller.vcs.xi_hat0", "1/s^2", 12, 0, 1000, false,
     "initial switching gain xi_hat_a(0) of seed 000 eq. (31)"},
    {"controller.vcs.psi", "1/s^2", 100, 0, 100'000, false,
     "adaptation gain Psi of seed 000 eq. (31)"},
    {"controller.vcs.rho", "1/s", 0.0025, 1e-9, 10, false,
     "boundary layer rho of seed 000 eq. (32)-(34)"},
    {"controller.vcs.layer_periods", "1", 2, 0, 100, false,
     "boundary layer floor: rho_eff = max(rho, layer_periods * xi_hat * T) (0: the fixed rho)"},
    {"controller.vcs.adapt", "bool", 1, 0, 1, true,
     "1: adapt the switching gain by (31)-(32); 0: keep xi_hat0"},
    {"controller.vcs.xi_max", "1/s^2", 1000, 0, 100'000, false,
     "upper bound of the adapted switching gain (a guard)"},
    {"controller.vcs.eps_t_limit_ratio", "1", 0.95, 0.05, 0.999, false,
     "|eps_t| used in the contour index (14) is clamped to this fraction of R = 1"},
    {"controller.ct.kp", "1/s^2", 302, 0, 1e6, false,
     "computed torque: position gain (poles of the VCS normal loop, k = 10)"},
    {"controller.ct.kv", "1/s", 30, 0, 1e4, false, "computed torque: velocity gain"},
    {"controller.ct.ki", "1/s^3", 1020, 0, 1e7, false, "computed torque: integral gain"},
    {"task.kind", "1", 0, 0, 2, true,
     "task: 0 joint sinusoid (task.q*), 1 circle, 2 ellipse (seed 000 eq. (4), Section 5)"},
    {"task.contour.center_x_m", "m", 0.21, -1, 1, false, "contour centre c_xo of eq. (4)"},
    {"task.contour.center_y_m", "m", 0.15, -1, 1, false, "contour centre c_yo of eq. (4)"},
    {"task.contour.frequency_hz", "Hz", 1, -10, 10, false,
     "f of eq. (4): turns per second (the feed rate is 2 pi f |T_beta kappa t|)"},
    {"task.contour.phase_rad", "rad", 0, -kPi, kPi, false,
     "VCS angle at the start of RUN (0: top of the unit circle, P_bar_d = (0, 1))"},
    {"task.circle.radius_m", "m", 0.1, 0.001, 1, false,
     "circle (task.kind 1): kappa_x = kappa_y of eq. (4)"},
    {"task.ellipse.beta_rad", "rad", kPi / 3.0, -kPi, kPi, false,
     "ellipse (task.kind 2): inclination beta of eq. (4)"},
    {"task.ellipse.kappa_x_m", "m", 0.15, 0.001, 1, false,
     "ellipse (task.kind 2): semi-axis kappa_x along the inclined axis"},
    {"task.ellipse.kappa_y_m", "m", 0.1, 0.001, 1, false,
     "ellipse (task.kind 2): semi-axis kappa_y"},
    {"task.q1_center", "rad", -1.2, -kPi, kPi, false, "centre of the joint 1 sinusoid"},
    {"task.q2_center", "rad", 0.6, -kPi, kPi, false, "centre of the joint 2 sinusoid"},
    {"task.q1_amplitude", "rad", 0.3, 0, kPi, false, "amplitude of the joint 1 sinusoid"},
    {"task.q2_amplitude", "rad", 0.4, 0, kPi, false, "amplitude of the joint 2 sinusoid"},
    {"task.frequency_hz", "Hz", 0.5, 0, 10, false, "frequency of both sinusoids"},
    {"task.blend_s", "s", 1.0, 0, 60, false,
     "quintic blend from the measured start pose into the sinusoid (0: none)"},
};

constexpr auto kParams = runtime::join_params(runtime::runtime_param_specs(kRuntime), kOwnParams);

double flight_storage[kFlightRecorderCycles * kMaxRecordColumns];

models::Arm2Model nominal_model(const hal::Platform& p) {
  return models::make_arm2_model(model_params(p));
}

/// The flight recorder of the selected law: kFlightRecorderCycles rows of its record.
std::span<double> flight_rows(std::span<double> storage, const runtime::ControlLaw& l) {
  const std::size_t n = kFlightRecorderCycles * (kFixedRecordColumns + l.telemetry_names().size());
  return storage.first(n < storage.size() ? n : storage.size());
}

}  // namespace

std::span<const hal::ParamSpec> param_specs() { return kParams; }

runtime::ExecutiveConfig executive_config(const hal::Platform& p) {
  return runtime::executive_config_from_params(p, 2);
}

models::Arm2Params model_params(const hal::Platform& p) {
  models::Arm2Params m;
  m.m1 = p.param("controller.model.m1");
  m.m2 = p.param("controller.model.m2");
  m.l1 = p.param("controller.model.l1");
  m.l2 = p.param("controller.model.l2");
  return m;
}

control::JointPdGravityGains gains(const hal::Platform& p) {
  control::JointPdGravityGains g;
  g.kp = {p.param("controller.kp1"), p.param("controller.kp2")};
  g.kd = {p.param("controller.kd1"), p.param("controller.kd2")};
  g.gravity_comp = p.param("controller.gravity_comp") != 0.0;
  return g;
}

trajectory::BlendedSinusoidSpec reference_spec(const hal::Platform& p) {
  trajectory::BlendedSinusoidSpec s;
  s.joints = 2;
  s.center[0] = p.param("task.q1_center");
  s.center[1] = p.param("task.q2_center");
  s.amplitude[0] = p.param("task.q1_amplitude");
  s.amplitude[1] = p.param("task.q2_amplitude");
  s.frequency_hz = p.param("task.frequency_hz");
  s.blend_s = p.param("task.blend_s");
  return s;
}

Law law_of(const hal::Platform& p) {
  return static_cast<Law>(static_cast<int>(p.param("controller.law")));
}

TaskKind task_of(const hal::Platform& p) {
  return static_cast<TaskKind>(static_cast<int>(p.param("task.kind")));
}

trajectory::ContourSpec contour_spec(const hal::Platform& p) {
  trajectory::ContourSpec c;
  c.center_x_m = p.param("task.contour.center_x_m");
  c.center_y_m = p.param("task.contour.center_y_m");
  c.frequency_hz = p.param("task.contour.frequency_hz");
  c.phase_rad = p.param("task.contour.phase_rad");
  if (task_of(p) == TaskKind::kEllipse) {
    c.beta_rad = p.param("task.ellipse.beta_rad");
    c.kappa_x_m = p.param("task.ellipse.kappa_x_m");
    c.kappa_y_m = p.param("task.ellipse.kappa_y_m");
  } else {
    c.beta_rad = 0.0;
    c.kappa_x_m = p.param("task.circle.radius_m");
    c.kappa_y_m = c.kappa_x_m;
  }
  return c;
}

control::VcsLawParams vcs_params(const hal::Platform& p) {
  control::VcsLawParams v;
  v.contour = contour_spec(p);
  v.eps_t_limit_ratio = p.param("controller.vcs.eps_t_limit_ratio");
  v.k1 = p.param("controller.vcs.k1");
  v.k2 = p.param("controller.vcs.k2");
  v.k3 = p.param("controller.vcs.k3");
  v.kvt = p.param("controller.vcs.kvt");
  v.kpt = p.param("controller.vcs.kpt");
  v.xi_hat0 = p.param("controller.vcs.xi_hat0");
  v.psi = p.param("controller.vcs.psi");
  v.rho = p.param("controller.vcs.rho");
  v.layer_periods = p.param("controller.vcs.layer_periods");
  v.adapt = p.param("controller.vcs.adapt") != 0.0;
  v.xi_max = p.param("controller.vcs.xi_max");
  v.effort_limit_nm = p.param("controller.effort_limit_nm");
  v.min_jacobian_det_m2 = p.param("controller.min_jacobian_det_m2");
  v.elbow = static_cast<int>(p.param("controller.elbow"));
  return v;
}

control::ComputedTorqueParams computed_torque_params(const hal::Platform& p) {
  control::ComputedTorqueParams c;
  c.contour = contour_spec(p);
  c.kp = p.param("controller.ct.kp");
  c.kv = p.param("controller.ct.kv");
  c.ki = p.param("controller.ct.ki");
  c.effort_limit_nm = p.param("controller.effort_limit_nm");
  c.min_jacobian_det_m2 = p.param("controller.min_jacobian_det_m2");
  c.elbow = static_cast<int>(p.param("controller.elbow"));
  c.eps_t_limit_ratio = p.param("controller.vcs.eps_t_limit_ratio");
  return c;
}

bool law_fits_task(Law l, TaskKind k) {
  const bool joint = k == TaskKind::kJoint;
  switch (l) {
    case Law::kPdGravity: return joint;
    case Law::kContourIndex:
    case Law::kComputedTorque:
    case Law::kTnNormal: return !joint && (k == TaskKind::kCircle || k == TaskKind::kEllipse);
  }
  return false;
}

const char* law_name(Law l) {
  switch (l) {
    case Law::kPdGravity: return "pd-gravity";
    case Law::kContourIndex: return "contour-index";
    case Law::kComputedTorque: return "computed-torque";
    case Law::kTnNormal: return "tn-normal";
  }
  return "unknown";
}

Arm2Image::Arm2Image(hal::Platform& platform, std::span<double> flight_storage)
    : platform_(platform),
      law_(law_of(platform)),
      task_(task_of(platform)),
      fits_(law_fits_task(law_, task_)),
      pd_(nominal_model(platform), gains(platform),
          trajectory::BlendedSinusoid(reference_spec(platform))),
      ci_(nominal_model(platform), vcs_params(platform)),
      ct_(nominal_model(platform), computed_torque_params(platform)),
      tn_(nominal_model(platform), vcs_params(platform)),
      active_(select(law_)),
      executive_(platform, executive_config(platform), active_,
                 flight_rows(flight_storage, active_)) {}

runtime::ControlLaw& Arm2Image::select(Law l) {
  switch (l) {
    case Law::kPdGravity: return pd_;
    case Law::kContourIndex: return ci_;
    case Law::kComputedTorque: return ct_;
    case Law::kTnNormal: return tn_;
  }
  return pd_;
}

int Arm2Image::run() {
  if (!fits_) {
    hal::LogLine<200> l;
    l.str("controller.law ")
        .str(law_name(law_))
        .str(" does not fit task.kind ")
        .i64(static_cast<std::int64_t>(task_))
        .str(" (pd-gravity needs task.kind 0, the contour laws 1 or 2): nothing started");
    l.emit(platform_.log, hal::LogLevel::kError);
    if (platform_.stats != nullptr) {
      hal::LogLine<220> st;
      st.str("fault: ").str(l.c_str());
      platform_.stats->text("status", st.c_str());
      platform_.stats->text("law", law_name(law_));
      platform_.stats->integer("task_kind", static_cast<std::int64_t>(task_));
    }
    return 2;
  }
  hal::LogLine<200> l;
  l.str("law ").str(law_name(law_)).str(", task.kind ").i64(static_cast<std::int64_t>(task_));
  l.emit(platform_.log, hal::LogLevel::kInfo);
  const int status = executive_.run();
  if (platform_.stats != nullptr) {
    platform_.stats->text("law", law_name(law_));
    platform_.stats->integer("task_kind", static_cast<std::int64_t>(task_));
  }
  return status;
}

}  // namespace arm2

std::span<const hal::ParamSpec> app_param_specs() { return arm2::param_specs(); }

const char* app_check_params(std::span<const hal::ParamSpec> specs,
                             std::span<const double> values) {
  const int il = hal::find_param(specs, "controller.law");
  const int it = hal::find_param(specs, "task.kind");
  if (il < 0 || it < 0 || static_cast<std::size_t>(il) >= values.size() ||
      static_cast<std::size_t>(it) >= values.size()) {
    return nullptr;  // not this image's table: nothing to check
  }
  const auto law = static_cast<arm2::Law>(static_cast<int>(values[static_cast<std::size_t>(il)]));
  const auto task =
      static_cast<arm2::TaskKind>(static_cast<int>(values[static_cast<std::size_t>(it)]));
  if (arm2::law_fits_task(law, task)) return nullptr;
  return "controller.law does not fit task.kind (pd-gravity needs task.kind 0, the contour laws "
         "1 or 2)";
}

int app_main(hal::Platform& platform) {
  // Static: the image's state (some 50 KiB with the flight recorder) is not on the stack.
  static arm2::Arm2Image image(platform, arm2::flight_storage);
  return image.run();
}

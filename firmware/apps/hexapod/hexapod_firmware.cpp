// Firmware image `hexapod-firmware`: the seed 003 hexapod (PaLiDA-like 6-6 platform, linear
// direct drives) on six CiA 402 force drives (CANopen nodes 1..6, node j = strut j; "torque"
// fields carry the strut force [N], positions the strut length [m]). The cyclic executive
// (runtime::CyclicExecutive, 2 kHz: runtime.period_us = 500) boots and enables the drives and
// runs control::hexapod::HexapodController with the law of controller.law on the desired motion
// of task.kind. On an FD bus the HIL runner sets runtime.packed_commands = 1: one PackedCommand
// frame carries the six forces. Exit status 0 only for a clean run.
//
// Parameter prefixes: runtime.* (the executive), controller.* (the law and its gains, Table 2),
// task.* (the desired motion), model.* (the firmware's nominal model: the contract's geometry and
// mass keys with the prefix model., the plant uses plant.). INTERFACE.md lists them.
#include "hexapod_firmware.hpp"

#include "runtime/image_params.hpp"

#include <cstdint>

namespace hexapod_app {

namespace {

constexpr double kDefaultBAngle[6] = {-12, 12, 108, 132, 228, 252};
constexpr double kDefaultPAngle[6] = {-48, 48, 72, 168, 192, 288};
constexpr const char* kBAngleKey[6] = {"model.b_angle1_deg", "model.b_angle2_deg",
                                       "model.b_angle3_deg", "model.b_angle4_deg",
                                       "model.b_angle5_deg", "model.b_angle6_deg"};
constexpr const char* kPAngleKey[6] = {"model.p_angle1_deg", "model.p_angle2_deg",
                                       "model.p_angle3_deg", "model.p_angle4_deg",
                                       "model.p_angle5_deg", "model.p_angle6_deg"};
constexpr const char* kF1Key[6] = {"model.f1_1", "model.f1_2", "model.f1_3",
                                   "model.f1_4", "model.f1_5", "model.f1_6"};
constexpr const char* kF2Key[6] = {"model.f2_1", "model.f2_2", "model.f2_3",
                                   "model.f2_4", "model.f2_5", "model.f2_6"};

constexpr runtime::RuntimeParamDefaults kRuntime{
    .period_us = 500,
    .run_cycles = 4000,
    .enable_timeout_cycles = 4000,
    .flight_recorder_cycles = static_cast<double>(kFlightRecorderCycles)};

constexpr hal::ParamSpec kOwnParams[] = {
    {"controller.law", "1", 2, 0, 3, true, "0 cf-ff, 1 p-ff (15)-(17), 2 p-sm (36)-(38), 3 p-sm'"},
    {"controller.kp", "N/m", 38000, 0, 1e7, false, "CF-FF proportional gain K_P (Table 2)"},
    {"controller.ki", "N/(m*s)", 85000, 0, 1e8, false, "CF-FF integral gain k_I (Table 2)"},
    {"controller.kd_cf", "N*s/m", 1000, 0, 1e5, false,
     "CF-FF derivative gain on the difference quotient of the lengths (Table 2)"},
    {"controller.kd", "N*s/m", 1400, 0, 1e5, false, "P-FF / P-SM K_D of (15) (Table 2)"},
    {"controller.lambda1", "1/s", 42, 0, 1e4, false, "Lambda_1 of s1 (Table 2)"},
    {"controller.lambda2", "1/s", 42, 0, 1e4, false, "Lambda_2 of s2 and the observer (Table 2)"},
    {"controller.l_d", "1/s", 180, 0, 1e5, false,
     "observer l_D of (16): L_D = l_D + Lambda_2, L_P = l_D Lambda_2 (Table 2)"},
    {"controller.ff_friction_scale", "1", 0.5, 0, 10, false,
     "feedforward friction p_f_bar = scale * p_f_hat (the seed's experiment: 0.5)"},
    {"controller.ff_rigid_scale", "1", 1.0, 0, 10, false,
     "scale on the 10 rigid-body parameters p_hat of the feedforward"},
    {"controller.rho_scale", "1", 1.0, 0, 100, false, "scale on Table 2's rho_k (P-SM, P-SM')"},
    {"controller.eps_scale", "1", 1.0, 1e-3, 1000, false,
     "scale on Table 2's epsilon_k (1: Table 2, stable over the bus with the latency "
     "compensation; without it, controller.latency_periods = 0, P-SM needs about 6)"},
    {"controller.kis_scale", "1", 1.0, 0, 1e6, false,
     "scale on Table 2's K_I,k taken as printed (1000: the column read as thousands)"},
    {"controller.prime_ki_factor", "1", 100, 0, 1e6, false, "P-SM': K_I multiplied by this"},
    {"controller.prime_eps_divisor", "1", 4, 1e-3, 1000, false, "P-SM': epsilon divided by this"},
    {"controller.force_limit_N", "N", 300, 1, 2000, false, "commanded force clamp per strut"},
    {"controller.latency_periods", "count", 1, 0, 8, false,
     "periods between a measurement and the interval in which its command acts (over the bus: 1, "
     "latched at the next SYNC); the laws evaluate the desired motion there and predict the "
     "strut state over it (0: no compensation, the seed's convention)"},
    {"controller.latency_prediction", "1", 1, 0, 1, false,
     "prediction over the latency: 1 the law's velocity estimate plus the in-flight commands "
     "through the nominal mass matrix, 0 the velocity estimate (observer (16) propagated) only"},
    {"task.kind", "1", 0, 0, 2, true, "0 circle, 1 square, 2 square-offset"},
    {"task.circle_diameter_m", "m", 0.02, 0, 0.2, false, "circle diameter (Fig. 3: 20 mm)"},
    {"task.circle_frequency_hz", "Hz", 8.3, 0, 30, false, "circle revolutions per second"},
    {"task.ramp_s", "s", 0.3, 0, 10, false, "circle: smooth speed ramp from rest"},
    {"task.square_edge_m", "m", 0.028, 0, 0.2, false, "square edge (Fig. 3: 28 mm)"},
    {"task.square_edge_time_s", "s", 0.08, 0.005, 10, false,
     "square: time per edge, rest-to-rest cycloidal profile"},
    {"task.hold_s", "s", 0.05, 0, 10, false, "rest at the start point before the motion"},
    {"task.offset_x_m", "m", 0.004, -0.05, 0.05, false,
     "square-offset: the reference is shifted by this from the home-based square"},
    {"task.offset_y_m", "m", 0.004, -0.05, 0.05, false, "square-offset: y shift"},
    {"task.offset_z_m", "m", 0.003, -0.05, 0.05, false, "square-offset: z shift"},
    {"model.p_hat_identified", "bool", 1, 0, 1, false,
     "1: the feedforward's 10 rigid-body parameters p_hat are the identified ones "
     "(models::hexapod::kIdentifiedRigidParams, tests/hexapod/identification.hpp); 0: computed "
     "from the mass keys below with the struts lumped"},
    {"model.r_b", "m", 0.30, 0.01, 5, false, "base joint radius"},
    {"model.r_p", "m", 0.12, 0.01, 5, false, "platform joint radius"},
    {"model.z_home", "m", 0.45, 0.05, 5, false, "home height of the platform frame"},
    {"model.b_angle1_deg", "deg", kDefaultBAngle[0], -360, 360, false, "base joint 1 angle"},
    {"model.b_angle2_deg", "deg", kDefaultBAngle[1], -360, 360, false, "base joint 2 angle"},
    {"model.b_angle3_deg", "deg", kDefaultBAngle[2], -360, 360, false, "base joint 3 angle"},
    {"model.b_angle4_deg", "deg", kDefaultBAngle[3], -360, 360, false, "base joint 4 angle"},
    {"model.b_angle5_deg", "deg", kDefaultBAngle[4], -360, 360, false, "base joint 5 angle"},
    {"model.b_angle6_deg", "deg", kDefaultBAngle[5], -360, 360, false, "base joint 6 angle"},
    {"model.p_angle1_deg", "deg", kDefaultPAngle[0], -360, 360, false, "platform joint 1 angle"},
    {"model.p_angle2_deg", "deg", kDefaultPAngle[1], -360, 360, false, "platform joint 2 angle"},
    {"model.p_angle3_deg", "deg", kDefaultPAngle[2], -360, 360, false, "platform joint 3 angle"},
    {"model.p_angle4_deg", "deg", kDefaultPAngle[3], -360, 360, false, "platform joint 4 angle"},
    {"model.p_angle5_deg", "deg", kDefaultPAngle[4], -360, 360, false, "platform joint 5 angle"},
    {"model.p_angle6_deg", "deg", kDefaultPAngle[5], -360, 360, false, "platform joint 6 angle"},
    {"model.m_p", "kg", 4.0, 0.01, 1000, false, "platform mass"},
    {"model.com_pz", "m", -0.02, -1, 1, false, "platform centre of mass z in P"},
    {"model.ixx_p", "kg*m^2", 0.04, 0, 100, false, "platform inertia about its centre, x"},
    {"model.iyy_p", "kg*m^2", 0.04, 0, 100, false, "platform inertia about its centre, y"},
    {"model.izz_p", "kg*m^2", 0.07, 0, 100, false, "platform inertia about its centre, z"},
    {"model.m_stator", "kg", 1.5, 0, 100, false, "stator mass (turns with the universal joint)"},
    {"model.stator_com", "m", 0.10, 0, 1, false, "stator centre of mass from the base joint"},
    {"model.stator_it", "kg*m^2", 0.006, 0, 10, false,
     "stator transverse inertia about its centre"},
    {"model.m_slider", "kg", 0.8, 0, 100, false, "slider mass"},
    {"model.slider_com", "m", 0.12, 0, 1, false,
     "slider centre of mass short of the platform joint"},
    {"model.slider_it", "kg*m^2", 0.003, 0, 10, false,
     "slider transverse inertia about its centre"},
    {"model.f1_alpha", "N*m", 0.654, 0, 100, false, "dry friction of the alpha joints (Table 1)"},
    {"model.f1_beta", "N*m", 0.675, 0, 100, false, "dry friction of the beta joints (Table 1)"},
    {"model.f1_1", "N", 8.148, 0, 1000, false, "dry friction, actuator 1 (Table 1)"},
    {"model.f1_2", "N", 5.288, 0, 1000, false, "dry friction, actuator 2"},
    {"model.f1_3", "N", 16.574, 0, 1000, false, "dry friction, actuator 3"},
    {"model.f1_4", "N", 7.743, 0, 1000, false, "dry friction, actuator 4"},
    {"model.f1_5", "N", 6.295, 0, 1000, false, "dry friction, actuator 5"},
    {"model.f1_6", "N", 9.525, 0, 1000, false, "dry friction, actuator 6"},
    {"model.f2_1", "N*s/m", 18.774, 0, 1000, false, "viscous friction, actuator 1 (Table 1)"},
    {"model.f2_2", "N*s/m", 16.092, 0, 1000, false, "viscous friction, actuator 2"},
    {"model.f2_3", "N*s/m", 4.428, 0, 1000, false, "viscous friction, actuator 3"},
    {"model.f2_4", "N*s/m", 17.444, 0, 1000, false, "viscous friction, actuator 4"},
    {"model.f2_5", "N*s/m", 17.915, 0, 1000, false, "viscous friction, actuator 5"},
    {"model.f2_6", "N*s/m", 3.454, 0, 1000, false, "viscous friction, actuator 6"},
};

constexpr auto kParams = runtime::join_params(runtime::runtime_param_specs(kRuntime), kOwnParams);

double flight_storage[kFlightRecorderCycles * kRecordColumns];

}  // namespace

std::span<const hal::ParamSpec> param_specs() { return kParams; }

runtime::ExecutiveConfig executive_config(const hal::Platform& p) {
  return runtime::executive_config_from_params(p, 6);
}

control::hexapod::Law law(const hal::Platform& p) {
  switch (static_cast<int>(p.param("controller.law"))) {
    case 0: return control::hexapod::Law::kCfFf;
    case 1: return control::hexapod::Law::kPFf;
    case 3: return control::hexapod::Law::kPSmPrime;
    default: return control::hexapod::Law::kPSm;
  }
}

control::hexapod::LawGains gains(const hal::Platform& p) {
  control::hexapod::LawGains g;
  g.kp = p.param("controller.kp");
  g.ki = p.param("controller.ki");
  g.kd_cf = p.param("controller.kd_cf");
  g.kd = p.param("controller.kd");
  g.lambda1 = p.param("controller.lambda1");
  g.lambda2 = p.param("controller.lambda2");
  g.l_d = p.param("controller.l_d");
  const double rho = p.param("controller.rho_scale");
  const double eps = p.param("controller.eps_scale");
  const double kis = p.param("controller.kis_scale");
  for (std::size_t k = 0; k < g.rho.size(); ++k) {
    g.rho[k] = control::hexapod::kTable2Rho[k] * rho;
    g.eps[k] = control::hexapod::kTable2Eps[k] * eps;
    g.ki_sm[k] = control::hexapod::kTable2Ki[k] * kis;
  }
  g.prime_ki_factor = p.param("controller.prime_ki_factor");
  g.prime_eps_divisor = p.param("controller.prime_eps_divisor");
  g.force_limit = p.param("controller.force_limit_N");
  g.latency_periods = static_cast<int>(p.param("controller.latency_periods"));
  g.latency_prediction = p.param("controller.latency_prediction") != 0.0
                             ? control::hexapod::LatencyPrediction::kModel
                             : control::hexapod::LatencyPrediction::kObserver;
  return g;
}

control::hexapod::NominalModel nominal_model(const hal::Platform& p) {
  models::hexapod::Geometry geo;
  geo.r_b = p.param("model.r_b");
  geo.r_p = p.param("model.r_p");
  geo.z_home = p.param("model.z_home");
  models::hexapod::FrictionModel f;
  f.f1_alpha = p.param("model.f1_alpha");
  f.f1_beta = p.param("model.f1_beta");
  for (std::size_t j = 0; j < 6; ++j) {
    geo.b_angle_deg[j] = p.param(kBAngleKey[j]);
    geo.p_angle_deg[j] = p.param(kPAngleKey[j]);
    f.f1[j] = p.param(kF1Key[j]);
    f.f2[j] = p.param(kF2Key[j]);
  }
  models::hexapod::MassModel m;
  m.m_p = p.param("model.m_p");
  m.com_pz = p.param("model.com_pz");
  m.ixx_p = p.param("model.ixx_p");
  m.iyy_p = p.param("model.iyy_p");
  m.izz_p = p.param("model.izz_p");
  m.m_stator = p.param("model.m_stator");
  m.stator_com = p.param("model.stator_com");
  m.stator_it = p.param("model.stator_it");
  m.m_slider = p.param("model.m_slider");
  m.slider_com = p.param("model.slider_com");
  m.slider_it = p.param("model.slider_it");
  control::hexapod::NominalModel n;
  n.kin = models::hexapod::make_kinematics(geo);
  models::hexapod::RigidParams p_hat = models::hexapod::rigid_parameters(m, n.kin);
  if (p.param("model.p_hat_identified") != 0.0) {
    for (int i = 0; i < models::hexapod::kRigidParams; ++i) {
      p_hat(i) = models::hexapod::kIdentifiedRigidParams[static_cast<std::size_t>(i)];
    }
  }
  n.p_hat = p.param("controller.ff_rigid_scale") * p_hat;
  n.pf_bar = p.param("controller.ff_friction_scale") * models::hexapod::friction_parameters(f);
  return n;
}

control::hexapod::TaskSpec task_spec(const hal::Platform& p) {
  control::hexapod::TaskSpec s;
  const int kind = static_cast<int>(p.param("task.kind"));
  s.kind = kind == 1   ? control::hexapod::TaskKind::kSquare
           : kind == 2 ? control::hexapod::TaskKind::kSquareOffset
                       : control::hexapod::TaskKind::kCircle;
  s.z_home = p.param("model.z_home");
  s.circle_diameter_m = p.param("task.circle_diameter_m");
  s.circle_frequency_hz = p.param("task.circle_frequency_hz");
  s.ramp_s = p.param("task.ramp_s");
  s.square_edge_m = p.param("task.square_edge_m");
  s.square_edge_time_s = p.param("task.square_edge_time_s");
  s.hold_s = p.param("task.hold_s");
  s.offset = models::hexapod::Vec3(p.param("task.offset_x_m"), p.param("task.offset_y_m"),
                                   p.param("task.offset_z_m"));
  return s;
}

HexapodImage::HexapodImage(hal::Platform& platform, std::span<double> flight)
    : law_(law(platform), gains(platform), nominal_model(platform),
           control::hexapod::HexapodTrajectory(task_spec(platform))),
      executive_(platform, executive_config(platform), law_, flight) {}

}  // namespace hexapod_app

std::span<const hal::ParamSpec> app_param_specs() { return hexapod_app::param_specs(); }

int app_main(hal::Platform& platform) {
  // Static: the image's state (some 210 KiB with the flight recorder) is not on the stack.
  static hexapod_app::HexapodImage image(platform, hexapod_app::flight_storage);
  return image.run();
}

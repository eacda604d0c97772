// Golden cases of seed 003 (firmware/control/hexapod): HexapodController with 6 axes at the
// seed's 0.5 ms period, the proposed P-SM (36)-(38) on the circle and the CF-FF baseline on the
// square. Everything the law depends on is set here explicitly (gains of Table 2, the model's
// geometry, masses and friction, the desired motion), so the case does not follow changes of the
// image's parameter table or of the config structs' defaults.
//
// Tolerance. As for the other laws, the replay runs the same double expressions on the target, so
// the differences are FMA contraction and newlib's sin/cos/sqrt against glibc's, carried by the
// observer (16), the integrals of (37) and of the CF-FF PID. The laws amplify them: qhat = q_a,d +
// dq rounds to 5.5e-17 m at 0.5 m, and K_D l_D = 2.5e5 N/m turns that into 1.4e-11 N per step,
// which the observer carries over tens of steps; (37) inside its boundary layer multiplies Y_f by
// rho / eps up to 1430 N s/m and integrates it. Tolerances |out - ref| <= abs + 1e-9 |ref| with
// abs = 1e-8 N for P-SM (measured at most 6.9e-10 N on M7, M4F and M3) and 1e-9 N for CF-FF
// (measured 4.6e-12 N); forces up to 300 N, the bus resolves 9.5e-7 N.
// One discontinuity could break the replay: (37)'s switch at |Y_f,k| = eps_k. A flip needs Y_f,k
// within a few 1e-16 relative of eps_k in one of 14 x 1000 evaluations, which the recorded run
// does not come near (the replay would report it as a failure, not hide it).
#pragma once

#include <array>
#include <cstddef>
#include <span>

#include "control/hexapod/hexapod_laws.hpp"
#include "control/hexapod/hexapod_trajectory.hpp"
#include "mcu_golden/replay.hpp"
#include "models/hexapod/hexapod_model.hpp"
#include "runtime/control_law.hpp"

namespace mcu_golden {

inline constexpr double kHexapodPeriodS = 5e-4;  ///< seed 003: 2 kHz

/// Table 2's gains (P-SM rows as the printed numbers; the readings are discussed in
/// hexapod_laws.hpp), the force limit of the drives.
inline control::hexapod::LawGains hexapod_gains() {
  control::hexapod::LawGains g;
  g.kp = 38000.0;
  g.ki = 85000.0;
  g.kd_cf = 1000.0;
  g.kd = 1400.0;
  g.lambda1 = 42.0;
  g.lambda2 = 42.0;
  g.l_d = 180.0;
  g.rho = {6.32,   7.15,   99.39,  74.43,  129.05, 72.67,  104.74,
           140.78, 210.72, 148.49, 228.80, 151.94, 178.42, 221.57};
  g.eps = {0.06, 0.06, 0.16, 0.16, 0.16, 0.16, 0.16, 0.16, 0.16, 0.16, 0.16, 0.16, 0.16, 0.16};
  g.ki_sm = {0.31,  0.35,   49.69, 37.21,  64.52, 36.33, 52.37,
             70.39, 105.36, 74.24, 114.40, 75.97, 89.21, 110.78};
  g.prime_ki_factor = 100.0;
  g.prime_eps_divisor = 4.0;
  g.force_limit = 300.0;
  // no latency compensation: the seed's convention (the command acts over the period that starts
  // at its measurement, as in the recorded loop); the predictor is then unused
  g.latency_periods = 0;
  g.latency_prediction = control::hexapod::LatencyPrediction::kModel;
  return g;
}

/// The hexapod's geometry, mass and friction model (the seed 003 machine as this tree models it).
inline models::hexapod::Geometry hexapod_geometry() {
  models::hexapod::Geometry geo;
  geo.r_b = 0.30;
  geo.r_p = 0.12;
  geo.z_home = 0.45;
  geo.b_angle_deg = {-12, 12, 108, 132, 228, 252};
  geo.p_angle_deg = {-48, 48, 72, 168, 192, 288};
  return geo;
}

inline models::hexapod::MassModel hexapod_masses() {
  models::hexapod::MassModel m;
  m.m_p = 4.0;
  m.com_px = 0.0;
  m.com_py = 0.0;
  m.com_pz = -0.02;
  m.ixx_p = 0.04;
  m.iyy_p = 0.04;
  m.izz_p = 0.07;
  m.m_stator = 1.5;
  m.stator_com = 0.10;
  m.stator_it = 0.006;
  m.m_slider = 0.8;
  m.slider_com = 0.12;
  m.slider_it = 0.003;
  return m;
}

inline models::hexapod::FrictionModel hexapod_friction() {
  models::hexapod::FrictionModel f;
  f.f1_alpha = 0.654;
  f.f1_beta = 0.675;
  f.f1 = {8.148, 5.288, 16.574, 7.743, 6.295, 9.525};
  f.f2 = {18.774, 16.092, 4.428, 17.444, 17.915, 3.454};
  return f;
}

/// The feedforward's nominal model: p_hat of the model, p_f_bar = p_f_hat / 2 (the paper's
/// robustness experiment, as in tests/hexapod).
inline control::hexapod::NominalModel hexapod_nominal() {
  control::hexapod::NominalModel n;
  n.kin = models::hexapod::make_kinematics(hexapod_geometry());
  n.p_hat = models::hexapod::rigid_parameters(hexapod_masses(), n.kin);
  n.pf_bar = 0.5 * models::hexapod::friction_parameters(hexapod_friction());
  return n;
}

/// Fig. 3's motions at the tree's speeds (circle 20 mm at 8.3 Hz after a 0.3 s ramp, square of
/// 28 mm at 0.08 s per edge), 0.05 s hold at home first.
inline control::hexapod::TaskSpec hexapod_task(control::hexapod::TaskKind kind) {
  control::hexapod::TaskSpec s;
  s.kind = kind;
  s.z_home = 0.45;
  s.circle_diameter_m = 0.02;
  s.circle_frequency_hz = 8.3;
  s.ramp_s = 0.3;
  s.square_edge_m = 0.028;
  s.square_edge_time_s = 0.08;
  s.hold_s = 0.05;
  s.offset = models::hexapod::Vec3(0.004, 0.004, 0.003);
  return s;
}

/// One 2 kHz step of the hexapod law as the executive calls it in RUN (t = k T, start() first).
/// Inputs per step: the six measured strut lengths [m]; outputs: the six strut forces [N].
class HexapodLawStep {
 public:
  static constexpr std::size_t kInputs = 6;
  static constexpr std::size_t kOutputs = 6;

  explicit HexapodLawStep(runtime::ControlLaw& law) : law_(law) {}

  void operator()(std::size_t k, const double* in, double* out) {
    for (std::size_t i = 0; i < 6; ++i) q_[i] = in[i];
    runtime::ControlInput ci;
    ci.cycle = k;
    ci.run_cycle = k;
    ci.t_s = static_cast<double>(k) * kHexapodPeriodS;
    ci.period_s = kHexapodPeriodS;
    ci.q = q_;
    ci.qd = qd_;
    ci.effort = effort_fb_;
    ci.fresh = fresh_;
    runtime::ControlOutput co{std::span<double>(out, 6),
                              std::span<double>(telemetry_.data(), telemetry_.size())};
    if (k == 0) law_.start(ci);
    law_.update(ci, co);
  }

 private:
  runtime::ControlLaw& law_;
  double q_[6] = {};
  double qd_[6] = {};
  double effort_fb_[6] = {};
  bool fresh_[6] = {true, true, true, true, true, true};
  std::array<double, runtime::kMaxTelemetry> telemetry_{};
};

/// seed 003 P-SM (36)-(38) with the observer (16), on the circle.
struct HexapodPsmCase {
  static constexpr const char* kName = "hexapod-p-sm";
  static constexpr std::size_t kInputs = HexapodLawStep::kInputs;
  static constexpr std::size_t kOutputs = HexapodLawStep::kOutputs;
  static constexpr Tolerance kTolerance{1e-8, 1e-9};  ///< [N], see the top of this file
  control::hexapod::HexapodController law{
      control::hexapod::Law::kPSm, hexapod_gains(), hexapod_nominal(),
      control::hexapod::HexapodTrajectory(hexapod_task(control::hexapod::TaskKind::kCircle))};
  HexapodLawStep stepper{law};
  void step(std::size_t k, const double* in, double* out) { stepper(k, in, out); }
};

/// seed 003 CF-FF baseline (Section 5.1), on the square.
struct HexapodCfffCase {
  static constexpr const char* kName = "hexapod-cf-ff";
  static constexpr std::size_t kInputs = HexapodLawStep::kInputs;
  static constexpr std::size_t kOutputs = HexapodLawStep::kOutputs;
  static constexpr Tolerance kTolerance{1e-9, 1e-9};  ///< [N], see the top of this file
  control::hexapod::HexapodController law{
      control::hexapod::Law::kCfFf, hexapod_gains(), hexapod_nominal(),
      control::hexapod::HexapodTrajectory(hexapod_task(control::hexapod::TaskKind::kSquare))};
  HexapodLawStep stepper{law};
  void step(std::size_t k, const double* in, double* out) { stepper(k, in, out); }
};

}  // namespace mcu_golden

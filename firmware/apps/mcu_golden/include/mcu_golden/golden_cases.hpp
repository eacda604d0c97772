// The laws covered by the golden-vector check (tests/mcu records, firmware/apps/mcu_golden
// replays on the Cortex-M targets), one case class each. Both sides construct the law through
// the class below, so the recorded run and the replay start from the same parameters.
//
// Adding a law: a case class here or in a header included at the end (a name, the input/output
// layout, a tolerance and step()), one line in the recorder's list (tests/mcu/golden_gen.cpp)
// with the closed-loop plant it runs against, one line in firmware/apps/mcu_golden/CMakeLists.txt,
// and the law in the lists of tests/mcu/CMakeLists.txt and tests/mcu/mcu_report.py.
//
// Tolerances. The laws are written in double; the MCU images run them in double too (hardware
// double on the M7's FPv5-D16, software double from libgcc on the M4F, whose FPU is single
// precision, and on the FPU-less M3), so the replay does not measure a precision loss but the
// differences between two IEEE double implementations of the same expressions: GCC contracts a * b
// + c into fused multiply-adds where the FPU has them (vfma.f64 on the M7; the x86-64 host build
// has none), and newlib's sin/cos/atan2/exp/sqrt are not glibc's (both within an ulp or so, not
// always the same ulp). Each difference is a few 1e-16 relative; the laws' integrators, the
// adaptation and the nearest-pose search carry it from step to step. Measured over the committed
// vectors
// (`ctest -L mcu`, M7 and M4F): at most 3.9e-13 N m (relative 3.9e-12) for the 2-link laws and
// 6.4e-12 N m (relative 2.4e-10) for the virtual-constraint law. The tolerances below,
// |out - ref| <= 1e-9 N m + 1e-9 |ref|, are two to three decades above that and far below what
// the drives resolve (Q12.20 efforts on the bus: 9.5e-7 N m). A float build of the laws (not
// written yet: the laws are double-only) would need its own, much wider tolerance.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>

#include "control/contour/computed_torque_controller.hpp"
#include "control/contour/contour_index_controller.hpp"
#include "control/joint_pd_gravity_controller.hpp"
#include "control/virtual_constraint.hpp"
#include "mcu_golden/replay.hpp"
#include "models/arm2_model.hpp"
#include "models/lwr4.hpp"
#include "runtime/control_law.hpp"
#include "trajectory/blended_sinusoid.hpp"
#include "trajectory/phri_tasks.hpp"

namespace mcu_golden {

inline constexpr double kPeriodS = 1e-3;  ///< control period of every recorded run [s]

/// The firmware's nominal model of the seed 000 arm (Section 5 nominal masses).
inline models::Arm2Model arm2_nominal() { return models::make_arm2_model(models::Arm2Params{}); }

/// One step of a 2-link law behind runtime::ControlLaw, called as the executive calls it in RUN:
/// t = k T, start() before the first update(), every axis fresh, no effort feedback.
/// Inputs per step: q1, q2, qd1, qd2; outputs: tau1, tau2.
class Arm2LawStep {
 public:
  static constexpr std::size_t kInputs = 4;
  static constexpr std::size_t kOutputs = 2;

  explicit Arm2LawStep(runtime::ControlLaw& law) : law_(law) {}

  void operator()(std::size_t k, const double* in, double* out) {
    q_[0] = in[0];
    q_[1] = in[1];
    qd_[0] = in[2];
    qd_[1] = in[3];
    runtime::ControlInput ci;
    ci.cycle = k;
    ci.run_cycle = k;
    ci.t_s = static_cast<double>(k) * kPeriodS;
    ci.period_s = kPeriodS;
    ci.q = q_;
    ci.qd = qd_;
    ci.effort = effort_fb_;
    ci.fresh = fresh_;
    double effort[2] = {0.0, 0.0};
    for (double& v : telemetry_) v = 0.0;
    runtime::ControlOutput co{std::span<double>(effort, 2),
                              std::span<double>(telemetry_.data(), law_.telemetry_names().size())};
    if (k == 0) law_.start(ci);
    law_.update(ci, co);
    out[0] = effort[0];
    out[1] = effort[1];
  }

 private:
  runtime::ControlLaw& law_;
  double q_[2] = {0.0, 0.0};
  double qd_[2] = {0.0, 0.0};
  double effort_fb_[2] = {0.0, 0.0};
  bool fresh_[2] = {true, true};
  std::array<double, runtime::kMaxTelemetry> telemetry_{};
};

/// Tolerance of the 2-link laws [N m]: see the top of this file.
inline constexpr Tolerance kArm2Tolerance{1e-9, 1e-9};

/// seed 000 contour-index law (Section 5.1 circle, the paper's gains).
struct ContourIndexCase {
  static constexpr const char* kName = "contour-index";
  static constexpr std::size_t kInputs = Arm2LawStep::kInputs;
  static constexpr std::size_t kOutputs = Arm2LawStep::kOutputs;
  static constexpr Tolerance kTolerance = kArm2Tolerance;
  control::ContourIndexController law{arm2_nominal()};
  Arm2LawStep stepper{law};
  void step(std::size_t k, const double* in, double* out) { stepper(k, in, out); }
};

/// Its T-N baseline (the same law on eps_n).
struct TnNormalCase {
  static constexpr const char* kName = "tn-normal";
  static constexpr std::size_t kInputs = Arm2LawStep::kInputs;
  static constexpr std::size_t kOutputs = Arm2LawStep::kOutputs;
  static constexpr Tolerance kTolerance = kArm2Tolerance;
  control::TnNormalController law{arm2_nominal()};
  Arm2LawStep stepper{law};
  void step(std::size_t k, const double* in, double* out) { stepper(k, in, out); }
};

/// Its computed-torque baseline.
struct ComputedTorqueCase {
  static constexpr const char* kName = "computed-torque";
  static constexpr std::size_t kInputs = Arm2LawStep::kInputs;
  static constexpr std::size_t kOutputs = Arm2LawStep::kOutputs;
  static constexpr Tolerance kTolerance = kArm2Tolerance;
  control::ComputedTorqueController law{arm2_nominal()};
  Arm2LawStep stepper{law};
  void step(std::size_t k, const double* in, double* out) { stepper(k, in, out); }
};

/// The arm2 image's joint PD with gravity compensation, with the image's default gains and
/// reference (firmware/apps/arm2 parameter table: kp 150/15, kd 10/0.5, centre -1.2/0.6 rad,
/// amplitude 0.3/0.4 rad, 0.5 Hz, 1 s blend).
inline trajectory::BlendedSinusoidSpec arm2_track_reference() {
  trajectory::BlendedSinusoidSpec s;
  s.joints = 2;
  s.center[0] = -1.2;
  s.center[1] = 0.6;
  s.amplitude[0] = 0.3;
  s.amplitude[1] = 0.4;
  s.frequency_hz = 0.5;
  s.blend_s = 1.0;
  return s;
}

struct JointPdCase {
  static constexpr const char* kName = "joint-pd";
  static constexpr std::size_t kInputs = Arm2LawStep::kInputs;
  static constexpr std::size_t kOutputs = Arm2LawStep::kOutputs;
  static constexpr Tolerance kTolerance = kArm2Tolerance;
  control::JointPdGravityController law{arm2_nominal(), control::JointPdGravityGains{},
                                        trajectory::BlendedSinusoid(arm2_track_reference())};
  Arm2LawStep stepper{law};
  void step(std::size_t k, const double* in, double* out) { stepper(k, in, out); }
};

/// The LWR4+ with the seed 004 cutting tool (flange -> tool edge along z7).
inline models::lwr4::Model lwr4_cutting_model() {
  models::lwr4::Model m = models::lwr4::make_lwr4_model();
  m.tool.p = math::Vec3(0.0, 0.0, trajectory::phri::kCuttingToolLength);
  return m;
}

/// The seed's start pose of the cutting experiment [rad].
inline models::lwr4::JointVector lwr4_cutting_q0() {
  models::lwr4::JointVector q;
  for (int i = 0; i < 7; ++i) {
    q(i) = trajectory::phri::kCuttingQ0Deg[static_cast<std::size_t>(i)] * math::kPi / 180.0;
  }
  return q;
}

/// seed 004 virtual-constraint law (GAC) on the cutting arc with the seed's parameters
/// (Section VI-A). Inputs per step: q (7), qdot (7); outputs: tau (7).
struct VirtualConstraintCase {
  static constexpr const char* kName = "virtual-constraint-gac";
  static constexpr std::size_t kInputs = 14;
  static constexpr std::size_t kOutputs = 7;
  /// See the top of this file [N m].
  static constexpr Tolerance kTolerance{1e-9, 1e-9};
  trajectory::phri::CuttingArcTask task{};
  control::VirtualConstraintController law{lwr4_cutting_model(),
                                           control::VirtualConstraintParams{}};
  VirtualConstraintCase() { law.set_task(&task, trajectory::phri::TaskParams::Zero()); }
  void step(std::size_t /*k*/, const double* in, double* out) {
    models::lwr4::JointVector q;
    models::lwr4::JointVector qd;
    for (int i = 0; i < 7; ++i) {
      q(i) = in[i];
      qd(i) = in[7 + i];
    }
    const control::PhriCommand& c = law.step(q, qd);
    for (int i = 0; i < 7; ++i) out[i] = c.tau(i);
  }
};

}  // namespace mcu_golden

// seed 002 (impedance in contact) and seed 003 (hexapod at 2 kHz)
#include "mcu_golden/golden_cases_hexapod.hpp"
#include "mcu_golden/golden_cases_impedance.hpp"

// The 2-link arm firmware image: its parameter table and how the parameters become the
// executive's configuration, the firmware model, the task and the law (exposed for tests; the
// image itself is app_main()).
//
// Laws (controller.law): 0 joint PD + gravity compensation on the joint reference (task.kind 0);
// 1 the seed 000 contour-index law, 2 joint-space computed torque on the inverse kinematics (39)
// and 3 the T-N law, all three on a contour of eq. (4) (task.kind 1 circle, 2 ellipse, Section 5
// values by default).
#pragma once

#include <cstddef>
#include <span>

#include "control/contour/computed_torque_controller.hpp"
#include "control/contour/contour_index_controller.hpp"
#include "control/contour/contour_law_params.hpp"
#include "control/joint_pd_gravity_controller.hpp"
#include "hal/platform.hpp"
#include "models/arm2_model.hpp"
#include "runtime/cyclic_executive.hpp"
#include "trajectory/blended_sinusoid.hpp"
#include "trajectory/contour/contour_reference.hpp"

namespace arm2 {

/// Flight recorder depth: cycles kept for the dump on a fault (compile-time, 256 ms at 1 kHz;
/// listed as runtime.flight_recorder_cycles, which accepts this value only).
inline constexpr std::size_t kFlightRecorderCycles = 256;
/// Record columns besides the law's telemetry: cycle, t_s, phase, 2 x (q, qd), 2 x (tau,
/// statusword), compute_ns.
inline constexpr std::size_t kFixedRecordColumns = 12;
/// Record columns with the joint PD law (4 telemetry values: q_ref, qd_ref per joint).
inline constexpr std::size_t kRecordColumns = kFixedRecordColumns + 4;
/// Record columns with a contour law (control::contour_telemetry, the widest telemetry).
inline constexpr std::size_t kContourRecordColumns =
    kFixedRecordColumns + control::contour_telemetry::kCount;
/// The flight recorder's storage holds kFlightRecorderCycles rows of the widest record.
inline constexpr std::size_t kMaxRecordColumns = kContourRecordColumns;
static_assert(control::contour_telemetry::kCount <= runtime::kMaxTelemetry,
              "the executive records every telemetry value of the contour laws");

/// controller.law
enum class Law : int {
  kPdGravity = 0,       ///< control::JointPdGravityController
  kContourIndex = 1,    ///< control::ContourIndexController (seed 000, proposed)
  kComputedTorque = 2,  ///< control::ComputedTorqueController (baseline (a))
  kTnNormal = 3,        ///< control::TnNormalController (baseline (b))
};
/// task.kind
enum class TaskKind : int {
  kJoint = 0,    ///< quintic blend into a joint sinusoid (task.q*, task.frequency_hz)
  kCircle = 1,   ///< Section 5.1 circle (task.circle.*, task.contour.*)
  kEllipse = 2,  ///< Section 5.2 ellipse (task.ellipse.*, task.contour.*)
};

[[nodiscard]] std::span<const hal::ParamSpec> param_specs();
[[nodiscard]] runtime::ExecutiveConfig executive_config(const hal::Platform& p);
[[nodiscard]] models::Arm2Params model_params(const hal::Platform& p);
[[nodiscard]] control::JointPdGravityGains gains(const hal::Platform& p);
[[nodiscard]] trajectory::BlendedSinusoidSpec reference_spec(const hal::Platform& p);
[[nodiscard]] Law law_of(const hal::Platform& p);
[[nodiscard]] TaskKind task_of(const hal::Platform& p);
/// The contour of task.kind (the circle's values for task.kind 0, where no law uses it).
[[nodiscard]] trajectory::ContourSpec contour_spec(const hal::Platform& p);
[[nodiscard]] control::VcsLawParams vcs_params(const hal::Platform& p);
[[nodiscard]] control::ComputedTorqueParams computed_torque_params(const hal::Platform& p);
/// The law needs this task: task.kind 0 for the joint PD law, a contour (1, 2) for the others.
[[nodiscard]] bool law_fits_task(Law l, TaskKind k);
/// Name of the law as the HIL controllers call it ("pd-gravity", "contour-index", ...).
[[nodiscard]] const char* law_name(Law l);

/// The image: every law built from the platform's parameters (one instance of each, inside the
/// image, which app_main() keeps in static storage), the executive running the selected one,
/// with a flight recorder of kFlightRecorderCycles rows of that law's record.
class Arm2Image {
 public:
  /// flight_storage must hold kFlightRecorderCycles * kMaxRecordColumns values.
  Arm2Image(hal::Platform& platform, std::span<double> flight_storage);
  /// Boot, enable, run, disable; 0 when the status is ok. A law that does not fit the task
  /// (law_fits_task) is refused before anything is sent on the bus: error logged, stats status
  /// "fault: ...", return 2. The stats also name the law ("law") and the task ("task_kind").
  int run();

  [[nodiscard]] bool configuration_ok() const { return fits_; }
  [[nodiscard]] Law selected_law() const { return law_; }
  [[nodiscard]] TaskKind task() const { return task_; }
  [[nodiscard]] const runtime::CyclicExecutive& executive() const { return executive_; }
  [[nodiscard]] const runtime::ControlLaw& active_law() const { return active_; }
  [[nodiscard]] const control::JointPdGravityController& law() const { return pd_; }
  [[nodiscard]] const control::ContourIndexController& contour_index() const { return ci_; }
  [[nodiscard]] const control::ComputedTorqueController& computed_torque() const { return ct_; }
  [[nodiscard]] const control::TnNormalController& tn_normal() const { return tn_; }

 private:
  runtime::ControlLaw& select(Law l);

  hal::Platform& platform_;
  Law law_;
  TaskKind task_;
  bool fits_;
  control::JointPdGravityController pd_;
  control::ContourIndexController ci_;
  control::ComputedTorqueController ct_;
  control::TnNormalController tn_;
  runtime::ControlLaw& active_;
  runtime::CyclicExecutive executive_;
};

}  // namespace arm2

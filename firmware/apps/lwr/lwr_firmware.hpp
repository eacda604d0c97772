// The KUKA LWR4+ firmware image of seed 004: its parameter table, the control law behind the
// executive (LwrLaw: gac, dc or gc on the cutting or folding task), the tap that takes the F/T
// sensor's frames off the bus, and the image (exposed for tests; the image itself is
// app_main()).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "control/phri_baselines.hpp"
#include "control/virtual_constraint.hpp"
#include "hal/can.hpp"
#include "hal/platform.hpp"
#include "lwr/ft_frame.hpp"
#include "models/lwr4.hpp"
#include "runtime/control_law.hpp"
#include "runtime/cyclic_executive.hpp"
#include "runtime/latency_histogram.hpp"
#include "trajectory/phri_tasks.hpp"

namespace lwr {

inline constexpr std::size_t kAxes = 7;
/// Flight recorder depth (cycles; listed as runtime.flight_recorder_cycles, this value only).
inline constexpr std::size_t kFlightRecorderCycles = 128;
/// Record columns: cycle, t_s, phase, 7 x (q, qd), 24 telemetry, 7 x (tau, statusword), compute.
inline constexpr std::size_t kRecordColumns = 4 + 4 * kAxes + 24;

enum class LawKind : std::uint8_t { kGac = 0, kDc = 1, kGc = 2 };
enum class TaskKind : std::uint8_t { kCutting = 0, kFolding = 1 };
/// Folding: when phase 2 (rotation about the contact line) begins.
///  kAtTime: at RUN time task.switch_s (the operator's key press, scheduled);
///  kAtRest: at the end of phase 1, taken as the tool coming to rest: after task.switch_min_s,
///           the first time the tool's speed (measured, low-passed with 0.1 s) has stayed below
///           task.switch_speed for task.switch_hold_s (the hand's wobble keeps the default hand
///           moving: the scenarios use kAtTime);
///  kNever:  phase 1 only.
enum class PhaseSwitch : std::uint8_t { kAtTime = 0, kAtRest = 1, kNever = 2 };

/// Flags of the `flags` telemetry column beyond control::PhriFlag.
enum LwrFlag : std::uint32_t {
  kLwrWrenchStale = 1U << 8,   ///< no valid F/T frame in this cycle (the last one is shown)
  kLwrPhaseSwitch = 1U << 9,   ///< the folding task switched to phase 2 in this cycle
  kLwrFtSaturated = 1U << 10,  ///< the sensor frame says a component was saturated
};

[[nodiscard]] std::span<const hal::ParamSpec> param_specs();
[[nodiscard]] runtime::ExecutiveConfig executive_config(const hal::Platform& p);

/// The bus as the executive sees it, with the F/T sensor's frames taken out: receive() decodes
/// and keeps every FtWrench frame (E2E-checked) and hands every other frame on. Sending,
/// filters and counters are the underlying bus's.
class FtTapBus final : public hal::CanBus {
 public:
  explicit FtTapBus(hal::CanBus& inner) : inner_(inner) {}

  hal::CanStatus send(const hal::CanFrame& frame) override { return inner_.send(frame); }
  hal::CanStatus receive(hal::CanFrame& out, std::int64_t timeout_ns) override;
  hal::CanStatus set_filters(std::span<const hal::CanFilter> filters) override {
    return inner_.set_filters(filters);
  }
  [[nodiscard]] bool fd_enabled() const override { return inner_.fd_enabled(); }
  [[nodiscard]] hal::CanCounters counters() const override { return inner_.counters(); }
  [[nodiscard]] hal::CanBitTiming bit_timing() const override { return inner_.bit_timing(); }
  [[nodiscard]] const char* name() const override { return inner_.name(); }

  /// The last accepted wrench and how many frames came (accepted / rejected).
  [[nodiscard]] const FtWrench& wrench() const { return wrench_; }
  [[nodiscard]] std::uint64_t accepted() const { return accepted_; }
  [[nodiscard]] std::uint64_t rejected() const { return rejected_; }

 private:
  hal::CanBus& inner_;
  protocol::E2eChecker checker_ = make_ft_checker();
  FtWrench wrench_{};
  std::uint64_t accepted_ = 0;
  std::uint64_t rejected_ = 0;
};

struct LawConfig {
  LawKind law = LawKind::kGac;
  TaskKind task = TaskKind::kCutting;
  PhaseSwitch phase_switch = PhaseSwitch::kAtTime;
  double switch_s = 4.5;
  double switch_speed = 0.005;
  double switch_hold_s = 0.3;
  double switch_min_s = 1.0;
  control::VirtualConstraintParams gac{};
  control::DissipativeConstraintParams dc{};
  control::GravityCompensationParams gc{};
};

[[nodiscard]] LawConfig law_config(const hal::Platform& p);
/// The firmware's model with the task's tool frame (cutting: 0.1265 m along z7; folding: the
/// board edge, trajectory/phri_tasks.hpp).
[[nodiscard]] models::lwr4::Model lwr_model(TaskKind task);

/// The control law of the image.
class LwrLaw final : public runtime::ControlLaw {
 public:
  LwrLaw(const LawConfig& config, FtTapBus& ft, hal::Clock& clock, hal::RecordSink* record);

  [[nodiscard]] std::size_t axis_count() const override { return kAxes; }
  [[nodiscard]] std::span<const char* const> telemetry_names() const override;
  void idle(const runtime::ControlInput& in, std::span<double> telemetry) override;
  void start(const runtime::ControlInput& in) override;
  void update(const runtime::ControlInput& in, runtime::ControlOutput& out) override;

  /// Run statistics of the law (stats group "phri").
  void write_stats(hal::StatsSink& sink) const;
  [[nodiscard]] int folding_phase() const { return folding_.phase(); }
  [[nodiscard]] double phase_switch_s() const { return switch_t_s_; }
  [[nodiscard]] const control::PhriCounters& counters() const;
  /// The active law's last command.
  [[nodiscard]] const control::PhriCommand& command() const;

 private:
  class Clock final : public control::PhriClock {
   public:
    explicit Clock(hal::Clock& c) : c_(c) {}
    [[nodiscard]] std::int64_t now_ns() override { return c_.now_ns(); }

   private:
    hal::Clock& c_;
  };

  const control::PhriCommand& step(const models::lwr4::JointVector& q,
                                   const models::lwr4::JointVector& qd);
  void set_task(const trajectory::phri::Task* task);
  void maybe_switch(const runtime::ControlInput& in, const models::lwr4::JointVector& q);
  void fill_telemetry(const control::PhriCommand& c, std::span<double> t, std::uint32_t extra);

  LawConfig cfg_;
  FtTapBus& ft_;
  hal::Clock& hal_clock_;
  Clock clock_;
  hal::RecordSink* record_;
  int timing_table_ = -1;
  models::lwr4::Model model_;
  models::lwr4::Data data_{};
  trajectory::phri::CuttingArcTask cutting_{};
  trajectory::phri::FoldingTask folding_{};
  control::VirtualConstraintController gac_;
  control::DissipativeConstraintController dc_;
  control::GravityCompensationController gc_;
  std::uint64_t ft_seen_ = 0;
  double slow_since_s_ = -1.0;
  double rest_speed_ = 1.0;  ///< low-passed tool speed [m/s] (starts high: not at rest)
  double switch_t_s_ = -1.0;
  bool switch_now_ = false;
  runtime::LatencyHistogram nearest_hist_{};
  runtime::LatencyHistogram step_hist_{};
  std::uint64_t stale_wrench_cycles_ = 0;
};

/// The image: the tap, the law and the executive built from the platform's parameters.
class LwrImage {
 public:
  LwrImage(hal::Platform& platform, std::span<double> flight_storage);
  /// Boot, enable, run, disable; 0 when the status is ok. Adds the law's "phri" stats group.
  int run();

  [[nodiscard]] const runtime::CyclicExecutive& executive() const { return executive_; }
  [[nodiscard]] const LwrLaw& law() const { return law_; }

 private:
  hal::Platform& outer_;
  FtTapBus tap_;
  hal::Platform platform_;
  LwrLaw law_;
  runtime::CyclicExecutive executive_;
};

}  // namespace lwr

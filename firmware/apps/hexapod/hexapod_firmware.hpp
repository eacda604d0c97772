// The seed 003 hexapod firmware image: its parameter table and how the parameters become the
// executive's configuration, the nominal model, the desired motion and the law (exposed for
// tests; the image itself is app_main()). Keys and record columns: INTERFACE.md.
#pragma once

#include <cstddef>
#include <span>

#include "control/hexapod/hexapod_laws.hpp"
#include "control/hexapod/hexapod_trajectory.hpp"
#include "hal/platform.hpp"
#include "runtime/cyclic_executive.hpp"

namespace hexapod_app {

/// Flight recorder depth: cycles kept for the dump on a fault (256 ms at 2 kHz).
inline constexpr std::size_t kFlightRecorderCycles = 512;
/// Record columns: cycle, t_s, phase, 6 x (q, qd), 24 telemetry, 6 x (tau, statusword),
/// compute_ns.
inline constexpr std::size_t kRecordColumns = 3 + 12 + control::hexapod::kTelemetryCount + 12 + 1;

[[nodiscard]] std::span<const hal::ParamSpec> param_specs();
[[nodiscard]] runtime::ExecutiveConfig executive_config(const hal::Platform& p);
[[nodiscard]] control::hexapod::Law law(const hal::Platform& p);
[[nodiscard]] control::hexapod::LawGains gains(const hal::Platform& p);
[[nodiscard]] control::hexapod::NominalModel nominal_model(const hal::Platform& p);
[[nodiscard]] control::hexapod::TaskSpec task_spec(const hal::Platform& p);

class HexapodImage {
 public:
  HexapodImage(hal::Platform& platform, std::span<double> flight_storage);
  /// Boot, enable, run, disable; 0 when the status is ok.
  int run() { return executive_.run(); }

  [[nodiscard]] const runtime::CyclicExecutive& executive() const { return executive_; }
  [[nodiscard]] const control::hexapod::HexapodController& controller() const { return law_; }

 private:
  control::hexapod::HexapodController law_;
  runtime::CyclicExecutive executive_;
};

}  // namespace hexapod_app

// The seed 002 contact firmware image: its parameter table, how the parameters become the
// executive's configuration and the laws' parameters, and the bus tap that takes the
// force-sensor frames out of the executive's stream (exposed for tests; the image is
// app_main()).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "control/impedance/impedance_laws.hpp"
#include "force_sensor_frame.hpp"
#include "hal/can.hpp"
#include "hal/platform.hpp"
#include "runtime/cyclic_executive.hpp"

namespace arm2_impedance {

inline constexpr std::size_t kFlightRecorderCycles = 256;
/// cycle, t_s, phase, 2 x (q, qd), the laws' telemetry, 2 x (tau, statusword), compute_ns.
inline constexpr std::size_t kRecordColumns = 3 + 4 + control::impedance::telemetry::kCount + 4 + 1;

enum class Law : int { kImpedanceEs = 0, kImpedanceFixed = 1, kTorqueImpedance = 2 };

[[nodiscard]] std::span<const hal::ParamSpec> param_specs();
[[nodiscard]] runtime::ExecutiveConfig executive_config(const hal::Platform& p);
[[nodiscard]] control::impedance::ImpedanceParams law_params(const hal::Platform& p);

/// A CanBus in front of the platform's bus: frames of the force sensor (force_sensor::kCanId)
/// are decoded into the measurement and not passed on; everything else goes through unchanged.
class ForceTap final : public hal::CanBus {
 public:
  ForceTap(hal::CanBus& inner, control::impedance::ForceMeasurement& out)
      : inner_(inner), out_(out) {}
  hal::CanStatus send(const hal::CanFrame& frame) override { return inner_.send(frame); }
  hal::CanStatus receive(hal::CanFrame& out, std::int64_t timeout_ns) override;
  hal::CanStatus set_filters(std::span<const hal::CanFilter> filters) override {
    return inner_.set_filters(filters);
  }
  [[nodiscard]] bool fd_enabled() const override { return inner_.fd_enabled(); }
  [[nodiscard]] hal::CanCounters counters() const override { return inner_.counters(); }
  [[nodiscard]] hal::CanBitTiming bit_timing() const override { return inner_.bit_timing(); }
  [[nodiscard]] const char* name() const override { return inner_.name(); }

  [[nodiscard]] std::uint64_t accepted() const { return accepted_; }
  [[nodiscard]] std::uint64_t rejected() const { return rejected_; }

 private:
  hal::CanBus& inner_;
  control::impedance::ForceMeasurement& out_;
  int last_counter_ = -1;
  std::uint64_t accepted_ = 0;
  std::uint64_t rejected_ = 0;
};

class Arm2ImpedanceImage {
 public:
  Arm2ImpedanceImage(hal::Platform& platform, std::span<double> flight_storage);
  int run();
  [[nodiscard]] const runtime::CyclicExecutive& executive() const { return executive_; }

 private:
  runtime::ControlLaw& select(Law law);

  hal::Platform& outer_;
  control::impedance::ForceMeasurement force_{};
  ForceTap tap_;
  hal::Platform platform_;
  control::impedance::ImpedanceParams params_;
  control::impedance::ImpedanceEsController es_;
  control::impedance::ImpedanceEsController fixed_;
  control::impedance::TorqueImpedanceController torque_;
  Law law_;
  runtime::CyclicExecutive executive_;
};

}  // namespace arm2_impedance

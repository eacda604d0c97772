// Drive emulation of the hexapod plant beyond the protocol end (plant::DriveNode): the force
// response of the linear direct drive's current loop and the Hall-sensor position measurement.
// Heap-free, nothing allocates.
#pragma once

#include <cmath>

namespace hexapod_plant {

/// First-order force response  T_c dF/dt = u - F  to the (saturated) setpoint u, u constant over
/// each integration step. Exact over a step h: F(t + h) = u + (F(t) - u) exp(-h / T_c); the
/// mechanics get the mean force over the step (the impulse the exponential delivers):
///   mean = u + (F(t) - u) (T_c / h) (1 - exp(-h / T_c)).
/// T_c = 0: ideal, F = u at once.
class ForceResponse {
 public:
  ForceResponse() = default;
  explicit ForceResponse(double time_constant_s) : tc_(time_constant_s) {}

  /// Advance by h > 0 with setpoint u; returns the mean force over the step [N].
  double step(double u, double h) {
    if (!(tc_ > 0.0)) {
      actual_ = u;
      return u;
    }
    const double one_minus_a = -std::expm1(-h / tc_);
    const double d = actual_ - u;
    const double mean = u + d * (tc_ / h) * one_minus_a;
    actual_ = u + d * (1.0 - one_minus_a);
    return mean;
  }

  [[nodiscard]] double actual() const { return actual_; }

 private:
  double tc_ = 0.0;
  double actual_ = 0.0;
};

/// Hall-sensor length measurement: the (noisy) length rounded to the nearest multiple of the
/// resolution (ties away from zero); resolution 0 means no quantisation. The noise is added by
/// the caller before the rounding, so a reading is always a whole number of steps.
class HallSensor {
 public:
  explicit HallSensor(double resolution_m = 1e-6) : res_(resolution_m) {}

  [[nodiscard]] double read(double length_m) const {
    return res_ > 0.0 ? std::round(length_m / res_) * res_ : length_m;
  }
  [[nodiscard]] double resolution() const { return res_; }

 private:
  double res_;
};

}  // namespace hexapod_plant

// Golden-vector replay: feeds recorded inputs to a control law step by step and compares its
// outputs with the recorded ones. The same code runs on the host (tests/mcu, which also records
// the vectors) and in the bare-metal images of firmware/apps/mcu_golden, so that the only
// difference between the two is the target's arithmetic and libm.
//
// A "case" (golden_cases.hpp) is a class with
//   static constexpr const char* kName;               law name in reports
//   static constexpr std::size_t kInputs, kOutputs;   doubles per step
//   static constexpr Tolerance kTolerance;            |out - ref| <= abs + rel |ref|
//   void step(std::size_t k, const double* in, double* out);
// step() is called for k = 0, 1, ... in order: the law keeps its own state (integrals,
// adaptation, the nearest-pose window), so a replay must start from a fresh case object.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>

namespace mcu_golden {

/// Accepted difference per output value: |out - ref| <= abs + rel * |ref|.
struct Tolerance {
  double abs = 0.0;
  double rel = 0.0;
};

struct ReplayStats {
  std::size_t steps = 0;
  std::size_t failures = 0;    ///< output values outside the tolerance (NaN counts)
  double max_abs_error = 0.0;  ///< largest |out - ref|
  double max_rel_error = 0.0;  ///< largest |out - ref| / max(|ref|, 1e-300)
  double max_tol_ratio = 0.0;  ///< largest |out - ref| / (abs + rel |ref|): <= 1 passes
  std::size_t worst_step = 0;  ///< step of max_tol_ratio
  std::size_t worst_output = 0;
  double max_abs_output = 0.0;  ///< largest |ref| (scale of the outputs)
};

/// Probe without timing (host).
struct NoProbe {
  void begin() {}
  void end() {}
};

/// Replays `steps` steps of `c` from `input` (steps x kInputs) against `output`
/// (steps x kOutputs). probe.begin()/end() bracket every step() call (instruction counting on
/// the MCU). `actual`, when not null, receives the outputs (steps x kOutputs).
template <typename Case, typename Probe>
ReplayStats replay(Case& c, const double* input, const double* output, std::size_t steps,
                   Probe& probe, double* actual = nullptr) {
  ReplayStats s;
  s.steps = steps;
  const Tolerance tol = Case::kTolerance;
  double out[Case::kOutputs];
  for (std::size_t k = 0; k < steps; ++k) {
    for (double& v : out) v = 0.0;
    probe.begin();
    c.step(k, input + k * Case::kInputs, out);
    probe.end();
    for (std::size_t i = 0; i < Case::kOutputs; ++i) {
      const double ref = output[k * Case::kOutputs + i];
      const double err = std::fabs(out[i] - ref);
      const double bound = tol.abs + tol.rel * std::fabs(ref);
      if (actual != nullptr) actual[k * Case::kOutputs + i] = out[i];
      if (std::fabs(ref) > s.max_abs_output) s.max_abs_output = std::fabs(ref);
      if (!(err <= bound)) ++s.failures;  // NaN fails too
      if (err > s.max_abs_error) s.max_abs_error = err;
      const double rel = err / (std::fabs(ref) > 1e-300 ? std::fabs(ref) : 1e-300);
      if (rel > s.max_rel_error) s.max_rel_error = rel;
      const double ratio = bound > 0.0 ? err / bound : (err > 0.0 ? 1e300 : 0.0);
      if (ratio > s.max_tol_ratio || ratio != ratio) {
        s.max_tol_ratio = ratio != ratio ? 1e300 : ratio;
        s.worst_step = k;
        s.worst_output = i;
      }
    }
  }
  return s;
}

}  // namespace mcu_golden

// Bare-metal check of seed 003's fixed-point observer (16) and K_D (s1 - s2) term
// (fixed_control/hexapod_observer_q.hpp) on the target: the recorded P-SM runs on the circle and
// on the square (golden/hexapod_observer_*.inc: measured and desired strut lengths per step, and
// the double law's -K_D (s1 - s2)) are quantized to Q4.60 (not timed: on a fixed-point part the
// lengths arrive in Q8.24 from the bus and from the fixed-point feedforward), the six-strut Q step
// runs (timed), and every u_a must stay within the header's error bound of the recorded double
// value with no saturation or other flag. For comparison the same six-strut step in double is
// timed as well (software floating point on the Cortex-M3). Prints one report line; exits with
// the number of failing values (0 = pass, at most 100), 3 when the instruction counter does not
// calibrate.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "fixed_control/hexapod_observer_q.hpp"
#include "golden/hexapod_observer_circle.inc"
#include "golden/hexapod_observer_square.inc"
#include "hal/log.hpp"
#include "hal_mcu/entry.hpp"
#include "hal_mcu/format.hpp"
#include "hal_mcu/instruction_counter.hpp"
#include "hal_mcu/semihosting.hpp"

namespace {

namespace fc = fixed_control;
using Axes = std::array<fc::QLen, fc::kHexapodAxes>;

hal_mcu::SemihostingLogSink g_log;

// seed 003 Table 2: l_D, Lambda_1, Lambda_2, K_D; 2 kHz
constexpr double kLd = 180.0;
constexpr double kL1 = 42.0;
constexpr double kL2 = 42.0;
constexpr double kKd = 1400.0;
constexpr double kT = 5e-4;
constexpr double kBound =
    fc::hexapod_observer_q_error_bound(kLd, kL1, kL2, kKd, kT, fc::HexapodObserverRanges{});

/// The same six-strut step in double (as HexapodController computes it), for the timing.
struct DoubleObserver {
  double dq[6] = {};
  double dz[6] = {};
  void reset(const double* q, const double* q_d) {
    for (int j = 0; j < 6; ++j) {
      dq[j] = q[j] - q_d[j];
      dz[j] = 0.0;
    }
  }
};

__attribute__((noipa)) void step_double(DoubleObserver& o, const double* q, const double* q_d,
                                        double* u) {
  for (int j = 0; j < 6; ++j) {
    const double e = q[j] - q_d[j];
    const double ehat = e - o.dq[j];
    const double sigma = o.dz[j] + kLd * ehat + kL1 * e;
    u[j] = -kKd * sigma;
    o.dq[j] += kT * (o.dz[j] + (kLd + kL2) * ehat);
    o.dz[j] += kT * (kLd * kL2 * ehat);
  }
}

__attribute__((noipa)) fc::HexapodObserverStepQ step_q(fc::HexapodObserverQ& o, const Axes& q,
                                                       const Axes& q_d) {
  return o.step(q, q_d);
}

struct Totals {
  std::size_t steps = 0;
  std::size_t failures = 0;
  std::uint8_t flags = math::kQOk;
  double max_err = 0.0;
  double max_ratio = 0.0;
};

Axes quantize(const double* x, math::QStatus& st) {
  Axes a{};
  for (int j = 0; j < fc::kHexapodAxes; ++j) a[j] = st.take(fc::QLen::from_double(x[j]));
  return a;
}

void run(const double* in, const double* out, std::size_t steps, hal_mcu::InstructionProbe& qp,
         hal_mcu::InstructionProbe& dp, Totals& t) {
  fc::HexapodObserverQ obs;
  DoubleObserver dbl;
  math::QStatus st;
  t.flags = static_cast<std::uint8_t>(t.flags | obs.configure(kLd, kL1, kL2, kKd, kT));
  t.flags = static_cast<std::uint8_t>(t.flags | obs.reset(quantize(in, st), quantize(in + 6, st)));
  dbl.reset(in, in + 6);
  volatile double sink = 0.0;
  for (std::size_t k = 0; k < steps; ++k) {
    const double* x = in + 12 * k;
    const Axes q = quantize(x, st);
    const Axes q_d = quantize(x + 6, st);
    qp.begin();
    const fc::HexapodObserverStepQ r = step_q(obs, q, q_d);
    qp.end();
    double u[6];
    dp.begin();
    step_double(dbl, x, x + 6, u);
    dp.end();
    sink = u[0];
    t.flags = static_cast<std::uint8_t>(t.flags | st.flags | r.flags);
    for (int j = 0; j < 6; ++j) {
      const double err = std::fabs(r.u_a[static_cast<std::size_t>(j)].to_double() - out[6 * k + j]);
      if (!(err <= kBound)) ++t.failures;
      if (err > t.max_err) t.max_err = err;
      if (err / kBound > t.max_ratio) t.max_ratio = err / kBound;
    }
    ++t.steps;
  }
  (void)sink;
}

}  // namespace

extern "C" int mcu_main() {
  if (!hal_mcu::start_instruction_counter(g_log)) return 3;
  namespace v = mcu_golden::vectors;
  hal_mcu::InstructionProbe q_probe;
  hal_mcu::InstructionProbe d_probe;
  Totals t;
  run(v::hexapod_observer_circle::kInput, v::hexapod_observer_circle::kOutput,
      v::hexapod_observer_circle::kSteps, q_probe, d_probe, t);
  run(v::hexapod_observer_square::kInput, v::hexapod_observer_square::kOutput,
      v::hexapod_observer_square::kSteps, q_probe, d_probe, t);
  const bool pass = t.failures == 0U && t.flags == math::kQOk;
  hal::LogLine<320> line;
  line.str("fixed-point hexapod-observer ").str(MC_MCU_NAME).str(": steps ").u64(t.steps);
  line.str(", Q instructions per step mean ").u64(q_probe.mean()).str(" max ").u64(q_probe.max);
  line.str(", double mean ").u64(d_probe.mean()).str(" max ").u64(d_probe.max);
  line.str(", max |err| ");
  hal_mcu::sci(line, t.max_err).str(" N (of bound ");
  hal_mcu::sci(line, t.max_ratio).str("), flags ").u64(t.flags);
  line.str(pass ? ": PASS" : ": FAIL");
  line.emit(g_log, pass ? hal::LogLevel::kInfo : hal::LogLevel::kError);
  if (pass) return 0;
  const std::size_t n = t.failures == 0U ? 1U : t.failures;
  return n > 100U ? 100 : static_cast<int>(n);
}

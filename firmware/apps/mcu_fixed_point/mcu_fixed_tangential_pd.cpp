// Bare-metal check of the fixed-point tangential PD (fixed_control/tangential_pd_q.hpp) on the
// target: the recorded inputs of 3 s of the contour-index law on the seed 000 Section 5.1
// circle (golden/tangential_pd.inc) are quantized to their Q formats (not timed: on a fixed-point
// part they come from the fixed-point error transform), the Q step runs (timed), and its result
// must stay within the header's per-step error bound of the recorded double result with no
// saturation or other flag. For comparison the same law in double is timed as well (software
// floating point on the Cortex-M3). Prints one report line; exits with the number of failing
// steps (0 = pass), 3 when the instruction counter does not calibrate.
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "fixed_control/tangential_pd_q.hpp"
#include "golden/tangential_pd.inc"
#include "hal/log.hpp"
#include "hal_mcu/entry.hpp"
#include "hal_mcu/format.hpp"
#include "hal_mcu/instruction_counter.hpp"
#include "hal_mcu/semihosting.hpp"

namespace {

namespace vec = mcu_golden::vectors::tangential_pd;
namespace fc = fixed_control;

hal_mcu::SemihostingLogSink g_log;

// seed 000 Section 5 gains (control::VcsLawParams defaults).
constexpr double kKvt = 9.0;
constexpr double kKpt = 20.0;

// The double step, kept out of line so that it is timed as one call like the Q step.
__attribute__((noipa)) double pd_double(const double* in) {
  return fc::tangential_pd_double(kKvt, kKpt, in[0], in[1], in[2], in[3], in[4], in[5]);
}

__attribute__((noipa)) fc::TangentialPdResultQ pd_q(const fc::TangentialPdGainsQ& g,
                                                    const fc::TangentialPdInputQ& in) {
  return fc::tangential_pd_q(g, in);
}

}  // namespace

extern "C" int mcu_main() {
  if (!hal_mcu::start_instruction_counter(g_log)) return 3;

  math::QStatus gst;
  fc::TangentialPdGainsQ g;
  g.kvt = gst.take(fc::QRate::from_double(kKvt));
  g.kpt = gst.take(fc::QRate::from_double(kKpt));
  hal_mcu::InstructionProbe q_probe;
  hal_mcu::InstructionProbe d_probe;
  std::size_t failures = 0;
  std::uint8_t flags = gst.flags;
  double max_err = 0.0;
  double max_ratio = 0.0;
  volatile double sink = 0.0;
  for (std::size_t k = 0; k < vec::kSteps; ++k) {
    const double* x = vec::kInput + k * vec::kInputs;
    math::QStatus st;
    fc::TangentialPdInputQ in;
    in.eps_n = st.take(fc::QEps::from_double(x[0]));
    in.eps_t = st.take(fc::QEps::from_double(x[1]));
    in.deps_n = st.take(fc::QRate::from_double(x[2]));
    in.deps_t = st.take(fc::QRate::from_double(x[3]));
    in.gamma_d = st.take(fc::QRate::from_double(x[4]));
    in.gamma_dd = st.take(fc::QRate::from_double(x[5]));
    q_probe.begin();
    const fc::TangentialPdResultQ r = pd_q(g, in);
    q_probe.end();
    d_probe.begin();
    sink = pd_double(x);
    d_probe.end();
    const double err = std::fabs(r.tau_eps_t.to_double() - vec::kOutput[k]);
    const double bound = fc::tangential_pd_q_error_bound(kKvt, kKpt, x[0], x[1], x[2], x[4], x[5]);
    flags = static_cast<std::uint8_t>(flags | st.flags | r.flags);
    if (!(err <= bound) || r.flags != math::kQOk || st.flags != math::kQOk) ++failures;
    if (err > max_err) max_err = err;
    if (err / bound > max_ratio) max_ratio = err / bound;
  }
  (void)sink;
  hal::LogLine<320> line;
  line.str("fixed-point tangential-pd ").str(MC_MCU_NAME).str(": steps ").u64(vec::kSteps);
  line.str(", Q instructions per step mean ").u64(q_probe.mean()).str(" max ").u64(q_probe.max);
  line.str(", double mean ").u64(d_probe.mean()).str(" max ").u64(d_probe.max);
  line.str(", max |err| ");
  hal_mcu::sci(line, max_err).str(" 1/s^2 (of bound ");
  hal_mcu::sci(line, max_ratio).str("), flags ").u64(flags);
  line.str(failures == 0U ? ": PASS" : ": FAIL");
  line.emit(g_log, failures == 0U ? hal::LogLevel::kInfo : hal::LogLevel::kError);
  return failures > 100U ? 100 : static_cast<int>(failures);
}

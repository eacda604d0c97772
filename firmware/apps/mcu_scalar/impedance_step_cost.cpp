// Bare-metal image: the cost of one 1 kHz update() of seed 002's impedance laws in double and in
// float on the Cortex-M target (issue 8: the M4F's FPU is single precision, so its double laws
// run in libgcc's software double). Counted with SysTick under qemu-system-arm `-icount shift=0`
// (hal_mcu/instruction_counter.hpp: one instruction per virtual nanosecond, 40 per tick).
//
// Laws: impedance-es (observer (18)-(19), extremum seeking from 0.3 s, CPG (2)-(13) with 12
// harmonics per joint, law (21)), the same law with l fixed (impedance-fixed), and the
// torque-based baseline (torque-impedance), every parameter those of the golden cases
// (mcu_golden/golden_cases_impedance.hpp: Case 1's circle at 100 N). Inputs, the same for both
// scalar types: the committed golden vectors of the impedance tests' closed loop
// (firmware/apps/mcu_golden/golden/impedance_es.inc, torque_impedance.inc: 1000 cycles, 1 s, of
// the measured q, qd and, for the baseline, the sensor's tip force); the drives' reported effort
// is not used: the observer's torque of the last period is the recorded run's previous command
// (for both types, as in tests/scalar). The count is of step(), the law alone, as the golden
// images count it (update() adds the boundary's conversions and the telemetry copy).
//
// Float against double on those inputs: within the bound tests/scalar/impedance_scalar_test.cpp
// derives for 4 s of the same task on the same arm (0.688 N m for the impedance laws, 0.465 N m for
// the baseline, evaluated on that run's scales, which this 1 s of the same loop does not exceed).
// The law is continuous there (boundary layer phi = 0.02, the effort limit not reached), so
// every cycle is compared. The float efforts must also differ from the double ones by more than
// one float ulp of the run's scale somewhere (the float path computes in float), and the double
// law's efforts of impedance-es and torque-impedance must equal the recorded ones within the
// golden cases' tolerance (the same law as the golden images). Exit status: the number of failed
// checks.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "control/impedance/impedance_laws.hpp"
#include "golden/impedance_es.inc"
#include "golden/torque_impedance.inc"
#include "hal/log.hpp"
#include "hal_mcu/entry.hpp"
#include "hal_mcu/format.hpp"
#include "hal_mcu/instruction_counter.hpp"
#include "hal_mcu/semihosting.hpp"
#include "mcu_golden/golden_cases_impedance.hpp"

namespace {

namespace ci = control::impedance;
namespace es_vec = mcu_golden::vectors::impedance_es;
namespace tb_vec = mcu_golden::vectors::torque_impedance;
using hal_mcu::InstructionCounter;

hal_mcu::SemihostingLogSink g_log;

constexpr std::size_t kSteps = es_vec::kSteps;
static_assert(tb_vec::kSteps == kSteps);
constexpr double kPeriodS = mcu_golden::kImpedancePeriodS;
constexpr double kU = 0x1p-24;
constexpr double kBoundImpedance = 0.688;  // [N m], tests/scalar
constexpr double kBoundTorque = 0.465;     // [N m], tests/scalar

double g_tau_d[kSteps][2];
double g_tau_f[kSteps][2];
ci::ForceMeasurement g_sensor{};

/// One set of recorded inputs: per step q1, q2, qd1, qd2 (and fx, fy), the recorded efforts.
struct Vectors {
  const double* in;
  std::size_t inputs;
  const double* out;
};

template <class S>
ci::Vec2<S> vec(const double* v) {
  return ci::Vec2<S>(static_cast<S>(v[0]), static_cast<S>(v[1]));
}

/// One law of scalar S over the inputs, the law alone (step(); update() adds the boundary's
/// conversions and the telemetry copy): the efforts into tau; returns the instructions per step.
template <class Law>
hal_mcu::InstructionProbe run(Law& law, const Vectors& v, double (*tau)[2]) {
  using S = typename Law::Scalar;
  hal_mcu::InstructionProbe cost;
  for (std::size_t k = 0; k < kSteps; ++k) {
    const double* in_k = v.in + k * v.inputs;
    const ci::Vec2<S> q = vec<S>(in_k);
    const ci::Vec2<S> qd = vec<S>(in_k + 2);
    ci::Vec2<S> tau_k;
    if constexpr (std::is_same_v<Law, ci::TorqueImpedanceControllerT<S>>) {
      g_sensor.fx = in_k[4];
      g_sensor.fy = in_k[5];
      if (k == 0) law.reset(q);
      cost.begin();
      tau_k = law.step(q, qd, kPeriodS);
      cost.end();
    } else {
      // the observer's torque of the last period: the recorded run's previous command
      const ci::Vec2<S> applied =
          k == 0 ? ci::Vec2<S>(ci::Vec2<S>::Zero()) : vec<S>(v.out + 2 * (k - 1));
      if (k == 0) law.reset(q, qd);
      cost.begin();
      tau_k = law.step(q, qd, kPeriodS, k == 0 ? nullptr : &applied);
      cost.end();
    }
    tau[k][0] = static_cast<double>(tau_k[0]);
    tau[k][1] = static_cast<double>(tau_k[1]);
  }
  return cost;
}

/// Counts both types, checks float against double (and double against the recording when
/// `golden_tol` > 0); returns the number of failed checks.
template <class LawD, class LawF>
int compare_and_report(const char* name, LawD& law_d, LawF& law_f, const Vectors& v, double bound,
                       double golden_abs, double golden_rel) {
  const hal_mcu::InstructionProbe cd = run(law_d, v, g_tau_d);
  const hal_mcu::InstructionProbe cf = run(law_f, v, g_tau_f);
  double diff = 0.0;
  double ref = 0.0;
  double golden = 0.0;
  bool finite = true;
  bool golden_ok = true;
  for (std::size_t k = 0; k < kSteps; ++k) {
    for (int i = 0; i < 2; ++i) {
      finite = finite && std::isfinite(g_tau_f[k][i]);
      diff = std::fmax(diff, std::fabs(g_tau_f[k][i] - g_tau_d[k][i]));
      ref = std::fmax(ref, std::fabs(g_tau_d[k][i]));
      const double rec = v.out[2 * k + static_cast<std::size_t>(i)];
      const double e = std::fabs(g_tau_d[k][i] - rec);
      golden = std::fmax(golden, e);
      if (golden_abs > 0.0 && e > golden_abs + golden_rel * std::fabs(rec)) golden_ok = false;
    }
  }
  const bool ok = finite && diff <= bound && diff > kU * ref && golden_ok;
  hal::LogLine<320> line;
  line.str("impedance-step ").str(name).str(": ");
  hal_mcu::append_double_float_cost(line, cd, cf).str("; float vs double max|dtau| ");
  hal_mcu::sci(line, diff).str(" N m of bound ");
  line.fixed(bound, 3).str(" (max|tau| ").fixed(ref, 1).str("); double vs recorded ");
  hal_mcu::sci(line, golden).str(golden_abs > 0.0 ? "" : " (not checked)");
  line.str(": ").str(ok ? "PASS" : "FAIL");
  line.emit(g_log, ok ? hal::LogLevel::kInfo : hal::LogLevel::kError);
  return ok ? 0 : 1;
}

}  // namespace

extern "C" int mcu_main() {
  if (!hal_mcu::start_instruction_counter(g_log)) return 3;
  const ci::ImpedanceParams p = mcu_golden::impedance_params();
  const Vectors es_in{es_vec::kInput, es_vec::kInputs, es_vec::kOutput};
  const Vectors tb_in{tb_vec::kInput, tb_vec::kInputs, tb_vec::kOutput};
  const mcu_golden::Tolerance es_tol = mcu_golden::ImpedanceEsCase::kTolerance;
  const mcu_golden::Tolerance tb_tol = mcu_golden::TorqueImpedanceCase::kTolerance;
  int failures = 0;
  {
    static ci::ImpedanceEsControllerT<double> d(p, ci::ImpedanceEsControllerT<double>::Mode::kEs);
    static ci::ImpedanceEsControllerT<float> f(p, ci::ImpedanceEsControllerT<float>::Mode::kEs);
    failures +=
        compare_and_report("impedance-es", d, f, es_in, kBoundImpedance, es_tol.abs, es_tol.rel);
  }
  {
    static ci::ImpedanceEsControllerT<double> d(p,
                                                ci::ImpedanceEsControllerT<double>::Mode::kFixed);
    static ci::ImpedanceEsControllerT<float> f(p, ci::ImpedanceEsControllerT<float>::Mode::kFixed);
    failures += compare_and_report("impedance-fixed", d, f, es_in, kBoundImpedance, 0.0, 0.0);
  }
  {
    static ci::TorqueImpedanceControllerT<double> d(p, &g_sensor);
    static ci::TorqueImpedanceControllerT<float> f(p, &g_sensor);
    failures +=
        compare_and_report("torque-impedance", d, f, tb_in, kBoundTorque, tb_tol.abs, tb_tol.rel);
  }
  {
    // Long run: the float impedance-es over 16 s (the inputs replayed 16 times). Its phases are
    // reduced mod 2 pi (cpg.hpp, extremum_seeking.hpp), so the step's cost must not grow with t:
    // the last 2 s within 10% of the first 2 s (without the reduction the M4F's float sin/cos go
    // into their slow argument reduction past 201 rad: 10.6e3 instructions at the start, 69e3
    // after 14 s).
    static ci::ImpedanceEsControllerT<float> f(p, ci::ImpedanceEsControllerT<float>::Mode::kEs);
    constexpr std::size_t kWindows = 8;
    constexpr std::size_t kPerWindow = 2000;
    std::uint64_t max_at[kWindows] = {};
    bool finite = true;
    for (std::size_t k = 0; k < kWindows * kPerWindow; ++k) {
      const double* in_k = es_in.in + (k % kSteps) * es_in.inputs;
      const ci::Vec2<float> q = vec<float>(in_k);
      const ci::Vec2<float> qd = vec<float>(in_k + 2);
      if (k == 0) f.reset(q, qd);
      const std::uint32_t a = InstructionCounter::now();
      const ci::Vec2<float> tau = f.step(q, qd, kPeriodS);
      const std::uint64_t n = InstructionCounter::instructions(a, InstructionCounter::now());
      finite = finite && std::isfinite(tau[0]) && std::isfinite(tau[1]);
      if (n > max_at[k / kPerWindow]) max_at[k / kPerWindow] = n;
    }
    const bool ok = finite && 10U * max_at[kWindows - 1] <= 11U * max_at[0];
    hal::LogLine<200> line;
    line.str("impedance-step long run: float impedance-es max instructions per 2 s over 16 s:");
    for (std::size_t i = 0; i < kWindows; ++i) line.str(" ").u64(max_at[i]);
    line.str(": ").str(ok ? "PASS" : "FAIL");
    line.emit(g_log, ok ? hal::LogLevel::kInfo : hal::LogLevel::kError);
    if (!ok) ++failures;
  }
  hal::LogLine<64> line;
  line.str("impedance-step: ").u64(static_cast<std::uint64_t>(failures)).str(" failures");
  line.emit(g_log, hal::LogLevel::kInfo);
  return failures;
}

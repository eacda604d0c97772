// One control step (update()) of each seed 002 law on a moving state.
#include <benchmark/benchmark.h>

#include <cmath>

#include "control/impedance/impedance_laws.hpp"

namespace {

using namespace control::impedance;

template <typename Law>
void run(benchmark::State& st, Law& law) {
  double q[2] = {-0.3, -1.7}, qd[2] = {0.0, 0.0}, effort[2] = {0.0, 0.0};
  bool fresh[2] = {true, true};
  double tau[2] = {0.0, 0.0};
  double tel[runtime::kMaxTelemetry] = {};
  runtime::ControlInput in;
  in.period_s = 1e-3;
  in.q = q;
  in.qd = qd;
  in.effort = effort;
  in.fresh = fresh;
  runtime::ControlOutput out{tau, std::span<double>(tel, law.telemetry_names().size())};
  law.start(in);
  std::uint64_t k = 0;
  for (auto _ : st) {
    const double t = static_cast<double>(k % 100000) * 1e-3;
    q[0] = -0.3 + 0.1 * std::sin(t);
    q[1] = -1.7 + 0.1 * std::cos(t);
    qd[0] = 0.1 * std::cos(t);
    qd[1] = -0.1 * std::sin(t);
    in.run_cycle = k++;
    law.update(in, out);
    benchmark::DoNotOptimize(tau[0]);
  }
}

void BM_ImpedanceEs(benchmark::State& st) {
  static ImpedanceEsController law(ImpedanceParams{}, ImpedanceEsController::Mode::kEs);
  run(st, law);
}
void BM_ImpedanceFixed(benchmark::State& st) {
  static ImpedanceEsController law(ImpedanceParams{}, ImpedanceEsController::Mode::kFixed);
  run(st, law);
}
/// The triangle scenario's reference: 48 harmonics per joint (the CPG's step and output grow
/// with N; the rest of the step does not).
ImpedanceParams triangle_params() {
  ImpedanceParams p;
  p.task.shape = TaskShape::kTriangle;
  p.task.corner_radius = 0.05;
  p.harmonics = 48;
  p.ell0 = 0.00112;
  return p;
}
void BM_ImpedanceEsTriangle48(benchmark::State& st) {
  static ImpedanceEsController law(triangle_params(), ImpedanceEsController::Mode::kEs);
  run(st, law);
}
void BM_TorqueImpedance(benchmark::State& st) {
  static ForceMeasurement fm{20.0, -40.0, 1};
  static TorqueImpedanceController law(ImpedanceParams{}, &fm);
  run(st, law);
}

}  // namespace

BENCHMARK(BM_ImpedanceEs);
BENCHMARK(BM_ImpedanceFixed);
BENCHMARK(BM_ImpedanceEsTriangle48);
BENCHMARK(BM_TorqueImpedance);
BENCHMARK_MAIN();

// One update() of each seed 002 law in double and in float on the host (issue 8, item 3: the
// float instantiation's cost beside the double one; figures only, never fails on a slow machine).
// The laws see the same moving state as tests/impedance/bench_impedance.cpp; the Cortex-M counts
// are firmware/control/impedance/mcu/impedance_step_cost.cpp's.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>

#include "control/impedance/impedance_laws.hpp"

namespace {

namespace ci = control::impedance;

template <typename Law>
void run(benchmark::State& st, Law& law) {
  double q[2] = {-0.3, -1.7}, qd[2] = {0.0, 0.0}, effort[2] = {0.0, 0.0};
  bool fresh[2] = {true, true};
  double tau[2] = {0.0, 0.0};
  double tel[ci::telemetry::kCount] = {};
  runtime::ControlInput in;
  in.period_s = 1e-3;
  in.q = q;
  in.qd = qd;
  in.effort = effort;
  in.fresh = fresh;
  runtime::ControlOutput out{tau, tel};
  law.start(in);
  std::uint64_t k = 0;
  for (auto _ : st) {
    const double t = static_cast<double>(k % 100000) * 1e-3;
    q[0] = -0.3 + 0.1 * std::sin(t);
    q[1] = -1.7 + 0.1 * std::cos(t);
    qd[0] = 0.1 * std::cos(t);
    qd[1] = -0.1 * std::sin(t);
    effort[0] = tau[0];
    effort[1] = tau[1];
    in.run_cycle = k++;
    law.update(in, out);
    benchmark::DoNotOptimize(tau[0]);
  }
}

template <class S>
void BM_ImpedanceEs(benchmark::State& st) {
  static ci::ImpedanceEsControllerT<S> law(ci::ImpedanceParams{},
                                           ci::ImpedanceEsControllerT<S>::Mode::kEs);
  run(st, law);
}
template <class S>
void BM_ImpedanceFixed(benchmark::State& st) {
  static ci::ImpedanceEsControllerT<S> law(ci::ImpedanceParams{},
                                           ci::ImpedanceEsControllerT<S>::Mode::kFixed);
  run(st, law);
}
template <class S>
void BM_TorqueImpedance(benchmark::State& st) {
  static ci::ForceMeasurement fm{20.0, -40.0, 1};
  static ci::TorqueImpedanceControllerT<S> law(ci::ImpedanceParams{}, &fm);
  run(st, law);
}

}  // namespace

BENCHMARK(BM_ImpedanceEs<double>);
BENCHMARK(BM_ImpedanceEs<float>);
BENCHMARK(BM_ImpedanceFixed<double>);
BENCHMARK(BM_ImpedanceFixed<float>);
BENCHMARK(BM_TorqueImpedance<double>);
BENCHMARK(BM_TorqueImpedance<float>);
BENCHMARK_MAIN();

// One 2 kHz control step of the hexapod laws including the trajectory generation and the model
// evaluation (inverse kinematics, K, the rigid and friction regressors, an LU of K^T), Google
// Benchmark. Figures only (the machine is shared); the seed needed 0.15 ms on a 333 MHz PowerPC.
#include <benchmark/benchmark.h>

#include <cmath>

#include "control/hexapod/hexapod_laws.hpp"
#include "hex_fixtures.hpp"
#include "law_io.hpp"

namespace {

namespace hm = models::hexapod;
using control::hexapod::Law;

void run_updates(benchmark::State& state, Law law, control::hexapod::TaskKind kind,
                 int latency_periods = 0) {
  control::hexapod::HexapodController c = hexfix::test_law(law, kind, latency_periods);
  mc_test::LawIo<6> io(c, 5e-4);
  for (double& v : io.q) v = 0.4986;
  c.start(io.in);
  std::uint64_t k = 0;
  for (auto _ : state) {
    io.in.run_cycle = k;
    io.in.t_s = 5e-4 * static_cast<double>(k % 4000);
    io.q[0] = 0.4986 + 1e-6 * static_cast<double>(k % 100);  // keep the inputs changing
    c.update(io.in, io.out);
    benchmark::DoNotOptimize(io.effort);
    benchmark::DoNotOptimize(io.telemetry);
    ++k;
  }
}

void BM_PsmStepCircle(benchmark::State& s) {
  run_updates(s, Law::kPSm, control::hexapod::TaskKind::kCircle);
}
BENCHMARK(BM_PsmStepCircle);
void BM_PsmStepSquare(benchmark::State& s) {
  run_updates(s, Law::kPSm, control::hexapod::TaskKind::kSquare);
}
BENCHMARK(BM_PsmStepSquare);
// with the latency compensation of the image (one period, in-flight commands through M_a)
void BM_PsmStepCircleLatency1(benchmark::State& s) {
  run_updates(s, Law::kPSm, control::hexapod::TaskKind::kCircle, 1);
}
BENCHMARK(BM_PsmStepCircleLatency1);
void BM_PffStepCircle(benchmark::State& s) {
  run_updates(s, Law::kPFf, control::hexapod::TaskKind::kCircle);
}
BENCHMARK(BM_PffStepCircle);
void BM_CfffStepCircle(benchmark::State& s) {
  run_updates(s, Law::kCfFf, control::hexapod::TaskKind::kCircle);
}
BENCHMARK(BM_CfffStepCircle);

void BM_ModelEvaluation(benchmark::State& state) {
  const hm::Kinematics kin = hm::make_kinematics(hm::Geometry{});
  const control::hexapod::HexapodTrajectory traj{control::hexapod::TaskSpec{}};
  hm::Motion m;
  hm::Evaluation ev;
  std::uint64_t k = 0;
  for (auto _ : state) {
    traj.at(5e-4 * static_cast<double>(k % 4000), m);
    hm::evaluate(kin, m, ev);
    benchmark::DoNotOptimize(ev.a);
    benchmark::DoNotOptimize(ev.af);
    ++k;
  }
}
BENCHMARK(BM_ModelEvaluation);

}  // namespace

BENCHMARK_MAIN();

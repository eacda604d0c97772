// One 2 kHz control step of the hexapod laws including the trajectory generation and the model
// evaluation (inverse kinematics, K, the rigid and friction regressors, an LU of K^T), Google
// Benchmark. Figures only (the machine is shared); the seed needed 0.15 ms on a 333 MHz PowerPC.
#include <benchmark/benchmark.h>

#include <cmath>

#include "control/hexapod/hexapod_laws.hpp"
#include "hex_fixtures.hpp"

namespace {

namespace hm = models::hexapod;
using control::hexapod::Law;

void run_updates(benchmark::State& state, Law law, control::hexapod::TaskKind kind,
                 int latency_periods = 0) {
  const control::hexapod::NominalModel nom = hexfix::test_nominal();
  control::hexapod::TaskSpec spec;
  spec.kind = kind;
  control::hexapod::LawGains gains;
  gains.latency_periods = latency_periods;
  control::hexapod::HexapodController c(law, gains, nom, control::hexapod::HexapodTrajectory(spec));
  double q[6], qd[6] = {}, fb[6] = {}, effort[6] = {};
  bool fresh[6] = {true, true, true, true, true, true};
  double telemetry[runtime::kMaxTelemetry] = {};
  for (double& v : q) v = 0.4986;
  runtime::ControlInput in;
  in.q = q;
  in.qd = qd;
  in.effort = fb;
  in.fresh = fresh;
  in.period_s = 5e-4;
  runtime::ControlOutput out{effort, std::span<double>(telemetry, c.telemetry_names().size())};
  c.start(in);
  std::uint64_t k = 0;
  for (auto _ : state) {
    in.run_cycle = k;
    in.t_s = 5e-4 * static_cast<double>(k % 4000);
    q[0] = 0.4986 + 1e-6 * static_cast<double>(k % 100);  // keep the inputs changing
    c.update(in, out);
    benchmark::DoNotOptimize(effort);
    benchmark::DoNotOptimize(telemetry);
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

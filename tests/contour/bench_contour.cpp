// One control step (update()) of each contour law (Google Benchmark): the per-cycle compute
// time of seed 000's laws on the host. Figures only (the machine is shared).
#include <benchmark/benchmark.h>

#include <cmath>

#include "control/contour/computed_torque_controller.hpp"
#include "control/contour/contour_index_controller.hpp"
#include "control/contour/vcs_error.hpp"
#include "law_io.hpp"

namespace {

template <typename Law>
void run_updates(benchmark::State& state, Law& law) {
  mc_test::LawIo<2> io(law, 0.001);
  io.q[0] = 0.17;
  io.q[1] = 1.57;
  io.qd[0] = 0.1;
  io.qd[1] = -0.2;
  law.start(io.in);
  std::uint64_t k = 0;
  for (auto _ : state) {
    io.in.run_cycle = k;
    io.in.t_s = 0.001 * static_cast<double>(k % 1000);
    io.q[0] = 0.17 + 1e-4 * static_cast<double>(k % 100);  // keep the inputs changing
    law.update(io.in, io.out);
    benchmark::DoNotOptimize(io.effort);
    benchmark::DoNotOptimize(io.telemetry);
    ++k;
  }
}

const models::Arm2Model& model() {
  static const models::Arm2Model m = models::make_arm2_model(models::Arm2Params{});
  return m;
}

void BM_ContourIndexUpdateCircle(benchmark::State& state) {
  control::ContourIndexController law(model());
  run_updates(state, law);
}
BENCHMARK(BM_ContourIndexUpdateCircle);

void BM_ContourIndexUpdateEllipse(benchmark::State& state) {
  control::VcsLawParams p;
  p.contour = trajectory::section5_ellipse();
  control::ContourIndexController law(model(), p);
  run_updates(state, law);
}
BENCHMARK(BM_ContourIndexUpdateEllipse);

void BM_TnNormalUpdate(benchmark::State& state) {
  control::TnNormalController law(model());
  run_updates(state, law);
}
BENCHMARK(BM_TnNormalUpdate);

void BM_ComputedTorqueUpdate(benchmark::State& state) {
  control::ComputedTorqueController law(model());
  run_updates(state, law);
}
BENCHMARK(BM_ComputedTorqueUpdate);

// The exact contour distance (the metric, not part of a control step) for comparison.
void BM_EllipseDistance(benchmark::State& state) {
  const trajectory::ContourReference c(trajectory::section5_ellipse());
  Eigen::Vector2d p(0.2, 0.17);
  for (auto _ : state) {
    p[0] += 1e-9;
    benchmark::DoNotOptimize(c.distance_to_contour(p));
  }
}
BENCHMARK(BM_EllipseDistance);

}  // namespace

BENCHMARK_MAIN();

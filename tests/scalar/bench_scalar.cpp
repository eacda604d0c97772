// One update() of each law in double and in float (Google Benchmark; figures only, never fails
// on a slow machine). On the host both run on a double FPU, so the ratio here is not the MCU's
// (on a Cortex-M4F the double laws run in software): it shows the float path costs no more.
#include <benchmark/benchmark.h>

#include <cmath>

#include "control/contour/computed_torque_controller.hpp"
#include "control/contour/contour_index_controller.hpp"
#include "control/joint_pd_gravity_controller.hpp"
#include "law_io.hpp"
#include "models/arm2_model.hpp"
#include "trajectory/blended_sinusoid.hpp"

namespace {

models::Arm2Model nominal() { return models::make_arm2_model(models::Arm2Params{}); }

trajectory::BlendedSinusoid track_reference() {
  trajectory::BlendedSinusoidSpec s;
  s.joints = 2;
  s.center[0] = -1.2;
  s.center[1] = 0.6;
  s.amplitude[0] = 0.3;
  s.amplitude[1] = 0.4;
  s.frequency_hz = 0.5;
  s.blend_s = 1.0;
  return trajectory::BlendedSinusoid(s);
}

void run_updates(benchmark::State& state, runtime::ControlLaw& law) {
  mc_test::LawIo<2> io(law, 0.001);
  io.q[0] = 0.17;
  io.q[1] = 1.57;
  law.start(io.in);
  std::uint64_t k = 0;
  for (auto _ : state) {
    io.at(k % 10'000);
    io.q[0] = 0.17 + 0.05 * std::sin(io.in.t_s);
    io.q[1] = 1.57 + 0.05 * std::cos(io.in.t_s);
    law.update(io.in, io.out);
    benchmark::DoNotOptimize(io.effort[0]);
    ++k;
  }
}

template <class S>
void BM_ContourIndex(benchmark::State& state) {
  control::ContourIndexControllerT<S> law(nominal());
  run_updates(state, law);
}

template <class S>
void BM_TnNormal(benchmark::State& state) {
  control::TnNormalControllerT<S> law(nominal());
  run_updates(state, law);
}

template <class S>
void BM_ComputedTorque(benchmark::State& state) {
  control::ComputedTorqueControllerT<S> law(nominal());
  run_updates(state, law);
}

template <class S>
void BM_JointPd(benchmark::State& state) {
  control::JointPdGravityControllerT<S> law(nominal(), control::JointPdGravityGains{},
                                            track_reference());
  run_updates(state, law);
}

BENCHMARK_TEMPLATE(BM_ContourIndex, double);
BENCHMARK_TEMPLATE(BM_ContourIndex, float);
BENCHMARK_TEMPLATE(BM_TnNormal, double);
BENCHMARK_TEMPLATE(BM_TnNormal, float);
BENCHMARK_TEMPLATE(BM_ComputedTorque, double);
BENCHMARK_TEMPLATE(BM_ComputedTorque, float);
BENCHMARK_TEMPLATE(BM_JointPd, double);
BENCHMARK_TEMPLATE(BM_JointPd, float);

}  // namespace

BENCHMARK_MAIN();

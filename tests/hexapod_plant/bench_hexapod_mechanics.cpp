// Hexapod plant mechanics (Google Benchmark): acceleration() and one RK4 step at the plant's
// dt of the library beside the test-only reference copy (mechanics_reference.*), which it
// reproduces bit for bit (mechanics_bitexact_test). Compare the two as a ratio within one run.
#include <benchmark/benchmark.h>

#include <array>
#include <random>

#include "hexapod_plant/mechanics.hpp"
#include "mechanics_reference.hpp"

namespace hp = hexapod_plant;
namespace ref = hexapod_plant_reference;

namespace {

constexpr int kStates = 64;
constexpr double kDt = 2.5e-5;

struct Sample {
  hp::Mat3 R;
  hp::Vec3 r;
  hp::Vec6 v;
  hp::Vec6 Q;
};

/// Moving states near home (a mix as in the HIL runs).
const std::array<Sample, kStates>& samples() {
  static const std::array<Sample, kStates> s = [] {
    std::array<Sample, kStates> out{};
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (Sample& x : out) {
      x.R = hp::rotation_zyx(0.1 * u(rng), 0.1 * u(rng), 0.1 * u(rng));
      x.r = hp::Vec3(0.03 * u(rng), 0.03 * u(rng), 0.46 + 0.03 * u(rng));
      for (int i = 0; i < 6; ++i) {
        x.v[i] = (i < 3 ? 0.1 : 0.5) * u(rng);
        x.Q[i] = 40.0 + 50.0 * u(rng);
      }
    }
    return out;
  }();
  return s;
}

template <typename Model>
void acceleration(benchmark::State& state) {
  const Model model;
  const auto& s = samples();
  std::size_t i = 0;
  for (auto _ : state) {
    const Sample& x = s[i++ % kStates];
    benchmark::DoNotOptimize(model.acceleration(x.R, x.r, x.v, x.Q));
  }
}

template <typename Model, typename State>
void step(benchmark::State& state) {
  const Model model;
  const auto& s = samples();
  State st;
  st.r = s[0].r;
  st.q = Eigen::Quaterniond(s[0].R);
  st.v = s[0].v;
  const State start = st;
  int n = 0;
  for (auto _ : state) {
    step_rk4(model, st, s[0].Q, kDt);
    benchmark::DoNotOptimize(st);
    if (++n == 4000) {  // stay near the start state (80 ms of plant time)
      st = start;
      n = 0;
    }
  }
}

void BM_AccelerationReference(benchmark::State& state) { acceleration<ref::Hexapod>(state); }
void BM_Acceleration(benchmark::State& state) { acceleration<hp::Hexapod>(state); }
void BM_StepRk4Reference(benchmark::State& state) { step<ref::Hexapod, ref::State>(state); }
void BM_StepRk4(benchmark::State& state) { step<hp::Hexapod, hp::State>(state); }

BENCHMARK(BM_AccelerationReference);
BENCHMARK(BM_Acceleration);
BENCHMARK(BM_StepRk4Reference);
BENCHMARK(BM_StepRk4);

}  // namespace

BENCHMARK_MAIN();

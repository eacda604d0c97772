// The steady-state control cycle never touches the heap. This binary replaces the global
// allocation functions (and, outside the sanitizer build, malloc, calloc and realloc) with
// counting versions and runs the arm2 law in the cyclic executive against the scripted drives,
// with the CSV record sink writing to a file (its buffer is small, so the write path is inside
// the window too) and heartbeat supervision on. Counting covers 10,000 whole RUN cycles, from the
// end of the 100th law update to the start of the 10,100th: everything the executive does per
// cycle (waiting, frames, masters, law, commands, record row, flight recorder) is inside.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <new>
#include <string>
#include <vector>

#include "control/joint_pd_gravity_controller.hpp"
#include "hal_linux/record_sink.hpp"
#include "runtime/cyclic_executive.hpp"
#include "runtime_test_support.hpp"

#define MC_TEST_ALLOC_HOOKS_IMPLEMENTATION  // this binary links no mc_test_alloc_hooks
#include "../common/alloc_hooks.hpp"

using mc_test::g_counting;
using mc_test::g_mallocs;
using mc_test::g_news;

namespace {

constexpr std::uint64_t kWindowStart = 100;      // counting starts after this law update
constexpr std::uint64_t kWindowCycles = 10'000;  // whole cycles counted

/// Wraps the real law and opens / closes the counting window at its update calls.
class WindowLaw final : public runtime::ControlLaw {
 public:
  explicit WindowLaw(runtime::ControlLaw& inner) : inner_(inner) {}
  [[nodiscard]] std::size_t axis_count() const override { return inner_.axis_count(); }
  [[nodiscard]] std::span<const char* const> telemetry_names() const override {
    return inner_.telemetry_names();
  }
  void idle(const runtime::ControlInput& in, std::span<double> t) override { inner_.idle(in, t); }
  void start(const runtime::ControlInput& in) override { inner_.start(in); }
  void update(const runtime::ControlInput& in, runtime::ControlOutput& out) override {
    ++calls;
    if (calls == kWindowStart + kWindowCycles + 1) g_counting.store(false);
    inner_.update(in, out);
    if (calls == kWindowStart) g_counting.store(true);
  }
  std::uint64_t calls = 0;

 private:
  runtime::ControlLaw& inner_;
};

void run_window(runtime::Mode mode) {
  const auto pmode = mode == runtime::Mode::kLockstep ? rt_test::PlantMode::kLockstep
                                                      : rt_test::PlantMode::kRealtime;
  auto h = std::make_unique<rt_test::Harness>(2, pmode);
  h->plant.q_start = {-1.5707963267948966, 0.0};
  h->plant.heartbeat_period_cycles = 100;
  const std::string path = ::testing::TempDir() + "noalloc-" + std::to_string(::getpid()) + "-" +
                           runtime::to_string(mode) + ".csv";
  hal_linux::CsvRecordSink csv(path, 16 * 1024);
  h->platform.record = &csv;

  trajectory::BlendedSinusoidSpec spec;
  spec.center = {-1.2, 0.6};
  spec.amplitude = {0.3, 0.4};
  spec.frequency_hz = 0.5;
  spec.blend_s = 1.0;
  control::JointPdGravityController pd(models::make_arm2_model(models::Arm2Params{}),
                                       control::JointPdGravityGains{},
                                       trajectory::BlendedSinusoid(spec));
  WindowLaw law(pd);
  runtime::ExecutiveConfig cfg;
  cfg.axes = 2;
  cfg.mode = mode;
  cfg.run_cycles = kWindowStart + kWindowCycles + 50;
  cfg.heartbeat_timeout_ns = 500'000'000;
  std::vector<double> flight(256 * runtime::CyclicExecutive::kMaxColumns);
  auto ex = std::make_unique<runtime::CyclicExecutive>(h->platform, cfg, law, flight);

  g_news = 0;
  g_mallocs = 0;
  ASSERT_EQ(ex->run(), 0) << ex->status();
  g_counting.store(false);
  EXPECT_GT(law.calls, kWindowStart + kWindowCycles);
  EXPECT_EQ(g_news.load(), 0U) << "operator new calls in " << kWindowCycles << " cycles";
#if MC_COUNTS_MALLOC
  EXPECT_EQ(g_mallocs.load(), 0U) << "malloc calls in " << kWindowCycles << " cycles";
#endif
  EXPECT_GT(csv.rows(0), kWindowCycles);
  EXPECT_EQ(csv.write_errors(), 0U);
  ::unlink(path.c_str());
}

TEST(RuntimeNoAlloc, LockstepCycleAllocatesNothing) { run_window(runtime::Mode::kLockstep); }

TEST(RuntimeNoAlloc, RealtimeCycleAllocatesNothing) { run_window(runtime::Mode::kRealtime); }

TEST(RuntimeNoAlloc, TheCountersSeeAllocations) {
  g_news = 0;
  g_mallocs = 0;
  g_counting.store(true);
  auto* p = new int(3);
  void* m = std::malloc(16);
  g_counting.store(false);
  EXPECT_EQ(g_news.load(), 1U);
#if MC_COUNTS_MALLOC
  EXPECT_GE(g_mallocs.load(), 1U);
#endif
  delete p;
  std::free(m);
}

}  // namespace

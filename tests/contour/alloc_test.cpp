// The contour laws never touch the heap per cycle: this binary replaces the global allocation
// functions (and, outside the sanitizer build, malloc/calloc/realloc) with counting versions and
// runs 10,000 update() calls of each law on a moving state.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <new>

#include "control/contour/computed_torque_controller.hpp"
#include "control/contour/contour_index_controller.hpp"

#define MC_TEST_ALLOC_HOOKS_IMPLEMENTATION  // this binary links no mc_test_alloc_hooks
#include "../common/alloc_hooks.hpp"

#define CONTOUR_COUNTS_MALLOC MC_COUNTS_MALLOC

namespace {

using mc_test::allocations_in;

TEST(ContourNoAlloc, CounterSeesAnAllocation) {
  // Without this a zero below would prove nothing.
  EXPECT_GE(allocations_in([] {
              int* volatile p = new int(7);
              delete p;
            }),
            1u);
#if CONTOUR_COUNTS_MALLOC
  EXPECT_EQ(allocations_in([] {
              void* volatile p = std::malloc(24);
              std::free(p);
            }),
            1u);
#endif
}

std::uint64_t allocations_over_updates(runtime::ControlLaw& law) {
  double q[2] = {0.17, 1.57};
  double qd[2] = {0.0, 0.0};
  double fb[2] = {0.0, 0.0};
  bool fresh[2] = {true, true};
  double effort[2] = {0.0, 0.0};
  double telemetry[runtime::kMaxTelemetry] = {};
  runtime::ControlInput in;
  in.q = q;
  in.qd = qd;
  in.effort = fb;
  in.fresh = fresh;
  in.period_s = 0.001;
  runtime::ControlOutput out{effort, std::span<double>(telemetry, law.telemetry_names().size())};
  law.idle(in, out.telemetry);
  law.start(in);
  double checksum = 0.0;
  const std::uint64_t n = allocations_in([&] {
    for (std::uint64_t k = 0; k < 10'000; ++k) {
      in.cycle = k;
      in.run_cycle = k;
      in.t_s = 0.001 * static_cast<double>(k);
      // A state that moves around the start pose (the efforts are not applied to anything).
      q[0] = 0.17 + 0.2 * std::sin(3.0 * in.t_s);
      q[1] = 1.57 + 0.3 * std::cos(2.0 * in.t_s);
      qd[0] = 0.6 * std::cos(3.0 * in.t_s);
      qd[1] = -0.6 * std::sin(2.0 * in.t_s);
      law.update(in, out);
      checksum += effort[0] + effort[1];
    }
  });
  EXPECT_TRUE(std::isfinite(checksum));
  return n;
}

TEST(ContourNoAlloc, TenThousandUpdatesOfEachLaw) {
  const models::Arm2Model model = models::make_arm2_model(models::Arm2Params{});
  control::VcsLawParams ellipse;
  ellipse.contour = trajectory::section5_ellipse();
  control::ContourIndexController ci(model);
  control::ContourIndexController ci_ellipse(model, ellipse);
  control::TnNormalController tn(model);
  control::ComputedTorqueController ct(model);
  EXPECT_EQ(allocations_over_updates(ci), 0u);
  EXPECT_EQ(allocations_over_updates(ci_ellipse), 0u);
  EXPECT_EQ(allocations_over_updates(tn), 0u);
  EXPECT_EQ(allocations_over_updates(ct), 0u);
}

}  // namespace

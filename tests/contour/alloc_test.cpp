// The contour laws never touch the heap per cycle: this binary links the counting allocation
// functions of tests/common (operator new and, outside the sanitizer build, malloc/calloc/realloc)
// and runs 10,000 update() calls of each law on a moving state.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <new>

#include "control/contour/computed_torque_controller.hpp"
#include "control/contour/contour_index_controller.hpp"

#include "alloc_hooks.hpp"
#include "law_io.hpp"

namespace {

using mc_test::allocations_in;

TEST(ContourNoAlloc, CounterSeesAnAllocation) {
  // Without this a zero below would prove nothing.
  EXPECT_GE(allocations_in([] {
              int* volatile p = new int(7);
              delete p;
            }),
            1u);
#if MC_COUNTS_MALLOC
  EXPECT_EQ(allocations_in([] {
              void* volatile p = std::malloc(24);
              std::free(p);
            }),
            1u);
#endif
}

std::uint64_t allocations_over_updates(runtime::ControlLaw& law) {
  mc_test::LawIo<2> io(law, 0.001);
  io.q[0] = 0.17;
  io.q[1] = 1.57;
  law.idle(io.in, io.out.telemetry);
  law.start(io.in);
  double checksum = 0.0;
  const std::uint64_t n = allocations_in([&] {
    for (std::uint64_t k = 0; k < 10'000; ++k) {
      io.at(k);
      const double t = io.in.t_s;
      // A state that moves around the start pose (the efforts are not applied to anything).
      io.q[0] = 0.17 + 0.2 * std::sin(3.0 * t);
      io.q[1] = 1.57 + 0.3 * std::cos(2.0 * t);
      io.qd[0] = 0.6 * std::cos(3.0 * t);
      io.qd[1] = -0.6 * std::sin(2.0 * t);
      law.update(io.in, io.out);
      checksum += io.effort[0] + io.effort[1];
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

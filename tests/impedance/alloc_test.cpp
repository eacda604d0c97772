// The seed 002 laws never touch the heap in their steady-state step: this binary links the
// counting allocation functions of tests/common (operator new and, outside the sanitizer build,
// malloc/calloc/realloc) and runs 10,000 update() calls of each law on a moving state.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>

#include "alloc_hooks.hpp"
#include "control/impedance/impedance_laws.hpp"
#include "law_io.hpp"

namespace {

using namespace control::impedance;

template <typename Law>
std::uint64_t count_updates(Law& law) {
  mc_test::LawIo<2> io(law, 1e-3);
  io.q[0] = -0.3;
  io.q[1] = -1.7;
  law.start(io.in);
  return mc_test::allocations_in([&] {
    for (std::uint64_t k = 0; k < 10000; ++k) {
      io.at(k);
      const double t = io.in.t_s;
      io.q[0] = -0.3 + 0.1 * std::sin(t);
      io.q[1] = -1.7 + 0.1 * std::cos(t);
      io.qd[0] = 0.1 * std::cos(t);
      io.qd[1] = -0.1 * std::sin(t);
      law.update(io.in, io.out);
    }
  });
}

}  // namespace

TEST(ImpedanceAlloc, CountingWorks) {
  EXPECT_GE(mc_test::allocations_in([] {
              int* volatile p = new int(3);
              delete p;
            }),
            1U);  // operator new, and malloc below it where counted
#if MC_COUNTS_MALLOC
  EXPECT_EQ(mc_test::allocations_in([] {
              void* volatile p = std::malloc(24);
              std::free(p);
            }),
            1U);
#endif
}

TEST(ImpedanceAlloc, NoHeapInTheSteadyStateStep) {
  const ImpedanceParams p;
  ImpedanceEsController es(p, ImpedanceEsController::Mode::kEs);
  ImpedanceEsController fixed(p, ImpedanceEsController::Mode::kFixed);
  ForceMeasurement fm;
  fm.fx = 10.0;
  TorqueImpedanceController tb(p, &fm);
  EXPECT_EQ(count_updates(es), 0U);
  EXPECT_EQ(count_updates(fixed), 0U);
  EXPECT_EQ(count_updates(tb), 0U);
}

// The hexapod laws never touch the heap per cycle: this binary links the counting allocation
// functions of tests/common (alloc_hooks.hpp: operator new and, outside the sanitizer build,
// malloc/calloc/realloc) and runs 2,000 update() calls (1 s at 2 kHz) of each law (trajectory
// generation and the model included) on a moving measurement.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>

#include "alloc_hooks.hpp"
#include "control/hexapod/hexapod_laws.hpp"
#include "hex_fixtures.hpp"
#include "law_io.hpp"

namespace {

namespace hm = models::hexapod;
using control::hexapod::HexapodController;
using control::hexapod::Law;

using mc_test::allocations_in;

TEST(HexapodNoAlloc, CounterSeesAnAllocation) {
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

std::uint64_t allocations_over_updates(Law law, control::hexapod::TaskKind kind,
                                       int latency_periods = 0) {
  HexapodController c = hexfix::test_law(law, kind, latency_periods);
  mc_test::LawIo<6> io(c, 5e-4);
  for (double& v : io.q) v = 0.4986;
  c.idle(io.in, io.out.telemetry);
  c.start(io.in);
  double checksum = 0.0;
  const std::uint64_t n = allocations_in([&] {
    for (std::uint64_t k = 0; k < 2'000; ++k) {
      io.at(k);
      for (int j = 0; j < 6; ++j) io.q[j] = 0.4986 + 0.004 * std::sin(20.0 * io.in.t_s + j);
      c.update(io.in, io.out);
      checksum += io.effort[0] + io.effort[5];
    }
  });
  EXPECT_TRUE(std::isfinite(checksum));
  return n;
}

TEST(HexapodNoAlloc, TwoThousandUpdatesOfEachLaw) {
  for (Law l : {Law::kCfFf, Law::kPFf, Law::kPSm, Law::kPSmPrime}) {
    EXPECT_EQ(allocations_over_updates(l, control::hexapod::TaskKind::kCircle), 0u)
        << control::hexapod::to_string(l);
    EXPECT_EQ(allocations_over_updates(l, control::hexapod::TaskKind::kSquareOffset), 0u)
        << control::hexapod::to_string(l);
    // with the latency compensation (the image's default)
    EXPECT_EQ(allocations_over_updates(l, control::hexapod::TaskKind::kCircle, 1), 0u)
        << control::hexapod::to_string(l);
  }
}

}  // namespace

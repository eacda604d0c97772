// The hexapod laws never touch the heap per cycle: this binary replaces the global allocation
// functions (and, outside the sanitizer build, malloc/calloc/realloc) with counting versions and
// runs 2,000 update() calls (1 s at 2 kHz) of each law (trajectory generation and the model
// included) on a moving measurement.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <new>

#include "control/hexapod/hexapod_laws.hpp"

namespace {

std::atomic<std::uint64_t> g_allocations{0};
std::atomic<bool> g_counting{false};

void note() {
  if (g_counting.load(std::memory_order_relaxed)) {
    g_allocations.fetch_add(1, std::memory_order_relaxed);
  }
}

void* plain_new(std::size_t n) {
  note();
  void* p = std::malloc(n == 0 ? 1 : n);
  if (p == nullptr) std::abort();
  return p;
}

void* aligned_new(std::size_t n, std::align_val_t al) {
  note();
  const auto a = static_cast<std::size_t>(al);
  void* p = std::aligned_alloc(a, ((n == 0 ? 1 : n) + a - 1) / a * a);
  if (p == nullptr) std::abort();
  return p;
}

}  // namespace

void* operator new(std::size_t n) { return plain_new(n); }
void* operator new[](std::size_t n) { return plain_new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept { return plain_new(n); }
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept { return plain_new(n); }
void* operator new(std::size_t n, std::align_val_t a) { return aligned_new(n, a); }
void* operator new[](std::size_t n, std::align_val_t a) { return aligned_new(n, a); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

// AddressSanitizer provides malloc itself: the sanitizer build counts operator new only.
#if !defined(__SANITIZE_ADDRESS__)
extern "C" {
void* __libc_malloc(std::size_t);               // NOLINT
void* __libc_calloc(std::size_t, std::size_t);  // NOLINT
void* __libc_realloc(void*, std::size_t);       // NOLINT
void* malloc(std::size_t n) noexcept {
  note();
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t m) noexcept {
  note();
  return __libc_calloc(n, m);
}
void* realloc(void* p, std::size_t n) noexcept {
  note();
  return __libc_realloc(p, n);
}
}
#define HEXAPOD_COUNTS_MALLOC 1
#else
#define HEXAPOD_COUNTS_MALLOC 0
#endif

namespace {

namespace hm = models::hexapod;
using control::hexapod::HexapodController;
using control::hexapod::Law;

template <typename F>
std::uint64_t allocations_in(F&& f) {
  g_allocations = 0;
  g_counting = true;
  f();
  g_counting = false;
  return g_allocations.load();
}

TEST(HexapodNoAlloc, CounterSeesAnAllocation) {
  EXPECT_GE(allocations_in([] {
              int* volatile p = new int(7);
              delete p;
            }),
            1u);
#if HEXAPOD_COUNTS_MALLOC
  EXPECT_EQ(allocations_in([] {
              void* volatile p = std::malloc(24);
              std::free(p);
            }),
            1u);
#endif
}

std::uint64_t allocations_over_updates(Law law, control::hexapod::TaskKind kind,
                                       int latency_periods = 0) {
  control::hexapod::NominalModel nom;
  nom.p_hat = hm::rigid_parameters(hm::MassModel{}, nom.kin);
  nom.pf_bar = 0.5 * hm::friction_parameters(hm::FrictionModel{});
  control::hexapod::TaskSpec spec;
  spec.kind = kind;
  control::hexapod::LawGains gains;
  gains.latency_periods = latency_periods;
  HexapodController c(law, gains, nom, control::hexapod::HexapodTrajectory(spec));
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
  c.idle(in, out.telemetry);
  c.start(in);
  double checksum = 0.0;
  const std::uint64_t n = allocations_in([&] {
    for (std::uint64_t k = 0; k < 2'000; ++k) {
      in.cycle = k;
      in.run_cycle = k;
      in.t_s = 5e-4 * static_cast<double>(k);
      for (int j = 0; j < 6; ++j) q[j] = 0.4986 + 0.004 * std::sin(20.0 * in.t_s + j);
      c.update(in, out);
      checksum += effort[0] + effort[5];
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

// The seed 002 laws never touch the heap in their steady-state step: this binary replaces the
// global allocation functions (and, outside the sanitizer build, malloc/calloc/realloc) with
// counting versions and runs 10,000 update() calls of each law on a moving state.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <new>

#include "control/impedance/impedance_laws.hpp"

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
#endif

namespace {

using namespace control::impedance;

template <typename Law>
std::uint64_t count_updates(Law& law) {
  double q[2] = {-0.3, -1.7}, qd[2] = {0.0, 0.0}, effort[2] = {0.0, 0.0};
  bool fresh[2] = {true, true};
  double tau[2] = {0.0, 0.0};
  double tel[runtime::kMaxTelemetry] = {};
  runtime::ControlInput in;
  in.period_s = 1e-3;
  in.q = q;
  in.qd = qd;
  in.effort = effort;
  in.fresh = fresh;
  runtime::ControlOutput out{tau, std::span<double>(tel, law.telemetry_names().size())};
  law.start(in);
  g_allocations.store(0);
  g_counting.store(true);
  for (int k = 0; k < 10000; ++k) {
    in.run_cycle = static_cast<std::uint64_t>(k);
    in.t_s = k * 1e-3;
    q[0] = -0.3 + 0.1 * std::sin(in.t_s);
    q[1] = -1.7 + 0.1 * std::cos(in.t_s);
    qd[0] = 0.1 * std::cos(in.t_s);
    qd[1] = -0.1 * std::sin(in.t_s);
    law.update(in, out);
  }
  g_counting.store(false);
  return g_allocations.load();
}

}  // namespace

TEST(ImpedanceAlloc, CountingWorks) {
  g_allocations.store(0);
  g_counting.store(true);
  int* volatile p = new int(3);
  g_counting.store(false);
  delete p;
  EXPECT_GE(g_allocations.load(), 1U);  // operator new, and malloc below it where counted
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

// Allocation counting for the no-heap tests: replacements of the global operator new/delete
// (every form) and, outside the AddressSanitizer build (ASan owns malloc), of malloc, calloc and
// realloc, forwarding to glibc's own entry points. Counting is off until a test switches it on,
// so gtest's own allocations outside the measured window are not seen.
//
// Use: link the object library mc_test_alloc_hooks (tests/common/CMakeLists.txt), or, in a test
// binary whose build does not link it, define MC_TEST_ALLOC_HOOKS_IMPLEMENTATION before
// including this header in exactly one source file of the binary (the replacements must be
// defined once per program).
//
//   mc_test::alloc_reset(); mc_test::g_counting = true; ...; mc_test::g_counting = false;
//   EXPECT_EQ(mc_test::g_news.load(), 0U);  if (MC_COUNTS_MALLOC) EXPECT_EQ(mc_test::g_mallocs...)
// or  mc_test::allocations_in([&] { ... })  (news + mallocs).
#pragma once

#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <new>

#if defined(__SANITIZE_ADDRESS__)
#define MC_COUNTS_MALLOC 0
#else
#define MC_COUNTS_MALLOC 1
#endif

namespace mc_test {

extern std::atomic<std::uint64_t> g_news;     ///< operator new calls while counting
extern std::atomic<std::uint64_t> g_mallocs;  ///< malloc/calloc/realloc calls while counting
extern std::atomic<bool> g_counting;

/// True when malloc and friends are counted too (not under AddressSanitizer).
inline constexpr bool kCountsMalloc = MC_COUNTS_MALLOC != 0;

inline void alloc_reset() {
  g_news = 0;
  g_mallocs = 0;
}

/// Allocations (operator new + counted mallocs) made by f().
template <typename F>
std::uint64_t allocations_in(F&& f) {
  alloc_reset();
  g_counting = true;
  f();
  g_counting = false;
  return g_news.load() + g_mallocs.load();
}

}  // namespace mc_test

#if defined(MC_TEST_ALLOC_HOOKS_IMPLEMENTATION)

namespace mc_test {

std::atomic<std::uint64_t> g_news{0};
std::atomic<std::uint64_t> g_mallocs{0};
std::atomic<bool> g_counting{false};

namespace {

void* counted_new(std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_news.fetch_add(1, std::memory_order_relaxed);
  void* p = std::malloc(n == 0 ? 1 : n);
  if (p == nullptr) std::abort();  // built without exceptions: no std::bad_alloc
  return p;
}

void* counted_new_aligned(std::size_t n, std::align_val_t a) {
  if (g_counting.load(std::memory_order_relaxed)) g_news.fetch_add(1, std::memory_order_relaxed);
  const auto align = static_cast<std::size_t>(a);
  const std::size_t size = ((n == 0 ? 1 : n) + align - 1) / align * align;
  void* p = std::aligned_alloc(align, size);
  if (p == nullptr) std::abort();
  return p;
}

}  // namespace
}  // namespace mc_test

void* operator new(std::size_t n) { return mc_test::counted_new(n); }
void* operator new[](std::size_t n) { return mc_test::counted_new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  return mc_test::counted_new(n);
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  return mc_test::counted_new(n);
}
void* operator new(std::size_t n, std::align_val_t a) { return mc_test::counted_new_aligned(n, a); }
void* operator new[](std::size_t n, std::align_val_t a) {
  return mc_test::counted_new_aligned(n, a);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

#if MC_COUNTS_MALLOC
extern "C" {
void* __libc_malloc(std::size_t);               // NOLINT
void* __libc_calloc(std::size_t, std::size_t);  // NOLINT
void* __libc_realloc(void*, std::size_t);       // NOLINT
void* malloc(std::size_t n) noexcept {
  if (mc_test::g_counting.load(std::memory_order_relaxed)) {
    mc_test::g_mallocs.fetch_add(1, std::memory_order_relaxed);
  }
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t m) noexcept {
  if (mc_test::g_counting.load(std::memory_order_relaxed)) {
    mc_test::g_mallocs.fetch_add(1, std::memory_order_relaxed);
  }
  return __libc_calloc(n, m);
}
void* realloc(void* p, std::size_t n) noexcept {
  if (mc_test::g_counting.load(std::memory_order_relaxed)) {
    mc_test::g_mallocs.fetch_add(1, std::memory_order_relaxed);
  }
  return __libc_realloc(p, n);
}
}
#endif

#endif  // MC_TEST_ALLOC_HOOKS_IMPLEMENTATION

// POSIX clocks for the host: CLOCK_MONOTONIC with absolute clock_nanosleep.
#pragma once

#include <cstdint>

#include "hal/clock.hpp"

namespace hal_linux {

/// Wall-time monotonic clock. sleep_until_ns() uses clock_nanosleep(TIMER_ABSTIME), retried on
/// EINTR, so periodic tasks do not drift. cycle_count() reads the x86 time-stamp counter where
/// available (0 elsewhere). cpu_time_ns() is CLOCK_THREAD_CPUTIME_ID (a system call: no vDSO
/// path for CPU-time clocks).
class PosixClock final : public hal::Clock {
 public:
  [[nodiscard]] std::int64_t now_ns() override;
  [[nodiscard]] std::int64_t cpu_time_ns() override;
  void sleep_until_ns(std::int64_t deadline_ns) override;
  [[nodiscard]] std::uint64_t cycle_count() override;
};

/// Virtual clock for lockstep runs and tests: time moves only when advanced.
/// sleep_until_ns() jumps to the deadline (nothing else runs in between in a single thread).
class ManualClock final : public hal::Clock {
 public:
  explicit ManualClock(std::int64_t start_ns = 0) : now_(start_ns) {}
  [[nodiscard]] std::int64_t now_ns() override { return now_; }
  void sleep_until_ns(std::int64_t deadline_ns) override {
    if (deadline_ns > now_) now_ = deadline_ns;
  }
  void advance_ns(std::int64_t dt) { now_ += dt; }
  void set_ns(std::int64_t t) { now_ = t; }

 private:
  std::int64_t now_;
};

/// Monotonic nanoseconds (CLOCK_MONOTONIC), for code that needs a time stamp without a Clock.
[[nodiscard]] std::int64_t monotonic_ns();
/// CPU time of the calling thread (CLOCK_THREAD_CPUTIME_ID), nanoseconds.
[[nodiscard]] std::int64_t thread_cpu_ns();

}  // namespace hal_linux

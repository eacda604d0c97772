// Clock interface of the HAL: monotonic time, absolute sleep, cycle counter hook.
#pragma once

#include <cstdint>

namespace hal {

class Clock {
 public:
  virtual ~Clock() = default;

  /// Monotonic time in nanoseconds (origin unspecified; differences are meaningful).
  [[nodiscard]] virtual std::int64_t now_ns() = 0;

  /// Sleep until now_ns() >= deadline_ns. Returns at once when the deadline has passed.
  virtual void sleep_until_ns(std::int64_t deadline_ns) = 0;

  /// Free-running cycle counter for fine-grained compute measurements (DWT CYCCNT on Cortex-M,
  /// the time-stamp counter or 0 where none is available). Only differences are meaningful.
  [[nodiscard]] virtual std::uint64_t cycle_count() { return 0; }

  /// CPU time of the calling thread in nanoseconds (only differences are meaningful): what the
  /// task itself consumed, without the time it was preempted. On a target that runs the task
  /// alone (bare metal) it is the monotonic time, the default.
  [[nodiscard]] virtual std::int64_t cpu_time_ns() { return now_ns(); }

  /// Frequency of cycle_count() in Hz, 0 when there is no cycle counter.
  [[nodiscard]] virtual std::uint64_t cycle_frequency_hz() const { return 0; }

 protected:
  Clock() = default;
  Clock(const Clock&) = default;
  Clock& operator=(const Clock&) = default;
};

}  // namespace hal

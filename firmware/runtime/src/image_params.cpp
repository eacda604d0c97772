// Shared runtime.* parameters of the firmware images: see the header.
#include "runtime/image_params.hpp"

#include <cstdint>

namespace runtime {

ExecutiveConfig executive_config_from_params(const hal::Platform& p, std::size_t axes) {
  ExecutiveConfig c;
  c.axes = axes;
  c.mode = p.param("runtime.mode") != 0.0 ? Mode::kLockstep : Mode::kRealtime;
  c.period_ns = static_cast<std::int64_t>(p.param("runtime.period_us")) * 1000;
  c.run_cycles = static_cast<std::uint64_t>(p.param("runtime.run_cycles"));
  c.budget_ns = static_cast<std::int64_t>(p.param("runtime.budget_us") * 1000.0);
  c.feedback_timeout_cycles =
      static_cast<std::uint32_t>(p.param("runtime.feedback_timeout_cycles"));
  c.enable_timeout_cycles = static_cast<std::uint32_t>(p.param("runtime.enable_timeout_cycles"));
  c.max_fault_resets = static_cast<std::uint32_t>(p.param("runtime.max_fault_resets"));
  c.boot_timeout_ns = static_cast<std::int64_t>(p.param("runtime.boot_timeout_ms")) * 1'000'000;
  c.sync_timeout_ns = static_cast<std::int64_t>(p.param("runtime.sync_timeout_ms")) * 1'000'000;
  c.heartbeat_timeout_ns =
      static_cast<std::int64_t>(p.param("runtime.heartbeat_timeout_ms")) * 1'000'000;
  c.packed_commands = p.param("runtime.packed_commands") != 0.0;
  return c;
}

}  // namespace runtime

// The runtime.* parameters every firmware image shares (the cyclic executive's configuration),
// their table entries and their conversion into an ExecutiveConfig. An image declares only what
// differs (its defaults below) and appends its own controller.* / task.* entries:
//
//   constexpr runtime::RuntimeParamDefaults kRuntime{.period_us = 500, ...};
//   constexpr hal::ParamSpec kOwn[] = {{"controller.kp", ...}, ...};
//   constexpr auto kParams = runtime::join_params(runtime::runtime_param_specs(kRuntime), kOwn);
//
// One place for the keys, units, ranges and descriptions keeps the images' parameter files,
// `--list-params` and the runner's checks the same for every robot.
#pragma once

#include <array>
#include <cstddef>

#include "hal/platform.hpp"
#include "runtime/cyclic_executive.hpp"

namespace runtime {

/// What an image may choose of the shared runtime.* entries (everything else is common).
struct RuntimeParamDefaults {
  double period_us = 1000;              ///< runtime.period_us
  double run_cycles = 5000;             ///< runtime.run_cycles
  double enable_timeout_cycles = 2000;  ///< runtime.enable_timeout_cycles
  double packed_commands = 0;           ///< runtime.packed_commands (0 or 1)
  /// runtime.flight_recorder_cycles: a compile-time constant of the image, listed read-only
  /// (its range is the one value).
  double flight_recorder_cycles = 256;
};

inline constexpr std::size_t kRuntimeParamCount = 12;

/// The shared runtime.* entries with the image's defaults.
[[nodiscard]] constexpr std::array<hal::ParamSpec, kRuntimeParamCount> runtime_param_specs(
    const RuntimeParamDefaults& d) {
  return {{
      {"runtime.mode", "1", 1, 0, 1, true, "0 realtime (firmware sends SYNC), 1 lockstep (plant)"},
      {"runtime.period_us", "us", d.period_us, 250, 100'000, true, "control period T"},
      {"runtime.run_cycles", "count", d.run_cycles, 0, 1'000'000'000, true,
       "cycles in RUN after all drives are enabled"},
      {"runtime.budget_us", "us", 500, 1, 100'000, false, "compute-time budget per cycle"},
      {"runtime.feedback_timeout_cycles", "count", 10, 1, 10'000, true,
       "consecutive cycles without valid feedback of a drive before the safe stop"},
      {"runtime.enable_timeout_cycles", "count", d.enable_timeout_cycles, 1, 1'000'000, true,
       "cycles a drive has to reach Operation enabled (and Switch on disabled at the end)"},
      {"runtime.max_fault_resets", "count", 3, 0, 100, true,
       "fault reset attempts per drive while enabling"},
      {"runtime.boot_timeout_ms", "ms", 5000, 10, 600'000, true,
       "wait for the boot-up message of every drive"},
      {"runtime.sync_timeout_ms", "ms", 2000, 10, 600'000, true,
       "lockstep: no SYNC (or feedback) from the plant within this wall time is a fault"},
      {"runtime.heartbeat_timeout_ms", "ms", 500, 0, 60'000, true,
       "heartbeat supervision of each drive from its first heartbeat (0: off)"},
      {"runtime.flight_recorder_cycles", "count", d.flight_recorder_cycles,
       d.flight_recorder_cycles, d.flight_recorder_cycles, true,
       "cycles kept by the flight recorder for the dump on a fault (compile-time constant)"},
      {"runtime.packed_commands", "bool", d.packed_commands, 0, 1, true,
       "1: one PackedCommand CAN FD frame (0x120) for all drives instead of one Command frame "
       "per drive (needs an FD bus; tools/hil sets it, with the drives' FD feedback, on one)"},
  }};
}

/// `a` followed by `b`: an image's full parameter table.
template <std::size_t N, std::size_t M>
[[nodiscard]] constexpr std::array<hal::ParamSpec, N + M> join_params(
    const std::array<hal::ParamSpec, N>& a, const hal::ParamSpec (&b)[M]) {
  std::array<hal::ParamSpec, N + M> out{};
  for (std::size_t i = 0; i < N; ++i) out[i] = a[i];
  for (std::size_t i = 0; i < M; ++i) out[N + i] = b[i];
  return out;
}

/// The executive's configuration from the runtime.* values of `p` (validated against the table
/// when the platform loaded them), for an image with `axes` drives.
[[nodiscard]] ExecutiveConfig executive_config_from_params(const hal::Platform& p,
                                                           std::size_t axes);

}  // namespace runtime

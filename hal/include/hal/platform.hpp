// What a firmware image gets from its platform: the bus, the clock, the log, its parameters, a
// stop request and, optionally, a per-cycle record sink and a run statistics sink. The process
// entry (hal/linux: argument parsing, signals, bus selection) or the MCU reset handler (hal/mcu)
// builds a Platform and calls the image's app_main().
//
// Parameters: each image declares a constant table of ParamSpec (key, unit, default, range). The
// platform fills one value per entry before app_main() runs: on Linux from `--set key=value`,
// where an unknown key or an out-of-range value is refused before anything starts; on the MCU
// the defaults (or a build-time table). The image reads them by index or key, never parses text.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>

#include "hal/can.hpp"
#include "hal/clock.hpp"
#include "hal/log.hpp"

namespace hal {

struct ParamSpec {
  const char* key;   ///< e.g. "controller.kp"
  const char* unit;  ///< SI unit or "1" for dimensionless, "count", "bool"
  double default_value;
  double min;               ///< inclusive
  double max;               ///< inclusive
  bool integer;             ///< value must be a whole number
  const char* description;  ///< one line
};

/// Index of `key` in `specs`, or -1.
[[nodiscard]] inline int find_param(std::span<const ParamSpec> specs, const char* key) {
  for (std::size_t i = 0; i < specs.size(); ++i) {
    if (std::strcmp(specs[i].key, key) == 0) return static_cast<int>(i);
  }
  return -1;
}

/// Per-cycle numeric records. The firmware hands over numbers only; the sink decides how they are
/// stored (CSV on Linux, nothing or a debug probe on the MCU). A record has one or more tables;
/// each table gets its column names once, then rows of doubles, one value per column.
///
/// Rules for implementations: row() is called once per control cycle and must take a bounded
/// time and not allocate (buffers are set up in begin_table()); values that are whole numbers
/// should be shown as integers. The strings passed to begin_table() are string literals or live
/// as long as the sink (the sink may keep the pointers).
class RecordSink {
 public:
  virtual ~RecordSink() = default;
  /// Start table `name` ("cycles", "flight_recorder", ...) with its columns. Returns the table's
  /// handle (>= 0) for row(), or -1 when the sink cannot take the table.
  virtual int begin_table(const char* name, std::span<const char* const> columns) = 0;
  /// One row of `table`: values.size() should equal the table's column count (missing values
  /// are written as empty, extra ones are ignored).
  virtual void row(int table, std::span<const double> values) = 0;
  /// Push buffered rows out (not per cycle: at the end of a run or before a long wait).
  virtual void flush() = 0;

 protected:
  RecordSink() = default;
  RecordSink(const RecordSink&) = default;
  RecordSink& operator=(const RecordSink&) = default;
};

/// Summary statistics of a run as keyed values: numbers, short texts, null and nested groups
/// (a JSON object on Linux). Called at the end of a run, not per cycle. Setting a key a second
/// time in the same group replaces its value (keeping its position).
class StatsSink {
 public:
  virtual ~StatsSink() = default;
  /// A number; a non-finite value is stored as null.
  virtual void number(const char* key, double value) = 0;
  virtual void integer(const char* key, std::int64_t value) = 0;
  virtual void boolean(const char* key, bool value) = 0;
  virtual void text(const char* key, const char* value) = 0;
  virtual void null(const char* key) = 0;
  /// Open a nested group under `key`; the following keys go into it until end_group().
  virtual void begin_group(const char* key) = 0;
  virtual void end_group() = 0;

 protected:
  StatsSink() = default;
  StatsSink(const StatsSink&) = default;
  StatsSink& operator=(const StatsSink&) = default;
};

struct Platform {
  CanBus& bus;
  Clock& clock;
  LogSink& log;
  std::span<const ParamSpec> param_specs{};
  std::span<const double> param_values{};  ///< one per spec, validated against its range
  /// Set asynchronously (SIGINT/SIGTERM on Linux); the image polls it once per cycle.
  const std::atomic<bool>* stop_requested = nullptr;
  /// Per-cycle record (Linux: --record FILE); nullptr when nothing is recorded.
  RecordSink* record = nullptr;
  /// Run statistics (Linux: --stats FILE, written when app_main() returns); nullptr when none.
  StatsSink* stats = nullptr;

  [[nodiscard]] bool stop() const {
    return stop_requested != nullptr && stop_requested->load(std::memory_order_relaxed);
  }
  /// Value of parameter `key`; the key must be in the image's own table (a programming error
  /// otherwise, answered with the NaN that makes it visible at once).
  [[nodiscard]] double param(const char* key) const {
    const int i = find_param(param_specs, key);
    if (i < 0 || static_cast<std::size_t>(i) >= param_values.size()) return __builtin_nan("");
    return param_values[static_cast<std::size_t>(i)];
  }
};

}  // namespace hal

/// Defined by each firmware image (firmware/apps/...).
/// The image's parameter table.
std::span<const hal::ParamSpec> app_param_specs();
/// Optional: checks the combination of the parameter values beyond each value's own range (for
/// example a law that does not fit the chosen task), before anything starts: with
/// `--check-params` and before the bus is opened. Returns nullptr when the values are valid,
/// else the reason (a string with static storage duration). The Linux main has a weak default
/// that accepts everything; an image defines its own to refuse a combination.
const char* app_check_params(std::span<const hal::ParamSpec> specs, std::span<const double> values);
/// Runs the image. Returns the process exit status: 0 for a clean run, non-zero for a fault
/// (the image logs why).
int app_main(hal::Platform& platform);

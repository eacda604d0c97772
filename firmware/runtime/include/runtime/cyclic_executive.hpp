// The cyclic executive every robot image runs: boots the drives, enables them, runs the control
// law once per cycle and stops safely. OS-free and heap-free; it talks to the HAL (bus, clock,
// log, record and stats sinks, stop request) and to the protocol layer only.
//
// Sequence of a run
//   boot     NMT reset communication to all nodes; wait (runtime boot timeout, HAL clock) for
//            the boot-up message of every drive 1..axes; a drive that stays silent is a fault
//            naming it ("boot: no boot-up message from drive 2 within 5000 ms"). Then NMT start.
//   cycles   phase 0 ENABLE: every axis is driven to Operation enabled by a protocol::
//            Cia402Master (timeout enable_timeout_cycles, max_fault_resets fault resets); phase 1
//            RUN: run_cycles cycles of the control law; phase 2 DISABLE: every axis to Switch on
//            disabled (disable voltage); the cycle whose feedback shows every drive disabled
//            sends NMT stop instead of commands, and the executive returns.
//
// One cycle
//   realtime: sleep until the absolute period boundary t_k (Clock::sleep_until_ns), record the
//             wake-up lateness (jitter), handle every frame already queued (late answers to an
//             earlier SYNC: decoded, so that E2E counters stay in step, but never taken as this
//             cycle's feedback), send SYNC, then wait for feedback until SYNC + feedback window
//             (default T/2). A wake-up later than a whole period skips the missed boundaries
//             (counted) instead of sending SYNCs back to back.
//   lockstep: the plant is the time master and SYNC producer: the executive never sleeps on its
//             own clock; it waits for the next SYNC (wall-clock guard sync_timeout: no SYNC in
//             that time is the fault "no SYNC from the plant"), handling every frame before it
//             as late, then waits for this cycle's feedback (same guard; a SYNC that arrives
//             first ends the wait and starts the next cycle). The cycle index is the SYNC index
//             of the plant (counter unwrapped), so both sides number cycles alike.
//   Then: the Cia402Masters take the fresh statuswords, the active law runs (RUN only), the
//   commands (controlword + effort, one Command frame per drive or one packed FD frame) go out.
//   The compute time is measured with the HAL clock from "feedback complete" (all fresh or
//   deadline) to "commands sent", both as wall time and as the thread's CPU time
//   (Clock::cpu_time_ns). The budget is checked on the CPU time in lockstep, where a process
//   that was preempted has not computed any longer (virtual time does not move while it waits),
//   and on the wall time in real time, where the deadline is the wall clock's; above budget is
//   an overrun. Then the record row (its compute_ns: the budget's measure) is written (record
//   sink table "cycles" and the flight recorder).
//
// Feedback of an axis is fresh in a cycle when its Feedback and Feedback2 (or one FeedbackFd)
// for this SYNC were accepted. A cycle without fresh feedback of an axis (missing or rejected
// frames) counts towards feedback_timeout_cycles; the law then sees that axis's last accepted
// values (ControlInput::fresh says so).
//
// Safe state, entered on the first of these faults (the reason is logged and becomes the status
// "fault: <reason>"): no fresh feedback of a drive for feedback_timeout_cycles consecutive
// cycles; an EMCY with an error code (not 0x0000); a heartbeat timeout (heartbeat_timeout, from
// the drive's first heartbeat on), a drive leaving NMT Operational or rebooting; a Cia402Master
// that timed out, gave up on a fault or lost Operation enabled; a non-finite effort from the
// law; in lockstep no SYNC. Safe state: zero effort and disable voltage (controlword 0x0000) to
// every drive, in realtime one more SYNC so that the drives latch it, then NMT stop; the flight
// recorder is dumped to the record sink (table "flight_recorder") or, without one, to the log.
//
// Stop request (Platform::stop(), SIGINT/SIGTERM on Linux): the executive leaves ENABLE or RUN
// for DISABLE, disables every drive cleanly and returns; the status stays "ok" and the stats say
// stop_requested (a stop during boot sends NMT stop and returns at once).
//
// Heartbeat supervision uses the control time in lockstep (cycle index * period, as the plant's
// virtual time) and the HAL clock in realtime.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "hal/log.hpp"
#include "hal/platform.hpp"
#include "protocol/canopen.hpp"
#include "protocol/cia402.hpp"
#include "protocol/codec.hpp"
#include "protocol/nmt.hpp"
#include "runtime/control_law.hpp"
#include "runtime/flight_recorder.hpp"
#include "runtime/latency_histogram.hpp"

namespace runtime {

enum class Mode : std::uint8_t { kRealtime = 0, kLockstep = 1 };
enum class Phase : std::uint8_t { kEnable = 0, kRun = 1, kDisable = 2 };

[[nodiscard]] constexpr const char* to_string(Mode m) {
  return m == Mode::kLockstep ? "lockstep" : "realtime";
}
[[nodiscard]] constexpr const char* to_string(Phase p) {
  switch (p) {
    case Phase::kEnable: return "enable";
    case Phase::kRun: return "run";
    case Phase::kDisable: return "disable";
  }
  return "?";
}

struct ExecutiveConfig {
  std::size_t axes = 2;  ///< drives, CANopen nodes 1..axes (1..protocol::kMaxNodes)
  Mode mode = Mode::kLockstep;
  std::int64_t period_ns = 1'000'000;
  std::uint64_t run_cycles = 5000;  ///< cycles in RUN (0: enable, then disable at once)
  std::int64_t budget_ns = 500'000;
  std::uint32_t feedback_timeout_cycles = 10;  ///< consecutive cycles without fresh feedback
  /// Cycles a Cia402Master has to reach Operation enabled (ENABLE) or Switch on disabled
  /// (DISABLE), counted in cycles with fresh feedback.
  std::uint32_t enable_timeout_cycles = 2000;
  std::uint32_t max_fault_resets = 3;  ///< fault reset attempts per axis while enabling
  std::int64_t boot_timeout_ns = 5'000'000'000;
  std::int64_t sync_timeout_ns = 2'000'000'000;     ///< lockstep: SYNC / feedback wall-clock guard
  std::int64_t heartbeat_timeout_ns = 500'000'000;  ///< 0: heartbeats are not supervised
  std::int64_t feedback_window_ns = 0;  ///< realtime: feedback deadline after SYNC; 0 = T/2
  bool packed_commands = false;         ///< one PackedCommand FD frame instead of per-drive ones
};

struct ExecutiveStats {
  std::uint64_t cycles = 0;                  ///< cycles run (SYNCs handled), all phases
  std::uint64_t run_cycles = 0;              ///< cycles in RUN
  std::uint64_t enable_cycles = 0;           ///< cycles from the first one until all were enabled
  std::uint64_t disable_cycles = 0;          ///< cycles of the clean disable (0 after a fault)
  std::uint64_t overruns = 0;                ///< cycles whose compute time exceeded the budget
  std::uint64_t missed_feedback_cycles = 0;  ///< cycles in which some axis had no fresh feedback
  std::uint64_t emcy_received = 0;
  std::uint64_t heartbeat_timeouts = 0;
  std::uint64_t sync_lost = 0;        ///< lockstep: SYNCs missed (counter gaps)
  std::uint64_t foreign_syncs = 0;    ///< realtime: SYNC frames from another producer (ignored)
  std::uint64_t skipped_periods = 0;  ///< realtime: period boundaries skipped after late wake-ups
  std::uint64_t late_frames = 0;      ///< accepted feedback that came after its cycle's deadline
  std::uint64_t unknown_frames = 0;   ///< frames not in the protocol table
  std::uint64_t tx_frames = 0;
  std::uint64_t tx_failed = 0;
  std::uint64_t rx_frames = 0;
  std::uint64_t commands_saturated = 0;  ///< command frames with a clamped field
  protocol::RejectCounters rejects{};    ///< rejected frames by reason
  LatencyHistogram compute;              ///< compute time per cycle on the budget's measure, ns
  LatencyHistogram compute_alt;  ///< the other measure: wall time in lockstep, else CPU time
  LatencyHistogram wakeup;       ///< realtime: wake-up lateness, ns
  bool stop_requested = false;
  std::int64_t boot_ns = 0;  ///< time from NMT reset communication to the last boot-up
};

class CyclicExecutive {
 public:
  /// Columns of a record row: cycle, t_s, phase, q, qd, telemetry, tau, statusword per axis,
  /// compute_ns.
  static constexpr std::size_t kMaxColumns = 4 + 4 * protocol::kMaxNodes + kMaxTelemetry;

  /// `flight_storage` holds the flight recorder: it keeps storage.size() / columns().size() rows.
  CyclicExecutive(hal::Platform& platform, const ExecutiveConfig& config, ControlLaw& law,
                  std::span<double> flight_storage);

  /// Run once: boot, enable, run, disable. Returns 0 when the status is ok, 1 after a fault.
  /// Writes the stats to platform.stats (when set) before returning.
  int run();

  [[nodiscard]] bool ok() const { return !fault_; }
  /// "ok" or "fault: <reason>".
  [[nodiscard]] const char* status() const { return status_.c_str(); }
  /// The reason alone ("" when ok).
  [[nodiscard]] const char* fault_reason() const { return reason_.c_str(); }
  [[nodiscard]] const ExecutiveStats& stats() const { return stats_; }
  [[nodiscard]] const ExecutiveConfig& config() const { return cfg_; }
  [[nodiscard]] Phase phase() const { return phase_; }
  /// Record column names (valid for the executive's lifetime).
  [[nodiscard]] std::span<const char* const> columns() const { return {columns_, column_count_}; }
  [[nodiscard]] const FlightRecorder& flight_recorder() const { return flight_; }

  /// Write the run statistics (the keys of the firmware stats JSON, see the top of the file).
  void write_stats(hal::StatsSink& sink) const;

 private:
  struct Axis {
    std::uint8_t node = 0;
    protocol::Cia402Master master;
    protocol::E2eChecker fb_checker;
    protocol::E2eChecker fb2_checker;
    protocol::E2eChecker fbfd_checker;
    protocol::E2eProtector cmd_protector;
    std::uint16_t statusword = 0;
    bool got_fb = false;   // Feedback accepted this cycle
    bool got_fb2 = false;  // Feedback2 accepted this cycle
    std::uint32_t missed = 0;
    std::uint16_t controlword = 0;
    double effort_cmd = 0.0;
  };

  bool validate();
  bool boot();
  bool begin_cycle();
  bool begin_cycle_realtime();
  bool begin_cycle_lockstep();
  void collect_feedback(std::int64_t deadline_ns);
  void start_cycle_feedback();
  [[nodiscard]] bool all_fresh() const;
  void step();
  void send_commands();
  void record_row(std::int64_t compute_ns);
  void handle(const hal::CanFrame& f, bool current);
  void on_heartbeat(std::uint8_t node, std::uint8_t state);
  void request_all(protocol::Cia402Target target);
  void enter_disable(const char* why);
  void raise_fault(const hal::LogLine<200>& reason);
  void safe_outputs();
  void finish_safe_stop(bool in_cycle);
  void dump_flight_recorder();
  void send(const hal::CanFrame& f);
  void send_nmt(protocol::canopen::NmtCommand c);
  void log_summary();
  [[nodiscard]] std::int64_t supervision_now() const;
  void info(const hal::LogLine<200>& l) { l.emit(p_.log, hal::LogLevel::kInfo); }

  hal::Platform& p_;
  ExecutiveConfig cfg_;
  ControlLaw& law_;
  std::span<double> flight_storage_;
  FlightRecorder flight_;
  Axis axes_[protocol::kMaxNodes];
  std::size_t n_ = 0;
  std::size_t telemetry_n_ = 0;

  // record layout
  const char* columns_[kMaxColumns] = {};
  std::size_t column_count_ = 0;
  double row_[kMaxColumns] = {};
  int record_table_ = -1;
  bool recording_ = false;

  // per-cycle values handed to the law
  double q_[protocol::kMaxNodes] = {};
  double qd_[protocol::kMaxNodes] = {};
  double effort_meas_[protocol::kMaxNodes] = {};
  bool fresh_[protocol::kMaxNodes] = {};
  double tau_[protocol::kMaxNodes] = {};
  double telemetry_[kMaxTelemetry] = {};

  protocol::E2eProtector packed_protector_ =
      protocol::make_protector(protocol::FrameKind::kPackedCommand, 0);
  protocol::canopen::SyncCounter sync_counter_;
  protocol::canopen::SyncUnwrapper sync_unwrap_;
  protocol::HeartbeatConsumer heartbeats_;
  bool cycling_ = false;

  Phase phase_ = Phase::kEnable;
  std::uint64_t cycle_ = 0;        // SYNC index of the current cycle
  std::uint64_t phase_start_ = 0;  // stats_.cycles when the phase began
  std::uint64_t run_index_ = 0;    // RUN cycles done
  bool law_started_ = false;
  bool done_ = false;
  std::int64_t next_boundary_ns_ = 0;  // realtime
  std::int64_t sync_sent_ns_ = 0;
  bool pending_sync_ = false;  // lockstep: a SYNC arrived while waiting for feedback
  hal::CanFrame pending_sync_frame_{};

  bool fault_ = false;
  hal::LogLine<200> reason_;
  hal::LogLine<220> status_;
  ExecutiveStats stats_;
};

}  // namespace runtime

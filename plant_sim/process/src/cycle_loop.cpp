// The plant process cycle: boot, lockstep and real-time cycles (see cycle_loop.hpp).
#include "plant_process/cycle_loop.hpp"

#include <time.h>

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdarg>
#include <cstring>
#include <limits>

#include "hal_linux/posix_clock.hpp"
#include "protocol/canopen.hpp"

namespace plant_process {

namespace {

namespace co = protocol::canopen;

constexpr std::int64_t kNoTime = std::numeric_limits<std::int64_t>::max();
constexpr std::int64_t kPollSliceNs = 5'000'000;        // blocking waits in slices (stop requests)
constexpr std::int64_t kProgressPeriodNs = 50'000'000;  // about 20 progress lines a second
constexpr double kMaxIntervalS = 10.0;                  // longest real-time interval integrated
constexpr int kLoggedWaitProblems = 20;                 // then only counted (summary at the end)

plant::DriveNodeConfig drive_config(const LoopConfig& c, const Robot& robot) {
  plant::DriveNodeConfig d;
  d.heartbeat_period_ns = c.heartbeat_period_ns;
  d.fd_feedback = c.fd_feedback;
  robot.configure_drives(d);
  return d;
}

/// The bus as the drives see it, with heartbeat pacing: once cycling, the heartbeats the drives
/// produce (0x701..0x77F, classical) are held here and released one per control cycle, in the
/// slack after the cycle's commands. All of them fall due in the same cycle (one period for
/// all); sent at once they can take more bus time than a cycle has to spare (the hexapod's six:
/// 6 x 65 us = 390 us against a slack of 72 us at 1/16 Mbit/s, README, seed 003 schedule), and
/// one of them would start in every idle gap of the next cycles (while the firmware computes),
/// pushing SYNC, feedback and command past the next SYNC. Paced, a heartbeat lags its due time
/// by at most n - 1 cycles for n drives. Before start_pacing() (and without pacing) every frame
/// goes out at once.
class HeartbeatPacer final : public hal::CanBus {
 public:
  explicit HeartbeatPacer(hal::CanBus& bus) : bus_(bus) {}

  hal::CanStatus send(const hal::CanFrame& f) override {
    const bool heartbeat = !f.fd() && !f.extended() && f.id >= 0x701 && f.id <= 0x77F;
    if (!pacing_ || !heartbeat) return bus_.send(f);
    if (count_ == held_.size()) return hal::CanStatus::kWouldBlock;
    held_[(head_ + count_) % held_.size()] = f;
    ++count_;
    return hal::CanStatus::kOk;
  }
  hal::CanStatus receive(hal::CanFrame& out, std::int64_t timeout_ns) override {
    return bus_.receive(out, timeout_ns);
  }
  hal::CanStatus set_filters(std::span<const hal::CanFilter> filters) override {
    return bus_.set_filters(filters);
  }
  [[nodiscard]] bool fd_enabled() const override { return bus_.fd_enabled(); }
  [[nodiscard]] hal::CanCounters counters() const override { return bus_.counters(); }
  [[nodiscard]] hal::CanBitTiming bit_timing() const override { return bus_.bit_timing(); }
  [[nodiscard]] const char* name() const override { return bus_.name(); }

  /// From now on heartbeats are held (boot-up messages before it go out at once).
  void start_pacing() { pacing_ = true; }
  /// Send the oldest held heartbeat, if any.
  void release_one() {
    if (count_ == 0) return;
    (void)bus_.send(held_[head_]);
    head_ = (head_ + 1) % held_.size();
    --count_;
  }

 private:
  hal::CanBus& bus_;
  std::array<hal::CanFrame, 32> held_{};
  std::size_t head_ = 0;
  std::size_t count_ = 0;
  bool pacing_ = false;
};

class Plant final : public Loop {
 public:
  Plant(const LoopConfig& c, Robot& robot, hal_linux::BusSelection& bus, hal::LogSink& log,
        std::FILE* gt, const std::atomic<bool>& stop, Stats& stats)
      : cfg_(c),
        robot_(robot),
        bus_(*bus.bus),
        sim_(bus.sim),
        virtual_clock_(bus.sim != nullptr && bus.sim->virtual_time()),
        timing_virtual_(virtual_clock_ && bus.sim->timing_model()),
        log_(log),
        gt_(gt),
        stop_(stop),
        stats_(stats),
        pacer_(bus_),
        node_(pacer_, drive_config(c, robot), log),
        axes_(node_.axis_count()),
        period_ns_(std::llround(c.period_s * 1e9)),
        deadline_ns_(std::llround(c.command_deadline_s * 1e9)),
        guard_ns_(std::llround(c.lockstep_guard_s * 1e9)),
        boot_guard_ns_(std::llround(c.boot_guard_s * 1e9)) {}

  int run() {
    if (gt_ != nullptr) std::fprintf(gt_, "%s\n", robot_.header());
    node_.power_on(cfg_.lockstep ? bus_now(0) : hal_linux::monotonic_ns());
    {
      hal::LogLine<200> l;
      l.str(cfg_.lockstep ? "lockstep" : "real time").str(" on ").str(bus_.name());
      if (cfg_.lockstep) {
        l.str(virtual_clock_ ? (timing_virtual_ ? " (virtual clock, timing model)"
                                                : " (virtual clock, no timing model)")
                             : " (wall clock: frame time stamps are not reproducible)");
      }
      l.str(", ").str(robot_.devices()).str(" powered on, waiting for NMT start");
      l.emit(log_, hal::LogLevel::kInfo);
    }
    progress(0.0, true);  // the first line also says: on the bus, boot-up messages sent
    char why[200];
    if (robot_.refuses(bus_, why, sizeof why)) {
      fault("%s", why);
      finish();
      return 2;
    }
    if (cfg_.lockstep) {
      run_lockstep();
    } else {
      run_realtime();
    }
    finish();
    return stats_.status == "ok" ? 0 : 1;
  }

  // ---- what the robot sees ------------------------------------------------------------------

  [[nodiscard]] const LoopConfig& config() const override { return cfg_; }
  [[nodiscard]] const DriveSignals& signals() const override { return sig_; }
  [[nodiscard]] plant::DriveNode& node() override { return node_; }
  [[nodiscard]] const plant::DriveNode& node() const override { return node_; }
  [[nodiscard]] double t_s() const override { return last_t_s_; }

  __attribute__((format(printf, 2, 3))) void fault(const char* fmt, ...) override {
    char text[256];
    va_list ap;
    va_start(ap, fmt);
    std::vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    hal::LogLine<300> l;
    l.str("fault: ").str(text);
    l.emit(log_, hal::LogLevel::kError);
    if (stats_.status == "ok") stats_.status = std::string("fault: ") + text;
  }

  __attribute__((format(printf, 2, 3))) void info(const char* fmt, ...) override {
    char text[256];
    va_list ap;
    va_start(ap, fmt);
    std::vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    log_.write(hal::LogLevel::kInfo, text, std::strlen(text));
  }

 private:
  // ---- common pieces ------------------------------------------------------------------------

  /// The plant's time base in lockstep: the bus's virtual time, or the notional t_k elsewhere.
  std::int64_t bus_now(std::int64_t notional) const {
    return virtual_clock_ ? sim_->bus_time_ns() : notional;
  }

  void warn_limited(int& counter, const char* fmt, ...) __attribute__((format(printf, 3, 4))) {
    if (++counter > kLoggedWaitProblems) return;
    char text[256];
    va_list ap;
    va_start(ap, fmt);
    std::vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    log_.write(hal::LogLevel::kWarning, text, std::strlen(text));
    if (counter == kLoggedWaitProblems) {
      const char* more = "(further ones of this kind are only counted)";
      log_.write(hal::LogLevel::kWarning, more, std::strlen(more));
    }
  }

  void progress(double t_s, bool force) {
    if (!cfg_.progress) return;
    const std::int64_t now = hal_linux::monotonic_ns();
    if (!force && now - last_progress_ns_ < kProgressPeriodNs) return;
    last_progress_ns_ = now;
    std::printf("progress %.3f %.3f\n", t_s, cfg_.duration_s);
    std::fflush(stdout);
  }

  void note_foreign_sync() {
    ++foreign_syncs_;
    if (foreign_syncs_ == 1) {
      const char* text = cfg_.lockstep
                             ? "lockstep: ignoring a SYNC received from the bus (this plant is the "
                               "SYNC producer; another producer, or own=1 on the bus URI?)"
                             : "ignoring a SYNC received before NMT start";
      log_.write(hal::LogLevel::kWarning, text, std::strlen(text));
    }
  }

  /// Receive everything deliverable now. SYNCs are not the plant's in lockstep: ignored.
  std::uint32_t drain(std::int64_t now) {
    std::uint32_t frames = 0;
    for (;;) {
      const plant::DrivePollResult r = node_.poll(0, now);
      frames += r.frames;
      if (r.sync) note_foreign_sync();
      if (r.frames == 0) return frames;
    }
  }

  /// Integrate the mechanics over `interval` seconds with the setpoints latched last, in equal
  /// steps of at most plant.dt.
  void integrate(double interval) {
    if (!(interval > 0.0)) return;
    if (interval > kMaxIntervalS) {
      info("interval of %.3f s since the previous SYNC: integrating only the last %.0f s", interval,
           kMaxIntervalS);
      interval = kMaxIntervalS;
    }
    const auto n = std::max<long long>(1, std::llround(std::ceil(interval / cfg_.dt - 1e-9)));
    const double h = interval / static_cast<double>(n);
    robot_.integrate(*this, n, h);
  }

  /// Steps 2 and 3 of a cycle: latch, sample the sensors, write the ground-truth row.
  /// `sample_dt` is the time since the previous sample (velocity estimate; 0 for the first).
  void latch_and_sample(std::uint64_t cycle, double t_s, double sample_dt) {
    const plant::LatchReport rep = node_.latch();
    if (rep.missed_mask != 0U) ++missed_cycles_;
    for (std::size_t i = 0; i < axes_; ++i) {
      if ((rep.watchdog_mask & (1U << i)) != 0U) {
        fault("watchdog: drive %zu had no valid command for %u cycles (cycle %" PRIu64
              "): torque off, EMCY 0x8130 sent",
              i + 1, cfg_.watchdog_cycles, cycle);
      }
      sig_.setpoint[i] = node_.applied_effort(i);
      sig_.actual[i] = robot_.actual_effort(i);
      robot_.latched(node_, i, sig_.setpoint[i]);
    }
    std::array<double, kMaxAxes> reading{};
    robot_.read_positions(std::span<double>(reading.data(), axes_));
    for (std::size_t i = 0; i < axes_; ++i) {
      sig_.velocity[i] =
          have_sample_ && sample_dt > 0.0 ? (reading[i] - sig_.position[i]) / sample_dt : 0.0;
      sig_.position[i] = reading[i];
    }
    have_sample_ = true;
    ++stats_.cycles;
    robot_.sampled(*this, cycle, t_s, gt_);
  }

  /// The robot's sensor frames, then the drives' feedback.
  void publish() {
    robot_.publish(bus_);
    node_.publish_feedback(std::span<const double>(sig_.position.data(), axes_),
                           std::span<const double>(sig_.velocity.data(), axes_),
                           std::span<const double>(sig_.actual.data(), axes_));
  }

  void send_sync() {
    hal::CanFrame f;
    (void)co::encode_sync(co::Sync{sync_counter_.next()}, f);
    if (bus_.send(f) != hal::CanStatus::kOk) ++sync_send_failures_;
  }

  bool all_stopped() const { return node_.stopped_axes() == axes_; }

  /// Lockstep on the user-space bus: fewer nodes than at NMT start (the firmware process left;
  /// the bus logger or another node leaving counts too). What a leaving node had queued still
  /// goes on the bus (wait_commands delivers it first), so its last NMT stop arrives; without
  /// this end a firmware gone without one would only run into the wall-clock guard,
  /// watchdog_cycles times.
  bool firmware_departed() {
    if (sim_ == nullptr || joined_at_start_ == 0) return false;
    return sim_->joined_nodes() < joined_at_start_;
  }

  /// Virtual clock with the timing model: nothing is on the bus, the plant waits in wall time
  /// for another node to queue a frame (or to leave): woken by the bus, not by polling.
  void wait_for_bus(std::uint32_t token, std::int64_t wall_left) {
    const std::int64_t t = hal_linux::monotonic_ns();
    sim_->wait_activity(token, std::min(wall_left, kPollSliceNs));
    idle_ns_ += hal_linux::monotonic_ns() - t;
  }

  /// Adds the wall time since `t` to `sum` and returns now.
  static std::int64_t lap(std::int64_t t, double& sum) {
    const std::int64_t now = hal_linux::monotonic_ns();
    sum += static_cast<double>(now - t) * 1e-9;
    return now;
  }

  void finish() {
    for (std::size_t i = 0; i < axes_; ++i) {
      const plant::AxisCounters& c = node_.counters(i);
      stats_.watchdog_faults += c.watchdog_faults;
      stats_.emcy_sent += c.emcy_sent;
      stats_.commands_rejected += c.commands_rejected;
    }
    stats_.missed_command_cycles = missed_cycles_;
    if (cfg_.lockstep) stats_.simulated_s = static_cast<double>(stats_.cycles) * cfg_.period_s;
    stats_.cpu_s = static_cast<double>(hal_linux::thread_cpu_ns()) * 1e-9;
    robot_.finish(*this);
    if (gt_ != nullptr) std::fflush(gt_);
    progress(last_t_s_, true);
    const auto& rj = node_.rejects();
    {
      // One line of at most 255 characters, the robot's tail included.
      char text[256];
      const int n = std::snprintf(
          text, sizeof text,
          "%" PRIu64 " cycles, %" PRIu64
          " with a missed command (%d late, %d past the guard), "
          "%" PRIu64 " watchdog faults, %" PRIu64 " EMCY sent, %" PRIu64
          " commands rejected (crc %u, repeated %u, sequence %u, length %u, kind %u, id %u, "
          "malformed %u), %" PRIu64 " foreign SYNCs, %" PRIu64 " SYNC send failures",
          stats_.cycles, stats_.missed_command_cycles, late_cycles_, guard_cycles_,
          stats_.watchdog_faults, stats_.emcy_sent, stats_.commands_rejected, rj.bad_crc,
          rj.repeated, rj.wrong_sequence, rj.bad_length, rj.wrong_kind, rj.wrong_id, rj.malformed,
          foreign_syncs_, sync_send_failures_);
      const std::size_t used = n < 0 ? 0 : std::min(static_cast<std::size_t>(n), sizeof text - 1);
      robot_.summary_tail(text + used, sizeof text - used);
      log_.write(hal::LogLevel::kInfo, text, std::strlen(text));
    }
    for (std::size_t i = 0; i < axes_; ++i) {
      char tail[160];
      robot_.drive_tail(i, sig_, tail, sizeof tail);
      info("drive %zu: %s, NMT %s%s", i + 1, protocol::to_string(node_.state_machine(i).state()),
           protocol::to_string(node_.nmt(i).state()), tail);
    }
    if (!cfg_.lockstep && cfg_.integrate_ahead) {
      info(
          "real time: %.6f s integrated beyond SYNCs that came early, taken off the next "
          "intervals (%.6f s left over at the end)",
          ahead_excess_s_, carry_s_);
    }
    info("status %s", stats_.status.c_str());
  }

  // ---- lockstep -----------------------------------------------------------------------------

  /// Until NMT start: answer NMT, step virtual time for frames on their way.
  bool boot_lockstep() {
    const std::int64_t guard_end = hal_linux::monotonic_ns() + boot_guard_ns_;
    if (timing_virtual_) sim_->set_wake_on_submit(true);
    for (;;) {
      const std::uint32_t token = timing_virtual_ ? sim_->activity_token() : 0U;
      if (stop_.load()) {
        fault("stopped by signal before NMT start");
        return false;
      }
      (void)drain(bus_now(0));
      if (node_.operational_axes() > 0) return true;
      if (timing_virtual_ && sim_->advance_to_next_delivery(kNoTime) != kNoTime) continue;
      const std::int64_t wall = hal_linux::monotonic_ns();
      if (wall >= guard_end) {
        fault("no NMT start from the firmware within %.3g s (plant.boot_guard_s)",
              cfg_.boot_guard_s);
        return false;
      }
      if (timing_virtual_) {
        wait_for_bus(token, guard_end - wall);
      } else {
        const plant::DrivePollResult r =
            node_.poll(std::min(guard_end - wall, kPollSliceNs), bus_now(0));
        if (r.sync) note_foreign_sync();
      }
    }
  }

  struct WaitResult {
    bool complete = false;
    bool late = false;      ///< timing model: the commands were (or will be) on the bus only after
                            ///< the virtual deadline
    bool guard = false;     ///< the wall-clock guard expired
    bool departed = false;  ///< a node left the user-space bus (see firmware_departed())
    std::uint32_t frames = 0;
  };

  /// Step 5 of a lockstep cycle (see cycle_loop.hpp). With the timing model the virtual time is
  /// stepped only to delivery instants, never past t_k+1, and the wait goes on in wall time
  /// while nothing is on the bus. It ends when the commands are complete or when the next
  /// delivery lies beyond t_k+1: then nothing the firmware still sends can arrive before
  /// SYNC k+1 either (it queues behind that frame), so ending the wait does not depend on how
  /// fast the firmware's process runs. The deadline only classifies: commands that arrive after
  /// it are late (counted and logged) but, arriving before SYNC k+1, are latched at SYNC k+1 as
  /// a CST drive does.
  WaitResult wait_commands(std::int64_t t_k) {
    WaitResult w;
    const std::int64_t wall_end = hal_linux::monotonic_ns() + guard_ns_;
    const std::int64_t deadline = t_k + deadline_ns_;
    const std::int64_t next_sync = t_k + period_ns_;
    for (;;) {
      const std::uint32_t token = timing_virtual_ ? sim_->activity_token() : 0U;
      w.frames += drain(bus_now(t_k));
      if (node_.commands_complete()) {
        w.complete = true;
        w.late = timing_virtual_ && sim_->bus_time_ns() > deadline;
        return w;
      }
      if (stop_.load()) return w;
      if (timing_virtual_) {
        // the next delivery instant, stepped to when it is not past SYNC k+1
        const std::int64_t nd = sim_->advance_to_next_delivery(next_sync);
        if (nd != kNoTime) {
          if (nd <= next_sync) continue;
          w.late = true;
          return w;
        }
      }
      // Only with nothing left to deliver: the frames a departed node queued still go out.
      if (cfg_.end_on_departure && firmware_departed()) {
        w.departed = true;
        return w;
      }
      const std::int64_t wall = hal_linux::monotonic_ns();
      if (wall >= wall_end) {
        w.guard = true;
        return w;
      }
      if (timing_virtual_) {
        wait_for_bus(token, wall_end - wall);  // the firmware computes: no virtual time passes
      } else {
        const plant::DrivePollResult r =
            node_.poll(std::min(wall_end - wall, kPollSliceNs), bus_now(t_k));
        idle_ns_ += hal_linux::monotonic_ns() - wall;
        w.frames += r.frames;
        if (r.sync) note_foreign_sync();
      }
    }
  }

  void run_lockstep() {
    if (!boot_lockstep()) return;
    if (cfg_.heartbeat_pacing) pacer_.start_pacing();
    joined_at_start_ = sim_ != nullptr ? sim_->joined_nodes() : 0;
    const std::int64_t start = bus_now(0);
    const std::int64_t t0 = (start + period_ns_ - 1) / period_ns_ * period_ns_;
    const double run_s = cfg_.duration_s + 2.0;
    const auto cycles_max = static_cast<std::uint64_t>(std::ceil(run_s / cfg_.period_s - 1e-9));
    info("NMT start: cycling from t = %.6f s (bus time), at most %" PRIu64 " cycles", t0 * 1e-9,
         cycles_max);
    std::uint32_t silent = 0;
    Stats::LockstepWall& wall = stats_.lockstep_wall;
    const std::int64_t cycling_start = hal_linux::monotonic_ns();
    // The cycle's last phase is timed by the loop's end (see the lap() calls below).
    struct Timed {
      Stats& s;
      std::int64_t start;
      ~Timed() {
        s.lockstep_wall.cycling += static_cast<double>(hal_linux::monotonic_ns() - start) * 1e-9;
      }
    } timed{stats_, cycling_start};
    for (std::uint64_t k = 0;; ++k) {
      if (stop_.load()) {
        fault("stopped by signal");
        return;
      }
      if (k >= cycles_max) {
        info("duration ran out (%.3f s + 2 s) after %" PRIu64 " cycles", cfg_.duration_s, k);
        return;
      }
      const std::int64_t t_k = t0 + static_cast<std::int64_t>(k) * period_ns_;
      const double t_s = static_cast<double>(k) * cfg_.period_s;
      last_t_s_ = t_s;
      if (virtual_clock_) (void)sim_->set_virtual_time_ns(t_k);
      // What arrived before t_k is latched at t_k. The end of the run by NMT stop is decided
      // only after a wait (below), never here: a stop that arrives just after the commands
      // then ends the run after the same number of rows whichever side of this drain it falls.
      (void)drain(t_k);
      // The firmware is gone when no frame at all came for watchdog_cycles waits: this latch is
      // the one in which the enabled drives' watchdogs fire (torque off, EMCY); then the end.
      const bool gone = silent >= cfg_.watchdog_cycles;
      if (gone) {
        fault(
            "no frame from the firmware for %u cycles (plant.lockstep_guard_s = %.3g s each): "
            "the drives' watchdogs fire",
            silent, cfg_.lockstep_guard_s);
      }
      std::int64_t t = hal_linux::monotonic_ns();
      latch_and_sample(k, t_s, cfg_.period_s);
      t = lap(t, wall.sample);
      if (gone) return;
      if (const char* why = robot_.ended()) {
        publish();  // the faulted statuswords (the EMCYs went out with the fault)
        info("run ended by %s after %" PRIu64 " cycles", why, stats_.cycles);
        return;
      }
      send_sync();
      publish();
      progress(t_s, false);
      t = lap(t, wall.publish);
      idle_ns_ = 0;
      const WaitResult w = wait_commands(t_k);
      {
        const double idle = static_cast<double>(idle_ns_) * 1e-9;
        wall.wait_idle += idle;
        wall.wait_bus -= idle;
        t = lap(t, wall.wait_bus);
      }
      if (w.late) {
        ++late_cycles_;
        warn_limited(late_warnings_,
                     "cycle %" PRIu64
                     ": command(s) on the bus only after the virtual deadline "
                     "(%.0f us after SYNC)",
                     k, cfg_.command_deadline_s * 1e6);
      } else if (w.guard) {
        ++guard_cycles_;
        warn_limited(guard_warnings_,
                     "cycle %" PRIu64
                     ": no command from every operational drive within %.3g s "
                     "(plant.lockstep_guard_s): a missed command",
                     k, cfg_.lockstep_guard_s);
      }
      if (w.departed) {
        bool enabled = false;
        for (std::size_t i = 0; i < axes_; ++i) {
          enabled = enabled || node_.state_machine(i).torque_enabled();
        }
        if (enabled) {
          fault("the firmware left the bus (cycle %" PRIu64 ") with drives still enabled", k);
        } else {
          info("the firmware left the bus after cycle %" PRIu64
               " with every drive disabled and not every node stopped by NMT: end of the run",
               k);
        }
        return;
      }
      silent = w.guard && w.frames == 0 ? silent + 1 : 0;
      // Heartbeats go out once the firmware is done with the cycle: queued earlier they would
      // contend with its commands, and which frame won would depend on process scheduling.
      node_.service_heartbeats(t_k);
      pacer_.release_one();
      if (all_stopped()) {
        info("every drive stopped by NMT after %" PRIu64 " cycles", stats_.cycles);
        return;
      }
      integrate(cfg_.period_s);
      (void)lap(t, wall.integrate);
    }
  }

  // ---- real time ----------------------------------------------------------------------------

  /// SYNC handling in real time: integrate the interval that ended (or, integrating ahead, the
  /// rest of it), latch, sample, feedback.
  void realtime_sync(std::int64_t t, std::int64_t now, bool& cycling, std::int64_t& t0,
                     std::int64_t& t_prev, std::int64_t& last_sync_wall) {
    double interval = 0.0;
    if (!cycling) {
      cycling = true;
      t0 = t;
    } else {
      interval = static_cast<double>(t - t_prev) * 1e-9;
      if (!cfg_.integrate_ahead) {
        integrate(interval);
      } else {
        // Integrated ahead after the previous SYNC (below): only the rest of the measured
        // interval. A SYNC that came early leaves the plant ahead by the difference: carried
        // over and taken off the next integration ahead, so the plant's time follows the
        // SYNCs' on average (ahead_excess_s_ sums it for the log).
        const double rest = interval - ahead_s_ - carry_s_;
        carry_s_ = 0.0;
        if (rest > 1e-9) {
          integrate(rest);
        } else if (rest < -1e-9) {
          carry_s_ = -rest;
          ahead_excess_s_ += -rest;
        }
        ahead_s_ = 0.0;
      }
    }
    t_prev = t;
    last_sync_wall = now;
    last_t_s_ = static_cast<double>(t - t0) * 1e-9;
    latch_and_sample(sync_cycle_, last_t_s_, interval);
    publish();
    released_since_sync_ = false;
  }

  void run_realtime() {
    const std::int64_t boot_end = hal_linux::monotonic_ns() + boot_guard_ns_;
    bool started = false;  // NMT start seen
    bool cycling = false;  // first SYNC after NMT start handled
    std::int64_t start_wall = 0;
    std::int64_t t0 = 0;
    std::int64_t t_prev = 0;
    std::int64_t last_sync_wall = 0;
    const std::int64_t sync_timeout_ns =
        static_cast<std::int64_t>(cfg_.watchdog_cycles) * period_ns_;
    const auto run_ns = static_cast<std::int64_t>(std::llround((cfg_.duration_s + 2.0) * 1e9));
    for (;;) {
      if (stop_.load()) {
        fault("stopped by signal");
        return;
      }
      std::int64_t now = hal_linux::monotonic_ns();
      node_.service_heartbeats(now);
      if (cycling && !released_since_sync_) {
        pacer_.release_one();  // one per cycle, after the cycle's feedback
        released_since_sync_ = true;
      }
      const plant::DrivePollResult r = node_.poll(kPollSliceNs, now);
      now = hal_linux::monotonic_ns();
      if (!started && node_.operational_axes() > 0) {
        started = true;
        start_wall = now;
        info("NMT start: waiting for SYNC");
        if (cfg_.heartbeat_pacing) pacer_.start_pacing();
      }
      if (r.sync) {
        if (!started) {
          note_foreign_sync();
        } else {
          sync_cycle_ = r.cycle;
          realtime_sync(r.sync_time_ns, now, cycling, t0, t_prev, last_sync_wall);
          if (const char* why = robot_.ended()) {
            info("run ended by %s after %" PRIu64 " cycles", why, stats_.cycles);
            return;
          }
          if (cfg_.integrate_ahead) {
            // The effort for [t_k, t_k+1) is latched now: integrate the nominal period at once,
            // so that the next SYNC's feedback leaves without the integration's compute time.
            ahead_s_ = std::max(0.0, cfg_.period_s - carry_s_);
            carry_s_ -= cfg_.period_s - ahead_s_;
            integrate(ahead_s_);
          }
          progress(last_t_s_, false);
        }
      }
      if (started && all_stopped()) {
        info("every drive stopped by NMT after %" PRIu64 " cycles", stats_.cycles);
        return;
      }
      if (!started && now >= boot_end) {
        fault("no NMT start from the firmware within %.3g s (plant.boot_guard_s)",
              cfg_.boot_guard_s);
        return;
      }
      if (started && !cycling && now - start_wall >= boot_guard_ns_) {
        fault("no SYNC from the firmware within %.3g s of NMT start (plant.boot_guard_s)",
              cfg_.boot_guard_s);
        return;
      }
      if (cycling && node_.operational_axes() > 0 && now - last_sync_wall >= sync_timeout_ns) {
        const std::uint32_t mask = node_.expire_watchdogs(cfg_.watchdog_cycles);
        fault("no SYNC from the firmware for %u periods (%.1f ms): %s", cfg_.watchdog_cycles,
              static_cast<double>(now - last_sync_wall) * 1e-6,
              mask != 0U ? "enabled drives faulted by the watchdog, EMCY 0x8130 sent"
                         : "no drive was enabled");
        return;
      }
      if (cycling && t_prev - t0 >= run_ns) {
        info("duration ran out (%.3f s + 2 s) after %" PRIu64 " cycles", cfg_.duration_s,
             stats_.cycles);
        return;
      }
    }
  }

  const LoopConfig& cfg_;
  Robot& robot_;
  hal::CanBus& bus_;
  hal_linux::SimCanBus* sim_;
  bool virtual_clock_;
  bool timing_virtual_;
  hal::LogSink& log_;
  std::FILE* gt_;
  const std::atomic<bool>& stop_;
  Stats& stats_;

  HeartbeatPacer pacer_;
  plant::DriveNode node_;
  std::size_t axes_;
  DriveSignals sig_{};
  bool have_sample_ = false;

  bool released_since_sync_ = true;  ///< real time: a heartbeat was released after the last SYNC
  std::uint64_t sync_cycle_ = 0;     ///< real time: the unwrapped cycle of the last SYNC
  std::size_t joined_at_start_ = 0;
  double ahead_s_ = 0.0;         ///< real time: integrated beyond the last SYNC [s]
  double ahead_excess_s_ = 0.0;  ///< real time: total integrated past SYNCs that came early [s]
  double carry_s_ = 0.0;         ///< real time: ahead of the last SYNC, still to be taken off [s]

  co::SyncCounter sync_counter_;
  std::int64_t period_ns_;
  std::int64_t deadline_ns_;
  std::int64_t guard_ns_;
  std::int64_t boot_guard_ns_;
  std::int64_t last_progress_ns_ = 0;
  double last_t_s_ = 0.0;
  std::uint64_t missed_cycles_ = 0;
  std::uint64_t foreign_syncs_ = 0;
  std::uint64_t sync_send_failures_ = 0;
  std::int64_t idle_ns_ = 0;  ///< lockstep: wall time of this cycle's waits on the bus
  int late_cycles_ = 0;
  int guard_cycles_ = 0;
  int late_warnings_ = 0;
  int guard_warnings_ = 0;
};

}  // namespace

void add_axes(plant::DriveNodeConfig& drives, const LoopConfig& config, std::size_t count,
              double effort_limit, std::uint8_t first_node) {
  for (std::size_t i = 0; i < count; ++i) {
    plant::DriveAxisConfig a;
    a.node = static_cast<std::uint8_t>(first_node + i);
    a.effort_limit = effort_limit;
    a.watchdog_cycles = config.watchdog_cycles;
    a.state_machine.quick_stop_cycles = config.quick_stop_cycles;
    drives.axes.push_back(a);
  }
}

int run(const LoopConfig& config, Robot& robot, hal_linux::BusSelection& bus, hal::LogSink& log,
        std::FILE* ground_truth, const std::atomic<bool>& stop, Stats& stats) {
  Plant p(config, robot, bus, log, ground_truth, stop, stats);
  return p.run();
}

}  // namespace plant_process

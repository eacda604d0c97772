// The LWR4+ plant run: boot, lockstep and real-time cycles (see lwr_plant.hpp; the cycle is the
// arm2 plant's with 7 axes, the hand, the sphere and the F/T sensor node).
#include "lwr_plant.hpp"

#include <time.h>

#include <algorithm>
#include <array>
#include <cinttypes>
#include <cmath>
#include <cstdarg>
#include <cstring>
#include <limits>
#include <random>
#include <span>

#include "drive_model.hpp"  // plant_sim/arm2_plant: torque response and encoder
#include "hal_linux/posix_clock.hpp"
#include "lwr/ft_frame.hpp"
#include "plant/drive_node.hpp"
#include "protocol/canopen.hpp"

namespace lwr_plant {

namespace {

namespace co = protocol::canopen;
using arm2_plant::Encoder;
using arm2_plant::TorqueResponse;

constexpr std::size_t kAxes = kJoints;
constexpr std::int64_t kNoTime = std::numeric_limits<std::int64_t>::max();
constexpr std::int64_t kPollSliceNs = 5'000'000;        // blocking waits in slices (stop requests)
constexpr std::int64_t kIdleSleepNs = 20'000;           // virtual-clock waits for the firmware
constexpr std::int64_t kProgressPeriodNs = 50'000'000;  // about 20 progress lines a second
constexpr double kMaxIntervalS = 10.0;                  // longest real-time interval integrated
constexpr int kLoggedWaitProblems = 20;                 // then only counted (summary at the end)

// Ground-truth columns (lwr_plant_main.cpp documents each).
const char* const kHeader =
    "cycle,t_s,q1,q2,q3,q4,q5,q6,q7,qd1,qd2,qd3,qd4,qd5,qd6,qd7,"
    "tau1_applied,tau2_applied,tau3_applied,tau4_applied,tau5_applied,tau6_applied,tau7_applied,"
    "x,y,z,qw,qx,qy,qz,vx,vy,vz,wx,wy,wz,"
    "fh_x,fh_y,fh_z,mh_x,mh_y,mh_z,hand_saturated,pushing,target_x,target_y,target_z,"
    "fs_x,fs_y,fs_z,kinetic_J,potential_J,sphere_J,w_motor_J,w_hand_J,w_sphere_J,w_loss_J,"
    "hand_energy_abs_J,limits,drives_enabled";

void sleep_ns(std::int64_t ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(ns % 1'000'000'000);
  nanosleep(&ts, nullptr);
}

plant::DriveNodeConfig drive_config(const Config& c) {
  plant::DriveNodeConfig d;
  d.heartbeat_period_ns = c.heartbeat_period_ns;
  d.fd_feedback = c.fd_feedback;
  for (std::size_t i = 0; i < kAxes; ++i) {
    plant::DriveAxisConfig a;
    a.node = static_cast<std::uint8_t>(i + 1);
    a.effort_limit =
        i < 2 ? c.effort_limit : (i < 5 ? c.effort_limit_middle : c.effort_limit_wrist);
    a.watchdog_cycles = c.watchdog_cycles;
    a.state_machine.quick_stop_cycles = c.quick_stop_cycles;
    d.axes.push_back(a);
  }
  return d;
}

class Plant {
 public:
  Plant(const Config& c, hal_linux::BusSelection& bus, hal::LogSink& log, std::FILE* gt,
        const std::atomic<bool>& stop, Stats& stats)
      : cfg_(c),
        bus_(*bus.bus),
        sim_(bus.sim),
        virtual_clock_(bus.sim != nullptr && bus.sim->virtual_time()),
        timing_virtual_(virtual_clock_ && bus.sim->timing_model()),
        log_(log),
        gt_(gt),
        stop_(stop),
        stats_(stats),
        node_(bus_, drive_config(c), log),
        encoder_(c.encoder_bits),
        rng_(c.seed),
        arm_(c.arm),
        hand_(c.human, c.geometry, c.seed),
        period_ns_(std::llround(c.period_s * 1e9)),
        deadline_ns_(std::llround(c.command_deadline_s * 1e9)),
        guard_ns_(std::llround(c.lockstep_guard_s * 1e9)),
        boot_guard_ns_(std::llround(c.boot_guard_s * 1e9)) {
    for (auto& t : torque_) t = TorqueResponse(c.torque_time_constant_s);
    state_.q = c.q0;
    state_.qd.setZero();
    energy0_ = arm_.kinetic_energy(state_) + arm_.potential_energy(state_.q);
    tool_state();
  }

  int run() {
    if (gt_ != nullptr) std::fprintf(gt_, "%s\n", kHeader);
    node_.power_on(cfg_.lockstep ? bus_now(0) : hal_linux::monotonic_ns());
    {
      hal::LogLine<200> l;
      l.str(cfg_.lockstep ? "lockstep" : "real time").str(" on ").str(bus_.name());
      if (cfg_.lockstep) {
        l.str(virtual_clock_ ? (timing_virtual_ ? " (virtual clock, timing model)"
                                                : " (virtual clock, no timing model)")
                             : " (wall clock: frame time stamps are not reproducible)");
      }
      l.str(", drives 1..7 and the F/T sensor powered on, waiting for NMT start");
      l.emit(log_, hal::LogLevel::kInfo);
    }
    progress(0.0, true);  // the first line also says: on the bus, boot-up messages sent
    if (!bus_.fd_enabled()) {
      fault("the F/T sensor frame (0x3A0, 24 bytes) needs a CAN FD bus; %s is classical",
            bus_.name());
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

 private:
  // ---- common pieces ------------------------------------------------------------------------

  /// The plant's time base in lockstep: the bus's virtual time, or the notional t_k elsewhere.
  std::int64_t bus_now(std::int64_t notional) const {
    return virtual_clock_ ? sim_->bus_time_ns() : notional;
  }

  void fault(const char* fmt, ...) __attribute__((format(printf, 2, 3))) {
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

  void info(const char* fmt, ...) __attribute__((format(printf, 2, 3))) {
    char text[256];
    va_list ap;
    va_start(ap, fmt);
    std::vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    log_.write(hal::LogLevel::kInfo, text, std::strlen(text));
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
    for (long long st = 0; st < n; ++st) {
      // Hand and sphere from the state at the start of the step, held over it.
      hand_.update(sim_t_, h, p_, r_, twist_.head<3>(), twist_.tail<3>());
      double es = 0.0;
      fs_ = sphere_force(cfg_.sphere, p_, &es);
      Vec6 wh;
      wh << hand_.force(), hand_.torque();
      const Vec7 tau_hand = jac_.transpose() * wh;
      const Vec7 tau_sphere = jac_.topRows<3>().transpose() * fs_;
      Vec7 tau_motor;
      for (std::size_t i = 0; i < kAxes; ++i) {
        tau_motor(static_cast<Eigen::Index>(i)) = torque_[i].step(setpoint_[i], h);
      }
      const Vec7 q_before = state_.q;
      arm_.step(state_, tau_motor, tau_hand, tau_sphere, h, work_);
      // int |v^T F_hand| dt with the held wrench: |tau_hand^T dq| per step.
      hand_abs_ += std::abs(tau_hand.dot(state_.q - q_before));
      sim_t_ += h;
      tool_state();
    }
  }

  /// Steps 2 and 3 of a cycle: latch, sample the sensors, write the ground-truth row.
  /// `sample_dt` is the time since the previous sample (velocity estimate; 0 for the first).
  void latch_and_sample(std::uint64_t cycle, double t_s, double sample_dt) {
    const plant::LatchReport rep = node_.latch();
    if (rep.missed_mask != 0U) ++missed_cycles_;
    for (std::size_t i = 0; i < kAxes; ++i) {
      if ((rep.watchdog_mask & (1U << i)) != 0U) {
        fault("watchdog: drive %zu had no valid command for %u cycles (cycle %" PRIu64
              "): torque off, EMCY 0x8130 sent",
              i + 1, cfg_.watchdog_cycles, cycle);
      }
      setpoint_[i] = node_.applied_effort(i);
      actual_[i] = torque_[i].actual();
      double reading = state_.q[static_cast<Eigen::Index>(i)];
      if (cfg_.position_noise_rad > 0.0) reading += cfg_.position_noise_rad * normal_(rng_);
      reading = encoder_.read(reading);
      velocity_[i] = have_sample_ && sample_dt > 0.0 ? (reading - position_[i]) / sample_dt : 0.0;
      position_[i] = reading;
    }
    have_sample_ = true;
    ++stats_.cycles;
    sample_ft();
    const double kin = arm_.kinetic_energy(state_);
    const double pot = arm_.potential_energy(state_.q);
    double es = 0.0;
    (void)sphere_force(cfg_.sphere, p_, &es);
    const double balance =
        kin + pot + es - energy0_ - work_.motor - work_.hand + work_.loss;  // W_sphere = -dU_s
    stats_.energy_balance_error_j = std::max(stats_.energy_balance_error_j, std::abs(balance));
    const unsigned limits = arm_.limit_mask(state_.q);
    if (limits != 0U) ++stats_.limit_cycles;
    if (hand_.saturated()) ++stats_.hand_saturated_cycles;
    stats_.max_hand_force_n = std::max(stats_.max_hand_force_n, hand_.force().norm());
    int enabled = 0;
    for (std::size_t i = 0; i < kAxes; ++i) {
      if (node_.state_machine(i).torque_enabled()) ++enabled;
    }
    if (gt_ != nullptr) {
      char row[2048];
      int n = std::snprintf(row, sizeof row, "%" PRIu64 ",%.12g", cycle, t_s);
      auto put = [&](double v) {
        if (n > 0 && static_cast<std::size_t>(n) < sizeof row) {
          n += std::snprintf(row + n, sizeof row - static_cast<std::size_t>(n), ",%.12g", v);
        }
      };
      for (int i = 0; i < kJoints; ++i) put(state_.q(i));
      for (int i = 0; i < kJoints; ++i) put(state_.qd(i));
      for (std::size_t i = 0; i < kAxes; ++i) put(setpoint_[i]);
      for (int i = 0; i < 3; ++i) put(p_(i));
      put(r_.w());
      put(r_.x());
      put(r_.y());
      put(r_.z());
      for (int i = 0; i < 6; ++i) put(twist_(i));
      for (int i = 0; i < 3; ++i) put(hand_.force()(i));
      for (int i = 0; i < 3; ++i) put(hand_.torque()(i));
      put(hand_.saturated() ? 1.0 : 0.0);
      put(hand_.pushing() ? 1.0 : 0.0);
      for (int i = 0; i < 3; ++i) put(hand_.target_position()(i));
      for (int i = 0; i < 3; ++i) put(fs_(i));
      put(kin);
      put(pot);
      put(es);
      put(work_.motor);
      put(work_.hand);
      put(work_.sphere);
      put(work_.loss);
      put(hand_abs_);
      put(static_cast<double>(limits));
      put(static_cast<double>(enabled));
      std::fprintf(gt_, "%s\n", row);
    }
  }

  /// The tool centre point's pose, velocity and Jacobian for the current state.
  void tool_state() {
    arm_.tool_pose(state_.q, p_, r_);
    arm_.tool_jacobian(state_.q, jac_);
    twist_ = jac_ * state_.qd;
  }

  /// The F/T sensor's reading of the hand's wrench at this instant, encoded for the bus.
  void sample_ft() {
    lwr::FtWrench w;
    for (int i = 0; i < 3; ++i) {
      w.force[i] = hand_.force()(i) + cfg_.ft_noise_force * normal_(rng_);
      w.torque[i] = hand_.torque()(i) + cfg_.ft_noise_torque * normal_(rng_);
    }
    const double fn = hand_.force().norm();
    w.flags =
        fn > cfg_.ft_range_force ? static_cast<std::uint8_t>(lwr::kFtOverload) : std::uint8_t{0};
    if (!lwr::encode_ft_wrench(w, ft_protector_, ft_frame_)) ++stats_.ft_saturated;
  }

  void send_ft() {
    if (bus_.send(ft_frame_) == hal::CanStatus::kOk) {
      ++stats_.ft_frames;
    } else {
      ++ft_send_failures_;
    }
  }

  void publish() {
    // The F/T frame first: the firmware's feedback of the cycle completes with the drives'.
    send_ft();
    node_.publish_feedback(position_, velocity_, actual_);
  }

  void send_sync() {
    hal::CanFrame f;
    (void)co::encode_sync(co::Sync{sync_counter_.next()}, f);
    if (bus_.send(f) != hal::CanStatus::kOk) ++sync_send_failures_;
  }

  bool all_stopped() const { return node_.stopped_axes() == kAxes; }

  void finish() {
    for (std::size_t i = 0; i < kAxes; ++i) {
      const plant::AxisCounters& c = node_.counters(i);
      stats_.watchdog_faults += c.watchdog_faults;
      stats_.emcy_sent += c.emcy_sent;
      stats_.commands_rejected += c.commands_rejected;
    }
    stats_.missed_command_cycles = missed_cycles_;
    stats_.energy_final_j = arm_.kinetic_energy(state_) + arm_.potential_energy(state_.q);
    stats_.hand_energy_abs_j = hand_abs_;
    if (gt_ != nullptr) std::fflush(gt_);
    progress(last_t_s_, true);
    const auto& rj = node_.rejects();
    info("%" PRIu64 " cycles, %" PRIu64
         " with a missed command (%d late, %d past the guard), "
         "%" PRIu64 " watchdog faults, %" PRIu64 " EMCY sent, %" PRIu64
         " commands rejected (crc %u, repeated %u, sequence %u, length %u, kind %u, id %u, "
         "malformed %u), %" PRIu64 " foreign SYNCs, %" PRIu64 " SYNC send failures, %" PRIu64
         " F/T frames (%" PRIu64 " send failures)",
         stats_.cycles, stats_.missed_command_cycles, late_cycles_, guard_cycles_,
         stats_.watchdog_faults, stats_.emcy_sent, stats_.commands_rejected, rj.bad_crc,
         rj.repeated, rj.wrong_sequence, rj.bad_length, rj.wrong_kind, rj.wrong_id, rj.malformed,
         foreign_syncs_, sync_send_failures_, stats_.ft_frames, ft_send_failures_);
    for (std::size_t i = 0; i < kAxes; ++i) {
      info("drive %zu: %s, NMT %s, q = %.6f rad, qd = %.6f rad/s", i + 1,
           protocol::to_string(node_.state_machine(i).state()),
           protocol::to_string(node_.nmt(i).state()), state_.q[static_cast<Eigen::Index>(i)],
           state_.qd[static_cast<Eigen::Index>(i)]);
    }
    info("status %s", stats_.status.c_str());
  }

  // ---- lockstep -----------------------------------------------------------------------------

  /// Until NMT start: answer NMT, step virtual time for frames on their way.
  bool boot_lockstep() {
    const std::int64_t guard_end = hal_linux::monotonic_ns() + boot_guard_ns_;
    for (;;) {
      if (stop_.load()) {
        fault("stopped by signal before NMT start");
        return false;
      }
      (void)drain(bus_now(0));
      if (node_.operational_axes() > 0) return true;
      if (timing_virtual_) {
        const std::int64_t nd = sim_->next_delivery_ns();
        if (nd != kNoTime) {
          (void)sim_->set_virtual_time_ns(nd);
          continue;
        }
      }
      const std::int64_t wall = hal_linux::monotonic_ns();
      if (wall >= guard_end) {
        fault("no NMT start from the firmware within %.3g s (plant.boot_guard_s)",
              cfg_.boot_guard_s);
        return false;
      }
      if (timing_virtual_) {
        sleep_ns(kIdleSleepNs);
      } else {
        const plant::DrivePollResult r =
            node_.poll(std::min(guard_end - wall, kPollSliceNs), bus_now(0));
        if (r.sync) note_foreign_sync();
      }
    }
  }

  struct WaitResult {
    bool complete = false;
    bool late = false;   ///< timing model: the commands were (or will be) on the bus only after
                         ///< the virtual deadline
    bool guard = false;  ///< the wall-clock guard expired
    std::uint32_t frames = 0;
  };

  /// Step 3 of a lockstep cycle (see arm2_plant.hpp). With the timing model the virtual time is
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
      w.frames += drain(bus_now(t_k));
      if (node_.commands_complete()) {
        w.complete = true;
        w.late = timing_virtual_ && sim_->bus_time_ns() > deadline;
        return w;
      }
      if (stop_.load()) return w;
      if (timing_virtual_) {
        const std::int64_t nd = sim_->next_delivery_ns();
        if (nd != kNoTime) {
          if (nd <= next_sync) {
            (void)sim_->set_virtual_time_ns(nd);
            continue;
          }
          w.late = true;
          return w;
        }
      }
      const std::int64_t wall = hal_linux::monotonic_ns();
      if (wall >= wall_end) {
        w.guard = true;
        return w;
      }
      if (timing_virtual_) {
        sleep_ns(kIdleSleepNs);  // the firmware computes: no virtual time passes, nothing queued
      } else {
        const plant::DrivePollResult r =
            node_.poll(std::min(wall_end - wall, kPollSliceNs), bus_now(t_k));
        w.frames += r.frames;
        if (r.sync) note_foreign_sync();
      }
    }
  }

  void run_lockstep() {
    if (!boot_lockstep()) return;
    const std::int64_t start = bus_now(0);
    const std::int64_t t0 = (start + period_ns_ - 1) / period_ns_ * period_ns_;
    const double run_s = cfg_.duration_s + 2.0;
    const auto cycles_max = static_cast<std::uint64_t>(std::ceil(run_s / cfg_.period_s - 1e-9));
    info("NMT start: cycling from t = %.6f s (bus time), at most %" PRIu64 " cycles", t0 * 1e-9,
         cycles_max);
    std::uint32_t silent = 0;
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
      latch_and_sample(k, t_s, cfg_.period_s);
      if (gone) return;
      send_sync();
      publish();
      progress(t_s, false);
      const WaitResult w = wait_commands(t_k);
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
      silent = w.guard && w.frames == 0 ? silent + 1 : 0;
      // Heartbeats go out once the firmware is done with the cycle: queued earlier they would
      // contend with its commands, and which frame won would depend on process scheduling.
      node_.service_heartbeats(t_k);
      if (all_stopped()) {
        info("every drive stopped by NMT after %" PRIu64 " cycles", stats_.cycles);
        return;
      }
      integrate(cfg_.period_s);
    }
  }

  // ---- real time ----------------------------------------------------------------------------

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
      const plant::DrivePollResult r = node_.poll(kPollSliceNs, now);
      now = hal_linux::monotonic_ns();
      if (!started && node_.operational_axes() > 0) {
        started = true;
        start_wall = now;
        info("NMT start: waiting for SYNC");
      }
      if (r.sync) {
        if (!started) {
          note_foreign_sync();
        } else {
          const std::int64_t t = r.sync_time_ns;
          double interval = 0.0;
          if (!cycling) {
            cycling = true;
            t0 = t;
          } else {
            interval = static_cast<double>(t - t_prev) * 1e-9;
            integrate(interval);
          }
          t_prev = t;
          last_sync_wall = now;
          last_t_s_ = static_cast<double>(t - t0) * 1e-9;
          latch_and_sample(r.cycle, last_t_s_, interval);
          publish();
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

  const Config& cfg_;
  hal::CanBus& bus_;
  hal_linux::SimCanBus* sim_;
  bool virtual_clock_;
  bool timing_virtual_;
  hal::LogSink& log_;
  std::FILE* gt_;
  const std::atomic<bool>& stop_;
  Stats& stats_;

  plant::DriveNode node_;
  std::array<TorqueResponse, kAxes> torque_{};
  Encoder encoder_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  LwrArm arm_;
  HumanHand hand_;
  ArmState state_{};
  ArmWork work_{};
  double energy0_ = 0.0;
  double hand_abs_ = 0.0;
  double sim_t_ = 0.0;  ///< time of the mechanics since power-on [s]
  Eigen::Vector3d p_ = Eigen::Vector3d::Zero();
  Eigen::Quaterniond r_ = Eigen::Quaterniond::Identity();
  Vec6 twist_ = Vec6::Zero();
  Jac6 jac_ = Jac6::Zero();
  Eigen::Vector3d fs_ = Eigen::Vector3d::Zero();
  protocol::E2eProtector ft_protector_ = lwr::make_ft_protector();
  hal::CanFrame ft_frame_{};
  std::uint64_t ft_send_failures_ = 0;

  std::array<double, kAxes> setpoint_{};  ///< torque setpoints latched for the current interval
  std::array<double, kAxes> actual_{};    ///< actual torques at the last sample
  std::array<double, kAxes> position_{};  ///< encoder readings at the last sample
  std::array<double, kAxes> velocity_{};
  bool have_sample_ = false;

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
  int late_cycles_ = 0;
  int guard_cycles_ = 0;
  int late_warnings_ = 0;
  int guard_warnings_ = 0;
};

}  // namespace

const char* ground_truth_header() { return kHeader; }

int run(const Config& config, hal_linux::BusSelection& bus, hal::LogSink& log,
        std::FILE* ground_truth, const std::atomic<bool>& stop, Stats& stats) {
  Plant p(config, bus, log, ground_truth, stop, stats);
  return p.run();
}

}  // namespace lwr_plant

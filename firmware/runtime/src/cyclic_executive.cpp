#include "runtime/cyclic_executive.hpp"

#include <cmath>

namespace runtime {

namespace co = protocol::canopen;
using protocol::Cia402Result;
using protocol::Cia402Target;
using protocol::FrameKind;

namespace {

// Column names per axis (string literals: the record sink may keep the pointers).
constexpr const char* kQMeas[protocol::kMaxNodes] = {"q1_meas", "q2_meas", "q3_meas", "q4_meas",
                                                     "q5_meas", "q6_meas", "q7_meas", "q8_meas"};
constexpr const char* kQdMeas[protocol::kMaxNodes] = {
    "qd1_meas", "qd2_meas", "qd3_meas", "qd4_meas", "qd5_meas", "qd6_meas", "qd7_meas", "qd8_meas"};
constexpr const char* kTauCmd[protocol::kMaxNodes] = {
    "tau1_cmd", "tau2_cmd", "tau3_cmd", "tau4_cmd", "tau5_cmd", "tau6_cmd", "tau7_cmd", "tau8_cmd"};
constexpr const char* kStatusword[protocol::kMaxNodes] = {
    "statusword1", "statusword2", "statusword3", "statusword4",
    "statusword5", "statusword6", "statusword7", "statusword8"};

// Receive slices while waiting long (so that a stop request is seen within 50 ms).
constexpr std::int64_t kWaitSliceNs = 50'000'000;

const char* emcy_code_name(std::uint16_t code) {
  for (const protocol::ValueName& v : protocol::kEmcyCodeNames) {
    if (v.value == code) return v.name;
  }
  return "unknown code";
}

const char* nmt_state_name(std::uint8_t b) {
  const auto s = protocol::nmt_state_from_heartbeat(b);
  return s ? protocol::to_string(*s) : "invalid state";
}

double us(std::int64_t ns) { return static_cast<double>(ns) * 1e-3; }

}  // namespace

CyclicExecutive::CyclicExecutive(hal::Platform& platform, const ExecutiveConfig& config,
                                 ControlLaw& law, std::span<double> flight_storage)
    : p_(platform), cfg_(config), law_(law), flight_storage_(flight_storage) {
  n_ = cfg_.axes <= protocol::kMaxNodes ? cfg_.axes : protocol::kMaxNodes;
  const auto names = law_.telemetry_names();
  telemetry_n_ = names.size() <= kMaxTelemetry ? names.size() : kMaxTelemetry;
  std::size_t c = 0;
  columns_[c++] = "cycle";
  columns_[c++] = "t_s";
  columns_[c++] = "phase";
  for (std::size_t i = 0; i < n_; ++i) columns_[c++] = kQMeas[i];
  for (std::size_t i = 0; i < n_; ++i) columns_[c++] = kQdMeas[i];
  for (std::size_t i = 0; i < telemetry_n_; ++i) columns_[c++] = names[i];
  for (std::size_t i = 0; i < n_; ++i) columns_[c++] = kTauCmd[i];
  for (std::size_t i = 0; i < n_; ++i) columns_[c++] = kStatusword[i];
  columns_[c++] = "compute_ns";
  column_count_ = c;
  flight_.reset(flight_storage_, column_count_);

  protocol::Cia402MasterConfig mc;
  mc.timeout_cycles = cfg_.enable_timeout_cycles;
  mc.max_fault_resets = cfg_.max_fault_resets;
  for (std::size_t i = 0; i < n_; ++i) {
    Axis& a = axes_[i];
    a.node = static_cast<std::uint8_t>(i + 1);
    a.master = protocol::Cia402Master(mc);
    a.fb_checker = protocol::make_checker(FrameKind::kFeedback, a.node);
    a.fb2_checker = protocol::make_checker(FrameKind::kFeedback2, a.node);
    a.fbfd_checker = protocol::make_checker(FrameKind::kFeedbackFd, a.node);
    a.cmd_protector = protocol::make_protector(FrameKind::kCommand, a.node);
  }
  status_.str("ok");
}

// ---- helpers ---------------------------------------------------------------------------------

void CyclicExecutive::send(const hal::CanFrame& f) {
  if (p_.bus.send(f) == hal::CanStatus::kOk) {
    ++stats_.tx_frames;
  } else {
    ++stats_.tx_failed;
  }
}

void CyclicExecutive::send_nmt(co::NmtCommand c) {
  hal::CanFrame f;
  (void)co::encode_nmt(co::Nmt{c, 0}, f);
  send(f);
}

std::int64_t CyclicExecutive::supervision_now() const {
  if (cfg_.mode == Mode::kLockstep) {
    return static_cast<std::int64_t>(cycle_) * cfg_.period_ns;
  }
  return p_.clock.now_ns();
}

void CyclicExecutive::raise_fault(const hal::LogLine<200>& reason) {
  if (fault_) return;  // the first fault is the reason
  fault_ = true;
  reason_.clear();
  reason_.str(reason.c_str());
  status_.clear();
  status_.str("fault: ").str(reason.c_str());
  hal::LogLine<220> l;
  l.str("fault: ").str(reason.c_str());
  l.emit(p_.log, hal::LogLevel::kError);
}

void CyclicExecutive::request_all(Cia402Target target) {
  for (std::size_t i = 0; i < n_; ++i) axes_[i].master.request(target);
}

void CyclicExecutive::enter_disable(const char* why) {
  if (phase_ == Phase::kDisable) return;
  hal::LogLine<200> l;
  l.str(why).str(": disabling the drives (cycle ").u64(cycle_).str(", ");
  l.u64(run_index_).str(" run cycles done)");
  info(l);
  request_all(Cia402Target::kDisabled);
  phase_ = Phase::kDisable;
  phase_start_ = stats_.cycles;
}

bool CyclicExecutive::validate() {
  hal::LogLine<200> r;
  r.str("configuration: ");
  if (cfg_.axes < 1 || cfg_.axes > protocol::kMaxNodes) {
    r.str("axes must be 1..").u64(protocol::kMaxNodes);
  } else if (law_.axis_count() != cfg_.axes) {
    r.str("the control law is for ").u64(law_.axis_count()).str(" axes, the image has ");
    r.u64(cfg_.axes);
  } else if (law_.telemetry_names().size() > kMaxTelemetry) {
    r.str("the control law has more than ").u64(kMaxTelemetry).str(" telemetry values");
  } else if (cfg_.period_ns <= 0) {
    r.str("the period must be positive");
  } else if (cfg_.feedback_timeout_cycles == 0) {
    r.str("feedback_timeout_cycles must be at least 1");
  } else if (cfg_.packed_commands && !p_.bus.fd_enabled()) {
    r.str("packed commands need a CAN FD bus, ").str(p_.bus.name()).str(" is classical");
  } else {
    return true;
  }
  raise_fault(r);
  return false;
}

// ---- boot ------------------------------------------------------------------------------------

bool CyclicExecutive::boot() {
  sync_counter_.reset();
  sync_unwrap_.reset();
  const std::int64_t t0 = p_.clock.now_ns();
  send_nmt(co::NmtCommand::kResetCommunication);
  bool booted[protocol::kMaxNodes] = {};
  std::size_t count = 0;
  const std::int64_t deadline = t0 + cfg_.boot_timeout_ns;
  hal::CanFrame f;
  while (count < n_) {
    if (p_.stop()) {
      stats_.stop_requested = true;
      hal::LogLine<200> l;
      l.str("stop requested during boot: NMT stop");
      info(l);
      send_nmt(co::NmtCommand::kStop);
      return false;
    }
    const std::int64_t left = deadline - p_.clock.now_ns();
    if (left <= 0) break;
    if (p_.bus.receive(f, left < kWaitSliceNs ? left : kWaitSliceNs) != hal::CanStatus::kOk) {
      continue;
    }
    ++stats_.rx_frames;
    const protocol::FrameClass c = protocol::classify(f);
    if (c.kind != FrameKind::kHeartbeat || c.node == 0 || c.node > n_) continue;
    co::Heartbeat hb;
    if (!protocol::accepted(co::decode_heartbeat(f, c.node, hb, stats_.rejects))) continue;
    if (hb.state == co::NmtState::kBootUp && !booted[c.node - 1]) {
      booted[c.node - 1] = true;
      ++count;
      hal::LogLine<200> l;
      l.str("drive ").u64(c.node).str(" booted (boot-up message)");
      info(l);
    }
  }
  if (count < n_) {
    hal::LogLine<200> r;
    r.str("boot: no boot-up message from drive");
    if (n_ - count > 1) r.chr('s');
    bool first = true;
    for (std::size_t i = 0; i < n_; ++i) {
      if (booted[i]) continue;
      r.str(first ? " " : ", ").u64(i + 1);
      first = false;
    }
    r.str(" within ").i64(cfg_.boot_timeout_ns / 1'000'000).str(" ms");
    raise_fault(r);
    send_nmt(co::NmtCommand::kStop);
    hal::LogLine<200> l;
    l.str("NMT stop sent to all drives");
    l.emit(p_.log, hal::LogLevel::kError);
    return false;
  }
  stats_.boot_ns = p_.clock.now_ns() - t0;
  send_nmt(co::NmtCommand::kStart);
  hal::LogLine<200> l;
  l.str("NMT start sent to all drives");
  info(l);
  return true;
}

// ---- frames ----------------------------------------------------------------------------------

void CyclicExecutive::on_heartbeat(std::uint8_t node, std::uint8_t state) {
  if (!cycling_) return;
  const protocol::HeartbeatEvent ev = heartbeats_.on_heartbeat(node, state, supervision_now());
  const auto operational = static_cast<std::uint8_t>(protocol::NmtHeartbeatByte::kOperational);
  hal::LogLine<200> r;
  switch (ev.type) {
    case protocol::HeartbeatEventType::kRebooted:
      r.str("drive ").u64(node).str(" rebooted (boot-up message during operation)");
      raise_fault(r);
      break;
    case protocol::HeartbeatEventType::kStateChanged:
      if (ev.previous_state == operational && state != operational) {
        r.str("drive ").u64(node).str(" left NMT operational (heartbeat: ");
        r.str(nmt_state_name(state)).chr(')');
        raise_fault(r);
      }
      break;
    default: break;
  }
}

void CyclicExecutive::handle(const hal::CanFrame& f, bool current) {
  ++stats_.rx_frames;
  const protocol::FrameClass c = protocol::classify(f);
  if (c.kind == FrameKind::kUnknown) {
    ++stats_.unknown_frames;
    return;
  }
  if (c.kind == FrameKind::kSync) {
    ++stats_.foreign_syncs;  // lockstep SYNCs are taken by the waits before they get here
    return;
  }
  if (c.node == 0 || c.node > n_) return;  // controller traffic or drives of another image
  Axis& a = axes_[c.node - 1];
  const std::size_t i = c.node - 1U;
  switch (c.kind) {
    case FrameKind::kFeedback: {
      protocol::DriveFeedback fb;
      if (!protocol::accepted(
              protocol::decode_feedback(f, a.node, a.fb_checker, fb, stats_.rejects))) {
        return;
      }
      if (!current) {
        ++stats_.late_frames;
        return;
      }
      a.statusword = fb.statusword;
      q_[i] = fb.position;
      a.got_fb = true;
      break;
    }
    case FrameKind::kFeedback2: {
      protocol::DriveFeedback2 fb2;
      if (!protocol::accepted(
              protocol::decode_feedback2(f, a.node, a.fb2_checker, fb2, stats_.rejects))) {
        return;
      }
      if (!current) {
        ++stats_.late_frames;
        return;
      }
      qd_[i] = fb2.velocity;
      effort_meas_[i] = fb2.effort;
      a.got_fb2 = true;
      break;
    }
    case FrameKind::kFeedbackFd: {
      protocol::DriveFeedbackFd fd;
      if (!protocol::accepted(
              protocol::decode_feedback_fd(f, a.node, a.fbfd_checker, fd, stats_.rejects))) {
        return;
      }
      if (!current) {
        ++stats_.late_frames;
        return;
      }
      a.statusword = fd.statusword;
      q_[i] = fd.position;
      qd_[i] = fd.velocity;
      effort_meas_[i] = fd.effort;
      a.got_fb = true;
      a.got_fb2 = true;
      break;
    }
    case FrameKind::kEmcy: {
      co::Emcy e;
      if (!protocol::accepted(co::decode_emcy(f, a.node, e, stats_.rejects))) return;
      ++stats_.emcy_received;
      hal::LogLine<200> l;
      l.str("EMCY from drive ").u64(a.node).str(": code 0x").hex(e.error_code, 4);
      l.str(" (").str(emcy_code_name(e.error_code)).str("), register 0x").hex(e.error_register, 2);
      l.str(", reason ").u64(e.reason).str(", detail ").u64(e.detail);
      if (e.error_code == 0) {
        info(l);  // error reset: the drive reports that its errors are gone
      } else {
        raise_fault(l);
      }
      break;
    }
    case FrameKind::kHeartbeat: {
      co::Heartbeat hb;
      if (!protocol::accepted(co::decode_heartbeat(f, a.node, hb, stats_.rejects))) return;
      on_heartbeat(a.node, static_cast<std::uint8_t>(hb.state));
      break;
    }
    default: break;  // NMT, commands: traffic of a controller, not for us
  }
}

void CyclicExecutive::start_cycle_feedback() {
  for (std::size_t i = 0; i < n_; ++i) {
    axes_[i].got_fb = false;
    axes_[i].got_fb2 = false;
  }
}

bool CyclicExecutive::all_fresh() const {
  for (std::size_t i = 0; i < n_; ++i) {
    if (!axes_[i].got_fb || !axes_[i].got_fb2) return false;
  }
  return true;
}

// ---- cycle start -----------------------------------------------------------------------------

bool CyclicExecutive::begin_cycle() {
  return cfg_.mode == Mode::kLockstep ? begin_cycle_lockstep() : begin_cycle_realtime();
}

bool CyclicExecutive::begin_cycle_realtime() {
  if (stats_.cycles == 0) next_boundary_ns_ = p_.clock.now_ns() + cfg_.period_ns;
  p_.clock.sleep_until_ns(next_boundary_ns_);
  const std::int64_t woke = p_.clock.now_ns();
  stats_.wakeup.add(woke - next_boundary_ns_);
  // Late answers to earlier SYNCs (and EMCY, heartbeats) queued since the last deadline.
  hal::CanFrame f;
  while (p_.bus.receive(f, 0) == hal::CanStatus::kOk) handle(f, false);
  start_cycle_feedback();
  hal::CanFrame sync;
  (void)co::encode_sync(co::Sync{sync_counter_.next()}, sync);
  send(sync);
  sync_sent_ns_ = p_.clock.now_ns();
  cycle_ = stats_.cycles;
  next_boundary_ns_ += cfg_.period_ns;
  if (sync_sent_ns_ >= next_boundary_ns_) {  // woke a whole period late: skip, don't burst
    const std::int64_t skip = (sync_sent_ns_ - next_boundary_ns_) / cfg_.period_ns + 1;
    next_boundary_ns_ += skip * cfg_.period_ns;
    stats_.skipped_periods += static_cast<std::uint64_t>(skip);
  }
  return true;
}

bool CyclicExecutive::begin_cycle_lockstep() {
  hal::CanFrame f;
  bool have = false;
  if (pending_sync_) {
    f = pending_sync_frame_;
    pending_sync_ = false;
    have = true;
  }
  const std::int64_t deadline = p_.clock.now_ns() + cfg_.sync_timeout_ns;
  while (!have) {
    if (p_.stop() && phase_ != Phase::kDisable) {
      stats_.stop_requested = true;
      enter_disable("stop requested");
    }
    const std::int64_t left = deadline - p_.clock.now_ns();
    if (left <= 0) {
      hal::LogLine<200> r;
      r.str("no SYNC from the plant within ").i64(cfg_.sync_timeout_ns / 1'000'000).str(" ms");
      r.str(" (after cycle ").u64(cycle_).chr(')');
      raise_fault(r);
      return false;
    }
    if (p_.bus.receive(f, left < kWaitSliceNs ? left : kWaitSliceNs) != hal::CanStatus::kOk) {
      continue;
    }
    if (protocol::classify(f).kind == FrameKind::kSync) {
      ++stats_.rx_frames;
      have = true;
    } else {
      handle(f, false);
    }
  }
  co::Sync s;
  if (!protocol::accepted(co::decode_sync(f, s, stats_.rejects))) {
    // A malformed SYNC is counted; the cycle still starts (the plant did start it).
    cycle_ = stats_.cycles == 0 ? 0 : cycle_ + 1;
  } else {
    const auto u = sync_unwrap_.update(s.counter);
    if (u.lost != 0U) stats_.sync_lost += u.lost;
    cycle_ = u.cycle;
  }
  start_cycle_feedback();
  sync_sent_ns_ = p_.clock.now_ns();
  return true;
}

void CyclicExecutive::collect_feedback(std::int64_t deadline_ns) {
  hal::CanFrame f;
  while (!all_fresh()) {
    const std::int64_t left = deadline_ns - p_.clock.now_ns();
    if (left <= 0) return;
    if (p_.bus.receive(f, left) != hal::CanStatus::kOk) continue;
    if (cfg_.mode == Mode::kLockstep && protocol::classify(f).kind == FrameKind::kSync) {
      ++stats_.rx_frames;
      pending_sync_frame_ = f;  // the plant went on: this cycle's feedback is missing
      pending_sync_ = true;
      return;
    }
    handle(f, true);
  }
}

// ---- the cycle's work ------------------------------------------------------------------------

void CyclicExecutive::safe_outputs() {
  for (std::size_t i = 0; i < n_; ++i) {
    axes_[i].effort_cmd = 0.0;
    axes_[i].controlword = protocol::kCwCmdDisableVoltage;
  }
}

void CyclicExecutive::step() {
  bool any_missed = false;
  for (std::size_t i = 0; i < n_; ++i) {
    Axis& a = axes_[i];
    fresh_[i] = a.got_fb && a.got_fb2;
    if (fresh_[i]) {
      a.missed = 0;
      a.controlword = a.master.update(a.statusword);
    } else {
      ++a.missed;
      any_missed = true;
    }
  }
  if (any_missed) ++stats_.missed_feedback_cycles;

  // Faults, in a fixed order so that the reason does not depend on timing.
  for (std::size_t i = 0; i < n_ && !fault_; ++i) {
    Axis& a = axes_[i];
    if (a.missed >= cfg_.feedback_timeout_cycles) {
      hal::LogLine<200> r;
      r.str("no valid feedback from drive ").u64(a.node).str(" for ").u64(a.missed);
      r.str(" cycles");
      raise_fault(r);
    }
  }
  if (!fault_ && cfg_.heartbeat_timeout_ns > 0) {
    protocol::HeartbeatEvent ev[protocol::kMaxNodes];
    const std::size_t k = heartbeats_.poll(supervision_now(), ev);
    for (std::size_t j = 0; j < k; ++j) {
      ++stats_.heartbeat_timeouts;
      hal::LogLine<200> r;
      r.str("heartbeat of drive ").u64(ev[j].node_id).str(" lost (none for ");
      r.i64(cfg_.heartbeat_timeout_ns / 1'000'000).str(" ms)");
      raise_fault(r);
    }
  }
  for (std::size_t i = 0; i < n_ && !fault_; ++i) {
    Axis& a = axes_[i];
    const Cia402Result res = a.master.result();
    if (res != Cia402Result::kTimedOut && res != Cia402Result::kFault &&
        res != Cia402Result::kLost) {
      continue;
    }
    hal::LogLine<200> r;
    r.str("drive ").u64(a.node).str(": ");
    const auto st = a.master.drive_state();
    const char* state = st ? protocol::to_string(*st) : "no valid statusword";
    if (res == Cia402Result::kTimedOut) {
      r.str(a.master.target() == Cia402Target::kOperationEnabled ? "enable" : "disable");
      r.str(" timed out after ").u64(a.master.cycles()).str(" cycles (state: ").str(state);
      r.chr(')');
    } else if (res == Cia402Result::kFault) {
      r.str("still in fault after ").u64(a.master.reset_attempts()).str(" fault resets");
    } else {
      r.str("left ").str(a.master.target() == Cia402Target::kOperationEnabled
                             ? "operation enabled"
                             : "switch on disabled");
      r.str(" (state: ").str(state).chr(')');
    }
    raise_fault(r);
  }

  // Law inputs: the latest accepted values.
  ControlInput in;
  in.cycle = cycle_;
  in.period_s = static_cast<double>(cfg_.period_ns) * 1e-9;
  in.q = std::span<const double>(q_, n_);
  in.qd = std::span<const double>(qd_, n_);
  in.effort = std::span<const double>(effort_meas_, n_);
  in.fresh = std::span<const bool>(fresh_, n_);
  for (std::size_t i = 0; i < telemetry_n_; ++i) telemetry_[i] = 0.0;
  for (std::size_t i = 0; i < n_; ++i) tau_[i] = 0.0;

  if (!fault_ && phase_ == Phase::kEnable) {
    bool all = true;
    for (std::size_t i = 0; i < n_; ++i) {
      all = all && axes_[i].master.result() == Cia402Result::kReached;
    }
    if (all) {
      stats_.enable_cycles = stats_.cycles - phase_start_ + 1;
      hal::LogLine<200> l;
      l.str("all drives Operation enabled after ").u64(stats_.enable_cycles).str(" cycles");
      info(l);
      if (cfg_.run_cycles == 0) {
        enter_disable("no run cycles");
      } else {
        phase_ = Phase::kRun;
        phase_start_ = stats_.cycles;
      }
    }
  }

  if (!fault_ && phase_ == Phase::kRun) {
    in.run_cycle = run_index_;
    in.t_s = static_cast<double>(run_index_) * in.period_s;
    if (!law_started_) {
      law_.start(in);
      law_started_ = true;
    }
    ControlOutput out{std::span<double>(tau_, n_), std::span<double>(telemetry_, telemetry_n_)};
    law_.update(in, out);
    for (std::size_t i = 0; i < n_ && !fault_; ++i) {
      if (!std::isfinite(tau_[i])) {
        hal::LogLine<200> r;
        r.str("control law gave a non-finite effort for drive ").u64(axes_[i].node);
        raise_fault(r);
      }
    }
    if (!fault_) {
      for (std::size_t i = 0; i < n_; ++i) axes_[i].effort_cmd = tau_[i];
      ++run_index_;
      ++stats_.run_cycles;
    }
  } else {
    in.run_cycle = run_index_;
    in.t_s = static_cast<double>(run_index_) * in.period_s;
    law_.idle(in, std::span<double>(telemetry_, telemetry_n_));
    for (std::size_t i = 0; i < n_; ++i) axes_[i].effort_cmd = 0.0;
  }

  if (!fault_ && phase_ == Phase::kDisable) {
    bool all = true;
    for (std::size_t i = 0; i < n_; ++i) {
      all = all && axes_[i].master.result() == Cia402Result::kReached;
    }
    if (all) {
      stats_.disable_cycles = stats_.cycles - phase_start_ + 1;
      hal::LogLine<200> l;
      l.str("all drives Switch on disabled after ").u64(stats_.disable_cycles).str(" cycles");
      info(l);
      done_ = true;
    }
  }

  if (fault_) {
    safe_outputs();
    for (std::size_t i = 0; i < n_; ++i) tau_[i] = 0.0;
  }
}

void CyclicExecutive::send_commands() {
  if (cfg_.packed_commands) {
    protocol::PackedCommand pc;
    pc.count = static_cast<std::uint8_t>(n_);
    for (std::size_t i = 0; i < n_; ++i) pc.axes[i] = {axes_[i].controlword, axes_[i].effort_cmd};
    hal::CanFrame f;
    const auto rep = protocol::encode_packed_command(pc, packed_protector_, f);
    if (rep.saturated != 0U) ++stats_.commands_saturated;
    if (rep.ok()) send(f);
    return;
  }
  for (std::size_t i = 0; i < n_; ++i) {
    Axis& a = axes_[i];
    hal::CanFrame f;
    const auto rep =
        protocol::encode_command({a.controlword, a.effort_cmd}, a.node, a.cmd_protector, f);
    if (rep.saturated != 0U) ++stats_.commands_saturated;
    if (rep.ok()) send(f);
  }
}

void CyclicExecutive::record_row(std::int64_t compute_ns) {
  std::size_t c = 0;
  row_[c++] = static_cast<double>(cycle_);
  row_[c++] = static_cast<double>(cycle_) * static_cast<double>(cfg_.period_ns) * 1e-9;
  row_[c++] = static_cast<double>(static_cast<int>(phase_));
  for (std::size_t i = 0; i < n_; ++i) row_[c++] = q_[i];
  for (std::size_t i = 0; i < n_; ++i) row_[c++] = qd_[i];
  for (std::size_t i = 0; i < telemetry_n_; ++i) row_[c++] = telemetry_[i];
  for (std::size_t i = 0; i < n_; ++i) row_[c++] = axes_[i].effort_cmd;
  for (std::size_t i = 0; i < n_; ++i) row_[c++] = static_cast<double>(axes_[i].statusword);
  row_[c++] = static_cast<double>(compute_ns);
  const std::span<const double> row(row_, c);
  flight_.push(row);
  if (!recording_ && all_fresh()) recording_ = true;  // from the first cycle with feedback
  if (recording_ && p_.record != nullptr && record_table_ >= 0) p_.record->row(record_table_, row);
}

// ---- safe stop and the end -------------------------------------------------------------------

void CyclicExecutive::finish_safe_stop(bool in_cycle) {
  if (!in_cycle) {
    safe_outputs();
    send_commands();
  }
  if (cfg_.mode == Mode::kRealtime && stats_.cycles > 0) {
    // The drives latch commands at SYNC: one more SYNC at the next boundary applies the
    // disable voltage before NMT stop ends their cyclic traffic.
    p_.clock.sleep_until_ns(next_boundary_ns_);
    hal::CanFrame sync;
    (void)co::encode_sync(co::Sync{sync_counter_.next()}, sync);
    send(sync);
  }
  send_nmt(co::NmtCommand::kStop);
  hal::LogLine<200> l;
  l.str("safe state: every drive sent zero effort and disable voltage, NMT stop sent");
  l.emit(p_.log, hal::LogLevel::kError);
  dump_flight_recorder();
}

void CyclicExecutive::dump_flight_recorder() {
  const std::size_t rows = flight_.size();
  if (rows == 0) return;
  const std::span<const double> first = flight_.row(0);
  const std::span<const double> last = flight_.row(rows - 1);
  hal::LogLine<200> l;
  l.str("flight recorder: last ").u64(rows).str(" cycles (cycle ");
  l.i64(static_cast<std::int64_t>(first[0])).str(" to ").i64(static_cast<std::int64_t>(last[0]));
  if (p_.record != nullptr) {
    const int t = p_.record->begin_table("flight_recorder", columns());
    if (t >= 0) {
      for (std::size_t i = 0; i < rows; ++i) p_.record->row(t, flight_.row(i));
      p_.record->flush();
      l.str(") written to the record table flight_recorder");
      l.emit(p_.log, hal::LogLevel::kError);
      return;
    }
  }
  l.str("), one line per cycle:");
  l.emit(p_.log, hal::LogLevel::kError);
  hal::LogLine<1024> h;
  h.str("flight recorder columns:");
  for (std::size_t c = 0; c < column_count_; ++c) h.chr(' ').str(columns_[c]);
  h.emit(p_.log, hal::LogLevel::kError);
  for (std::size_t i = 0; i < rows; ++i) {
    const std::span<const double> r = flight_.row(i);
    hal::LogLine<1024> line;
    line.str("flight recorder:");
    for (const double v : r) {
      line.chr(' ');
      if (v == std::floor(v) && std::fabs(v) < 1e15) {
        line.i64(static_cast<std::int64_t>(v));
      } else {
        line.fixed(v, 6);
      }
    }
    line.emit(p_.log, hal::LogLevel::kError);
  }
}

void CyclicExecutive::log_summary() {
  hal::LogLine<200> l;
  l.str("summary: ").str(status()).str("; cycles ").u64(stats_.cycles).str(", run ");
  l.u64(stats_.run_cycles).str(", missed feedback ").u64(stats_.missed_feedback_cycles);
  l.str(", rejected ").u64(stats_.rejects.total()).str(", EMCY ").u64(stats_.emcy_received);
  info(l);
  hal::LogLine<200> t;
  t.str(cfg_.mode == Mode::kLockstep ? "compute (thread CPU time): p50 " : "compute: p50 ");
  t.fixed(us(stats_.compute.percentile(0.5)), 2).str(" us, p99 ");
  t.fixed(us(stats_.compute.percentile(0.99)), 2).str(" us, max ");
  t.fixed(us(stats_.compute.max()), 2).str(" us (budget ").fixed(us(cfg_.budget_ns), 0);
  t.str(" us, overruns ").u64(stats_.overruns).chr(')');
  if (cfg_.mode == Mode::kRealtime) {
    t.str("; wake-up jitter p99 ").fixed(us(stats_.wakeup.percentile(0.99)), 1).str(" us, max ");
    t.fixed(us(stats_.wakeup.max()), 1).str(" us");
  }
  info(t);
}

int CyclicExecutive::run() {
  {
    hal::LogLine<200> l;
    l.str("runtime: ").u64(n_).str(" drives on ").str(p_.bus.name()).str(", ");
    l.str(to_string(cfg_.mode)).str(", period ").i64(cfg_.period_ns / 1000).str(" us, ");
    l.u64(cfg_.run_cycles).str(" run cycles, budget ").i64(cfg_.budget_ns / 1000).str(" us");
    info(l);
  }
  if (p_.record != nullptr) record_table_ = p_.record->begin_table("cycles", columns());
  if (validate() && boot()) {
    for (std::size_t i = 0; i < n_; ++i) {
      heartbeats_.add_node(axes_[i].node, cfg_.heartbeat_timeout_ns);
    }
    cycling_ = true;
    request_all(Cia402Target::kOperationEnabled);
    phase_ = Phase::kEnable;
    phase_start_ = 0;
    for (;;) {
      if (p_.stop() && phase_ != Phase::kDisable) {
        stats_.stop_requested = true;
        enter_disable("stop requested");
      }
      if (!begin_cycle()) {
        finish_safe_stop(false);
        break;
      }
      const std::int64_t deadline =
          cfg_.mode == Mode::kLockstep
              ? p_.clock.now_ns() + cfg_.sync_timeout_ns
              : sync_sent_ns_ +
                    (cfg_.feedback_window_ns > 0 ? cfg_.feedback_window_ns : cfg_.period_ns / 2);
      collect_feedback(deadline);
      const std::int64_t t0 = p_.clock.now_ns();
      const std::int64_t c0 = p_.clock.cpu_time_ns();
      step();
      // The cycle that sees every drive disabled ends the run with NMT stop in place of its
      // commands: the plant then has no command to wait for, and in lockstep nothing races
      // between a last command (which would start another plant cycle) and the NMT stop.
      if (done_) {
        send_nmt(co::NmtCommand::kStop);
      } else {
        send_commands();
      }
      const std::int64_t wall = p_.clock.now_ns() - t0;
      const std::int64_t cpu = p_.clock.cpu_time_ns() - c0;
      const bool on_cpu = cfg_.mode == Mode::kLockstep;
      const std::int64_t compute = on_cpu ? cpu : wall;
      ++stats_.cycles;
      stats_.compute.add(compute);
      stats_.compute_alt.add(on_cpu ? wall : cpu);
      if (compute > cfg_.budget_ns) ++stats_.overruns;
      record_row(compute);
      if (fault_) {
        finish_safe_stop(true);
        break;
      }
      if (phase_ == Phase::kRun && run_index_ >= cfg_.run_cycles) {
        enter_disable("run complete");
      }
      if (done_) {
        hal::LogLine<200> l;
        l.str("NMT stop sent to all drives");
        info(l);
        break;
      }
    }
    cycling_ = false;
  }
  if (p_.record != nullptr) p_.record->flush();
  log_summary();
  if (p_.stats != nullptr) write_stats(*p_.stats);
  return fault_ ? 1 : 0;
}

// ---- stats -----------------------------------------------------------------------------------

void CyclicExecutive::write_stats(hal::StatsSink& s) const {
  const auto u = [](std::uint64_t v) { return static_cast<std::int64_t>(v); };
  s.text("status", status());
  s.text("mode", to_string(cfg_.mode));
  s.number("period_s", static_cast<double>(cfg_.period_ns) * 1e-9);
  s.integer("axes", u(n_));
  s.integer("cycles", u(stats_.cycles));
  s.integer("run_cycles", u(stats_.run_cycles));
  s.integer("run_cycles_requested", u(cfg_.run_cycles));
  s.number("budget_us", us(cfg_.budget_ns));
  const auto group = [&](const char* name, const LatencyHistogram& h) {
    s.begin_group(name);
    s.number("p50", us(h.percentile(0.5)));
    s.number("p99", us(h.percentile(0.99)));
    s.number("p999", us(h.percentile(0.999)));
    s.number("max", us(h.max()));
    s.number("mean", h.count() == 0 ? 0.0 : us(h.sum()) / static_cast<double>(h.count()));
    s.end_group();
  };
  const bool on_cpu = cfg_.mode == Mode::kLockstep;
  group("cycle_compute_us", stats_.compute);
  s.text("cycle_compute_basis", on_cpu ? "thread CPU time" : "wall clock");
  group("cycle_compute_wall_us", on_cpu ? stats_.compute_alt : stats_.compute);
  group("cycle_compute_cpu_us", on_cpu ? stats_.compute : stats_.compute_alt);
  s.text("percentile_resolution",
         "log-linear histogram: exact below 64 ns, else bins of 1/32 of the value (3.1 %); "
         "percentiles are bin upper edges, max is exact");
  s.integer("overruns", u(stats_.overruns));
  if (cfg_.mode == Mode::kRealtime) {
    s.begin_group("wakeup_jitter_us");
    s.number("p50", us(stats_.wakeup.percentile(0.5)));
    s.number("p99", us(stats_.wakeup.percentile(0.99)));
    s.number("max", us(stats_.wakeup.max()));
    s.end_group();
  } else {
    s.null("wakeup_jitter_us");
  }
  s.integer("skipped_periods", u(stats_.skipped_periods));
  s.integer("rejected_frames", u(stats_.rejects.total()));
  s.begin_group("rejected_by_reason");
  s.integer("wrong_id", stats_.rejects.wrong_id);
  s.integer("wrong_kind", stats_.rejects.wrong_kind);
  s.integer("bad_length", stats_.rejects.bad_length);
  s.integer("bad_crc", stats_.rejects.bad_crc);
  s.integer("repeated", stats_.rejects.repeated);
  s.integer("wrong_sequence", stats_.rejects.wrong_sequence);
  s.integer("malformed", stats_.rejects.malformed);
  s.integer("checker_mismatch", stats_.rejects.checker_mismatch);
  s.end_group();
  s.integer("missed_feedback_cycles", u(stats_.missed_feedback_cycles));
  s.integer("late_frames", u(stats_.late_frames));
  s.integer("emcy_received", u(stats_.emcy_received));
  s.integer("heartbeat_timeouts", u(stats_.heartbeat_timeouts));
  s.integer("sync_lost", u(stats_.sync_lost));
  s.integer("enable_cycles", u(stats_.enable_cycles));
  s.integer("disable_cycles", u(stats_.disable_cycles));
  s.boolean("stop_requested", stats_.stop_requested);
  s.integer("tx_frames", u(stats_.tx_frames));
  s.integer("tx_failed", u(stats_.tx_failed));
  s.integer("rx_frames", u(stats_.rx_frames));
  s.integer("unknown_frames", u(stats_.unknown_frames));
  s.integer("commands_saturated", u(stats_.commands_saturated));
  s.integer("flight_recorder_cycles", u(flight_.capacity()));
}

}  // namespace runtime

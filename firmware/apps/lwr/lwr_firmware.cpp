// Firmware image `lwr-firmware`: seed 004's KUKA LWR4+ on seven CiA 402 torque drives (nodes
// 1..7) and a force/torque sensor node (include/lwr/ft_frame.hpp). The cyclic executive
// (runtime::CyclicExecutive) boots and enables the drives and runs LwrLaw: the passive
// virtual-constraint controller of seed 004 (gac: control::VirtualConstraintController,
// eq. (6)-(17) and Remark 3) or a baseline (dc: dissipative virtual fixture; gc: gravity
// compensation only), all with gravity compensation from the firmware's own LWR4+ model
// (firmware/models/lwr4), on the cutting task (arc (27)-(28)) or the folding task (phase 1
// plane + great circle, phase 2 arc about the contact line, switched as LawConfig says).
//
// Parameter prefixes: runtime.* (the executive; runtime.mode and runtime.run_cycles are set by
// the HIL runner), controller.* (law, gains, bounds, search), task.* (task and phase switch).
//
// Record: the executive's columns with the telemetry of LwrLaw::telemetry_names():
//   psi (psi* of eq. (6) at the nearest pose), storage_J (1/2 k eps^2, the potential part of
//   (22); 0 for the baselines), pos_err_m, ang_err_rad (|e_p*| and the angle of Q_e*),
//   nearest_iter (LM iterations, 0 for the closed form), flags (control::PhriFlag | LwrFlag),
//   task_phase (1, or 2 for the folding rotation), sigma1 (first parameter of sigma*),
//   xd_x..xd_z (position of x_d(sigma*)), fh_x..mh_z (the human's wrench as received from the
//   F/T sensor, base frame, N and N m about the tool centre point), g1..g7 (the gravity torque
//   of the firmware's model, part of each tau command).
// The wall-clock durations (not reproducible, so not in the record, which is hashed) go to the
// second table "timing" (firmware.timing.csv on Linux): cycle, nearest_ns (the nearest-pose
// search), step_ns (the whole law step), and to the stats group "phri".
#include "lwr_firmware.hpp"

#include "runtime/image_params.hpp"

#include <algorithm>
#include <cmath>

namespace lwr {

namespace {

namespace tp = trajectory::phri;
constexpr double kPi = 3.14159265358979323846;

constexpr runtime::RuntimeParamDefaults kRuntime{
    .run_cycles = 8000,
    .packed_commands = 1,
    .flight_recorder_cycles = static_cast<double>(kFlightRecorderCycles)};

constexpr hal::ParamSpec kOwnParams[] = {
    {"controller.law", "1", 0, 0, 2, true,
     "0 gac (seed 004's passive virtual-constraint law), 1 dc (dissipative fixture), 2 gc "
     "(gravity compensation only)"},
    {"controller.r_m", "m", 0.01, 1e-4, 1.0, false, "translational bound r_m of (6)"},
    {"controller.theta_m_deg", "deg", 5.0, 0.01, 180.0, false, "orientation bound theta_m of (6)"},
    {"controller.k", "1", 0.5, 0.0, 1000.0, false, "gain k of (17)"},
    {"controller.d", "N*s/m", 1.1, 0.0, 1000.0, false,
     "task damping D of (17), every diagonal entry (N s/m and N m s/rad)"},
    {"controller.d_q", "N*m*s/rad", 0.0, 0.0, 100.0, false,
     "joint damping D_q of Remark 3 (every joint; also gc's and dc's)"},
    {"controller.alpha", "1", 0.05, 1e-4, 10.0, false, "nearest-pose window alpha"},
    {"controller.max_iterations", "count", 20, 1, 1000, true, "LM iteration cap per cycle"},
    {"controller.psi_guard", "1", 0.999, 0.5, 0.999999, false,
     "psi* at or beyond this: T and J_T evaluated here (bounded response)"},
    {"controller.max_force", "N", 1000.0, 1.0, 1e5, false, "limit of the restoring force norm"},
    {"controller.max_torque", "N*m", 100.0, 0.1, 1e4, false, "limit of the restoring torque norm"},
    {"controller.wall_damping_gain", "1", 0.0, 0.0, 10.0, false,
     "sampled-wall damping (0: the seed's law; control/virtual_constraint.hpp)"},
    {"task.kind", "1", 0, 0, 1, true, "0 cutting (arc (27)-(28)), 1 folding (two phases)"},
    {"task.phase_switch", "1", 0, 0, 2, true,
     "folding phase 2: 0 at task.switch_s, 1 when the tool rests at the end of phase 1, 2 never"},
    {"task.switch_s", "s", 4.5, 0.0, 3600.0, false, "folding: RUN time of the scheduled switch"},
    {"task.switch_speed", "m/s", 0.005, 0.0, 10.0, false,
     "folding, switch at rest: speed (low-passed, 0.1 s) below which the tool rests"},
    {"task.switch_hold_s", "s", 0.3, 0.0, 60.0, false, "folding, switch at rest: rest duration"},
    {"task.switch_min_s", "s", 1.0, 0.0, 3600.0, false,
     "folding, switch at rest: not before this RUN time"},
};

constexpr auto kParams = runtime::join_params(runtime::runtime_param_specs(kRuntime), kOwnParams);

constexpr const char* kTelemetry[] = {
    "psi",        "storage_J", "pos_err_m", "ang_err_rad", "nearest_iter", "flags",
    "task_phase", "sigma1",    "xd_x",      "xd_y",        "xd_z",         "fh_x",
    "fh_y",       "fh_z",      "mh_x",      "mh_y",        "mh_z",         "g1",
    "g2",         "g3",        "g4",        "g5",          "g6",           "g7"};
static_assert(sizeof(kTelemetry) / sizeof(kTelemetry[0]) <= runtime::kMaxTelemetry);

constexpr const char* kTimingColumns[] = {"cycle", "nearest_ns", "step_ns"};
constexpr double kRestFilterS = 0.1;  ///< low-pass of the tool speed for the rest detection

double flight_storage[kFlightRecorderCycles * kRecordColumns];

models::lwr4::JointVector to_joints(std::span<const double> v) {
  models::lwr4::JointVector q;
  for (int i = 0; i < models::lwr4::kDof; ++i) q(i) = v[static_cast<std::size_t>(i)];
  return q;
}

}  // namespace

std::span<const hal::ParamSpec> param_specs() { return kParams; }

runtime::ExecutiveConfig executive_config(const hal::Platform& p) {
  return runtime::executive_config_from_params(p, kAxes);
}

hal::CanStatus FtTapBus::receive(hal::CanFrame& out, std::int64_t timeout_ns) {
  std::int64_t t = timeout_ns;
  for (;;) {
    const hal::CanStatus st = inner_.receive(out, t);
    if (st != hal::CanStatus::kOk) {
      // After a consumed F/T frame the wait ended early: the caller's loop waits again.
      return (st == hal::CanStatus::kWouldBlock && timeout_ns != 0) ? hal::CanStatus::kTimeout : st;
    }
    if (out.id != kFtWrenchId || out.extended()) return st;
    FtWrench w;
    if (decode_ft_wrench(out, checker_, w) == FtDecode::kOk) {
      wrench_ = w;
      ++accepted_;
    } else {
      ++rejected_;
    }
    t = 0;  // hand on whatever is queued behind it, do not wait again here
  }
}

models::lwr4::Model lwr_model(TaskKind task) {
  models::lwr4::Model m = models::lwr4::make_lwr4_model();
  if (task == TaskKind::kCutting) {
    m.tool.p = math::Vec3(0.0, 0.0, tp::kCuttingToolLength);
  } else {
    m.tool.p =
        math::Vec3(tp::kFoldingToolOffset[0], tp::kFoldingToolOffset[1], tp::kFoldingToolOffset[2]);
  }
  m.tool.q = math::quat_identity();
  // The drives' reflected rotor inertias as this firmware estimates them (used only where the
  // law needs the arm's inertia: the sampled-wall damping's step limit).
  m.rotor_inertia << 0.3, 0.3, 0.2, 0.2, 0.1, 0.1, 0.06;
  return m;
}

LawConfig law_config(const hal::Platform& p) {
  LawConfig c;
  c.law = static_cast<LawKind>(static_cast<int>(p.param("controller.law")));
  c.task = p.param("task.kind") != 0.0 ? TaskKind::kFolding : TaskKind::kCutting;
  c.phase_switch = static_cast<PhaseSwitch>(static_cast<int>(p.param("task.phase_switch")));
  c.switch_s = p.param("task.switch_s");
  c.switch_speed = p.param("task.switch_speed");
  c.switch_hold_s = p.param("task.switch_hold_s");
  c.switch_min_s = p.param("task.switch_min_s");
  const double r_m = p.param("controller.r_m");
  const double theta_m = p.param("controller.theta_m_deg") * kPi / 180.0;
  const double alpha = p.param("controller.alpha");
  const double d_q = p.param("controller.d_q");
  tp::NearestPoseSettings nearest{};
  nearest.max_iterations = static_cast<int>(p.param("controller.max_iterations"));
  const double period_s = p.param("runtime.period_us") * 1e-6;

  c.gac.r_m = r_m;
  c.gac.theta_m = theta_m;
  c.gac.k = p.param("controller.k");
  c.gac.d = math::Vec6::Constant(p.param("controller.d"));
  c.gac.d_q = control::JointVector::Constant(d_q);
  c.gac.alpha = alpha;
  c.gac.nearest = nearest;
  c.gac.psi_guard = p.param("controller.psi_guard");
  c.gac.max_force = p.param("controller.max_force");
  c.gac.max_torque = p.param("controller.max_torque");
  c.gac.wall_damping_gain = p.param("controller.wall_damping_gain");
  c.gac.period_s = period_s;

  c.dc.r_m = r_m;
  c.dc.theta_m = theta_m;
  c.dc.alpha = alpha;
  c.dc.nearest = nearest;
  c.dc.d_q = control::JointVector::Constant(d_q);

  c.gc.r_m = r_m;
  c.gc.theta_m = theta_m;
  c.gc.alpha = alpha;
  c.gc.nearest = nearest;
  c.gc.d_q = control::JointVector::Constant(d_q);
  return c;
}

LwrLaw::LwrLaw(const LawConfig& config, FtTapBus& ft, hal::Clock& clock, hal::RecordSink* record)
    : cfg_(config),
      ft_(ft),
      hal_clock_(clock),
      clock_(clock),
      record_(record),
      model_(lwr_model(config.task)),
      gac_(model_, config.gac),
      dc_(model_, config.dc),
      gc_(model_, config.gc) {
  gac_.set_clock(&clock_);
  dc_.set_clock(&clock_);
  gc_.set_clock(&clock_);
}

std::span<const char* const> LwrLaw::telemetry_names() const { return kTelemetry; }

const control::PhriCounters& LwrLaw::counters() const {
  switch (cfg_.law) {
    case LawKind::kDc: return dc_.counters();
    case LawKind::kGc: return gc_.counters();
    case LawKind::kGac: break;
  }
  return gac_.counters();
}

void LwrLaw::set_task(const tp::Task* task) {
  // x_d(sigma_0) = x_0 with sigma_0 = 0 for the cutting arc, folding phase 1 and phase 2.
  const tp::TaskParams sigma0 = tp::TaskParams::Zero();
  gac_.set_task(task, sigma0);
  dc_.set_task(task, sigma0);
  gc_.set_task(task, sigma0);
}

const control::PhriCommand& LwrLaw::command() const {
  switch (cfg_.law) {
    case LawKind::kDc: return dc_.command();
    case LawKind::kGc: return gc_.command();
    case LawKind::kGac: break;
  }
  return gac_.command();
}

const control::PhriCommand& LwrLaw::step(const models::lwr4::JointVector& q,
                                         const models::lwr4::JointVector& qd) {
  switch (cfg_.law) {
    case LawKind::kDc: return dc_.step(q, qd);
    case LawKind::kGc: return gc_.step(q, qd);
    case LawKind::kGac: break;
  }
  return gac_.step(q, qd);
}

void LwrLaw::fill_telemetry(const control::PhriCommand& c, std::span<double> t,
                            std::uint32_t extra) {
  const FtWrench& w = ft_.wrench();
  t[0] = c.psi;
  t[1] = c.storage;
  t[2] = c.pos_error_m;
  t[3] = c.ang_error_rad;
  t[4] = c.nearest_iterations;
  t[5] = static_cast<double>(static_cast<std::uint32_t>(c.flags) | extra);
  t[6] = cfg_.task == TaskKind::kFolding ? folding_.phase() : 1;
  t[7] = c.sigma(0);
  for (int i = 0; i < 3; ++i) {
    t[8 + static_cast<std::size_t>(i)] = c.x_desired.p(i);
    t[11 + static_cast<std::size_t>(i)] = w.force[i];
    t[14 + static_cast<std::size_t>(i)] = w.torque[i];
  }
  for (int i = 0; i < models::lwr4::kDof; ++i) {
    t[17 + static_cast<std::size_t>(i)] = c.tau_gravity(i);
  }
}

void LwrLaw::idle(const runtime::ControlInput& in, std::span<double> telemetry) {
  (void)in;
  std::fill(telemetry.begin(), telemetry.end(), 0.0);
  const FtWrench& w = ft_.wrench();
  for (std::size_t i = 0; i < 3; ++i) {
    telemetry[11 + i] = w.force[i];
    telemetry[14 + i] = w.torque[i];
  }
  telemetry[6] = cfg_.task == TaskKind::kFolding ? folding_.phase() : 1;
}

void LwrLaw::start(const runtime::ControlInput& in) {
  (void)in;
  if (cfg_.task == TaskKind::kCutting) {
    set_task(&cutting_);
  } else {
    (void)folding_.switch_to_contact();
    set_task(&folding_.active());
  }
  if (record_ != nullptr) timing_table_ = record_->begin_table("timing", kTimingColumns);
}

void LwrLaw::maybe_switch(const runtime::ControlInput& in, const models::lwr4::JointVector& q) {
  switch_now_ = false;
  if (cfg_.task != TaskKind::kFolding || folding_.phase() != 1) return;
  bool go = false;
  switch (cfg_.phase_switch) {
    case PhaseSwitch::kAtTime: go = in.t_s >= cfg_.switch_s; break;
    case PhaseSwitch::kAtRest: {
      // The speed of the previous step's tool velocity (the measured state of the last cycle).
      // The measured speed is a difference quotient of encoder counts (a few mm/s of
      // quantisation noise at the tool): low-passed with a 0.1 s time constant first.
      const double speed = command().v.head<3>().norm();
      const double a = std::min(1.0, in.period_s / kRestFilterS);
      rest_speed_ += a * (speed - rest_speed_);
      if (in.t_s >= cfg_.switch_min_s && rest_speed_ < cfg_.switch_speed) {
        if (slow_since_s_ < 0.0) slow_since_s_ = in.t_s;
        go = in.t_s - slow_since_s_ >= cfg_.switch_hold_s;
      } else {
        slow_since_s_ = -1.0;
      }
      break;
    }
    case PhaseSwitch::kNever: break;
  }
  if (!go) return;
  // Phase 2 starts from the measured tool pose: x_d(0) = x at the switch (psi* = 0).
  models::lwr4::forward_kinematics(model_, data_, q);
  (void)folding_.switch_to_rotation(models::lwr4::tool_pose(data_));
  set_task(&folding_.active());
  switch_t_s_ = in.t_s;
  switch_now_ = true;
}

void LwrLaw::update(const runtime::ControlInput& in, runtime::ControlOutput& out) {
  const models::lwr4::JointVector q = to_joints(in.q);
  const models::lwr4::JointVector qd = to_joints(in.qd);
  maybe_switch(in, q);
  const std::int64_t t0 = hal_clock_.now_ns();
  const control::PhriCommand& c = step(q, qd);
  const std::int64_t step_ns = hal_clock_.now_ns() - t0;
  for (std::size_t i = 0; i < kAxes; ++i) out.effort[i] = c.tau(static_cast<int>(i));
  std::uint32_t extra = 0;
  if (ft_.accepted() == ft_seen_) {
    extra |= kLwrWrenchStale;
    ++stale_wrench_cycles_;
  }
  ft_seen_ = ft_.accepted();
  if ((ft_.wrench().flags & kFtSaturated) != 0U) extra |= kLwrFtSaturated;
  if (switch_now_) extra |= kLwrPhaseSwitch;
  fill_telemetry(c, out.telemetry, extra);
  nearest_hist_.add(c.nearest_ns);
  step_hist_.add(step_ns);
  if (record_ != nullptr && timing_table_ >= 0) {
    const double row[3] = {static_cast<double>(in.cycle), static_cast<double>(c.nearest_ns),
                           static_cast<double>(step_ns)};
    record_->row(timing_table_, row);
  }
}

void LwrLaw::write_stats(hal::StatsSink& s) const {
  const control::PhriCounters& c = counters();
  s.begin_group("phri");
  s.text("law", cfg_.law == LawKind::kGac ? "gac" : (cfg_.law == LawKind::kDc ? "dc" : "gc"));
  s.text("task", cfg_.task == TaskKind::kCutting ? "cutting" : "folding");
  s.integer("steps", c.steps);
  s.number("psi_max", c.psi_max);
  s.integer("psi_guard_cycles", c.psi_guard);
  s.integer("wrench_saturated_cycles", c.wrench_saturated);
  s.integer("invalid_input_cycles", c.invalid_input);
  s.integer("nearest_not_converged", c.nearest_not_converged);
  s.integer("nearest_iterations_max", c.nearest_iterations_max);
  auto hist = [&s](const char* key, const runtime::LatencyHistogram& h) {
    s.begin_group(key);
    s.number("p50", static_cast<double>(h.percentile(0.5)) * 1e-3);
    s.number("p99", static_cast<double>(h.percentile(0.99)) * 1e-3);
    s.number("max", static_cast<double>(h.max()) * 1e-3);
    s.end_group();
  };
  hist("nearest_pose_us", nearest_hist_);
  hist("step_us", step_hist_);
  s.integer("ft_frames", static_cast<std::int64_t>(ft_.accepted()));
  s.integer("ft_rejected", static_cast<std::int64_t>(ft_.rejected()));
  s.integer("stale_wrench_cycles", static_cast<std::int64_t>(stale_wrench_cycles_));
  s.integer("folding_phase", cfg_.task == TaskKind::kFolding ? folding_.phase() : 0);
  if (switch_t_s_ >= 0.0) {
    s.number("phase_switch_s", switch_t_s_);
  } else {
    s.null("phase_switch_s");
  }
  s.end_group();
}

LwrImage::LwrImage(hal::Platform& platform, std::span<double> flight_storage)
    : outer_(platform),
      tap_(platform.bus),
      platform_{tap_,
                platform.clock,
                platform.log,
                platform.param_specs,
                platform.param_values,
                platform.stop_requested,
                platform.record,
                platform.stats},
      law_(law_config(platform), tap_, platform.clock, platform.record),
      executive_(platform_, executive_config(platform), law_, flight_storage) {}

int LwrImage::run() {
  const int rc = executive_.run();
  if (outer_.stats != nullptr) law_.write_stats(*outer_.stats);
  return rc;
}

}  // namespace lwr

std::span<const hal::ParamSpec> app_param_specs() { return lwr::param_specs(); }

int app_main(hal::Platform& platform) {
  // Static: the image's state is not on the stack.
  static lwr::LwrImage image(platform, lwr::flight_storage);
  return image.run();
}

#include "control/impedance/impedance_laws.hpp"

#include <cmath>

namespace control::impedance {

namespace {

namespace tl = telemetry;
constexpr double kRadToDeg = 57.29577951308232;

/// The switching term of (21): sgn(z) (phi = 0) or the boundary layer sat(z / phi).
double switching(double z, double phi) {
  if (!(phi > 0.0)) return z > 0.0 ? 1.0 : (z < 0.0 ? -1.0 : 0.0);
  const double s = z / phi;
  return s > 1.0 ? 1.0 : (s < -1.0 ? -1.0 : s);
}

bool clamp_effort(Eigen::Vector2d& tau, double limit) {
  bool limited = false;
  for (int i = 0; i < 2; ++i) {
    if (!std::isfinite(tau[i])) {
      tau[i] = 0.0;
      limited = true;
    } else if (std::fabs(tau[i]) > limit) {
      tau[i] = tau[i] > 0.0 ? limit : -limit;
      limited = true;
    }
  }
  return limited;
}

Eigen::Vector2d vec(std::span<const double> v) {
  return v.size() >= 2 ? Eigen::Vector2d(v[0], v[1]) : Eigen::Vector2d::Zero();
}

void copy_out(const std::array<double, tl::kCount>& tel, std::span<double> out) {
  for (std::size_t i = 0; i < out.size() && i < tel.size(); ++i) out[i] = tel[i];
}

void reference_telemetry(std::array<double, tl::kCount>& tel, const TaskReference::Sample& r) {
  tel[tl::kQ1d] = r.q[0];
  tel[tl::kQ2d] = r.q[1];
  tel[tl::kQd1d] = r.qd[0];
  tel[tl::kQd2d] = r.qd[1];
}

}  // namespace

// ---- TaskReference ---------------------------------------------------------------------------

TaskReference::TaskReference(const ImpedanceParams& p) {
  double q1[kRawSamples];
  double q2[kRawSamples];
  reachable_ = raw_joint_trajectory(p.model, p.task, q1, q2);                      // q_i0
  fit_[0] = fourier_fit<double, kMaxHarmonics>(q1, p.task.period_s, p.harmonics);  // (11)-(13)
  fit_[1] = fourier_fit<double, kMaxHarmonics>(q2, p.task.period_s, p.harmonics);
  cpg_[0].configure(fit_[0], p.cpg_g, p.cpg_g0);  // (7)-(10)
  cpg_[1].configure(fit_[1], p.cpg_g, p.cpg_g0);
  reset(Eigen::Vector2d(fit_[0].a0 / 2.0, fit_[1].a0 / 2.0));
}

void TaskReference::reset(const Eigen::Vector2d& q0) {
  cpg_[0].reset(q0[0]);
  cpg_[1].reset(q0[1]);
}

TaskReference::Sample TaskReference::sample() const {
  Sample s;
  for (int i = 0; i < 2; ++i) {
    const CpgOutput<double> o = cpg_[i].output();  // (2)
    s.q[i] = o.q;
    s.qd[i] = o.qd;
    s.qdd[i] = o.qdd;
  }
  return s;
}

void TaskReference::step(double dt) {
  cpg_[0].step(dt);  // (3)-(6)
  cpg_[1].step(dt);
}

// ---- ImpedanceEsController -------------------------------------------------------------------

ImpedanceEsController::ImpedanceEsController(const ImpedanceParams& p, Mode mode)
    : p_(p), mode_(mode), ref_(p), ell_(p.ell0) {
  cost_.configure(p.cost_window, p.cost_lambda, p.cost_alpha);
  es_.configure(p.es);
  obs_.reset(Eigen::Vector2d::Zero(), p.ell0);
}

void ImpedanceEsController::reset(const Eigen::Vector2d& q0, const Eigen::Vector2d& qd0) {
  ref_.reset(q0);
  ell_ = p_.ell0;
  obs_.reset(qd0, ell_);
  cost_.reset();
  es_.reset(p_.ell0, 0.0);
  have_prev_ = false;
  es_started_ = false;
  t_ = 0.0;
  tau_prev_.setZero();
  w_hat_.setZero();
  limited_cycles_ = 0;
  cost_J_ = 0.0;
}

Eigen::Vector2d ImpedanceEsController::step(const Eigen::Vector2d& q, const Eigen::Vector2d& qd,
                                            double dt, const Eigen::Vector2d* applied) {
  const Arm2Model<double>& m = p_.model;
  // Observer (18)-(19): one step over the last period, with that period's state and torque.
  if (have_prev_) {
    obs_.step(mass_matrix(m, q_prev_), coriolis_matrix(m, q_prev_, qd_prev_), gravity(m, q_prev_),
              qd_prev_, applied != nullptr ? *applied : tau_prev_, dt);
  }
  // Lambda = l I: the extremum-seeking gain with its probe, or the fixed l0.
  ell_ = mode_ == Mode::kEs ? es_.applied() : p_.ell0;
  obs_.set_gain(ell_, qd);
  w_hat_ = obs_.estimate(qd);

  // Tip force estimate F_hat = J^-T w_hat and its strength s_k.
  const Mat2<double> Jt = tip_jacobian(m, q).transpose();
  Mat2<double> Jt_inv;
  Eigen::Vector2d f_hat = Eigen::Vector2d::Zero();
  if (inverse2<double>(Jt, Jt_inv, 1e-6)) f_hat = Jt_inv * w_hat_;
  const double s = f_hat.norm();

  const TaskReference::Sample r = ref_.sample();
  const Eigen::Vector2d e = q - r.q;
  const Eigen::Vector2d ed = qd - r.qd;

  // Cost (14) and force weight (15) over the window.
  const double e_deg = kRadToDeg * e.norm();
  cost_.add({e_deg * e_deg, s * s, w_hat_.squaredNorm()});
  cost_J_ = cost_.cost();
  const double wf = p_.force_weight(cost_.mean().s2);

  // Impedance vector (17).
  const Eigen::Vector2d dinv_p = p_.pd.cwiseQuotient(p_.dd);
  const Eigen::Vector2d qd_r = r.qd - dinv_p.cwiseProduct(e) + w_hat_.cwiseQuotient(p_.dd) / wf;
  const Eigen::Vector2d qdd_r = r.qdd - dinv_p.cwiseProduct(ed);
  const Eigen::Vector2d z = qd - qd_r;

  // Law (21).
  const Eigen::Vector2d sw(p_.kg * switching(z[0], p_.boundary_layer),
                           p_.kg * switching(z[1], p_.boundary_layer));
  Eigen::Vector2d tau = -p_.kz.cwiseProduct(z) - w_hat_ - sw + mass_matrix(m, q) * qdd_r +
                        coriolis_matrix(m, q, qd) * qd_r + gravity(m, q);
  const bool limited = clamp_effort(tau, p_.effort_limit);
  if (limited) ++limited_cycles_;

  // Extremum seeking on the cost measured under this cycle's l, once the window of (14) is
  // full and es_start_s has passed (before that J rises with the reference's start-up and the
  // contact's build-up, which the loop would read as a gradient).
  if (mode_ == Mode::kEs && cost_.count() == cost_.samples() && t_ >= p_.es_start_s - 1e-12) {
    if (!es_started_) {
      es_.reset(ell_, cost_J_);
      es_started_ = true;
    } else {
      es_.step(cost_J_, dt);
    }
  }

  tel_.fill(0.0);
  reference_telemetry(tel_, r);
  tel_[tl::kW1] = w_hat_[0];
  tel_[tl::kW2] = w_hat_[1];
  tel_[tl::kFx] = f_hat[0];
  tel_[tl::kFy] = f_hat[1];
  tel_[tl::kCostJ] = cost_J_;
  tel_[tl::kEll] = ell_;
  tel_[tl::kOmegaForce] = wf;
  tel_[tl::kZ1] = z[0];
  tel_[tl::kZ2] = z[1];
  tel_[tl::kEta] = es_.eta();
  tel_[tl::kXi] = es_.xi();
  tel_[tl::kSw1] = sw[0];
  tel_[tl::kSw2] = sw[1];
  tel_[tl::kEffortLimited] = limited ? 1.0 : 0.0;

  ref_.step(dt);
  t_ += dt;
  q_prev_ = q;
  qd_prev_ = qd;
  tau_prev_ = tau;
  have_prev_ = true;
  return tau;
}

void ImpedanceEsController::idle(const runtime::ControlInput& in, std::span<double> telemetry) {
  if (!have_prev_) {
    tel_.fill(0.0);
    const Eigen::Vector2d q = vec(in.q);
    tel_[tl::kQ1d] = q[0];
    tel_[tl::kQ2d] = q[1];
    tel_[tl::kEll] = ell_;
  }
  copy_out(tel_, telemetry);
}

void ImpedanceEsController::start(const runtime::ControlInput& in) {
  reset(vec(in.q), vec(in.qd));
  effort_prev_ = vec(in.effort);
}

void ImpedanceEsController::update(const runtime::ControlInput& in, runtime::ControlOutput& out) {
  if (in.q.size() < 2 || in.qd.size() < 2 || out.effort.size() < 2) return;
  // The torque over the last period: the mean of the drives' reports at its two ends.
  const Eigen::Vector2d effort = vec(in.effort);
  const Eigen::Vector2d applied = 0.5 * (effort + effort_prev_);
  effort_prev_ = effort;
  const Eigen::Vector2d tau =
      step(vec(in.q), vec(in.qd), in.period_s, in.effort.size() >= 2 ? &applied : nullptr);
  out.effort[0] = tau[0];
  out.effort[1] = tau[1];
  copy_out(tel_, out.telemetry);
}

// ---- TorqueImpedanceController ---------------------------------------------------------------

TorqueImpedanceController::TorqueImpedanceController(const ImpedanceParams& p,
                                                     const ForceMeasurement* sensor)
    : p_(p), sensor_(sensor), ref_(p) {}

void TorqueImpedanceController::reset(const Eigen::Vector2d& q0) {
  ref_.reset(q0);
  limited_cycles_ = 0;
}

Eigen::Vector2d TorqueImpedanceController::step(const Eigen::Vector2d& q, const Eigen::Vector2d& qd,
                                                double dt) {
  const Arm2Model<double>& m = p_.model;
  const Eigen::Vector2d f_s =
      sensor_ != nullptr ? Eigen::Vector2d(sensor_->fx, sensor_->fy) : Eigen::Vector2d::Zero();
  const Eigen::Vector2d w_s = tip_jacobian(m, q).transpose() * f_s;
  const TaskReference::Sample r = ref_.sample();
  const Eigen::Vector2d kb = p_.kz.cwiseProduct(p_.pd.cwiseQuotient(p_.dd));  // K_z D^-1 P
  const Eigen::Vector2d& db = p_.kz;
  const double c2 = p_.force_weight.c2;
  const Eigen::Vector2d e_imp = w_s.cwiseQuotient(p_.pd) / c2;  // target deflection of (16)
  const Eigen::Vector2d e = q - r.q - e_imp;
  const Eigen::Vector2d ed = qd - r.qd;
  Eigen::Vector2d tau = mass_matrix(m, q) * r.qdd + coriolis_matrix(m, q, qd) * r.qd +
                        gravity(m, q) - kb.cwiseProduct(e) - db.cwiseProduct(ed) - w_s;
  const bool limited = clamp_effort(tau, p_.effort_limit);
  if (limited) ++limited_cycles_;

  tel_.fill(0.0);
  reference_telemetry(tel_, r);
  tel_[tl::kW1] = w_s[0];
  tel_[tl::kW2] = w_s[1];
  tel_[tl::kFx] = f_s[0];
  tel_[tl::kFy] = f_s[1];
  tel_[tl::kOmegaForce] = c2;
  tel_[tl::kEffortLimited] = limited ? 1.0 : 0.0;
  ref_.step(dt);
  return tau;
}

void TorqueImpedanceController::idle(const runtime::ControlInput& in, std::span<double> telemetry) {
  const Eigen::Vector2d q = vec(in.q);
  tel_.fill(0.0);
  tel_[tl::kQ1d] = q[0];
  tel_[tl::kQ2d] = q[1];
  copy_out(tel_, telemetry);
}

void TorqueImpedanceController::start(const runtime::ControlInput& in) { reset(vec(in.q)); }

void TorqueImpedanceController::update(const runtime::ControlInput& in,
                                       runtime::ControlOutput& out) {
  if (in.q.size() < 2 || in.qd.size() < 2 || out.effort.size() < 2) return;
  const Eigen::Vector2d tau = step(vec(in.q), vec(in.qd), in.period_s);
  out.effort[0] = tau[0];
  out.effort[1] = tau[1];
  copy_out(tel_, out.telemetry);
}

}  // namespace control::impedance

#include "control/impedance/impedance_laws.hpp"

#include <cmath>

// The float instantiation must compute in float: no silent promotion to double.
#pragma GCC diagnostic error "-Wdouble-promotion"

namespace control::impedance {

namespace {

namespace tl = telemetry;
constexpr double kRadToDeg = 57.29577951308232;

/// The switching term of (21): sgn(z) (phi = 0) or the boundary layer sat(z / phi).
template <class S>
S switching(S z, S phi) {
  if (!(phi > S(0))) return z > S(0) ? S(1) : (z < S(0) ? S(-1) : S(0));
  const S s = z / phi;
  return s > S(1) ? S(1) : (s < S(-1) ? S(-1) : s);
}

template <class S>
bool clamp_effort(Vec2<S>& tau, S limit) {
  bool limited = false;
  for (int i = 0; i < 2; ++i) {
    if (!std::isfinite(tau[i])) {
      tau[i] = S(0);
      limited = true;
    } else if (std::fabs(tau[i]) > limit) {
      tau[i] = tau[i] > S(0) ? limit : -limit;
      limited = true;
    }
  }
  return limited;
}

Eigen::Vector2d vec(std::span<const double> v) {
  return v.size() >= 2 ? Eigen::Vector2d(v[0], v[1]) : Eigen::Vector2d::Zero();
}

/// Entry: a double vector of the boundary rounded to S.
template <class S>
Vec2<S> to_s(const Eigen::Vector2d& v) {
  return Vec2<S>(static_cast<S>(v[0]), static_cast<S>(v[1]));
}

void copy_out(const std::array<double, tl::kCount>& tel, std::span<double> out) {
  for (std::size_t i = 0; i < out.size() && i < tel.size(); ++i) out[i] = tel[i];
}

template <class S>
void reference_telemetry(std::array<double, tl::kCount>& tel,
                         const typename TaskReferenceT<S>::Sample& r) {
  tel[tl::kQ1d] = static_cast<double>(r.q[0]);
  tel[tl::kQ2d] = static_cast<double>(r.q[1]);
  tel[tl::kQd1d] = static_cast<double>(r.qd[0]);
  tel[tl::kQd2d] = static_cast<double>(r.qd[1]);
}

template <class S>
FourierFit<S, kMaxHarmonics> round_fit(const FourierFit<double, kMaxHarmonics>& f) {
  FourierFit<S, kMaxHarmonics> r;
  r.harmonics = f.harmonics;
  r.period = static_cast<S>(f.period);
  r.a0 = static_cast<S>(f.a0);
  for (std::size_t j = 0; j < kMaxHarmonics; ++j) {
    r.a[j] = static_cast<S>(f.a[j]);
    r.b[j] = static_cast<S>(f.b[j]);
  }
  return r;
}

template <class S>
Arm2Model<S> round_model(const Arm2Model<double>& m) {
  Arm2Model<S> r;
  r.m1 = static_cast<S>(m.m1);
  r.m2 = static_cast<S>(m.m2);
  r.d1 = static_cast<S>(m.d1);
  r.d2 = static_cast<S>(m.d2);
  r.i1 = static_cast<S>(m.i1);
  r.i2 = static_cast<S>(m.i2);
  r.l1 = static_cast<S>(m.l1);
  r.l2 = static_cast<S>(m.l2);
  r.g = static_cast<S>(m.g);
  return r;
}

template <class S>
EsParams<S> round_es(const EsParams<double>& e) {
  EsParams<S> r;
  r.a = static_cast<S>(e.a);
  r.omega = static_cast<S>(e.omega);
  r.omega_h = static_cast<S>(e.omega_h);
  r.omega_l = static_cast<S>(e.omega_l);
  r.k = static_cast<S>(e.k);
  r.ell_min = static_cast<S>(e.ell_min);
  r.ell_max = static_cast<S>(e.ell_max);
  r.phase = static_cast<S>(e.phase);
  return r;
}

}  // namespace

// ---- ImpedanceConstantsT ---------------------------------------------------------------------

template <class S>
ImpedanceConstantsT<S>::ImpedanceConstantsT(const ImpedanceParams& p)
    : model(round_model<S>(p.model)),
      kz(to_s<S>(p.kz)),
      kg(static_cast<S>(p.kg)),
      boundary_layer(static_cast<S>(p.boundary_layer)),
      pd(to_s<S>(p.pd)),
      dd(to_s<S>(p.dd)),
      force_weight{static_cast<S>(p.force_weight.c1), static_cast<S>(p.force_weight.c2),
                   static_cast<S>(p.force_weight.l1), static_cast<S>(p.force_weight.l2)},
      ell0(static_cast<S>(p.ell0)),
      es(round_es<S>(p.es)),
      cost_lambda(static_cast<S>(p.cost_lambda)),
      cost_alpha(static_cast<S>(p.cost_alpha)),
      effort_limit(static_cast<S>(p.effort_limit)) {}

// ---- TaskReferenceT --------------------------------------------------------------------------

template <class S>
TaskReferenceT<S>::TaskReferenceT(const ImpedanceParams& p) {
  double q1[kRawSamples];
  double q2[kRawSamples];
  reachable_ = raw_joint_trajectory(p.model, p.task, q1, q2);  // q_i0
  fit_[0] = round_fit<S>(
      fourier_fit<double, kMaxHarmonics>(q1, p.task.period_s, p.harmonics));  // (11)-(13)
  fit_[1] = round_fit<S>(fourier_fit<double, kMaxHarmonics>(q2, p.task.period_s, p.harmonics));
  cpg_[0].configure(fit_[0], static_cast<S>(p.cpg_g), static_cast<S>(p.cpg_g0));  // (7)-(10)
  cpg_[1].configure(fit_[1], static_cast<S>(p.cpg_g), static_cast<S>(p.cpg_g0));
  reset(Vec2<S>(fit_[0].a0 / S(2), fit_[1].a0 / S(2)));
}

template <class S>
void TaskReferenceT<S>::reset(const Vec2<S>& q0) {
  cpg_[0].reset(q0[0]);
  cpg_[1].reset(q0[1]);
}

template <class S>
typename TaskReferenceT<S>::Sample TaskReferenceT<S>::sample() const {
  Sample s;
  for (int i = 0; i < 2; ++i) {
    const CpgOutput<S> o = cpg_[i].output();  // (2)
    s.q[i] = o.q;
    s.qd[i] = o.qd;
    s.qdd[i] = o.qdd;
  }
  return s;
}

template <class S>
void TaskReferenceT<S>::step(double dt) {
  cpg_[0].step(dt);  // (3)-(6)
  cpg_[1].step(dt);
}

// ---- ImpedanceEsControllerT ------------------------------------------------------------------

template <class S>
ImpedanceEsControllerT<S>::ImpedanceEsControllerT(const ImpedanceParams& p, Mode mode)
    : p_(p), k_(p), mode_(mode), ref_(p), ell_(k_.ell0) {
  cost_.configure(p.cost_window, k_.cost_lambda, k_.cost_alpha);
  es_.configure(k_.es);
  obs_.reset(Vec2<S>::Zero(), k_.ell0);
}

template <class S>
void ImpedanceEsControllerT<S>::reset(const Vec2<S>& q0, const Vec2<S>& qd0) {
  ref_.reset(q0);
  ell_ = k_.ell0;
  obs_.reset(qd0, ell_);
  cost_.reset();
  es_.reset(k_.ell0, S(0));
  have_prev_ = false;
  es_started_ = false;
  t_ = 0.0;
  tau_prev_.setZero();
  w_hat_.setZero();
  limited_cycles_ = 0;
  cost_J_ = S(0);
}

template <class S>
Vec2<S> ImpedanceEsControllerT<S>::step(const Vec2<S>& q, const Vec2<S>& qd, double dt,
                                        const Vec2<S>* applied) {
  const Arm2Model<S>& m = k_.model;
  const S h = static_cast<S>(dt);
  // Observer (18)-(19): one step over the last period, with that period's state and torque.
  if (have_prev_) {
    obs_.step(mass_matrix(m, q_prev_), coriolis_matrix(m, q_prev_, qd_prev_), gravity(m, q_prev_),
              qd_prev_, applied != nullptr ? *applied : tau_prev_, h);
  }
  // Lambda = l I: the extremum-seeking gain with its probe, or the fixed l0.
  ell_ = mode_ == Mode::kEs ? es_.applied() : k_.ell0;
  obs_.set_gain(ell_, qd);
  w_hat_ = obs_.estimate(qd);

  // Tip force estimate F_hat = J^-T w_hat and its strength s_k.
  const Mat2<S> Jt = tip_jacobian(m, q).transpose();
  Mat2<S> Jt_inv;
  Vec2<S> f_hat = Vec2<S>::Zero();
  if (inverse2<S>(Jt, Jt_inv, S(1e-6))) f_hat = Jt_inv * w_hat_;
  const S s = f_hat.norm();

  const typename TaskReferenceT<S>::Sample r = ref_.sample();
  const Vec2<S> e = q - r.q;
  const Vec2<S> ed = qd - r.qd;

  // Cost (14) and force weight (15) over the window.
  const S e_deg = static_cast<S>(kRadToDeg) * e.norm();
  cost_.add({e_deg * e_deg, s * s, w_hat_.squaredNorm()});
  cost_J_ = cost_.cost();
  const S wf = k_.force_weight(cost_.mean().s2);

  // Impedance vector (17).
  const Vec2<S> dinv_p = k_.pd.cwiseQuotient(k_.dd);
  const Vec2<S> qd_r = r.qd - dinv_p.cwiseProduct(e) + w_hat_.cwiseQuotient(k_.dd) / wf;
  const Vec2<S> qdd_r = r.qdd - dinv_p.cwiseProduct(ed);
  const Vec2<S> z = qd - qd_r;

  // Law (21).
  const Vec2<S> sw(k_.kg * switching(z[0], k_.boundary_layer),
                   k_.kg * switching(z[1], k_.boundary_layer));
  Vec2<S> tau = -k_.kz.cwiseProduct(z) - w_hat_ - sw + mass_matrix(m, q) * qdd_r +
                coriolis_matrix(m, q, qd) * qd_r + gravity(m, q);
  const bool limited = clamp_effort(tau, k_.effort_limit);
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
  reference_telemetry<S>(tel_, r);
  tel_[tl::kW1] = static_cast<double>(w_hat_[0]);
  tel_[tl::kW2] = static_cast<double>(w_hat_[1]);
  tel_[tl::kFx] = static_cast<double>(f_hat[0]);
  tel_[tl::kFy] = static_cast<double>(f_hat[1]);
  tel_[tl::kCostJ] = static_cast<double>(cost_J_);
  tel_[tl::kEll] = static_cast<double>(ell_);
  tel_[tl::kOmegaForce] = static_cast<double>(wf);
  tel_[tl::kZ1] = static_cast<double>(z[0]);
  tel_[tl::kZ2] = static_cast<double>(z[1]);
  tel_[tl::kEta] = static_cast<double>(es_.eta());
  tel_[tl::kXi] = static_cast<double>(es_.xi());
  tel_[tl::kSw1] = static_cast<double>(sw[0]);
  tel_[tl::kSw2] = static_cast<double>(sw[1]);
  tel_[tl::kEffortLimited] = limited ? 1.0 : 0.0;

  ref_.step(dt);
  t_ += dt;
  q_prev_ = q;
  qd_prev_ = qd;
  tau_prev_ = tau;
  have_prev_ = true;
  return tau;
}

template <class S>
void ImpedanceEsControllerT<S>::idle(const runtime::ControlInput& in, std::span<double> telemetry) {
  if (!have_prev_) {
    tel_.fill(0.0);
    const Eigen::Vector2d q = vec(in.q);
    tel_[tl::kQ1d] = q[0];
    tel_[tl::kQ2d] = q[1];
    tel_[tl::kEll] = static_cast<double>(ell_);
  }
  copy_out(tel_, telemetry);
}

template <class S>
void ImpedanceEsControllerT<S>::start(const runtime::ControlInput& in) {
  reset(to_s<S>(vec(in.q)), to_s<S>(vec(in.qd)));
  effort_prev_ = vec(in.effort);
}

template <class S>
void ImpedanceEsControllerT<S>::update(const runtime::ControlInput& in,
                                       runtime::ControlOutput& out) {
  if (in.q.size() < 2 || in.qd.size() < 2 || out.effort.size() < 2) return;
  // The torque over the last period: the mean of the drives' reports at its two ends (formed in
  // double at the boundary, then rounded to S).
  const Eigen::Vector2d effort = vec(in.effort);
  const Eigen::Vector2d applied_d = 0.5 * (effort + effort_prev_);
  effort_prev_ = effort;
  const Vec2<S> applied = to_s<S>(applied_d);
  const Vec2<S> tau = step(to_s<S>(vec(in.q)), to_s<S>(vec(in.qd)), in.period_s,
                           in.effort.size() >= 2 ? &applied : nullptr);
  out.effort[0] = static_cast<double>(tau[0]);
  out.effort[1] = static_cast<double>(tau[1]);
  copy_out(tel_, out.telemetry);
}

// ---- TorqueImpedanceControllerT --------------------------------------------------------------

template <class S>
TorqueImpedanceControllerT<S>::TorqueImpedanceControllerT(const ImpedanceParams& p,
                                                          const ForceMeasurement* sensor)
    : p_(p), k_(p), sensor_(sensor), ref_(p) {}

template <class S>
void TorqueImpedanceControllerT<S>::reset(const Vec2<S>& q0) {
  ref_.reset(q0);
  limited_cycles_ = 0;
}

template <class S>
Vec2<S> TorqueImpedanceControllerT<S>::step(const Vec2<S>& q, const Vec2<S>& qd, double dt) {
  const Arm2Model<S>& m = k_.model;
  const Vec2<S> f_s = sensor_ != nullptr
                          ? Vec2<S>(static_cast<S>(sensor_->fx), static_cast<S>(sensor_->fy))
                          : Vec2<S>(Vec2<S>::Zero());
  const Vec2<S> w_s = tip_jacobian(m, q).transpose() * f_s;
  const typename TaskReferenceT<S>::Sample r = ref_.sample();
  const Vec2<S> kb = k_.kz.cwiseProduct(k_.pd.cwiseQuotient(k_.dd));  // K_z D^-1 P
  const Vec2<S>& db = k_.kz;
  const S c2 = k_.force_weight.c2;
  const Vec2<S> e_imp = w_s.cwiseQuotient(k_.pd) / c2;  // target deflection of (16)
  const Vec2<S> e = q - r.q - e_imp;
  const Vec2<S> ed = qd - r.qd;
  Vec2<S> tau = mass_matrix(m, q) * r.qdd + coriolis_matrix(m, q, qd) * r.qd + gravity(m, q) -
                kb.cwiseProduct(e) - db.cwiseProduct(ed) - w_s;
  const bool limited = clamp_effort(tau, k_.effort_limit);
  if (limited) ++limited_cycles_;

  tel_.fill(0.0);
  reference_telemetry<S>(tel_, r);
  tel_[tl::kW1] = static_cast<double>(w_s[0]);
  tel_[tl::kW2] = static_cast<double>(w_s[1]);
  tel_[tl::kFx] = static_cast<double>(f_s[0]);
  tel_[tl::kFy] = static_cast<double>(f_s[1]);
  tel_[tl::kOmegaForce] = static_cast<double>(c2);
  tel_[tl::kEffortLimited] = limited ? 1.0 : 0.0;
  ref_.step(dt);
  return tau;
}

template <class S>
void TorqueImpedanceControllerT<S>::idle(const runtime::ControlInput& in,
                                         std::span<double> telemetry) {
  const Eigen::Vector2d q = vec(in.q);
  tel_.fill(0.0);
  tel_[tl::kQ1d] = q[0];
  tel_[tl::kQ2d] = q[1];
  copy_out(tel_, telemetry);
}

template <class S>
void TorqueImpedanceControllerT<S>::start(const runtime::ControlInput& in) {
  reset(to_s<S>(vec(in.q)));
}

template <class S>
void TorqueImpedanceControllerT<S>::update(const runtime::ControlInput& in,
                                           runtime::ControlOutput& out) {
  if (in.q.size() < 2 || in.qd.size() < 2 || out.effort.size() < 2) return;
  const Vec2<S> tau = step(to_s<S>(vec(in.q)), to_s<S>(vec(in.qd)), in.period_s);
  out.effort[0] = static_cast<double>(tau[0]);
  out.effort[1] = static_cast<double>(tau[1]);
  copy_out(tel_, out.telemetry);
}

template class TaskReferenceT<double>;
template class TaskReferenceT<float>;
template struct ImpedanceConstantsT<double>;
template struct ImpedanceConstantsT<float>;
template class ImpedanceEsControllerT<double>;
template class ImpedanceEsControllerT<float>;
template class TorqueImpedanceControllerT<double>;
template class TorqueImpedanceControllerT<float>;

}  // namespace control::impedance

#include "control/contour/contour_index_controller.hpp"

#include <cmath>

// The float instantiation must compute in float: no silent promotion to double.
#pragma GCC diagnostic error "-Wdouble-promotion"

namespace control {

namespace ct = contour_telemetry;

template <class S>
VcsContourControllerT<S>::VcsContourControllerT(const models::Arm2Model& model,
                                                const VcsLawParams& params, NormalVariable variable)
    : model_(models::cast_model<S>(model)),
      params_(params),
      k_{static_cast<S>(params.vcs_radius),
         static_cast<S>(params.eps_t_limit_ratio),
         static_cast<S>(params.k1),
         static_cast<S>(params.k2),
         static_cast<S>(params.k3),
         static_cast<S>(params.kvt),
         static_cast<S>(params.kpt),
         static_cast<S>(params.xi_hat0),
         static_cast<S>(params.psi),
         static_cast<S>(params.rho),
         static_cast<S>(params.layer_periods),
         static_cast<S>(params.xi_max),
         static_cast<S>(params.effort_limit_nm),
         static_cast<S>(params.min_jacobian_det_m2)},
      variable_(variable),
      contour_(params.contour),
      lengths_{model_.l1, model_.l2},
      xi_hat_(k_.xi_hat0),
      elbow_(params.elbow < 0 ? -1 : 1) {}

template <class S>
void VcsContourControllerT<S>::reset(const Vec2& q0) {
  w_ = S(0);
  xi_hat_ = k_.xi_hat0;
  ci_saturated_cycles_ = 0;
  effort_limited_cycles_ = 0;
  jacobian_clamped_cycles_ = 0;
  if (params_.elbow == 0) {
    elbow_ = q0[1] < S(0) ? -1 : 1;
  } else {
    elbow_ = params_.elbow < 0 ? -1 : 1;
  }
}

template <class S>
void VcsContourControllerT<S>::passive_step(double t, const Vec2& q, const Vec2& qd) {
  step_.ref = contour_.sample(t);
  step_.p_a = trajectory::arm2_position(lengths_, q);
  step_.pd_a = trajectory::arm2_jacobian(lengths_, q) * qd;
  step_.err = vcs::transform_error(contour_, step_.ref, step_.p_a, step_.pd_a);  // (6)-(8)
  step_.ni = variable_ == NormalVariable::kContourIndex
                 ? vcs::contour_index(step_.err, k_.vcs_radius, k_.eps_t_limit_ratio)
                 : vcs::normal_error(step_.err);  // (14) or eps_n
  step_.q_ref = trajectory::arm2_inverse_kinematics(lengths_, step_.ref.p, elbow_).q;  // (39)
  step_.w = w_;
  step_.xi_hat = xi_hat_;
  step_.rho = k_.rho;
}

template <class S>
const VcsLawStepT<S>& VcsContourControllerT<S>::step(double t, S dt, const Vec2& q,
                                                     const Vec2& qd) {
  passive_step(t, q, qd);
  const vcs::TransformedErrorT<S>& e = step_.err;
  const vcs::NormalIndexT<S>& ni = step_.ni;
  const S gd = step_.ref.gamma_d;
  const S gdd = step_.ref.gamma_dd;

  // seed 000 eq. (17), tangential PD (plus the -gamma'' eps_n of (13))
  step_.tau_eps_t = -k_.kvt * e.deps_t - k_.kpt * e.eps_t - S(2) * gd * e.deps_n -
                    gd * gd * e.eps_t - gdd * e.eps_n;

  // seed 000 eq. (15): eta1, eta2 (eta3 holds the unknown Lambda_t)
  step_.eta1 = vcs::eta1(e, ni, gd, gdd);
  step_.eta2 = vcs::eta2(ni, step_.tau_eps_t);

  // seed 000 eq. (19)-(27), backstepping
  const S k1 = k_.k1;
  const S k2 = k_.k2;
  const S phi1 = -k1 * w_;                                              // (20)
  step_.z1 = ni.value - phi1;                                           // z1 of (23)
  const S phi1_dot = -k1 * ni.value;                                    // phi1' = -k1 w'
  step_.phi2 = -w_ - k2 * step_.z1 + phi1_dot;                          // (24), see header
  step_.z2 = ni.rate - step_.phi2;                                      // sliding variable (27)
  step_.phi2_dot = -(S(1) + k1 * k2) * ni.value - (k1 + k2) * ni.rate;  // d/dt of (24)

  // seed 000 eq. (33) with sat of (34), in the layer rho_eff (VcsLawParams::layer_periods)
  step_.rho = k_.rho;
  if (dt > S(0) && k_.layer_periods * xi_hat_ * dt > step_.rho) {
    step_.rho = k_.layer_periods * xi_hat_ * dt;
  }
  step_.tau_eps_n = -step_.eta1 - step_.eta2 - step_.z1 - k_.k3 * step_.z2 + step_.phi2_dot -
                    xi_hat_ * vcs::sat(step_.z2, step_.rho);

  // seed 000 eq. (11), tau = Gamma^-1 (Sigma^ - tau_eps) in the form without M^-1 (header)
  const Mat2 j = trajectory::arm2_jacobian(lengths_, q);
  bool clamped = false;
  const Mat2 jinv = trajectory::arm2_jacobian_inverse(j, k_.min_jacobian_det_m2, &clamped);
  step_.jacobian_clamped = clamped;
  const Vec2 tau_eps(step_.tau_eps_n, step_.tau_eps_t);
  const Vec2 pdd_a_cmd =
      step_.ref.pdd - contour_.shape() * (vcs::projection(step_.ref.gamma) * tau_eps);
  const Vec2 qdd_cmd = jinv * (pdd_a_cmd - trajectory::arm2_jacobian_dot_qd(lengths_, q, qd));
  const Mat2& m = models::compute_mass_matrix(model_, data_, q);
  Vec2 tau = m * qdd_cmd;
  tau += models::compute_coriolis(model_, data_, q, qd);
  tau += models::compute_gravity(model_, data_, q);

  // Guards: bounded, finite efforts.
  step_.effort_limited = false;
  bool finite = true;
  for (int i = 0; i < 2; ++i) {
    if (!std::isfinite(tau[i])) {
      tau[i] = S(0);
      finite = false;
      step_.effort_limited = true;
    } else if (std::fabs(tau[i]) > k_.effort_limit_nm) {
      tau[i] = tau[i] > S(0) ? k_.effort_limit_nm : -k_.effort_limit_nm;
      step_.effort_limited = true;
    }
  }
  step_.effort = tau;
  if (ni.saturated) ++ci_saturated_cycles_;
  if (step_.effort_limited) ++effort_limited_cycles_;
  if (clamped) ++jacobian_clamped_cycles_;

  // seed 000 eq. (31)-(32): dead-zone adaptation; then the integral state of (19.a).
  if (finite && std::isfinite(step_.z2) && std::isfinite(ni.value) && dt > S(0)) {
    if (params_.adapt && std::fabs(step_.z2) > step_.rho) {
      xi_hat_ += dt * k_.psi * std::fabs(step_.z2);
      if (xi_hat_ > k_.xi_max) xi_hat_ = k_.xi_max;
    }
    w_ += dt * ni.value;
  }
  return step_;
}

template <class S>
void VcsContourControllerT<S>::fill_telemetry() {
  const auto d = [](S v) { return static_cast<double>(v); };
  telemetry_[ct::kXd] = d(step_.ref.p[0]);
  telemetry_[ct::kYd] = d(step_.ref.p[1]);
  telemetry_[ct::kXa] = d(step_.p_a[0]);
  telemetry_[ct::kYa] = d(step_.p_a[1]);
  telemetry_[ct::kEpsN] = d(step_.err.eps_n);
  telemetry_[ct::kEpsT] = d(step_.err.eps_t);
  telemetry_[ct::kEpsInd] = d(step_.ni.value);
  telemetry_[ct::kXiHat] = d(step_.xi_hat);
  telemetry_[ct::kZ2] = d(step_.z2);
  telemetry_[ct::kRho] = d(step_.rho);
  telemetry_[ct::kZ1] = d(step_.z1);
  telemetry_[ct::kW] = d(step_.w);
  telemetry_[ct::kTauEpsN] = d(step_.tau_eps_n);
  telemetry_[ct::kTauEpsT] = d(step_.tau_eps_t);
  telemetry_[ct::kQ1Ref] = d(step_.q_ref[0]);
  telemetry_[ct::kQ2Ref] = d(step_.q_ref[1]);
  telemetry_[ct::kCiSaturated] = step_.ni.saturated ? 1.0 : 0.0;
  telemetry_[ct::kCiSaturatedCycles] = static_cast<double>(ci_saturated_cycles_);
  telemetry_[ct::kEffortLimited] = step_.effort_limited ? 1.0 : 0.0;
  telemetry_[ct::kJacobianClamped] = step_.jacobian_clamped ? 1.0 : 0.0;
}

template <class S>
void VcsContourControllerT<S>::idle(const runtime::ControlInput& in, std::span<double> telemetry) {
  if (!started_ && in.q.size() >= 2 && in.qd.size() >= 2) {
    // Before RUN: the reference at t = 0 against the measured pose, nothing integrated.
    const Vec2 q(static_cast<S>(in.q[0]), static_cast<S>(in.q[1]));
    const Vec2 qd(static_cast<S>(in.qd[0]), static_cast<S>(in.qd[1]));
    if (params_.elbow == 0) elbow_ = q[1] < S(0) ? -1 : 1;
    passive_step(0.0, q, qd);
    step_.z1 = S(0);
    step_.z2 = S(0);
    step_.tau_eps_n = S(0);
    step_.tau_eps_t = S(0);
    step_.effort_limited = false;
    step_.jacobian_clamped = false;
    fill_telemetry();
  }
  // After RUN the last cycle's values stay.
  for (std::size_t i = 0; i < telemetry.size() && i < telemetry_.size(); ++i) {
    telemetry[i] = telemetry_[i];
  }
}

template <class S>
void VcsContourControllerT<S>::start(const runtime::ControlInput& in) {
  const Vec2 q0 = in.q.size() >= 2 ? Vec2(static_cast<S>(in.q[0]), static_cast<S>(in.q[1]))
                                   : Vec2(Vec2::Zero());
  reset(q0);
  started_ = true;
}

template <class S>
void VcsContourControllerT<S>::update(const runtime::ControlInput& in,
                                      runtime::ControlOutput& out) {
  if (in.q.size() < 2 || in.qd.size() < 2 || out.effort.size() < 2) return;
  // Entry: the measured state rounded to S; exit: the efforts back in double.
  const Vec2 q(static_cast<S>(in.q[0]), static_cast<S>(in.q[1]));
  const Vec2 qd(static_cast<S>(in.qd[0]), static_cast<S>(in.qd[1]));
  const VcsLawStepT<S>& s = step(in.t_s, static_cast<S>(in.period_s), q, qd);
  out.effort[0] = static_cast<double>(s.effort[0]);
  out.effort[1] = static_cast<double>(s.effort[1]);
  fill_telemetry();
  for (std::size_t i = 0; i < out.telemetry.size() && i < telemetry_.size(); ++i) {
    out.telemetry[i] = telemetry_[i];
  }
}

template class VcsContourControllerT<double>;
template class VcsContourControllerT<float>;
template class ContourIndexControllerT<double>;
template class ContourIndexControllerT<float>;
template class TnNormalControllerT<double>;
template class TnNormalControllerT<float>;

}  // namespace control

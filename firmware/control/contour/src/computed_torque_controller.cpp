#include "control/contour/computed_torque_controller.hpp"

#include <cmath>

// The float instantiation must compute in float: no silent promotion to double.
#pragma GCC diagnostic error "-Wdouble-promotion"

namespace control {

namespace ct = contour_telemetry;

template <class S>
ComputedTorqueControllerT<S>::ComputedTorqueControllerT(const models::Arm2Model& model,
                                                        const ComputedTorqueParams& params)
    : model_(models::cast_model<S>(model)),
      params_(params),
      k_{static_cast<S>(params.kp),
         static_cast<S>(params.kv),
         static_cast<S>(params.ki),
         static_cast<S>(params.effort_limit_nm),
         static_cast<S>(params.min_jacobian_det_m2),
         static_cast<S>(params.vcs_radius),
         static_cast<S>(params.eps_t_limit_ratio)},
      contour_(params.contour),
      lengths_{model_.l1, model_.l2},
      elbow_(params.elbow < 0 ? -1 : 1) {}

template <class S>
void ComputedTorqueControllerT<S>::reset(const Vec2& q0) {
  e_int_.setZero();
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
void ComputedTorqueControllerT<S>::passive_step(double t, const Vec2& q) {
  step_.ref = contour_.sample(t);
  // seed 000 eq. (39) and its derivatives
  step_.joint_ref =
      trajectory::arm2_joint_reference(lengths_, step_.ref, elbow_, k_.min_jacobian_det_m2);
  step_.p_a = trajectory::arm2_position(lengths_, q);
}

template <class S>
const ComputedTorqueStepT<S>& ComputedTorqueControllerT<S>::step(double t, S dt, const Vec2& q,
                                                                 const Vec2& qd) {
  passive_step(t, q);
  const trajectory::Arm2JointReferenceT<S>& r = step_.joint_ref;
  const Vec2 e = r.q - q;
  const Vec2 ed = r.qd - qd;
  const Vec2 v = r.qdd + k_.kv * ed + k_.kp * e + k_.ki * e_int_;
  Vec2 tau = models::compute_mass_matrix(model_, data_, q) * v;
  tau += models::compute_coriolis(model_, data_, q, qd);
  tau += models::compute_gravity(model_, data_, q);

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
  if (step_.effort_limited) ++effort_limited_cycles_;
  if (r.singular) ++jacobian_clamped_cycles_;

  // For the record: the VCS errors of the actual position (same transform as the contour laws).
  const Vec2 pd_a = trajectory::arm2_jacobian(lengths_, q) * qd;
  step_.err = vcs::transform_error(contour_, step_.ref, step_.p_a, pd_a);
  step_.ni = vcs::contour_index(step_.err, k_.vcs_radius, k_.eps_t_limit_ratio);
  if (step_.ni.saturated) ++ci_saturated_cycles_;

  if (finite && std::isfinite(e[0]) && std::isfinite(e[1]) && dt > S(0)) e_int_ += dt * e;
  return step_;
}

template <class S>
void ComputedTorqueControllerT<S>::fill_telemetry() {
  const auto d = [](S v) { return static_cast<double>(v); };
  telemetry_.fill(0.0);
  telemetry_[ct::kXd] = d(step_.ref.p[0]);
  telemetry_[ct::kYd] = d(step_.ref.p[1]);
  telemetry_[ct::kXa] = d(step_.p_a[0]);
  telemetry_[ct::kYa] = d(step_.p_a[1]);
  telemetry_[ct::kEpsN] = d(step_.err.eps_n);
  telemetry_[ct::kEpsT] = d(step_.err.eps_t);
  telemetry_[ct::kEpsInd] = d(step_.ni.value);
  telemetry_[ct::kQ1Ref] = d(step_.joint_ref.q[0]);
  telemetry_[ct::kQ2Ref] = d(step_.joint_ref.q[1]);
  telemetry_[ct::kCiSaturated] = step_.ni.saturated ? 1.0 : 0.0;
  telemetry_[ct::kCiSaturatedCycles] = static_cast<double>(ci_saturated_cycles_);
  telemetry_[ct::kEffortLimited] = step_.effort_limited ? 1.0 : 0.0;
  telemetry_[ct::kJacobianClamped] = step_.joint_ref.singular ? 1.0 : 0.0;
}

template <class S>
void ComputedTorqueControllerT<S>::idle(const runtime::ControlInput& in,
                                        std::span<double> telemetry) {
  if (!started_ && in.q.size() >= 2 && in.qd.size() >= 2) {
    const Vec2 q(static_cast<S>(in.q[0]), static_cast<S>(in.q[1]));
    const Vec2 qd(static_cast<S>(in.qd[0]), static_cast<S>(in.qd[1]));
    if (params_.elbow == 0) elbow_ = q[1] < S(0) ? -1 : 1;
    passive_step(0.0, q);
    const Vec2 pd_a = trajectory::arm2_jacobian(lengths_, q) * qd;
    step_.err = vcs::transform_error(contour_, step_.ref, step_.p_a, pd_a);
    step_.ni = vcs::contour_index(step_.err, k_.vcs_radius, k_.eps_t_limit_ratio);
    step_.effort_limited = false;
    fill_telemetry();
  }
  for (std::size_t i = 0; i < telemetry.size() && i < telemetry_.size(); ++i) {
    telemetry[i] = telemetry_[i];
  }
}

template <class S>
void ComputedTorqueControllerT<S>::start(const runtime::ControlInput& in) {
  const Vec2 q0 = in.q.size() >= 2 ? Vec2(static_cast<S>(in.q[0]), static_cast<S>(in.q[1]))
                                   : Vec2(Vec2::Zero());
  reset(q0);
  started_ = true;
}

template <class S>
void ComputedTorqueControllerT<S>::update(const runtime::ControlInput& in,
                                          runtime::ControlOutput& out) {
  if (in.q.size() < 2 || in.qd.size() < 2 || out.effort.size() < 2) return;
  // Entry: the measured state rounded to S; exit: the efforts back in double.
  const Vec2 q(static_cast<S>(in.q[0]), static_cast<S>(in.q[1]));
  const Vec2 qd(static_cast<S>(in.qd[0]), static_cast<S>(in.qd[1]));
  const ComputedTorqueStepT<S>& s = step(in.t_s, static_cast<S>(in.period_s), q, qd);
  out.effort[0] = static_cast<double>(s.effort[0]);
  out.effort[1] = static_cast<double>(s.effort[1]);
  fill_telemetry();
  for (std::size_t i = 0; i < out.telemetry.size() && i < telemetry_.size(); ++i) {
    out.telemetry[i] = telemetry_[i];
  }
}

template class ComputedTorqueControllerT<double>;
template class ComputedTorqueControllerT<float>;

}  // namespace control

#include "control/phri_baselines.hpp"

#include <cmath>

// The float instantiation must compute in float: no silent promotion to double.
#pragma GCC diagnostic error "-Wdouble-promotion"

namespace control {

namespace tp = trajectory::phri;
namespace lwr4 = models::lwr4;

// ---------------------------------------------------------------------------------------------
// GC
// ---------------------------------------------------------------------------------------------

template <class S>
GravityCompensationControllerT<S>::GravityCompensationControllerT(
    const lwr4::Model& model, const GravityCompensationParams& params)
    : model_(model.cast<S>()), params_(params), metric_(params.r_m, params.theta_m) {}

template <class S>
void GravityCompensationControllerT<S>::configure(const GravityCompensationParams& params) {
  params_ = params;
  metric_ = tp::DeviationMetricT<S>(params.r_m, params.theta_m);
}

template <class S>
void GravityCompensationControllerT<S>::set_task(const tp::TaskT<S>* task,
                                                 const tp::TaskParamsT<S>& sigma0) {
  tracker_.set_task(task, sigma0);
}

template <class S>
const PhriCommandT<S>& GravityCompensationControllerT<S>::step(const JointVectorS& q,
                                                               const JointVectorS& qd_in) {
  JointVectorS qd;
  if (!phri_measure<S>(model_, data_, jac_, true, q, qd_in, qd, cmd_, counters_)) return cmd_;
  cmd_.u_task.setZero();
  cmd_.tau = cmd_.tau_gravity - params_.d_q.cast<S>().cwiseProduct(qd);
  if (tracker_.task() == nullptr) {
    cmd_.flags |= kPhriNoTask;
    return cmd_;
  }
  // For the log only: where the task's nearest pose is and how far the tool is from it.
  tracker_.update(cmd_.x, metric_, static_cast<S>(params_.alpha), params_.nearest);
  record_nearest_pose<S>(tracker_, cmd_, counters_);
  return cmd_;
}

// ---------------------------------------------------------------------------------------------
// DC
// ---------------------------------------------------------------------------------------------

template <class S>
DissipativeWrenchResultT<S> dissipative_wrench(const DissipativeConstraintParams& p,
                                               const math::NoDeduce<math::Vec6T<S>>& e,
                                               const math::NoDeduce<math::Vec6T<S>>& v) {
  DissipativeWrenchResultT<S> w;
  const S sin_theta = static_cast<S>(std::sin(p.theta));
  for (int part = 0; part < 2; ++part) {
    const int o = 3 * part;
    const S limit = static_cast<S>(part == 0 ? p.f_c : p.tau_c);
    const S u_min = static_cast<S>(part == 0 ? p.min_speed : p.min_rate);
    // Would-be fixture wrench, limited in norm.
    math::Vec3T<S> fk = -(p.sigma0.segment<3>(o).cast<S>().cwiseProduct(e.template segment<3>(o)) +
                          p.sigma1.segment<3>(o).cast<S>().cwiseProduct(v.template segment<3>(o)));
    const S fk_norm = fk.norm();
    if (fk_norm > limit) fk *= limit / fk_norm;
    w.fixture.template segment<3>(o) = fk;
    const math::Vec3T<S> u = v.template segment<3>(o);
    const S speed = u.norm();
    const S fn = fk.norm();
    if (!(speed > u_min) || !(fn > S(0.0))) continue;
    const math::Vec3T<S> u_hat = u / speed;
    const S f_par = fk.dot(u_hat);
    math::Vec3T<S> applied = math::Vec3T<S>::Zero();
    if (f_par < S(0.0)) applied += f_par * u_hat;  // brake motion away from the fixture
    // Energy redirection: the workless part orthogonal to the motion, near-orthogonal motion only.
    if (std::fabs(f_par) <= sin_theta * fn) applied += fk - f_par * u_hat;
    w.applied.template segment<3>(o) = applied;
  }
  w.total = w.applied - p.sigma2.cast<S>().cwiseProduct(v);
  return w;
}

template <class S>
DissipativeConstraintControllerT<S>::DissipativeConstraintControllerT(
    const lwr4::Model& model, const DissipativeConstraintParams& params)
    : model_(model.cast<S>()), params_(params), metric_(params.r_m, params.theta_m) {}

template <class S>
void DissipativeConstraintControllerT<S>::configure(const DissipativeConstraintParams& params) {
  params_ = params;
  metric_ = tp::DeviationMetricT<S>(params.r_m, params.theta_m);
}

template <class S>
void DissipativeConstraintControllerT<S>::set_task(const tp::TaskT<S>* task,
                                                   const tp::TaskParamsT<S>& sigma0) {
  tracker_.set_task(task, sigma0);
}

template <class S>
const PhriCommandT<S>& DissipativeConstraintControllerT<S>::step(const JointVectorS& q,
                                                                 const JointVectorS& qd_in) {
  JointVectorS qd;
  if (!phri_measure<S>(model_, data_, jac_, params_.gravity_compensation, q, qd_in, qd, cmd_,
                       counters_)) {
    return cmd_;
  }
  cmd_.tau = cmd_.tau_gravity - params_.d_q.cast<S>().cwiseProduct(qd);
  if (tracker_.task() == nullptr) {
    cmd_.flags |= kPhriNoTask;
    cmd_.u_task = -params_.sigma2.cast<S>().cwiseProduct(cmd_.v);
    cmd_.tau += jac_.transpose() * cmd_.u_task;
    return cmd_;
  }
  tracker_.update(cmd_.x, metric_, static_cast<S>(params_.alpha), params_.nearest);
  record_nearest_pose<S>(tracker_, cmd_, counters_);
  math::Vec6T<S> e;
  e.template head<3>() = cmd_.x.p - cmd_.x_desired.p;
  e.template tail<3>() =
      math::quat_log<S>(math::quat_error<S>(cmd_.x.q, cmd_.x_desired.q));  // theta_e k_e
  const DissipativeWrenchResultT<S> w = dissipative_wrench<S>(params_, e, cmd_.v);
  cmd_.u_task = w.total;
  cmd_.tau += jac_.transpose() * w.total;
  return cmd_;
}

template DissipativeWrenchResultT<double> dissipative_wrench<double>(
    const DissipativeConstraintParams&, const math::Vec6T<double>&, const math::Vec6T<double>&);
template DissipativeWrenchResultT<float> dissipative_wrench<float>(
    const DissipativeConstraintParams&, const math::Vec6T<float>&, const math::Vec6T<float>&);
template class GravityCompensationControllerT<double>;
template class GravityCompensationControllerT<float>;
template class DissipativeConstraintControllerT<double>;
template class DissipativeConstraintControllerT<float>;

}  // namespace control

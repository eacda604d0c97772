#include "control/virtual_constraint.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

// The float instantiation must compute in float: no silent promotion to double.
#pragma GCC diagnostic error "-Wdouble-promotion"

namespace control {

namespace tp = trajectory::phri;
namespace lwr4 = models::lwr4;

template <class S>
S transformed_error(math::NoDeduce<S> psi) {
  // seed 004 eq. (14): T = ln(1 / (1 - psi)) = -log1p(-psi) (accurate near psi = 0).
  return -std::log1p(-psi);
}

template <class S>
S transformed_error_gradient(math::NoDeduce<S> psi) {
  return S(1.0) / (S(1.0) - psi);
}

template <class S>
math::Vec6T<S> pose_error(const math::NoDeduce<math::PoseT<S>>& x,
                          const math::NoDeduce<math::PoseT<S>>& xd) {
  math::Vec6T<S> e;
  e.template head<3>() = x.p - xd.p;                                         // eq. (4)
  e.template tail<3>() = math::quat_error<S>(x.q, xd.q).template tail<3>();  // eps_e, (5), (32)
  return e;
}

template <class S>
math::Vec6T<S> weighted_pose_error(const math::NoDeduce<tp::DeviationMetricT<S>>& metric,
                                   const math::NoDeduce<math::Vec6T<S>>& e) {
  math::Vec6T<S> me;
  me.template head<3>() = (S(2.0) / metric.m_p()) * e.template head<3>();  // M6 = diag(2/m_p I3,
  me.template tail<3>() =
      (S(1.0) / (S(2.0) * metric.m_o())) * e.template tail<3>();  //       1/(2 m_o) I3)
  return me;
}

namespace {

/// Scales a 3-vector down to norm `limit` when it is longer; true when it did.
template <class S>
bool limit_norm(Eigen::Ref<math::Vec3T<S>> v, S limit) {
  const S n = v.norm();
  if (n > limit) {
    v *= limit / n;
    return true;
  }
  return false;
}

/// Largest eigenvalue of a symmetric 3 x 3 matrix (closed form).
template <class S>
S max_eigenvalue(const math::Mat3T<S>& m) {
  Eigen::SelfAdjointEigenSolver<math::Mat3T<S>> es;
  es.computeDirect(S(0.5) * (m + m.transpose()), Eigen::EigenvaluesOnly);
  return es.eigenvalues().maxCoeff();
}

/// Floor of the damping scale's denominator (a normal number of S).
template <class S>
constexpr S kTiny = S(1e-300);
template <>
constexpr float kTiny<float> = 1e-30F;

}  // namespace

template <class S>
ConstraintWrenchResultT<S> constraint_wrench(const math::NoDeduce<tp::DeviationMetricT<S>>& metric,
                                             math::NoDeduce<S> psi,
                                             const math::NoDeduce<math::Vec6T<S>>& e,
                                             const math::NoDeduce<math::Vec6T<S>>& v,
                                             const VirtualConstraintParams& params) {
  ConstraintWrenchResultT<S> w;
  // psi* must stay below 1 (eq. (8)); a measurement at or beyond psi_guard (or NaN) is
  // evaluated at psi_guard: finite T and J_T, same direction (back to the nearest pose).
  const S guard = static_cast<S>(params.psi_guard);
  S psi_used = psi;
  if (!(psi < guard)) {
    psi_used = guard;
    w.guarded = true;
  }
  psi_used = std::max(psi_used, S(0.0));
  w.psi_used = psi_used;
  w.epsilon = transformed_error<S>(psi_used);  // eq. (13)-(14)
  const S jt = transformed_error_gradient<S>(psi_used);
  if (e.allFinite()) {
    // seed 004 eq. (17), restoring part: -k T(psi*) J_T(psi*) M6 e*.
    w.restoring = -static_cast<S>(params.k) * w.epsilon * jt * weighted_pose_error<S>(metric, e);
  } else {
    w.guarded = true;
  }
  const bool f_sat =
      limit_norm<S>(w.restoring.template head<3>(), static_cast<S>(params.max_force));
  const bool t_sat =
      limit_norm<S>(w.restoring.template tail<3>(), static_cast<S>(params.max_torque));
  w.saturated = f_sat || t_sat;
  w.damping = -params.d.cast<S>().cwiseProduct(v);  // eq. (17), -D v
  w.total = w.restoring + w.damping;
  return w;
}

template <class S>
Eigen::Matrix<S, 6, 6> restoring_stiffness(const math::NoDeduce<tp::DeviationMetricT<S>>& metric,
                                           math::NoDeduce<S> psi,
                                           const math::NoDeduce<math::Vec6T<S>>& e,
                                           const VirtualConstraintParams& params) {
  const S kk = static_cast<S>(params.k);
  const S p = std::min(std::max(psi, S(0.0)), static_cast<S>(params.psi_guard));
  const S t = transformed_error<S>(p);
  const S jt = transformed_error_gradient<S>(p);
  const math::Vec6T<S> g = weighted_pose_error<S>(metric, e);
  const S eta_e = std::sqrt(std::max(S(0.0), S(1.0) - e.template tail<3>().squaredNorm()));
  Eigen::Matrix<S, 6, 6> k = kk * jt * jt * (S(1.0) + t) * (g * g.transpose());
  for (int i = 0; i < 3; ++i) {
    k(i, i) += kk * t * jt * S(2.0) / metric.m_p();
    k(3 + i, 3 + i) += kk * t * jt * eta_e / (S(4.0) * metric.m_o());
  }
  return k;
}

template <class S>
WrenchT<S> sampled_wall_damping(const math::NoDeduce<Eigen::Matrix<S, 6, 6>>& stiffness,
                                const math::NoDeduce<math::Vec6T<S>>& v, math::NoDeduce<S> gain,
                                math::NoDeduce<S> period_s,
                                const math::NoDeduce<math::Mat3T<S>>& inv_inertia_lin,
                                const math::NoDeduce<math::Mat3T<S>>& inv_inertia_ang) {
  const Eigen::Matrix<S, 6, 6> d = (S(0.5) * gain * period_s) * stiffness;
  // One explicit damping step must not reverse the velocity: T_s lambda_max(A) |D| <= 1 per
  // block (the step is stable up to 2).
  const S n_lin = max_eigenvalue<S>(d.template topLeftCorner<3, 3>());
  const S n_ang = max_eigenvalue<S>(d.template bottomRightCorner<3, 3>());
  const S a_lin = max_eigenvalue<S>(inv_inertia_lin);
  const S a_ang = max_eigenvalue<S>(inv_inertia_ang);
  const S s_lin = std::min(S(1.0), S(1.0) / std::max(period_s * a_lin * n_lin, kTiny<S>));
  const S s_ang = std::min(S(1.0), S(1.0) / std::max(period_s * a_ang * n_ang, kTiny<S>));
  // Congruence scaling D' = S D S, S = diag(sqrt(s_lin) I3, sqrt(s_ang) I3): the blocks shrink
  // by s_lin, s_ang (and the coupling by their geometric mean) and D' stays positive
  // semi-definite, so v^T D' v >= 0.
  Eigen::Matrix<S, 6, 1> sc;
  sc << math::Vec3T<S>::Constant(std::sqrt(s_lin)), math::Vec3T<S>::Constant(std::sqrt(s_ang));
  const Eigen::Matrix<S, 6, 6> ds = sc.asDiagonal() * d * sc.asDiagonal();
  WrenchT<S> w = -(ds * v);
  if (!w.allFinite()) w.setZero();
  return w;
}

template <class S>
void NearestPoseTrackerT<S>::set_task(const Task* task, const Params& sigma0) {
  task_ = task;
  sigma_ = task != nullptr ? task->clamp(sigma0) : Params::Zero();
  result_ = Result{};
  result_.sigma = sigma_;
  if (task_ != nullptr) task_->evaluate(sigma_, point_);
}

template <class S>
const typename NearestPoseTrackerT<S>::Result& NearestPoseTrackerT<S>::update(
    const math::PoseT<S>& x, const tp::DeviationMetricT<S>& metric, S alpha,
    const tp::NearestPoseSettings& settings) {
  if (task_ == nullptr) return result_;
  const Params window = tp::uniform_window<S>(*task_, alpha);
  // Window around the previous solution (Section IV; Appendix B).
  const std::int64_t t0 = clock_ != nullptr ? clock_->now_ns() : 0;
  result_ = tp::nearest_pose<S>(*task_, metric, x, sigma_, window, settings, point_);
  last_ns_ = clock_ != nullptr ? clock_->now_ns() - t0 : 0;
  sigma_ = result_.sigma;
  return result_;
}

template <class S>
bool phri_measure(const lwr4::ModelT<S>& model, lwr4::DataT<S>& data, lwr4::JacobianT<S>& jac,
                  bool gravity_compensation, const lwr4::JointVectorT<S>& q,
                  const lwr4::JointVectorT<S>& qd_in, lwr4::JointVectorT<S>& qd,
                  PhriCommandT<S>& cmd, PhriCounters& counters) {
  cmd.flags = kPhriOk;
  ++counters.steps;
  const bool q_ok = q.allFinite();
  const bool qd_ok = qd_in.allFinite();
  if (!q_ok || !qd_ok) {
    cmd.flags |= kPhriInvalidInput;
    ++counters.invalid_input;
  }
  if (!q_ok) {
    // Nothing can be computed: hold the last gravity torque, no task wrench.
    cmd.tau = cmd.tau_gravity;
    cmd.u_task.setZero();
    return false;
  }
  qd = qd_ok ? qd_in : lwr4::JointVectorT<S>::Zero();
  if (gravity_compensation) {
    cmd.tau_gravity = lwr4::gravity_torque<S>(model, data, q);  // runs the FK
  } else {
    lwr4::forward_kinematics<S>(model, data, q);
    cmd.tau_gravity.setZero();
  }
  lwr4::tool_jacobian<S>(data, jac);
  cmd.x = lwr4::tool_pose<S>(data);
  cmd.v = jac * qd;  // v = J(q) qdot, eq. (1)
  return true;
}

template <class S>
void record_nearest_pose(const NearestPoseTrackerT<S>& tracker, PhriCommandT<S>& cmd,
                         PhriCounters& counters) {
  const tp::NearestPoseResultT<S>& res = tracker.result();
  cmd.x.q = res.q_aligned;
  cmd.x_desired = tracker.point().pose;
  cmd.sigma = res.sigma;
  cmd.psi = res.psi;
  cmd.nearest_iterations = res.iterations;
  cmd.nearest_ns = tracker.last_ns();
  cmd.nearest_analytic = res.analytic;
  cmd.pos_error_m = (cmd.x.p - cmd.x_desired.p).norm();
  cmd.ang_error_rad = math::quat_angle<S>(math::quat_error<S>(cmd.x.q, cmd.x_desired.q));
  if (!res.converged) {
    cmd.flags |= kPhriNearestNotConverged;
    ++counters.nearest_not_converged;
  }
  counters.nearest_iterations_max = std::max(counters.nearest_iterations_max, res.iterations);
  if (std::isfinite(res.psi)) {
    counters.psi_max = std::max(counters.psi_max, static_cast<double>(res.psi));
  }
}

template <class S>
VirtualConstraintControllerT<S>::VirtualConstraintControllerT(const lwr4::Model& model,
                                                              const VirtualConstraintParams& params)
    : model_(model.cast<S>()), params_(params), metric_(params.r_m, params.theta_m) {}

template <class S>
void VirtualConstraintControllerT<S>::configure(const VirtualConstraintParams& params) {
  params_ = params;
  metric_ = tp::DeviationMetricT<S>(params.r_m, params.theta_m);
}

template <class S>
void VirtualConstraintControllerT<S>::set_task(const tp::TaskT<S>* task,
                                               const tp::TaskParamsT<S>& sigma0) {
  tracker_.set_task(task, sigma0);
}

template <class S>
const PhriCommandT<S>& VirtualConstraintControllerT<S>::step(const JointVectorS& q,
                                                             const JointVectorS& qd_in) {
  JointVectorS qd;
  if (!phri_measure<S>(model_, data_, jac_, params_.gravity_compensation, q, qd_in, qd, cmd_,
                       counters_)) {
    return cmd_;
  }
  // Remark 3: tau = J^T u_T - D_q qdot (+ gravity compensation).
  cmd_.tau = cmd_.tau_gravity - params_.d_q.cast<S>().cwiseProduct(qd);
  if (tracker_.task() == nullptr) {
    cmd_.flags |= kPhriNoTask;
    cmd_.u_task = -params_.d.cast<S>().cwiseProduct(cmd_.v);
    cmd_.tau += jac_.transpose() * cmd_.u_task;
    return cmd_;
  }
  tracker_.update(cmd_.x, metric_, static_cast<S>(params_.alpha), params_.nearest);
  record_nearest_pose<S>(tracker_, cmd_, counters_);

  const math::Vec6T<S> e = pose_error<S>(cmd_.x, cmd_.x_desired);  // e*
  const ConstraintWrenchResultT<S> w = constraint_wrench<S>(metric_, cmd_.psi, e, cmd_.v, params_);
  if (w.guarded) {
    cmd_.flags |= kPhriPsiGuard;
    ++counters_.psi_guard;
  }
  if (w.saturated) {
    cmd_.flags |= kPhriWrenchSaturated;
    ++counters_.wrench_saturated;
  }
  const S k = static_cast<S>(params_.k);
  cmd_.epsilon = w.epsilon;
  cmd_.storage = S(0.5) * k * w.epsilon * w.epsilon;  // potential part of (22)
  cmd_.u_task = w.total;
  if (params_.wall_damping_gain > 0.0) {
    // Inverse task-space inertia A = J M^-1 J^T (its block traces bound the damping).
    lwr4::mass_matrix<S>(model_, data_, q, mass_);
    // Column by column: Eigen's multi-column triangular solve has a (heap) blocking path.
    const Eigen::LDLT<lwr4::JointMatrixT<S>> ldlt(mass_);
    Eigen::Matrix<S, lwr4::kDof, 6> mj;
    for (int c = 0; c < 6; ++c) mj.col(c) = ldlt.solve(lwr4::JointVectorT<S>(jac_.row(c)));
    const Eigen::Matrix<S, 6, 6> a = jac_ * mj;
    const WrenchT<S> wd = sampled_wall_damping<S>(
        restoring_stiffness<S>(metric_, cmd_.psi, e, params_), cmd_.v,
        static_cast<S>(params_.wall_damping_gain), static_cast<S>(params_.period_s),
        math::Mat3T<S>(a.template topLeftCorner<3, 3>()),
        math::Mat3T<S>(a.template bottomRightCorner<3, 3>()));
    cmd_.u_task += wd;
  }
  // The whole task wrench (with the sampled-wall damping when it is on) goes to the joints.
  cmd_.tau += jac_.transpose() * cmd_.u_task;
  return cmd_;
}

#define MC_VC_INSTANTIATE(S)                                                                      \
  template S transformed_error<S>(S);                                                             \
  template S transformed_error_gradient<S>(S);                                                    \
  template math::Vec6T<S> pose_error<S>(const math::PoseT<S>&, const math::PoseT<S>&);            \
  template math::Vec6T<S> weighted_pose_error<S>(const tp::DeviationMetricT<S>&,                  \
                                                 const math::Vec6T<S>&);                          \
  template ConstraintWrenchResultT<S> constraint_wrench<S>(                                       \
      const tp::DeviationMetricT<S>&, S, const math::Vec6T<S>&, const math::Vec6T<S>&,            \
      const VirtualConstraintParams&);                                                            \
  template Eigen::Matrix<S, 6, 6> restoring_stiffness<S>(                                         \
      const tp::DeviationMetricT<S>&, S, const math::Vec6T<S>&, const VirtualConstraintParams&);  \
  template WrenchT<S> sampled_wall_damping<S>(const Eigen::Matrix<S, 6, 6>&,                      \
                                              const math::Vec6T<S>&, S, S, const math::Mat3T<S>&, \
                                              const math::Mat3T<S>&);                             \
  template bool phri_measure<S>(const lwr4::ModelT<S>&, lwr4::DataT<S>&, lwr4::JacobianT<S>&,     \
                                bool, const lwr4::JointVectorT<S>&, const lwr4::JointVectorT<S>&, \
                                lwr4::JointVectorT<S>&, PhriCommandT<S>&, PhriCounters&);         \
  template void record_nearest_pose<S>(const NearestPoseTrackerT<S>&, PhriCommandT<S>&,           \
                                       PhriCounters&);                                            \
  template class NearestPoseTrackerT<S>;                                                          \
  template class VirtualConstraintControllerT<S>;
MC_VC_INSTANTIATE(double)
MC_VC_INSTANTIATE(float)
#undef MC_VC_INSTANTIATE

}  // namespace control

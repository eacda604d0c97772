#include "control/virtual_constraint.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace control {

namespace tp = trajectory::phri;

double transformed_error(double psi) {
  // seed 004 eq. (14): T = ln(1 / (1 - psi)) = -log1p(-psi) (accurate near psi = 0).
  return -std::log1p(-psi);
}

double transformed_error_gradient(double psi) { return 1.0 / (1.0 - psi); }

math::Vec6 pose_error(const math::Pose& x, const math::Pose& xd) {
  math::Vec6 e;
  e.head<3>() = x.p - xd.p;                             // eq. (4)
  e.tail<3>() = math::quat_error(x.q, xd.q).tail<3>();  // eps_e of eq. (5), (32)
  return e;
}

math::Vec6 weighted_pose_error(const tp::DeviationMetric& metric, const math::Vec6& e) {
  math::Vec6 me;
  me.head<3>() = (2.0 / metric.m_p()) * e.head<3>();          // M6 = diag(2/m_p I3,
  me.tail<3>() = (1.0 / (2.0 * metric.m_o())) * e.tail<3>();  //           1/(2 m_o) I3)
  return me;
}

namespace {

/// Scales a 3-vector down to norm `limit` when it is longer; true when it did.
bool limit_norm(Eigen::Ref<math::Vec3> v, double limit) {
  const double n = v.norm();
  if (n > limit) {
    v *= limit / n;
    return true;
  }
  return false;
}

}  // namespace

ConstraintWrenchResult constraint_wrench(const tp::DeviationMetric& metric, double psi,
                                         const math::Vec6& e, const math::Vec6& v,
                                         const VirtualConstraintParams& params) {
  ConstraintWrenchResult w;
  // psi* must stay below 1 (eq. (8)); a measurement at or beyond psi_guard (or NaN) is
  // evaluated at psi_guard: finite T and J_T, same direction (back to the nearest pose).
  double psi_used = psi;
  if (!(psi < params.psi_guard)) {
    psi_used = params.psi_guard;
    w.guarded = true;
  }
  psi_used = std::max(psi_used, 0.0);
  w.psi_used = psi_used;
  w.epsilon = transformed_error(psi_used);  // eq. (13)-(14)
  const double jt = transformed_error_gradient(psi_used);
  if (e.allFinite()) {
    // seed 004 eq. (17), restoring part: -k T(psi*) J_T(psi*) M6 e*.
    w.restoring = -params.k * w.epsilon * jt * weighted_pose_error(metric, e);
  } else {
    w.guarded = true;
  }
  const bool f_sat = limit_norm(w.restoring.head<3>(), params.max_force);
  const bool t_sat = limit_norm(w.restoring.tail<3>(), params.max_torque);
  w.saturated = f_sat || t_sat;
  w.damping = -params.d.cwiseProduct(v);  // eq. (17), -D v
  w.total = w.restoring + w.damping;
  return w;
}

Eigen::Matrix<double, 6, 6> restoring_stiffness(const tp::DeviationMetric& metric, double psi,
                                                const math::Vec6& e,
                                                const VirtualConstraintParams& params) {
  const double p = std::min(std::max(psi, 0.0), params.psi_guard);
  const double t = transformed_error(p);
  const double jt = transformed_error_gradient(p);
  const math::Vec6 g = weighted_pose_error(metric, e);
  const double eta_e = std::sqrt(std::max(0.0, 1.0 - e.tail<3>().squaredNorm()));
  Eigen::Matrix<double, 6, 6> k = params.k * jt * jt * (1.0 + t) * (g * g.transpose());
  for (int i = 0; i < 3; ++i) {
    k(i, i) += params.k * t * jt * 2.0 / metric.m_p();
    k(3 + i, 3 + i) += params.k * t * jt * eta_e / (4.0 * metric.m_o());
  }
  return k;
}

namespace {

/// Largest eigenvalue of a symmetric 3 x 3 matrix (closed form).
double max_eigenvalue(const math::Mat3& m) {
  Eigen::SelfAdjointEigenSolver<math::Mat3> es;
  es.computeDirect(0.5 * (m + m.transpose()), Eigen::EigenvaluesOnly);
  return es.eigenvalues().maxCoeff();
}

}  // namespace

Wrench sampled_wall_damping(const Eigen::Matrix<double, 6, 6>& stiffness, const math::Vec6& v,
                            double gain, double period_s, const math::Mat3& inv_inertia_lin,
                            const math::Mat3& inv_inertia_ang) {
  const Eigen::Matrix<double, 6, 6> d = (0.5 * gain * period_s) * stiffness;
  // One explicit damping step must not reverse the velocity: T_s lambda_max(A) |D| <= 1 per
  // block (the step is stable up to 2).
  const double n_lin = max_eigenvalue(d.topLeftCorner<3, 3>());
  const double n_ang = max_eigenvalue(d.bottomRightCorner<3, 3>());
  const double a_lin = max_eigenvalue(inv_inertia_lin);
  const double a_ang = max_eigenvalue(inv_inertia_ang);
  const double s_lin = std::min(1.0, 1.0 / std::max(period_s * a_lin * n_lin, 1e-300));
  const double s_ang = std::min(1.0, 1.0 / std::max(period_s * a_ang * n_ang, 1e-300));
  // Congruence scaling D' = S D S, S = diag(sqrt(s_lin) I3, sqrt(s_ang) I3): the blocks shrink
  // by s_lin, s_ang (and the coupling by their geometric mean) and D' stays positive
  // semi-definite, so v^T D' v >= 0.
  Eigen::Matrix<double, 6, 1> sc;
  sc << math::Vec3::Constant(std::sqrt(s_lin)), math::Vec3::Constant(std::sqrt(s_ang));
  const Eigen::Matrix<double, 6, 6> ds = sc.asDiagonal() * d * sc.asDiagonal();
  Wrench w = -(ds * v);
  if (!w.allFinite()) w.setZero();
  return w;
}

void NearestPoseTracker::set_task(const tp::Task* task, const tp::TaskParams& sigma0) {
  task_ = task;
  sigma_ = task != nullptr ? task->clamp(sigma0) : tp::TaskParams::Zero();
  result_ = tp::NearestPoseResult{};
  result_.sigma = sigma_;
  if (task_ != nullptr) task_->evaluate(sigma_, point_);
}

const tp::NearestPoseResult& NearestPoseTracker::update(const math::Pose& x,
                                                        const tp::DeviationMetric& metric,
                                                        double alpha,
                                                        const tp::NearestPoseSettings& settings) {
  if (task_ == nullptr) return result_;
  const tp::TaskParams window = tp::uniform_window(*task_, alpha);
  // Window around the previous solution (Section IV; Appendix B).
  const std::int64_t t0 = clock_ != nullptr ? clock_->now_ns() : 0;
  result_ = tp::nearest_pose(*task_, metric, x, sigma_, window, settings, point_);
  last_ns_ = clock_ != nullptr ? clock_->now_ns() - t0 : 0;
  sigma_ = result_.sigma;
  return result_;
}

bool phri_measure(const models::lwr4::Model& model, models::lwr4::Data& data,
                  models::lwr4::Jacobian& jac, bool gravity_compensation, const JointVector& q,
                  const JointVector& qd_in, JointVector& qd, PhriCommand& cmd,
                  PhriCounters& counters) {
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
  qd = qd_ok ? qd_in : JointVector::Zero();
  if (gravity_compensation) {
    cmd.tau_gravity = models::lwr4::gravity_torque(model, data, q);  // runs the FK
  } else {
    models::lwr4::forward_kinematics(model, data, q);
    cmd.tau_gravity.setZero();
  }
  models::lwr4::tool_jacobian(data, jac);
  cmd.x = models::lwr4::tool_pose(data);
  cmd.v = jac * qd;  // v = J(q) qdot, eq. (1)
  return true;
}

void record_nearest_pose(const NearestPoseTracker& tracker, PhriCommand& cmd,
                         PhriCounters& counters) {
  const tp::NearestPoseResult& res = tracker.result();
  cmd.x.q = res.q_aligned;
  cmd.x_desired = tracker.point().pose;
  cmd.sigma = res.sigma;
  cmd.psi = res.psi;
  cmd.nearest_iterations = res.iterations;
  cmd.nearest_ns = tracker.last_ns();
  cmd.nearest_analytic = res.analytic;
  cmd.pos_error_m = (cmd.x.p - cmd.x_desired.p).norm();
  cmd.ang_error_rad = math::quat_angle(math::quat_error(cmd.x.q, cmd.x_desired.q));
  if (!res.converged) {
    cmd.flags |= kPhriNearestNotConverged;
    ++counters.nearest_not_converged;
  }
  counters.nearest_iterations_max = std::max(counters.nearest_iterations_max, res.iterations);
  if (std::isfinite(res.psi)) counters.psi_max = std::max(counters.psi_max, res.psi);
}

VirtualConstraintController::VirtualConstraintController(const models::lwr4::Model& model,
                                                         const VirtualConstraintParams& params)
    : model_(model), params_(params), metric_(params.r_m, params.theta_m) {}

void VirtualConstraintController::configure(const VirtualConstraintParams& params) {
  params_ = params;
  metric_ = tp::DeviationMetric(params.r_m, params.theta_m);
}

void VirtualConstraintController::set_task(const tp::Task* task, const tp::TaskParams& sigma0) {
  tracker_.set_task(task, sigma0);
}

const PhriCommand& VirtualConstraintController::step(const JointVector& q,
                                                     const JointVector& qd_in) {
  JointVector qd;
  if (!phri_measure(model_, data_, jac_, params_.gravity_compensation, q, qd_in, qd, cmd_,
                    counters_)) {
    return cmd_;
  }
  // Remark 3: tau = J^T u_T - D_q qdot (+ gravity compensation).
  cmd_.tau = cmd_.tau_gravity - params_.d_q.cwiseProduct(qd);
  if (tracker_.task() == nullptr) {
    cmd_.flags |= kPhriNoTask;
    cmd_.u_task = -params_.d.cwiseProduct(cmd_.v);
    cmd_.tau += jac_.transpose() * cmd_.u_task;
    return cmd_;
  }
  tracker_.update(cmd_.x, metric_, params_.alpha, params_.nearest);
  record_nearest_pose(tracker_, cmd_, counters_);

  const math::Vec6 e = pose_error(cmd_.x, cmd_.x_desired);  // e*
  const ConstraintWrenchResult w = constraint_wrench(metric_, cmd_.psi, e, cmd_.v, params_);
  if (w.guarded) {
    cmd_.flags |= kPhriPsiGuard;
    ++counters_.psi_guard;
  }
  if (w.saturated) {
    cmd_.flags |= kPhriWrenchSaturated;
    ++counters_.wrench_saturated;
  }
  cmd_.epsilon = w.epsilon;
  cmd_.storage = 0.5 * params_.k * w.epsilon * w.epsilon;  // potential part of (22)
  cmd_.u_task = w.total;
  if (params_.wall_damping_gain > 0.0) {
    // Inverse task-space inertia A = J M^-1 J^T (its block traces bound the damping).
    models::lwr4::mass_matrix(model_, data_, q, mass_);
    // Column by column: Eigen's multi-column triangular solve has a (heap) blocking path.
    const Eigen::LDLT<models::lwr4::JointMatrix> ldlt(mass_);
    Eigen::Matrix<double, models::lwr4::kDof, 6> mj;
    for (int c = 0; c < 6; ++c) mj.col(c) = ldlt.solve(models::lwr4::JointVector(jac_.row(c)));
    const Eigen::Matrix<double, 6, 6> a = jac_ * mj;
    const Wrench wd = sampled_wall_damping(restoring_stiffness(metric_, cmd_.psi, e, params_),
                                           cmd_.v, params_.wall_damping_gain, params_.period_s,
                                           math::Mat3(a.topLeftCorner<3, 3>()),
                                           math::Mat3(a.bottomRightCorner<3, 3>()));
    cmd_.u_task += wd;
  }
  // The whole task wrench (with the sampled-wall damping when it is on) goes to the joints.
  cmd_.tau += jac_.transpose() * cmd_.u_task;
  return cmd_;
}

}  // namespace control

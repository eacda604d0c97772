// Passive virtual-constraint pHRI controller of seed 004 (Papageorgiou et al., "A Passive pHRI
// Controller for Assisting the User in Partially Known Tasks"), "GAC" in the seed, for the
// KUKA LWR4+ (firmware model models::lwr4) at 1 kHz:
//
//   x = FK(q), v = J(q) qdot                                 (eq. (1), geometric Jacobian)
//   sigma* = nearest desired pose of the task                (eq. (7)-(11), trajectory/phri)
//   psi* = psi(x, sigma*)                                    (eq. (6))
//   epsilon = T(psi*) = ln(1 / (1 - psi*)),  J_T = 1 / (1 - psi*)     (eq. (13)-(14))
//   u_T = -k T(psi*) J_T(psi*) M6 e* - D v,  M6 = diag(2/m_p I3, 1/(2 m_o) I3),
//         e* = [e_p*; eps_e*]                                (eq. (17), (12))
//   tau = g(q) + J^T u_T - D_q qdot                          (Remark 3, redundant arm; the arm is
//                                                             gravity compensated by the firmware)
//
// The guarantee psi* < 1 holds for the continuous closed loop (Theorem 1). A measurement can
// still put psi* at or beyond 1 (sensor glitch, a stiff environment, sampling, a solver
// failure). Then T and J_T, undefined or infinite there, are evaluated at psi_guard < 1 instead
// (default 0.999), so the restoring wrench keeps its direction back towards the nearest desired
// pose; its force and torque parts are further limited to max_force / max_torque (norms).
// Both events are counted (PhriCounters) and flagged in the command (kPhriPsiGuard,
// kPhriWrenchSaturated) for the runtime to log; the command stays finite and bounded. Non-finite
// joint measurements give kPhriInvalidInput: non-finite qdot is treated as zero; non-finite q
// holds the last gravity torque and applies no task wrench.
//
// Sampling: near psi* = 1 the law is a very stiff virtual wall (its stiffness grows like
// J_T^2). Theorem 1 is a continuous-time result; at 1 kHz the sampled wall is not passive by
// itself (the classic virtual-wall condition b > K T / 2) and relies on damping in the loop -
// the arm's joint friction, the hand - to keep psi* inside (tests/phri, closed-loop tests: a
// free 3 kg body at 1 kHz stays inside for step pushes up to 100 N with 30 N s/m of friction,
// and up to 150 N without limits or friction when the law runs at 10 kHz). The optional
// sampled-wall damping (wall_damping_gain) supplies that damping from the law itself.
//
// Heap-free; one step runs the forward kinematics, the Jacobian, the nearest-pose search and the
// gravity model.
//
// Scalar type (issue 8): the law, its task-space pieces, the tracker and the command are
// templates on the scalar S (VirtualConstraintControllerT<S>, constraint_wrench<S>(...),
// PhriCommandT<S>), instantiated for double and float in virtual_constraint.cpp, which computes
// float in float (-Wdouble-promotion is an error there). The names of before
// (VirtualConstraintController, PhriCommand, constraint_wrench(...), ...) are the double
// versions, the same arithmetic expression for expression. Parameters stay double
// (VirtualConstraintParams, the model as built by make_lwr4_model()): the model and the metric's
// constants are rounded to S once, the gains at their use; the counters, the clock and the
// search duration are not scalar-typed. The float law runs on a float task (TaskT<float>).
#pragma once

#include <cstdint>

#include "math/se3.hpp"
#include "models/lwr4.hpp"
#include "trajectory/nearest_pose.hpp"
#include "trajectory/phri_task.hpp"

namespace control {

using JointVector = models::lwr4::JointVector;
using Wrench = math::Vec6;
template <class S>
using WrenchT = math::Vec6T<S>;

/// Status bits of one step (PhriCommand::flags).
enum PhriFlag : std::uint16_t {
  kPhriOk = 0,
  kPhriPsiGuard = 1U << 0,             ///< psi* >= psi_guard: T, J_T evaluated at psi_guard
  kPhriWrenchSaturated = 1U << 1,      ///< restoring force or torque limited to its maximum
  kPhriInvalidInput = 1U << 2,         ///< non-finite q or qdot
  kPhriNearestNotConverged = 1U << 3,  ///< the LM search hit its iteration cap
  kPhriNoTask = 1U << 4,               ///< no task set: gravity compensation and damping only
};

/// Cumulative counters (never reset by step()).
struct PhriCounters {
  std::uint32_t steps = 0;
  std::uint32_t psi_guard = 0;
  std::uint32_t wrench_saturated = 0;
  std::uint32_t invalid_input = 0;
  std::uint32_t nearest_not_converged = 0;
  int nearest_iterations_max = 0;
  double psi_max = 0.0;  ///< largest psi* seen (finite values)
};

/// Optional time source for measuring the nearest-pose search of each step (a firmware image
/// passes its platform clock; the measurement goes to the log and the run summary, never into
/// the law).
class PhriClock {
 public:
  [[nodiscard]] virtual std::int64_t now_ns() = 0;

 protected:
  PhriClock() = default;
  PhriClock(const PhriClock&) = default;
  PhriClock& operator=(const PhriClock&) = default;
  ~PhriClock() = default;
};

/// Everything one step computed (for the drives and for the log).
template <class S>
struct PhriCommandT {
  models::lwr4::JointVectorT<S> tau = models::lwr4::JointVectorT<S>::Zero();          ///< [N m]
  models::lwr4::JointVectorT<S> tau_gravity = models::lwr4::JointVectorT<S>::Zero();  ///< g(q)
  WrenchT<S> u_task = WrenchT<S>::Zero();     ///< u_T (eq. (17)) or the baseline's wrench
  math::PoseT<S> x{};                         ///< tool pose (quaternion aligned to x_d)
  math::PoseT<S> x_desired{};                 ///< x_d(sigma*)
  math::Vec6T<S> v = math::Vec6T<S>::Zero();  ///< tool velocity J qdot
  trajectory::phri::TaskParamsT<S> sigma = trajectory::phri::TaskParamsT<S>::Zero();  ///< sigma*
  S psi = S(0);            ///< psi* (measured; may reach or pass 1)
  S epsilon = S(0);        ///< T(psi*) as used (psi clamped to psi_guard)
  S storage = S(0);        ///< 1/2 k epsilon^2, the potential part of the storage function
  S pos_error_m = S(0);    ///< |e_p*|
  S ang_error_rad = S(0);  ///< angle of Q_e*
  int nearest_iterations = 0;
  std::int64_t nearest_ns = 0;  ///< duration of the search (0 without a PhriClock)
  bool nearest_analytic = false;
  std::uint16_t flags = kPhriOk;
};
using PhriCommand = PhriCommandT<double>;

/// Parameters; the defaults are the seed's cutting-task values (Section VI-A).
struct VirtualConstraintParams {
  double r_m = 0.01;                         ///< [m]
  double theta_m = 5.0 * math::kPi / 180.0;  ///< [rad]
  double k = 0.5;                            ///< gain of (17)
  math::Vec6 d = math::Vec6::Constant(1.1);  ///< D, diagonal (N s/m, N m s/rad)
  JointVector d_q = JointVector::Zero();     ///< D_q, diagonal [N m s/rad] (negligible in the seed)
  double alpha = 0.05;                       ///< nearest-pose window, every parameter
  trajectory::phri::NearestPoseSettings nearest{};
  double psi_guard = 0.999;  ///< T and J_T are never evaluated beyond this
  /// Limits of the restoring force / torque norms: above what the LWR4+'s drives deliver at
  /// the tool, so in normal operation the drives' effort limits bind first; they keep the
  /// guarded response bounded. psi* < 1 is only guaranteed while the wrench the law asks for
  /// stays below them.
  double max_force = 1000.0;  ///< [N]
  double max_torque = 100.0;  ///< [N m]
  bool gravity_compensation = true;
  /// Sampled-wall damping (this project's addition, off by default = the seed's law): extra
  /// damping D_s = gain (T_s / 2) K(psi*) with K the local stiffness of the restoring term
  /// (restoring_stiffness()), the classic condition for a sampled virtual wall to stay passive,
  /// limited so that the damping itself stays stable at the sampling period (it uses the
  /// model's task-space inertia). Only adds dissipation (v^T D_s v >= 0), so Theorem 1 still
  /// holds; vanishes as T_s -> 0. 1.0 is the classic level (tests/phri: on a free 3 kg body
  /// at 1 kHz with no friction, step pushes of 250 N stay inside with it, 150 N do not without).
  double wall_damping_gain = 0.0;
  double period_s = 1e-3;  ///< T_s, the control period [s]
};

// ---------------------------------------------------------------------------------------------
// The law in task space (usable without the arm).
// ---------------------------------------------------------------------------------------------

/// T(psi) = ln(1 / (1 - psi)) (seed 004 eq. (14)), for psi in [0, 1).
template <class S>
[[nodiscard]] S transformed_error(math::NoDeduce<S> psi);
/// J_T(psi) = dT/dpsi = 1 / (1 - psi) (eq. (15)).
template <class S>
[[nodiscard]] S transformed_error_gradient(math::NoDeduce<S> psi);

/// e* = [e_p; eps_e] (below eq. (12)): e_p = p - p_d, eps_e the vector part of Q * Q_d^-1
/// (eq. (32)); x.q should be aligned to x_d.q.
template <class S>
[[nodiscard]] math::Vec6T<S> pose_error(const math::NoDeduce<math::PoseT<S>>& x,
                                        const math::NoDeduce<math::PoseT<S>>& xd);

/// M6 e (M6 = diag(2/m_p I3, 1/(2 m_o) I3)): v^T M6 e* is the first term of psi* dot, eq. (12).
template <class S>
[[nodiscard]] math::Vec6T<S> weighted_pose_error(
    const math::NoDeduce<trajectory::phri::DeviationMetricT<S>>& metric,
    const math::NoDeduce<math::Vec6T<S>>& e);

template <class S>
struct ConstraintWrenchResultT {
  WrenchT<S> restoring = WrenchT<S>::Zero();  ///< -k T J_T M6 e* (after the guard and the limits)
  WrenchT<S> damping = WrenchT<S>::Zero();    ///< -D v
  WrenchT<S> total = WrenchT<S>::Zero();      ///< u_T
  S psi_used = S(0);                          ///< min(psi, psi_guard)
  S epsilon = S(0);                           ///< T(psi_used)
  bool guarded = false;
  bool saturated = false;
};
using ConstraintWrenchResult = ConstraintWrenchResultT<double>;

/// u_T of eq. (17) with the guard and limits described at the top of this file (the gains and
/// limits of `params` rounded to S).
template <class S>
[[nodiscard]] ConstraintWrenchResultT<S> constraint_wrench(
    const math::NoDeduce<trajectory::phri::DeviationMetricT<S>>& metric, math::NoDeduce<S> psi,
    const math::NoDeduce<math::Vec6T<S>>& e, const math::NoDeduce<math::Vec6T<S>>& v,
    const VirtualConstraintParams& params);

/// Local stiffness K = -d(restoring)/dx of the term -k T J_T M6 e* (6 x 6, in the coordinates of
/// v, sigma* held): the Hessian of the potential 1/2 k T(psi)^2,
/// K = k J_T^2 (1 + T) g g^T + k T J_T diag(2/m_p I3, eta_e / (4 m_o) I3), g = M6 e*,
/// with d(T J_T)/dpsi = J_T^2 (1 + T) and the Hessian of psi in a world-frame rotation
/// eta_e / (4 m_o) I3 (symmetric part). psi is clamped to [0, psi_guard].
template <class S>
[[nodiscard]] Eigen::Matrix<S, 6, 6> restoring_stiffness(
    const math::NoDeduce<trajectory::phri::DeviationMetricT<S>>& metric, math::NoDeduce<S> psi,
    const math::NoDeduce<math::Vec6T<S>>& e, const VirtualConstraintParams& params);

/// Sampled-wall damping wrench -D_s v, D_s = gain (T_s / 2) K; the translational and rotational
/// parts are scaled down (congruently: D_s stays positive semi-definite) so that one explicit
/// damping step cannot reverse the velocity, T_s lambda_max(A_pp) |D_s,pp| <= 1 and the same for
/// the rotational block, with A = J M^-1 J^T the inverse task-space inertia (its translational
/// [1/kg] and rotational [1/(kg m^2)] diagonal blocks given).
template <class S>
[[nodiscard]] WrenchT<S> sampled_wall_damping(
    const math::NoDeduce<Eigen::Matrix<S, 6, 6>>& stiffness,
    const math::NoDeduce<math::Vec6T<S>>& v, math::NoDeduce<S> gain, math::NoDeduce<S> period_s,
    const math::NoDeduce<math::Mat3T<S>>& inv_inertia_lin,
    const math::NoDeduce<math::Mat3T<S>>& inv_inertia_ang);

// The double names of before.
[[nodiscard]] inline double transformed_error(double psi) { return transformed_error<double>(psi); }
[[nodiscard]] inline double transformed_error_gradient(double psi) {
  return transformed_error_gradient<double>(psi);
}
[[nodiscard]] inline math::Vec6 pose_error(const math::Pose& x, const math::Pose& xd) {
  return pose_error<double>(x, xd);
}
[[nodiscard]] inline math::Vec6 weighted_pose_error(const trajectory::phri::DeviationMetric& metric,
                                                    const math::Vec6& e) {
  return weighted_pose_error<double>(metric, e);
}
[[nodiscard]] inline ConstraintWrenchResult constraint_wrench(
    const trajectory::phri::DeviationMetric& metric, double psi, const math::Vec6& e,
    const math::Vec6& v, const VirtualConstraintParams& params) {
  return constraint_wrench<double>(metric, psi, e, v, params);
}
[[nodiscard]] inline Eigen::Matrix<double, 6, 6> restoring_stiffness(
    const trajectory::phri::DeviationMetric& metric, double psi, const math::Vec6& e,
    const VirtualConstraintParams& params) {
  return restoring_stiffness<double>(metric, psi, e, params);
}
[[nodiscard]] inline Wrench sampled_wall_damping(const Eigen::Matrix<double, 6, 6>& stiffness,
                                                 const math::Vec6& v, double gain, double period_s,
                                                 const math::Mat3& inv_inertia_lin,
                                                 const math::Mat3& inv_inertia_ang) {
  return sampled_wall_damping<double>(stiffness, v, gain, period_s, inv_inertia_lin,
                                      inv_inertia_ang);
}

// ---------------------------------------------------------------------------------------------
// Nearest-pose bookkeeping shared by the task-aware controllers.
// ---------------------------------------------------------------------------------------------

/// Holds the task, the previous solution sigma*_{k-1} (the window's centre) and the search
/// scratch.
template <class S>
class NearestPoseTrackerT {
 public:
  using Task = trajectory::phri::TaskT<S>;
  using Params = trajectory::phri::TaskParamsT<S>;
  using Result = trajectory::phri::NearestPoseResultT<S>;

  /// The task must outlive the tracker (or the next set_task()). sigma0: x_d(sigma0) = x_0.
  void set_task(const Task* task, const Params& sigma0);
  [[nodiscard]] const Task* task() const { return task_; }
  [[nodiscard]] const Params& sigma() const { return sigma_; }

  /// One search from the previous solution; stores and returns the new one.
  const Result& update(const math::PoseT<S>& x, const trajectory::phri::DeviationMetricT<S>& metric,
                       S alpha, const trajectory::phri::NearestPoseSettings& settings);
  /// x_d(sigma*) and its derivative after update().
  [[nodiscard]] const trajectory::phri::TaskPointT<S>& point() const { return point_; }
  [[nodiscard]] const Result& result() const { return result_; }
  /// Time source for the search duration (nullptr: not measured).
  void set_clock(PhriClock* clock) { clock_ = clock; }
  /// Duration of the last update()'s search [ns] (0 without a clock).
  [[nodiscard]] std::int64_t last_ns() const { return last_ns_; }

 private:
  PhriClock* clock_ = nullptr;
  std::int64_t last_ns_ = 0;
  const Task* task_ = nullptr;
  Params sigma_ = Params::Zero();
  trajectory::phri::TaskPointT<S> point_{};
  Result result_{};
};
using NearestPoseTracker = NearestPoseTrackerT<double>;

// ---------------------------------------------------------------------------------------------
// The controller (GAC).
// ---------------------------------------------------------------------------------------------

template <class S>
class VirtualConstraintControllerT {
 public:
  using Scalar = S;
  using JointVectorS = models::lwr4::JointVectorT<S>;
  using Command = PhriCommandT<S>;

  /// The model in double, rounded to S once.
  VirtualConstraintControllerT(const models::lwr4::Model& model,
                               const VirtualConstraintParams& params);

  /// New parameters (r_m, theta_m, gains, window...); the task and sigma* are kept.
  void configure(const VirtualConstraintParams& params);
  [[nodiscard]] const VirtualConstraintParams& params() const { return params_; }

  /// The task to assist (must outlive its use) and the start parameter sigma0 with
  /// x_d(sigma0) = x_0 (Section IV). Also used at the folding phase switch.
  void set_task(const trajectory::phri::TaskT<S>* task,
                const trajectory::phri::TaskParamsT<S>& sigma0);

  /// One control step from the measured joint angles and rates.
  const Command& step(const JointVectorS& q, const JointVectorS& qd);

  [[nodiscard]] const Command& command() const { return cmd_; }
  [[nodiscard]] const PhriCounters& counters() const { return counters_; }
  [[nodiscard]] const trajectory::phri::DeviationMetricT<S>& metric() const { return metric_; }
  [[nodiscard]] const models::lwr4::ModelT<S>& model() const { return model_; }
  /// Measure the nearest-pose search of every step with `clock` (PhriCommand::nearest_ns).
  void set_clock(PhriClock* clock) { tracker_.set_clock(clock); }

 private:
  models::lwr4::ModelT<S> model_;
  VirtualConstraintParams params_;
  trajectory::phri::DeviationMetricT<S> metric_;
  models::lwr4::DataT<S> data_{};
  models::lwr4::JacobianT<S> jac_ = models::lwr4::JacobianT<S>::Zero();
  models::lwr4::JointMatrixT<S> mass_ = models::lwr4::JointMatrixT<S>::Zero();
  NearestPoseTrackerT<S> tracker_{};
  Command cmd_{};
  PhriCounters counters_{};
};

/// Shared pieces of a step: joint measurements checked, gravity, pose, velocity. Returns false
/// when q is not finite (cmd.tau then holds the previous gravity torque).
template <class S>
bool phri_measure(const models::lwr4::ModelT<S>& model, models::lwr4::DataT<S>& data,
                  models::lwr4::JacobianT<S>& jac, bool gravity_compensation,
                  const models::lwr4::JointVectorT<S>& q,
                  const models::lwr4::JointVectorT<S>& qd_in, models::lwr4::JointVectorT<S>& qd,
                  PhriCommandT<S>& cmd, PhriCounters& counters);

/// The nearest pose of `tracker` into the command (x aligned, x_d, sigma*, psi*, errors,
/// iterations) and the counters (iteration maximum, psi maximum, non-converged searches).
template <class S>
void record_nearest_pose(const NearestPoseTrackerT<S>& tracker, PhriCommandT<S>& cmd,
                         PhriCounters& counters);

extern template class NearestPoseTrackerT<double>;
extern template class NearestPoseTrackerT<float>;
extern template class VirtualConstraintControllerT<double>;
extern template class VirtualConstraintControllerT<float>;

using VirtualConstraintController = VirtualConstraintControllerT<double>;

}  // namespace control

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
#pragma once

#include <cstdint>

#include "math/se3.hpp"
#include "models/lwr4.hpp"
#include "trajectory/nearest_pose.hpp"
#include "trajectory/phri_task.hpp"

namespace control {

using JointVector = models::lwr4::JointVector;
using Wrench = math::Vec6;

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
struct PhriCommand {
  JointVector tau = JointVector::Zero();          ///< joint torque command [N m]
  JointVector tau_gravity = JointVector::Zero();  ///< g(q) part
  Wrench u_task = Wrench::Zero();                 ///< u_T (eq. (17)) or the baseline's wrench
  math::Pose x{};                                 ///< tool pose (quaternion aligned to x_d)
  math::Pose x_desired{};                         ///< x_d(sigma*)
  math::Vec6 v = math::Vec6::Zero();              ///< tool velocity J qdot
  trajectory::phri::TaskParams sigma = trajectory::phri::TaskParams::Zero();  ///< sigma*
  double psi = 0.0;            ///< psi* (measured; may reach or pass 1)
  double epsilon = 0.0;        ///< T(psi*) as used (psi clamped to psi_guard)
  double storage = 0.0;        ///< 1/2 k epsilon^2, the potential part of the storage function
  double pos_error_m = 0.0;    ///< |e_p*|
  double ang_error_rad = 0.0;  ///< angle of Q_e*
  int nearest_iterations = 0;
  std::int64_t nearest_ns = 0;  ///< duration of the search (0 without a PhriClock)
  bool nearest_analytic = false;
  std::uint16_t flags = kPhriOk;
};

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
[[nodiscard]] double transformed_error(double psi);
/// J_T(psi) = dT/dpsi = 1 / (1 - psi) (eq. (15)).
[[nodiscard]] double transformed_error_gradient(double psi);

/// e* = [e_p; eps_e] (below eq. (12)): e_p = p - p_d, eps_e the vector part of Q * Q_d^-1
/// (eq. (32)); x.q should be aligned to x_d.q.
[[nodiscard]] math::Vec6 pose_error(const math::Pose& x, const math::Pose& xd);

/// M6 e (M6 = diag(2/m_p I3, 1/(2 m_o) I3)): v^T M6 e* is the first term of psi* dot, eq. (12).
[[nodiscard]] math::Vec6 weighted_pose_error(const trajectory::phri::DeviationMetric& metric,
                                             const math::Vec6& e);

struct ConstraintWrenchResult {
  Wrench restoring = Wrench::Zero();  ///< -k T J_T M6 e* (after the guard and the limits)
  Wrench damping = Wrench::Zero();    ///< -D v
  Wrench total = Wrench::Zero();      ///< u_T
  double psi_used = 0.0;              ///< min(psi, psi_guard)
  double epsilon = 0.0;               ///< T(psi_used)
  bool guarded = false;
  bool saturated = false;
};

/// u_T of eq. (17) with the guard and limits described at the top of this file.
[[nodiscard]] ConstraintWrenchResult constraint_wrench(
    const trajectory::phri::DeviationMetric& metric, double psi, const math::Vec6& e,
    const math::Vec6& v, const VirtualConstraintParams& params);

/// Local stiffness K = -d(restoring)/dx of the term -k T J_T M6 e* (6 x 6, in the coordinates of
/// v, sigma* held): the Hessian of the potential 1/2 k T(psi)^2,
/// K = k J_T^2 (1 + T) g g^T + k T J_T diag(2/m_p I3, eta_e / (4 m_o) I3), g = M6 e*,
/// with d(T J_T)/dpsi = J_T^2 (1 + T) and the Hessian of psi in a world-frame rotation
/// eta_e / (4 m_o) I3 (symmetric part). psi is clamped to [0, psi_guard].
[[nodiscard]] Eigen::Matrix<double, 6, 6> restoring_stiffness(
    const trajectory::phri::DeviationMetric& metric, double psi, const math::Vec6& e,
    const VirtualConstraintParams& params);

/// Sampled-wall damping wrench -D_s v, D_s = gain (T_s / 2) K; the translational and rotational
/// parts are scaled down (congruently: D_s stays positive semi-definite) so that one explicit
/// damping step cannot reverse the velocity, T_s lambda_max(A_pp) |D_s,pp| <= 1 and the same for
/// the rotational block, with A = J M^-1 J^T the inverse task-space inertia (its translational
/// [1/kg] and rotational [1/(kg m^2)] diagonal blocks given).
[[nodiscard]] Wrench sampled_wall_damping(const Eigen::Matrix<double, 6, 6>& stiffness,
                                          const math::Vec6& v, double gain, double period_s,
                                          const math::Mat3& inv_inertia_lin,
                                          const math::Mat3& inv_inertia_ang);

// ---------------------------------------------------------------------------------------------
// Nearest-pose bookkeeping shared by the task-aware controllers.
// ---------------------------------------------------------------------------------------------

/// Holds the task, the previous solution sigma*_{k-1} (the window's centre) and the search
/// scratch.
class NearestPoseTracker {
 public:
  /// The task must outlive the tracker (or the next set_task()). sigma0: x_d(sigma0) = x_0.
  void set_task(const trajectory::phri::Task* task, const trajectory::phri::TaskParams& sigma0);
  [[nodiscard]] const trajectory::phri::Task* task() const { return task_; }
  [[nodiscard]] const trajectory::phri::TaskParams& sigma() const { return sigma_; }

  /// One search from the previous solution; stores and returns the new one.
  const trajectory::phri::NearestPoseResult& update(
      const math::Pose& x, const trajectory::phri::DeviationMetric& metric, double alpha,
      const trajectory::phri::NearestPoseSettings& settings);
  /// x_d(sigma*) and its derivative after update().
  [[nodiscard]] const trajectory::phri::TaskPoint& point() const { return point_; }
  [[nodiscard]] const trajectory::phri::NearestPoseResult& result() const { return result_; }
  /// Time source for the search duration (nullptr: not measured).
  void set_clock(PhriClock* clock) { clock_ = clock; }
  /// Duration of the last update()'s search [ns] (0 without a clock).
  [[nodiscard]] std::int64_t last_ns() const { return last_ns_; }

 private:
  PhriClock* clock_ = nullptr;
  std::int64_t last_ns_ = 0;
  const trajectory::phri::Task* task_ = nullptr;
  trajectory::phri::TaskParams sigma_ = trajectory::phri::TaskParams::Zero();
  trajectory::phri::TaskPoint point_{};
  trajectory::phri::NearestPoseResult result_{};
};

// ---------------------------------------------------------------------------------------------
// The controller (GAC).
// ---------------------------------------------------------------------------------------------

class VirtualConstraintController {
 public:
  VirtualConstraintController(const models::lwr4::Model& model,
                              const VirtualConstraintParams& params);

  /// New parameters (r_m, theta_m, gains, window...); the task and sigma* are kept.
  void configure(const VirtualConstraintParams& params);
  [[nodiscard]] const VirtualConstraintParams& params() const { return params_; }

  /// The task to assist (must outlive its use) and the start parameter sigma0 with
  /// x_d(sigma0) = x_0 (Section IV). Also used at the folding phase switch.
  void set_task(const trajectory::phri::Task* task, const trajectory::phri::TaskParams& sigma0);

  /// One control step from the measured joint angles and rates.
  const PhriCommand& step(const JointVector& q, const JointVector& qd);

  [[nodiscard]] const PhriCommand& command() const { return cmd_; }
  [[nodiscard]] const PhriCounters& counters() const { return counters_; }
  [[nodiscard]] const trajectory::phri::DeviationMetric& metric() const { return metric_; }
  [[nodiscard]] const models::lwr4::Model& model() const { return model_; }
  /// Measure the nearest-pose search of every step with `clock` (PhriCommand::nearest_ns).
  void set_clock(PhriClock* clock) { tracker_.set_clock(clock); }

 private:
  models::lwr4::Model model_;
  VirtualConstraintParams params_;
  trajectory::phri::DeviationMetric metric_;
  models::lwr4::Data data_{};
  models::lwr4::Jacobian jac_ = models::lwr4::Jacobian::Zero();
  models::lwr4::JointMatrix mass_ = models::lwr4::JointMatrix::Zero();
  NearestPoseTracker tracker_{};
  PhriCommand cmd_{};
  PhriCounters counters_{};
};

/// Shared pieces of a step: joint measurements checked, gravity, pose, velocity. Returns false
/// when q is not finite (cmd.tau then holds the previous gravity torque).
bool phri_measure(const models::lwr4::Model& model, models::lwr4::Data& data,
                  models::lwr4::Jacobian& jac, bool gravity_compensation, const JointVector& q,
                  const JointVector& qd_in, JointVector& qd, PhriCommand& cmd,
                  PhriCounters& counters);

/// The nearest pose of `tracker` into the command (x aligned, x_d, sigma*, psi*, errors,
/// iterations) and the counters (iteration maximum, psi maximum, non-converged searches).
void record_nearest_pose(const NearestPoseTracker& tracker, PhriCommand& cmd,
                         PhriCounters& counters);

}  // namespace control

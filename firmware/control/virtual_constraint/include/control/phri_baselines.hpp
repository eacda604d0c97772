// Baselines of seed 004's experiments, for the same arm, task and nearest-pose search:
//
// GC - gravity compensation only (the folding comparison): tau = g(q) - D_q qdot.
//
// DC - a dissipative virtual-fixture controller (the cutting comparison, the seed's ref. [41],
// Bowyer and Rodriguez y Baena 2015), with the seed's parameter values Sigma_0 =
// diag(4000 I3 N/m, 3.2 I3 N m/rad), Sigma_1 = 0, Sigma_2 = diag(7 I3 N s/m,
// 0.006 I3 N m s/rad), f_c = 30 N, tau_c = 1.6 N m, theta = 0.52 rad. The seed gives only these
// values, not [41]'s law; the law below is this project's construction of a controller of that
// kind, written from its defining property (the fixture can only remove energy, never push):
//  - from the nearest desired pose, the deviation e = [e_p; theta_e k_e] (rotation vector of
//    Q_e) gives a would-be fixture wrench F_k = -(Sigma_0 e + Sigma_1 v), each part limited in
//    norm to f_c (force) and tau_c (torque);
//  - per part (force with the linear velocity u = pdot, torque with u = omega), with
//    u_hat = u / |u|: the component of F_k along u is applied only when it opposes the motion
//    (F_k . u < 0: moving away from the fixture, which is braked; moving towards it is free);
//  - energy redirection: the component of F_k orthogonal to u does no work (u^T F_perp = 0) and
//    is applied to turn the motion back towards the fixture, while the motion is within theta
//    of being orthogonal to F_k (|cos angle(u, F_k)| <= sin theta);
//  - below a speed threshold (u_min) no fixture wrench acts (nothing is felt at rest);
//  - viscous damping -Sigma_2 v throughout.
// Hence v^T u_T <= 0 at every step (tested): passive by construction, but with no restoring
// action, so it cannot guarantee the bounds (the seed's point). tau = g(q) + J^T u_T - D_q qdot.
//
// Scalar type (issue 8): both are templates on the scalar like the proposed law
// (GravityCompensationControllerT<S>, DissipativeConstraintControllerT<S>,
// dissipative_wrench<S>), instantiated for double and float in phri_baselines.cpp; the names of
// before are the double versions. Parameters stay double, rounded to S at their use.
#pragma once

#include <cstdint>

#include "control/virtual_constraint.hpp"
#include "math/se3.hpp"
#include "models/lwr4.hpp"
#include "trajectory/nearest_pose.hpp"
#include "trajectory/phri_task.hpp"

namespace control {

struct GravityCompensationParams {
  JointVector d_q = JointVector::Zero();
  /// The deviation metric is evaluated for the log (psi*, errors) when a task is set.
  double r_m = 0.005;
  double theta_m = 3.0 * math::kPi / 180.0;
  double alpha = 0.025;
  trajectory::phri::NearestPoseSettings nearest{};
};

/// GC: gravity compensation only; with a task set it still reports psi* and the errors.
template <class S>
class GravityCompensationControllerT {
 public:
  using Scalar = S;
  using JointVectorS = models::lwr4::JointVectorT<S>;
  using Command = PhriCommandT<S>;

  GravityCompensationControllerT(const models::lwr4::Model& model,
                                 const GravityCompensationParams& params);
  void configure(const GravityCompensationParams& params);
  void set_task(const trajectory::phri::TaskT<S>* task,
                const trajectory::phri::TaskParamsT<S>& sigma0);
  const Command& step(const JointVectorS& q, const JointVectorS& qd);
  [[nodiscard]] const Command& command() const { return cmd_; }
  [[nodiscard]] const PhriCounters& counters() const { return counters_; }
  /// Measure the nearest-pose search of every step with `clock` (PhriCommand::nearest_ns).
  void set_clock(PhriClock* clock) { tracker_.set_clock(clock); }

 private:
  models::lwr4::ModelT<S> model_;
  GravityCompensationParams params_;
  trajectory::phri::DeviationMetricT<S> metric_;
  models::lwr4::DataT<S> data_{};
  models::lwr4::JacobianT<S> jac_ = models::lwr4::JacobianT<S>::Zero();
  NearestPoseTrackerT<S> tracker_{};
  Command cmd_{};
  PhriCounters counters_{};
};

/// DC parameters; defaults are the seed's values (Section VI-A).
struct DissipativeConstraintParams {
  math::Vec6 sigma0 = (math::Vec6() << 4000.0, 4000.0, 4000.0, 3.2, 3.2, 3.2).finished();
  math::Vec6 sigma1 = math::Vec6::Zero();
  math::Vec6 sigma2 = (math::Vec6() << 7.0, 7.0, 7.0, 0.006, 0.006, 0.006).finished();
  double f_c = 30.0;        ///< [N]
  double tau_c = 1.6;       ///< [N m]
  double theta = 0.52;      ///< redirection cone half-width [rad]
  double min_speed = 1e-3;  ///< [m/s] below it no fixture force
  double min_rate = 1e-2;   ///< [rad/s] below it no fixture torque
  JointVector d_q = JointVector::Zero();
  /// Nearest-pose metric and window: the same as the proposed controller's (the seed uses the
  /// same search for both).
  double r_m = 0.01;
  double theta_m = 5.0 * math::kPi / 180.0;
  double alpha = 0.05;
  trajectory::phri::NearestPoseSettings nearest{};
  bool gravity_compensation = true;
};

template <class S>
struct DissipativeWrenchResultT {
  WrenchT<S> fixture = WrenchT<S>::Zero();  ///< clamped would-be wrench F_k
  WrenchT<S> applied = WrenchT<S>::Zero();  ///< dissipative + redirecting parts
  WrenchT<S> total = WrenchT<S>::Zero();    ///< applied - Sigma_2 v
};
using DissipativeWrenchResult = DissipativeWrenchResultT<double>;

/// The DC wrench for deviation e = [e_p; rotation vector] and velocity v (see the top).
template <class S>
[[nodiscard]] DissipativeWrenchResultT<S> dissipative_wrench(
    const DissipativeConstraintParams& p, const math::NoDeduce<math::Vec6T<S>>& e,
    const math::NoDeduce<math::Vec6T<S>>& v);
[[nodiscard]] inline DissipativeWrenchResult dissipative_wrench(
    const DissipativeConstraintParams& p, const math::Vec6& e, const math::Vec6& v) {
  return dissipative_wrench<double>(p, e, v);
}

template <class S>
class DissipativeConstraintControllerT {
 public:
  using Scalar = S;
  using JointVectorS = models::lwr4::JointVectorT<S>;
  using Command = PhriCommandT<S>;

  DissipativeConstraintControllerT(const models::lwr4::Model& model,
                                   const DissipativeConstraintParams& params);
  void configure(const DissipativeConstraintParams& params);
  void set_task(const trajectory::phri::TaskT<S>* task,
                const trajectory::phri::TaskParamsT<S>& sigma0);
  const Command& step(const JointVectorS& q, const JointVectorS& qd);
  [[nodiscard]] const Command& command() const { return cmd_; }
  [[nodiscard]] const PhriCounters& counters() const { return counters_; }
  /// Measure the nearest-pose search of every step with `clock` (PhriCommand::nearest_ns).
  void set_clock(PhriClock* clock) { tracker_.set_clock(clock); }

 private:
  models::lwr4::ModelT<S> model_;
  DissipativeConstraintParams params_;
  trajectory::phri::DeviationMetricT<S> metric_;
  models::lwr4::DataT<S> data_{};
  models::lwr4::JacobianT<S> jac_ = models::lwr4::JacobianT<S>::Zero();
  NearestPoseTrackerT<S> tracker_{};
  Command cmd_{};
  PhriCounters counters_{};
};

extern template class GravityCompensationControllerT<double>;
extern template class GravityCompensationControllerT<float>;
extern template class DissipativeConstraintControllerT<double>;
extern template class DissipativeConstraintControllerT<float>;

using GravityCompensationController = GravityCompensationControllerT<double>;
using DissipativeConstraintController = DissipativeConstraintControllerT<double>;

}  // namespace control

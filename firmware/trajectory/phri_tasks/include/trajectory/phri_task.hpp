// Partially known tasks of seed 004 (Papageorgiou et al., Section II): a set S of desired
// tool poses x_d(sigma) = [p_d(sigma)^T Q_d(sigma)^T]^T parameterised by sigma in a box
// lower <= sigma <= upper (eq. (2)-(3)), m <= 6 parameters; and the pose deviation metric (6)
// that the nearest-pose search (7)-(11) minimises over sigma.
//
// Heap-free: sigma is always a 6-vector; a task with m < 6 parameters uses the first m entries
// and leaves the rest at zero (its derivative columns are zero, its bounds [0, 0]).
//
// Scalar type (issue 8): TaskT<S>, TaskPointT<S>, DeviationMetricT<S> compute in S (double, or
// float for an MCU with a single-precision FPU); Task, TaskPoint, DeviationMetric, TaskParams
// are the double versions, the same code expression for expression as before. The metric's
// bounds are given in double and its derived constants m_p, m_o computed in double and rounded
// to S once (1 - cos(theta_m / 2) would lose 4 of float's 7 digits to cancellation).
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "math/se3.hpp"

namespace trajectory::phri {

inline constexpr int kMaxTaskParams = 6;

/// sigma (eq. (2)); entries at and beyond Task::dimension() are unused and zero.
template <class S>
using TaskParamsT = Eigen::Matrix<S, kMaxTaskParams, 1>;
/// d x_d / d sigma: rows p (3) then Q (4); columns beyond dimension() are zero.
template <class S>
using PoseJacobianT = Eigen::Matrix<S, 7, kMaxTaskParams>;

using TaskParams = TaskParamsT<double>;
using PoseJacobian = PoseJacobianT<double>;

/// A desired pose of the task and its derivative with respect to the parameters.
template <class S>
struct TaskPointT {
  math::PoseT<S> pose{};
  PoseJacobianT<S> d_sigma = PoseJacobianT<S>::Zero();
};
using TaskPoint = TaskPointT<double>;

/// Translational and orientational deviation bounds r_m, theta_m of the metric (6).
template <class S>
class DeviationMetricT {
 public:
  /// r_m [m] > 0, theta_m [rad] in (0, pi]; m_p and m_o are computed in double, rounded to S.
  DeviationMetricT(double r_m, double theta_m)
      : r_m_(static_cast<S>(r_m)),
        theta_m_(static_cast<S>(theta_m)),
        m_p_(static_cast<S>(r_m * r_m)),
        m_o_(static_cast<S>(1.0 - std::cos(0.5 * theta_m))) {}

  [[nodiscard]] S r_m() const { return r_m_; }
  [[nodiscard]] S theta_m() const { return theta_m_; }
  /// m_p = r_m^2 (seed 004, below eq. (12)).
  [[nodiscard]] S m_p() const { return m_p_; }
  /// m_o = 1 - cos(theta_m / 2).
  [[nodiscard]] S m_o() const { return m_o_; }

  /// psi(x, sigma) of seed 004 eq. (6) for x and x_d = x_d(sigma):
  /// |p - p_d|^2 / r_m^2 + (1 - eta_e) / (1 - cos(theta_m / 2)), eta_e = Q^T Q_d (eq. (32)).
  /// Q is used as given (align its sign first: see math::quat_align).
  [[nodiscard]] S psi(const math::PoseT<S>& x, const math::PoseT<S>& xd) const {
    const math::Vec3T<S> ep = x.p - xd.p;
    return ep.squaredNorm() / m_p_ + (S(1.0) - x.q.dot(xd.q)) / m_o_;
  }

  /// psi as a sum of squares: for unit Q, Q_d, |Q - Q_d|^2 = 2 (1 - Q^T Q_d), so
  /// psi = |r|^2 with r = [(p - p_d) / r_m; (Q - Q_d) / sqrt(2 m_o)]. The nearest-pose search
  /// is thus a bounded nonlinear least-squares problem in sigma.
  [[nodiscard]] math::Vec7T<S> residual(const math::PoseT<S>& x, const math::PoseT<S>& xd) const {
    math::Vec7T<S> r;
    r.template head<3>() = (x.p - xd.p) / r_m_;
    r.template tail<4>() = (x.q - xd.q) / std::sqrt(S(2.0) * m_o_);
    return r;
  }

  /// The weights of residual(): r = W (x - x_d), W = diag(1/r_m I3, 1/sqrt(2 m_o) I4).
  [[nodiscard]] S position_weight() const { return S(1.0) / r_m_; }
  [[nodiscard]] S orientation_weight() const { return S(1.0) / std::sqrt(S(2.0) * m_o_); }

 private:
  S r_m_;
  S theta_m_;
  S m_p_;
  S m_o_;
};
using DeviationMetric = DeviationMetricT<double>;

/// A parameterised task (seed 004 eq. (2)-(3)). Concrete tasks are final classes; the solver
/// and the controller see them through this interface (no heap, no RTTI).
template <class S>
class TaskT {
 public:
  using Scalar = S;
  using Params = TaskParamsT<S>;
  using Point = TaskPointT<S>;

  /// m, the number of parameters in use (1..6).
  [[nodiscard]] int dimension() const { return dim_; }
  [[nodiscard]] const Params& lower() const { return lower_; }
  [[nodiscard]] const Params& upper() const { return upper_; }

  /// x_d(sigma) and d x_d / d sigma. Q_d is a unit quaternion, continuous in sigma.
  virtual void evaluate(const Params& sigma, Point& out) const = 0;

  /// True when nearest_analytic() solves (11) in closed form.
  [[nodiscard]] virtual bool has_analytic_nearest() const { return false; }

  /// The nearest desired pose (7)-(11) over the whole box, in closed form, for tasks that allow
  /// it (plane projection, the great-circle formula of Appendix A). sigma_prev (the previous
  /// solution) only picks among equivalent solutions. Returns false when not available.
  virtual bool nearest_analytic(const math::PoseT<S>& x, const DeviationMetricT<S>& metric,
                                const Params& sigma_prev, Params& sigma) const {
    (void)x;
    (void)metric;
    (void)sigma_prev;
    (void)sigma;
    return false;
  }

  /// x_d(sigma) alone.
  [[nodiscard]] math::PoseT<S> pose(const Params& sigma) const {
    Point tp;
    evaluate(sigma, tp);
    return tp.pose;
  }

  /// sigma clamped into the box.
  [[nodiscard]] Params clamp(const Params& sigma) const {
    return sigma.cwiseMax(lower_).cwiseMin(upper_);
  }

 protected:
  TaskT() = default;
  ~TaskT() = default;
  TaskT(const TaskT&) = default;
  TaskT& operator=(const TaskT&) = default;

  /// Bounds of the first `dim` parameters; the rest are pinned to [0, 0].
  void set_bounds(int dim, const Params& lower, const Params& upper) {
    dim_ = dim;
    lower_.setZero();
    upper_.setZero();
    lower_.head(dim) = lower.head(dim);
    upper_.head(dim) = upper.head(dim);
  }

 private:
  int dim_ = 0;
  Params lower_ = Params::Zero();
  Params upper_ = Params::Zero();
};
using Task = TaskT<double>;

}  // namespace trajectory::phri

// Nearest desired pose of seed 004, eq. (7)-(11): sigma* = argmin psi(x, sigma) over the task's
// box, searched in the window [sigma_c - alpha, sigma_c + alpha] around the previous solution
// sigma_c (Section IV: psi is locally convex there, and keeping sigma* in that window is what
// Appendix B's zeta >= 0 rests on).
//
// Closed form where the task has one (Task::nearest_analytic); for a task of one parameter
// (the cutting arc (27)-(28), folding phase 2) a safeguarded Newton search on dpsi/dsigma = 0
// (nearest_pose_1d, below); otherwise a bounded Levenberg-Marquardt search on the
// least-squares form psi = |r(sigma)|^2 of the metric (6) (DeviationMetric::residual) with an
// iteration cap:
//  - box = task bounds intersected with the window; start at sigma_c clamped into it;
//  - each iteration solves (B + mu diag(H)) delta = -g on the free variables, H = Jr^T Jr,
//    g = Jr^T r, B = H + S with S a structured secant estimate of the second-order term of the
//    Hessian (falls back to Gauss-Newton, B = H, when H + S is not positive definite), where a
//    variable is fixed when it sits on a bound and the gradient pushes it outwards (a projected
//    active-set step, Bertsekas' bound-constrained Newton);
//    the trial point is clamped into the box; accepted when psi decreases (mu / 10), else
//    rejected (mu * 10);
//  - converged when the free parameters are stationary (scale-free test), or the next step or
//    the decrease of psi it promises (Gauss-Newton model) or achieves falls below its tolerance.
//    Every trial point counts as one iteration (one task evaluation and one 6x6 LDLT), so the
//    cap bounds the work per control cycle deterministically.
// Heap-free; tests/phri/bench_phri.cpp measures the cost per iteration and per search.
//
// Scalar type (issue 8): the search is a template on the task's scalar S, instantiated for
// double and float in nearest_pose.cpp; the untemplated names are the double versions, the
// same arithmetic as before. The settings stay double (parameters); the float search uses them
// as given except that a positive tolerance below what float resolves is raised to it
// (search_tolerances<float>(): a test that float rounding can meet only by accident would
// leave every search to run into the iteration cap).
#pragma once

#include "math/se3.hpp"
#include "trajectory/phri_task.hpp"

namespace trajectory::phri {

struct NearestPoseSettings {
  /// Iteration cap per call (each trial point one iteration). The seed allowed 120 dlib
  /// iterations in its 1 ms cycle. Measured on the Cortex-M7 image (phri_step_cost, qemu
  /// instruction counts): about 4,600 instructions per iteration and 9,000 for the rest of the
  /// step, so 20 iterations are about 100,000 instructions, 0.2-0.4 ms at 480 MHz and 1-2
  /// cycles per instruction - inside a 0.5 ms compute budget. The searches of the tests and
  /// benchmarks need at most 12 (most 2-5).
  int max_iterations = 20;
  /// Stationarity: |g_i| <= tol |Jr_i| |r| on every free parameter (g = Jr^T r).
  double gradient_tolerance = 1e-8;
  /// On max |step| / (1 + max |sigma|) of the next step.
  double step_tolerance = 1e-12;
  /// The same for a step that was just rejected (no decrease at round-off size).
  double rejected_step_tolerance = 1e-9;
  /// On the relative decrease of psi, predicted (next step) or achieved (accepted step).
  double decrease_tolerance = 1e-12;
  double initial_damping = 1e-4;  ///< mu at the start of a call
};

/// The tolerances of NearestPoseSettings in the search's scalar.
template <class S>
struct SearchTolerances {
  S gradient;
  S step;
  S rejected_step;
  S decrease;
};

/// For double: the settings as given. For float (unit roundoff u = 2^-24) a positive tolerance
/// is raised to the level float resolves (a negative one, "off", is kept): step 4 u (a relative
/// step of a few ulps of sigma is no step), rejected step 64 u, decrease 16 u (psi itself is
/// computed to a few u relative at best; an accepted decrease below that is rounding), gradient
/// 64 u (g = Jr^T r sums 7 products, each rounded, and r carries the pose's rounding).
template <class S>
[[nodiscard]] SearchTolerances<S> search_tolerances(const NearestPoseSettings& s);

template <class S>
struct NearestPoseResultT {
  TaskParamsT<S> sigma = TaskParamsT<S>::Zero();  ///< sigma*
  S psi = S(0);                                   ///< psi(x, sigma*) with x's quaternion aligned
  int iterations = 0;                             ///< LM trials (0 for the closed form)
  bool converged = false;                         ///< a tolerance was met within the cap
  bool analytic = false;                          ///< solved in closed form
  math::QuatT<S> q_aligned =
      math::quat_identity<S>();  ///< x.q or -x.q, the hemisphere of Q_d(sigma*)
};
using NearestPoseResult = NearestPoseResultT<double>;

/// The search box of (11) with the window: [max(lower, sigma_c - alpha),
/// min(upper, sigma_c + alpha)] per parameter (alpha per parameter; unused entries zero).
template <class S>
void search_box(const TaskT<S>& task, const math::NoDeduce<TaskParamsT<S>>& sigma_c,
                const math::NoDeduce<TaskParamsT<S>>& alpha, math::NoDeduce<TaskParamsT<S>>& lo,
                math::NoDeduce<TaskParamsT<S>>& hi);

/// Bounded LM search alone (the task's closed form is not used). `scratch` is caller storage.
template <class S>
[[nodiscard]] NearestPoseResultT<S> nearest_pose_lm(
    const TaskT<S>& task, const math::NoDeduce<DeviationMetricT<S>>& metric,
    const math::NoDeduce<math::PoseT<S>>& x, const math::NoDeduce<TaskParamsT<S>>& sigma_c,
    const math::NoDeduce<TaskParamsT<S>>& alpha, const NearestPoseSettings& settings,
    math::NoDeduce<TaskPointT<S>>& scratch);

/// One-parameter search (task.dimension() == 1; any other task goes to nearest_pose_lm()):
/// safeguarded Newton on dpsi/dsigma_1 = 0 over the box of search_box(). Each step is Newton's
/// with psi''/2 = Jr^T Jr + r^T d2r/dsigma^2, the second term by a structured secant on the
/// last two points (Gauss-Newton alone at the first step or where psi is not convex); a
/// bracket [a, b] of the minimiser is kept from the signs of dpsi/dsigma and from trials that
/// did not decrease psi; a Newton step past an untried box bound is projected onto it, past an
/// evaluated end (or one that does not halve the previous step there) it is replaced by
/// bisection. A trial becomes the current point when it lowers psi or |dpsi/dsigma| (near the
/// minimum psi's rounding hides the decrease, the slope does not); else it closes the
/// bracket. Converged on
/// the tests of nearest_pose_lm() (stationarity |g| <= tol |Jr| |r|, a bound with psi rising
/// inwards, next step or bracket below the step tolerance, a rejected step below its
/// tolerance). Every trial point is one iteration (one task evaluation), capped by
/// settings.max_iterations; `scratch` ends holding x_d(sigma*) and its derivative.
template <class S>
[[nodiscard]] NearestPoseResultT<S> nearest_pose_1d(
    const TaskT<S>& task, const math::NoDeduce<DeviationMetricT<S>>& metric,
    const math::NoDeduce<math::PoseT<S>>& x, const math::NoDeduce<TaskParamsT<S>>& sigma_c,
    const math::NoDeduce<TaskParamsT<S>>& alpha, const NearestPoseSettings& settings,
    math::NoDeduce<TaskPointT<S>>& scratch);

/// The nearest desired pose: the closed form when the task has one (global over the box, the
/// window is not needed), else nearest_pose_1d() for a one-parameter task, else
/// nearest_pose_lm().
template <class S>
[[nodiscard]] NearestPoseResultT<S> nearest_pose(const TaskT<S>& task,
                                                 const math::NoDeduce<DeviationMetricT<S>>& metric,
                                                 const math::NoDeduce<math::PoseT<S>>& x,
                                                 const math::NoDeduce<TaskParamsT<S>>& sigma_c,
                                                 const math::NoDeduce<TaskParamsT<S>>& alpha,
                                                 const NearestPoseSettings& settings,
                                                 math::NoDeduce<TaskPointT<S>>& scratch);

/// alpha as one value for the first task.dimension() parameters (the seed's scalar window).
template <class S>
[[nodiscard]] TaskParamsT<S> uniform_window(const TaskT<S>& task, math::NoDeduce<S> alpha);

// The scalar is deduced from the task alone (every other argument converts, Eigen expressions
// included), so the double calls of before read as they did.

#define MC_PHRI_NEAREST_EXTERN(S)                                                                \
  extern template SearchTolerances<S> search_tolerances<S>(const NearestPoseSettings&);          \
  extern template void search_box<S>(const TaskT<S>&, const TaskParamsT<S>&,                     \
                                     const TaskParamsT<S>&, TaskParamsT<S>&, TaskParamsT<S>&);   \
  extern template NearestPoseResultT<S> nearest_pose_lm<S>(                                      \
      const TaskT<S>&, const DeviationMetricT<S>&, const math::PoseT<S>&, const TaskParamsT<S>&, \
      const TaskParamsT<S>&, const NearestPoseSettings&, TaskPointT<S>&);                        \
  extern template NearestPoseResultT<S> nearest_pose_1d<S>(                                      \
      const TaskT<S>&, const DeviationMetricT<S>&, const math::PoseT<S>&, const TaskParamsT<S>&, \
      const TaskParamsT<S>&, const NearestPoseSettings&, TaskPointT<S>&);                        \
  extern template NearestPoseResultT<S> nearest_pose<S>(                                         \
      const TaskT<S>&, const DeviationMetricT<S>&, const math::PoseT<S>&, const TaskParamsT<S>&, \
      const TaskParamsT<S>&, const NearestPoseSettings&, TaskPointT<S>&);                        \
  extern template TaskParamsT<S> uniform_window<S>(const TaskT<S>&, S);
MC_PHRI_NEAREST_EXTERN(double)
MC_PHRI_NEAREST_EXTERN(float)
#undef MC_PHRI_NEAREST_EXTERN

}  // namespace trajectory::phri

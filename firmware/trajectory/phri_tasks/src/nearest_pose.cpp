#include "trajectory/nearest_pose.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>

// The float instantiation must compute in float: no silent promotion to double.
#pragma GCC diagnostic error "-Wdouble-promotion"

namespace trajectory::phri {
namespace {

template <class S>
using Mat6T = Eigen::Matrix<S, kMaxTaskParams, kMaxTaskParams>;
template <class S>
using Mat76T = Eigen::Matrix<S, 7, kMaxTaskParams>;

/// Floor of the Hessian scale (a normal number of S: the double 1e-300 flushes to 0 in float).
template <class S>
constexpr S kScaleFloor = S(1e-300);
template <>
constexpr float kScaleFloor<float> = 1e-30F;

/// r = W (x - x_d) and Jr = dr/dsigma = -W dx_d/dsigma at the evaluated point.
template <class S>
void weighted(const DeviationMetricT<S>& metric, const math::PoseT<S>& x, const TaskPointT<S>& tp,
              math::Vec7T<S>& r, Mat76T<S>& jr) {
  r = metric.residual(x, tp.pose);
  jr.template topRows<3>() = -metric.position_weight() * tp.d_sigma.template topRows<3>();
  jr.template bottomRows<4>() = -metric.orientation_weight() * tp.d_sigma.template bottomRows<4>();
}

/// A positive tolerance raised to `floor`; an "off" (negative) one kept.
template <class S>
S raised(double tol, S floor) {
  const S t = static_cast<S>(tol);
  return t > S(0) && t < floor ? floor : t;
}

}  // namespace

template <class S>
SearchTolerances<S> search_tolerances(const NearestPoseSettings& s) {
  if constexpr (std::is_same_v<S, double>) {
    return SearchTolerances<S>{s.gradient_tolerance, s.step_tolerance, s.rejected_step_tolerance,
                               s.decrease_tolerance};
  } else {
    constexpr S u = std::numeric_limits<S>::epsilon() / S(2);  // unit roundoff
    return SearchTolerances<S>{raised<S>(s.gradient_tolerance, S(64) * u),
                               raised<S>(s.step_tolerance, S(4) * u),
                               raised<S>(s.rejected_step_tolerance, S(64) * u),
                               raised<S>(s.decrease_tolerance, S(16) * u)};
  }
}

template <class S>
void search_box(const TaskT<S>& task, const math::NoDeduce<TaskParamsT<S>>& sigma_c,
                const math::NoDeduce<TaskParamsT<S>>& alpha, math::NoDeduce<TaskParamsT<S>>& lo,
                math::NoDeduce<TaskParamsT<S>>& hi) {
  lo = task.lower().cwiseMax(sigma_c - alpha);
  hi = task.upper().cwiseMin(sigma_c + alpha);
  for (int i = 0; i < kMaxTaskParams; ++i) {
    if (i >= task.dimension()) {
      lo(i) = S(0.0);
      hi(i) = S(0.0);
    } else if (lo(i) > hi(i)) {
      // sigma_c outside the task's box by more than alpha: search the nearest bound.
      const S b = sigma_c(i) < task.lower()(i) ? task.lower()(i) : task.upper()(i);
      lo(i) = b;
      hi(i) = b;
    }
  }
}

template <class S>
TaskParamsT<S> uniform_window(const TaskT<S>& task, math::NoDeduce<S> alpha) {
  TaskParamsT<S> a = TaskParamsT<S>::Zero();
  for (int i = 0; i < task.dimension(); ++i) a(i) = alpha;
  return a;
}

template <class S>
NearestPoseResultT<S> nearest_pose_lm(const TaskT<S>& task,
                                      const math::NoDeduce<DeviationMetricT<S>>& metric,
                                      const math::NoDeduce<math::PoseT<S>>& x_in,
                                      const math::NoDeduce<TaskParamsT<S>>& sigma_c,
                                      const math::NoDeduce<TaskParamsT<S>>& alpha,
                                      const NearestPoseSettings& settings,
                                      math::NoDeduce<TaskPointT<S>>& scratch) {
  using Params = TaskParamsT<S>;
  using Mat6s = Mat6T<S>;
  using Mat76s = Mat76T<S>;
  const SearchTolerances<S> tol = search_tolerances<S>(settings);
  NearestPoseResultT<S> res;
  const int m = task.dimension();
  Params lo;
  Params hi;
  search_box<S>(task, sigma_c, alpha, lo, hi);

  Params sigma = sigma_c.cwiseMax(lo).cwiseMin(hi);
  TaskPointT<S> current;  // the accepted point; `scratch` takes the trials
  task.evaluate(sigma, current);
  math::PoseT<S> x = x_in;
  x.q = math::quat_align<S>(x_in.q, current.pose.q);

  math::Vec7T<S> r;
  Mat76s jr;
  weighted<S>(metric, x, current, r, jr);
  S f = r.squaredNorm();
  S mu = static_cast<S>(settings.initial_damping);
  bool converged = f == S(0.0);
  int it = 0;

  // Secant estimate of the second-order part sum_k r_k d2r_k/dsigma2 of the Hessian of psi / 2,
  // which Gauss-Newton leaves out: where the residual stays large (a pose far from the task)
  // Gauss-Newton alone converges only linearly. Updated after every accepted step so that
  // S s = (Jr_new - Jr_old)^T r_new (the structured secant condition of Dennis, Gay and Welsch)
  // with the symmetric Powell update; used while H + S stays positive definite.
  Mat6s sec = Mat6s::Zero();
  Eigen::LDLT<Mat6s> ldlt;
  while (!converged && it < settings.max_iterations) {
    const Params g = jr.transpose() * r;  // (1/2) d psi / d sigma
    const Mat6s h = jr.transpose() * jr;
    const S rn = std::sqrt(f);
    // Free variables: not pinned by a bound the gradient pushes against. Stationarity test on
    // the free ones, scale-free: |g_i| <= gtol |Jr_i| |r| (the cosine between the residual and
    // the column; MINPACK's orthogonality test).
    bool free_var[kMaxTaskParams];
    bool stationary = true;
    for (int i = 0; i < kMaxTaskParams; ++i) {
      const bool pinned = i >= m || lo(i) >= hi(i) || (sigma(i) <= lo(i) && g(i) > S(0.0)) ||
                          (sigma(i) >= hi(i) && g(i) < S(0.0));
      free_var[i] = !pinned;
      if (!pinned && std::fabs(g(i)) > tol.gradient * std::sqrt(h(i, i)) * rn) {
        stationary = false;
      }
    }
    if (stationary) {
      converged = true;
      break;
    }
    const S scale = std::max(h.diagonal().maxCoeff(), kScaleFloor<S>);
    Params rhs = Params::Zero();
    for (int i = 0; i < kMaxTaskParams; ++i) {
      if (free_var[i]) rhs(i) = -g(i);
    }
    // (B + mu diag(H)) delta = -g on the free variables, B = H + S, or B = H (Gauss-Newton)
    // when H + S is not positive definite there.
    Mat6s model = h + sec;
    for (int pass = 0; pass < 2; ++pass) {
      Mat6s a = Mat6s::Identity();
      for (int i = 0; i < kMaxTaskParams; ++i) {
        if (!free_var[i]) continue;
        for (int j = 0; j < kMaxTaskParams; ++j) {
          if (free_var[j]) a(i, j) = model(i, j);
        }
        a(i, i) = model(i, i) + mu * std::max(h(i, i), S(1e-12) * scale);
      }
      ldlt.compute(a);
      if (ldlt.info() == Eigen::Success && (ldlt.vectorD().array() > S(0.0)).all()) break;
      model = h;
    }
    Params delta = ldlt.solve(rhs);
    if (!delta.allFinite()) delta = rhs / (mu * scale);  // steepest descent fallback
    const Params trial = (sigma + delta).cwiseMax(lo).cwiseMin(hi);
    const Params step = trial - sigma;
    // Decrease of psi / 2 promised by the quadratic model for the clamped step (times 2: psi).
    const S predicted = -(S(2.0) * g.dot(step) + step.dot(model * step));
    if (step.cwiseAbs().maxCoeff() <= tol.step * (S(1.0) + sigma.cwiseAbs().maxCoeff()) ||
        predicted <= tol.decrease * f) {
      converged = true;  // nothing left to gain at working precision
      break;
    }
    ++it;

    task.evaluate(trial, scratch);
    math::Vec7T<S> r_trial;
    Mat76s jr_trial;
    weighted<S>(metric, x, scratch, r_trial, jr_trial);
    const S f_trial = r_trial.squaredNorm();
    if (f_trial < f) {
      const S decrease = f - f_trial;
      // Structured secant update of S (Powell's symmetric form): S s = y#.
      const Params y = (jr_trial - jr).transpose() * r_trial;
      const S ss = step.squaredNorm();
      if (ss > S(0.0)) {
        const Params u = y - sec * step;
        sec += (u * step.transpose() + step * u.transpose()) / ss -
               (u.dot(step) / (ss * ss)) * (step * step.transpose());
      }
      sigma = trial;
      current = scratch;
      r = r_trial;
      jr = jr_trial;
      f = f_trial;
      mu = std::max(mu * S(0.1), S(1e-15));
      if (decrease <= tol.decrease * f || f == S(0.0)) converged = true;
    } else {
      // Rejected: sigma, its point, r and jr are kept; a shorter, more gradient-like step next.
      // A rejected step that is already at round-off size means sigma is the minimum.
      mu *= S(10.0);
      if (step.cwiseAbs().maxCoeff() <=
          tol.rejected_step * (S(1.0) + sigma.cwiseAbs().maxCoeff())) {
        converged = true;
      }
    }
  }

  scratch = current;
  res.sigma = sigma;
  res.q_aligned = math::quat_align<S>(x_in.q, scratch.pose.q);
  x.q = res.q_aligned;
  res.psi = metric.psi(x, scratch.pose);
  res.iterations = it;
  res.converged = converged;
  res.analytic = false;
  return res;
}

namespace {

/// One evaluated point of the 1-D search: sigma_1 = s, r and its column jr = dr/dsigma_1 =
/// -W dx_d/dsigma_1 (the least-squares form of the metric (6)), psi = |r|^2,
/// g = jr^T r = (1/2) dpsi/dsigma_1 and the Gauss-Newton curvature h = jr^T jr. Position and
/// quaternion parts kept apart (a 7-vector assembled from a 3- and a 4-part is read back across
/// the seam, which stalls the loads on x86).
template <class S>
struct Probe1 {
  S s = S(0);
  math::Vec3T<S> rp;
  math::QuatT<S> rq;
  math::Vec3T<S> jp;
  math::QuatT<S> jq;
  S f = S(0);
  S g = S(0);
  S h = S(0);
};

/// r = W (x - x_d) as DeviationMetricT::residual, with the weights W = diag(pw I3, ow I4)
/// computed once per search.
template <class S>
void probe1(S pw, S ow, const math::PoseT<S>& x, const TaskPointT<S>& tp, S s, Probe1<S>& p) {
  p.s = s;
  p.rp = pw * (x.p - tp.pose.p);
  p.rq = ow * (x.q - tp.pose.q);
  p.jp = -pw * tp.d_sigma.template block<3, 1>(0, 0);
  p.jq = -ow * tp.d_sigma.template block<4, 1>(3, 0);
  p.f = p.rp.squaredNorm() + p.rq.squaredNorm();
  p.g = p.jp.dot(p.rp) + p.jq.dot(p.rq);
  p.h = p.jp.squaredNorm() + p.jq.squaredNorm();
}

}  // namespace

template <class S>
NearestPoseResultT<S> nearest_pose_1d(const TaskT<S>& task,
                                      const math::NoDeduce<DeviationMetricT<S>>& metric,
                                      const math::NoDeduce<math::PoseT<S>>& x_in,
                                      const math::NoDeduce<TaskParamsT<S>>& sigma_c,
                                      const math::NoDeduce<TaskParamsT<S>>& alpha,
                                      const NearestPoseSettings& settings,
                                      math::NoDeduce<TaskPointT<S>>& scratch) {
  if (task.dimension() != 1) {
    return nearest_pose_lm<S>(task, metric, x_in, sigma_c, alpha, settings, scratch);
  }
  using Params = TaskParamsT<S>;
  const SearchTolerances<S> tol = search_tolerances<S>(settings);
  // The box of (11) with the window of Section IV, as search_box() for the one parameter.
  S box_lo = std::max(task.lower()(0), sigma_c(0) - alpha(0));
  S box_hi = std::min(task.upper()(0), sigma_c(0) + alpha(0));
  if (box_lo > box_hi) {
    box_lo = sigma_c(0) < task.lower()(0) ? task.lower()(0) : task.upper()(0);
    box_hi = box_lo;
  }

  // Two point buffers: the current point and the trial; the current one ends in scratch.
  TaskPointT<S> spare;
  TaskPointT<S>* pts[2] = {&scratch, &spare};
  const S pw = metric.position_weight();
  const S ow = metric.orientation_weight();
  // Stationarity without a square root: g^2 <= tol^2 |Jr|^2 |r|^2 (off when tol < 0).
  const S gtol2 = tol.gradient >= S(0) ? tol.gradient * tol.gradient : S(-1);
  math::PoseT<S> x = x_in;
  Params sigma = Params::Zero();

  Probe1<S> cur;
  int ic = 0;  // the buffer holding cur's point
  // The previous evaluated point (accepted or not) for the secant term of psi''.
  S s_old = S(0);
  math::Vec3T<S> jp_old = math::Vec3T<S>::Zero();
  math::QuatT<S> jq_old = math::QuatT<S>::Zero();
  bool have_old = false;
  // Bracket [a, b] of the minimiser; cur is always one of its ends. An end that is still the
  // box bound and not evaluated ("open") may be stepped onto; past an evaluated end the search
  // bisects.
  S a = box_lo;
  S b = box_hi;
  bool a_open = true;
  bool b_open = true;
  S last_step = std::numeric_limits<S>::infinity();
  S step = S(0);
  bool converged = false;
  int it = -1;  // trial points; the start (sigma_c clamped into the box) is not one
  S t = std::min(std::max(sigma_c(0), box_lo), box_hi);
  int dst = 0;
  for (;;) {
    // One task evaluation per pass: the start, then one trial point.
    sigma(0) = t;
    task.evaluate(sigma, *pts[dst]);
    if (it < 0) x.q = math::quat_align<S>(x_in.q, pts[dst]->pose.q);  // Q_d's hemisphere
    Probe1<S> trial;
    probe1<S>(pw, ow, x, *pts[dst], t, trial);
    if (it < 0) {
      cur = trial;
    } else if (trial.f < cur.f || std::fabs(trial.g) < std::fabs(cur.g)) {
      // Accepted: lower psi, or a smaller slope (near the minimum psi changes by h step^2,
      // below its rounding once the step is small - 1e-9 in double on folding phase 2, 1e-5 in
      // float - while the slope still resolves the distance). The trial becomes the current
      // point; its end of the bracket is set below.
      s_old = cur.s;
      jp_old = cur.jp;
      jq_old = cur.jq;
      cur = trial;
      ic = dst;
      have_old = true;
    } else {
      // Neither psi nor the slope decreased along a descent direction: a minimiser lies
      // between cur and t.
      s_old = trial.s;
      jp_old = trial.jp;
      jq_old = trial.jq;
      have_old = true;
      if (step > S(0)) {
        b = t;
        b_open = false;
      } else {
        a = t;
        a_open = false;
      }
      if (std::fabs(step) <= tol.rejected_step * (S(1) + std::fabs(cur.s))) {
        converged = true;  // a rejected step at round-off size: cur is the minimum
        ++it;
        break;
      }
    }
    ++it;

    // Optimality of (11) in one variable: stationary, or on a bound with psi rising inwards.
    if (cur.f == S(0) || (cur.s <= box_lo && cur.g >= S(0)) || (cur.s >= box_hi && cur.g <= S(0)) ||
        cur.g * cur.g <= gtol2 * cur.h * cur.f) {
      converged = true;
      break;
    }
    // psi falls towards the interior of the bracket on the side g points away from.
    if (cur.g > S(0)) {
      b = cur.s;
      b_open = false;
    } else {
      a = cur.s;
      a_open = false;
    }
    const S scale = S(1) + std::fabs(cur.s);
    if (b - a <= tol.step * scale) {
      converged = true;
      break;
    }
    if (it >= settings.max_iterations) break;

    // Newton on dpsi/dsigma = 0 with psi''/2 = jr^T jr + r^T d2r/dsigma2: the second term by
    // the structured secant r^T (jr - jr_old) / (s - s_old) (exact Gauss-Newton part, secant
    // only for what the task's first derivative does not give); Gauss-Newton alone while no
    // second point exists or the sum is not positive (psi not convex there).
    S h = cur.h;
    if (have_old && cur.s != s_old) {
      const S hs =
          cur.h + (cur.rp.dot(cur.jp - jp_old) + cur.rq.dot(cur.jq - jq_old)) / (cur.s - s_old);
      if (hs > S(0) && std::isfinite(hs)) h = hs;
    }
    const S newton = -cur.g / h;
    if (std::fabs(newton) <= tol.step * scale) {
      converged = true;  // the next step is below working precision
      break;
    }
    t = cur.s + newton;
    if (!(t > a && t < b)) {
      // Past the bracket: onto a box bound not tried yet (projected Newton step), else bisect.
      if (t <= a && a_open) {
        t = a;
      } else if (t >= b && b_open) {
        t = b;
      } else {
        t = S(0.5) * (a + b);
      }
    } else if (!a_open && !b_open && std::fabs(newton) > S(0.5) * last_step) {
      t = S(0.5) * (a + b);  // Newton not halving the step inside a closed bracket
    }
    step = t - cur.s;
    last_step = std::fabs(step);
    dst = 1 - ic;
  }

  if (ic != 0) scratch = spare;
  NearestPoseResultT<S> res;
  res.sigma = Params::Zero();
  res.sigma(0) = cur.s;
  res.q_aligned = math::quat_align<S>(x_in.q, scratch.pose.q);
  x.q = res.q_aligned;
  res.psi = metric.psi(x, scratch.pose);
  res.iterations = it;
  res.converged = converged;
  res.analytic = false;
  return res;
}

template <class S>
NearestPoseResultT<S> nearest_pose(const TaskT<S>& task,
                                   const math::NoDeduce<DeviationMetricT<S>>& metric,
                                   const math::NoDeduce<math::PoseT<S>>& x,
                                   const math::NoDeduce<TaskParamsT<S>>& sigma_c,
                                   const math::NoDeduce<TaskParamsT<S>>& alpha,
                                   const NearestPoseSettings& settings,
                                   math::NoDeduce<TaskPointT<S>>& scratch) {
  if (task.has_analytic_nearest()) {
    NearestPoseResultT<S> res;
    if (task.nearest_analytic(x, metric, sigma_c, res.sigma)) {
      task.evaluate(res.sigma, scratch);
      res.q_aligned = math::quat_align<S>(x.q, scratch.pose.q);
      math::PoseT<S> xa = x;
      xa.q = res.q_aligned;
      res.psi = metric.psi(xa, scratch.pose);
      res.iterations = 0;
      res.converged = true;
      res.analytic = true;
      return res;
    }
  }
  if (task.dimension() == 1) {
    return nearest_pose_1d<S>(task, metric, x, sigma_c, alpha, settings, scratch);
  }
  return nearest_pose_lm<S>(task, metric, x, sigma_c, alpha, settings, scratch);
}

#define MC_PHRI_NEAREST_INSTANTIATE(S)                                                           \
  template SearchTolerances<S> search_tolerances<S>(const NearestPoseSettings&);                 \
  template void search_box<S>(const TaskT<S>&, const TaskParamsT<S>&, const TaskParamsT<S>&,     \
                              TaskParamsT<S>&, TaskParamsT<S>&);                                 \
  template NearestPoseResultT<S> nearest_pose_lm<S>(                                             \
      const TaskT<S>&, const DeviationMetricT<S>&, const math::PoseT<S>&, const TaskParamsT<S>&, \
      const TaskParamsT<S>&, const NearestPoseSettings&, TaskPointT<S>&);                        \
  template NearestPoseResultT<S> nearest_pose_1d<S>(                                             \
      const TaskT<S>&, const DeviationMetricT<S>&, const math::PoseT<S>&, const TaskParamsT<S>&, \
      const TaskParamsT<S>&, const NearestPoseSettings&, TaskPointT<S>&);                        \
  template NearestPoseResultT<S> nearest_pose<S>(                                                \
      const TaskT<S>&, const DeviationMetricT<S>&, const math::PoseT<S>&, const TaskParamsT<S>&, \
      const TaskParamsT<S>&, const NearestPoseSettings&, TaskPointT<S>&);                        \
  template TaskParamsT<S> uniform_window<S>(const TaskT<S>&, S);
MC_PHRI_NEAREST_INSTANTIATE(double)
MC_PHRI_NEAREST_INSTANTIATE(float)
#undef MC_PHRI_NEAREST_INSTANTIATE

}  // namespace trajectory::phri

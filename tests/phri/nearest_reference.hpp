// A reference for the one-parameter nearest-pose search (seed 004 eq. (11) with m = 1), for the
// tests and the benchmark: the best point of a fine grid over the search box, then bisection on
// the sign of dpsi/dsigma in the grid cells around it down to adjacent doubles. Slow (thousands
// of task evaluations) and independent of the searches it checks: psi and its derivative are
// computed here from the task's pose and derivative, with x's quaternion aligned at every point.
#pragma once

#include <algorithm>
#include <cmath>

#include "math/quaternion.hpp"
#include "trajectory/phri_task.hpp"

namespace phri_test {

struct Reference1d {
  double sigma = 0.0;  ///< the minimiser of psi over [lo, hi]
  double psi = 0.0;    ///< psi there
};

/// psi(x, sigma) and (1/2) dpsi/dsigma_1 for a one-parameter task.
inline double psi_1d(const trajectory::phri::Task& task,
                     const trajectory::phri::DeviationMetric& metric, const math::Pose& x, double s,
                     double* half_slope = nullptr) {
  trajectory::phri::TaskParams sg = trajectory::phri::TaskParams::Zero();
  sg(0) = s;
  trajectory::phri::TaskPoint tp;
  task.evaluate(sg, tp);
  math::Pose xa = x;
  xa.q = math::quat_align(x.q, tp.pose.q);
  if (half_slope != nullptr) {
    // psi = |p - p_d|^2 / r_m^2 + (1 - Q^T Q_d) / m_o (eq. (6)): the derivative by hand.
    const math::Vec3 dp = tp.d_sigma.block<3, 1>(0, 0);
    const math::Quat dq = tp.d_sigma.block<4, 1>(3, 0);
    *half_slope = -(xa.p - tp.pose.p).dot(dp) / metric.m_p() - 0.5 * xa.q.dot(dq) / metric.m_o();
  }
  return metric.psi(xa, tp.pose);
}

/// The minimiser of psi over [lo, hi] (global on a grid of `grid` cells, then exact to the
/// last bit by bisection on the sign of the derivative).
inline Reference1d reference_nearest_1d(const trajectory::phri::Task& task,
                                        const trajectory::phri::DeviationMetric& metric,
                                        const math::Pose& x, double lo, double hi,
                                        int grid = 4000) {
  Reference1d ref;
  if (!(hi > lo)) {
    ref.sigma = lo;
    ref.psi = psi_1d(task, metric, x, lo);
    return ref;
  }
  int best = 0;
  double best_psi = psi_1d(task, metric, x, lo);
  for (int k = 1; k <= grid; ++k) {
    const double s = lo + (hi - lo) * k / grid;
    const double f = psi_1d(task, metric, x, s);
    if (f < best_psi) {
      best_psi = f;
      best = k;
    }
  }
  double l = best == 0 ? lo : lo + (hi - lo) * (best - 1) / grid;
  double r = best == grid ? hi : lo + (hi - lo) * (best + 1) / grid;
  double gl = 0.0;
  double gr = 0.0;
  psi_1d(task, metric, x, l, &gl);
  psi_1d(task, metric, x, r, &gr);
  if (gl >= 0.0) {
    ref.sigma = l;  // psi rises from the left end of the cell (the box bound)
  } else if (gr <= 0.0) {
    ref.sigma = r;
  } else {
    for (int n = 0; n < 200; ++n) {
      const double m = 0.5 * (l + r);
      if (m <= l || m >= r) break;
      double gm = 0.0;
      psi_1d(task, metric, x, m, &gm);
      if (gm > 0.0) {
        r = m;
      } else {
        l = m;
      }
    }
    ref.sigma = psi_1d(task, metric, x, l) <= psi_1d(task, metric, x, r) ? l : r;
  }
  ref.psi = psi_1d(task, metric, x, ref.sigma);
  return ref;
}

}  // namespace phri_test

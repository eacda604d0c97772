// The one-parameter nearest-pose search of seed 004 (eq. (11) with m = 1, nearest_pose_1d):
// against a reference converged to the last bit (tests/phri/nearest_reference.hpp) on the
// cutting arc (27)-(28) and folding phase 2, with minima inside the window, on the window's
// edge and on the task's bounds; the float instantiation; the iteration cap; the result fields.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "math/quaternion.hpp"
#include "nearest_reference.hpp"
#include "phri_test_util.hpp"
#include "trajectory/nearest_pose.hpp"
#include "trajectory/phri_tasks.hpp"

namespace {

using math::Pose;
using math::Vec3;
using phri_test::perturb;
using phri_test::random_vec;
namespace tp = trajectory::phri;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
/// The accuracy asked of the search on sigma (the cutting arc: 6 nm of curve).
constexpr double kSigmaTol = 5e-9;

struct Stats {
  double max_ds = 0.0;
  int max_iter = 0;
  int n = 0;
  int on_bound = 0;  ///< queries whose minimum is on the search box's bound
};

/// One query: nearest_pose_1d against the reference, and the result fields.
void check_query(const tp::Task& task, const tp::DeviationMetric& metric, double alpha,
                 const Pose& x, const tp::TaskParams& s_c, Stats& st) {
  const tp::TaskParams window = tp::uniform_window(task, alpha);
  tp::TaskParams lo;
  tp::TaskParams hi;
  tp::search_box(task, s_c, window, lo, hi);
  const phri_test::Reference1d ref = phri_test::reference_nearest_1d(task, metric, x, lo(0), hi(0));
  tp::TaskPoint scratch;
  const tp::NearestPoseSettings set;
  const tp::NearestPoseResult r = tp::nearest_pose_1d(task, metric, x, s_c, window, set, scratch);
  const double ds = std::fabs(r.sigma(0) - ref.sigma);
  EXPECT_LE(ds, kSigmaTol) << "sigma_c " << s_c(0) << " box [" << lo(0) << ", " << hi(0) << "]";
  EXPECT_TRUE(r.converged);
  EXPECT_FALSE(r.analytic);
  EXPECT_LE(r.iterations, set.max_iterations);
  EXPECT_GE(r.sigma(0), lo(0));
  EXPECT_LE(r.sigma(0), hi(0));
  for (int i = 1; i < tp::kMaxTaskParams; ++i) EXPECT_EQ(r.sigma(i), 0.0);
  // scratch is x_d(sigma*); q_aligned is +-x.q in the hemisphere of Q_d(sigma*); psi is (6).
  const Pose xd = task.pose(r.sigma);
  EXPECT_EQ((scratch.pose.p - xd.p).norm(), 0.0);
  EXPECT_EQ((scratch.pose.q - xd.q).norm(), 0.0);
  EXPECT_GE(r.q_aligned.dot(xd.q), 0.0);
  EXPECT_EQ(std::fabs(r.q_aligned.dot(x.q)), std::fabs(x.q.dot(x.q)));
  Pose xa = x;
  xa.q = r.q_aligned;
  EXPECT_EQ(r.psi, metric.psi(xa, xd));
  EXPECT_LE(r.psi, ref.psi + 1e-12 * (1.0 + ref.psi));
  st.max_ds = std::max(st.max_ds, ds);
  st.max_iter = std::max(st.max_iter, r.iterations);
  if (ref.sigma == lo(0) || ref.sigma == hi(0)) ++st.on_bound;
  ++st.n;
}

double uniform(std::mt19937& rng, double a, double b) {
  return std::uniform_real_distribution<double>(a, b)(rng);
}

/// Random queries around the task: sigma_true anywhere in [lower - margin, upper + margin]
/// (beyond the task's bounds: the minimum on the bound), the window centre within
/// +-centre_spread of it (beyond alpha: the minimum on the window's edge).
Stats random_queries(const tp::Task& task, const tp::DeviationMetric& metric, double alpha,
                     std::mt19937& rng, int n, double margin, double centre_spread,
                     double pos_scale, double rot_scale) {
  Stats st;
  for (int k = 0; k < n; ++k) {
    tp::TaskParams s_true = tp::TaskParams::Zero();
    s_true(0) = uniform(rng, task.lower()(0) - margin, task.upper()(0) + margin);
    const Pose x = perturb(task.pose(s_true), random_vec(rng, pos_scale * metric.r_m()),
                           random_vec(rng, rot_scale * metric.theta_m()));
    tp::TaskParams s_c = tp::TaskParams::Zero();
    s_c(0) = task.clamp(s_true)(0) + uniform(rng, -centre_spread, centre_spread);
    s_c = task.clamp(s_c);
    check_query(task, metric, alpha, x, s_c, st);
  }
  return st;
}

tp::FoldingArcTask make_folding_arc() {
  tp::FoldingArcTask arc;
  arc.set_start(perturb(tp::FoldingPlaneTask().pose(tp::TaskParams::Zero()), Vec3(0.0, 0.02, -0.12),
                        Vec3(0.0, 0.0, 0.3)));
  return arc;
}

TEST(NearestPose1d, AgreesWithTheReferenceOnTheCuttingArc) {
  std::mt19937 rng(71);
  const tp::CuttingArcTask cut;
  const tp::DeviationMetric metric(0.01, 5.0 * kDeg);
  // Near the task (as the controller meets it), inside the window.
  const Stats near = random_queries(cut, metric, 0.05, rng, 400, 0.0, 0.01, 0.5, 0.4);
  // Window centre up to 1.6 alpha off and sigma_true beyond the task's bounds: many minima on
  // the box's bound.
  const Stats edge = random_queries(cut, metric, 0.05, rng, 400, 0.03, 0.08, 0.5, 0.4);
  // Far from the task (psi up to ~10: large residual, where Gauss-Newton alone is slow).
  const Stats far = random_queries(cut, metric, 0.05, rng, 400, 0.01, 0.02, 2.5, 2.0);
  std::printf(
      "cutting arc: max |dsigma| %.2e / %.2e / %.2e (near / edge / far), iterations max %d / %d "
      "/ %d, minima on the box bound %d / %d / %d of %d\n",
      near.max_ds, edge.max_ds, far.max_ds, near.max_iter, edge.max_iter, far.max_iter,
      near.on_bound, edge.on_bound, far.on_bound, near.n);
  EXPECT_GT(edge.on_bound, 100);  // the bound cases are exercised
  EXPECT_LE(std::max({near.max_iter, edge.max_iter, far.max_iter}), 10);
}

TEST(NearestPose1d, AgreesWithTheReferenceOnFoldingPhase2) {
  std::mt19937 rng(72);
  const tp::FoldingArcTask arc = make_folding_arc();
  const tp::DeviationMetric metric(0.005, 3.0 * kDeg);
  // sigma in [-pi, pi]; the queries near the start of the arc (a window of +-0.025 rad).
  Stats st;
  for (int k = 0; k < 600; ++k) {
    tp::TaskParams s_true = tp::TaskParams::Zero();
    s_true(0) = uniform(rng, -0.3, 0.3);
    const Pose x = perturb(arc.pose(s_true), random_vec(rng, 0.5 * metric.r_m()),
                           random_vec(rng, 0.4 * metric.theta_m()));
    tp::TaskParams s_c = tp::TaskParams::Zero();
    s_c(0) = s_true(0) + uniform(rng, -0.04, 0.04);
    check_query(arc, metric, 0.025, x, s_c, st);
  }
  std::printf("folding phase 2: max |dsigma| %.2e, iterations max %d, on the bound %d of %d\n",
              st.max_ds, st.max_iter, st.on_bound, st.n);
  EXPECT_GT(st.on_bound, 50);
  EXPECT_LE(st.max_iter, 10);
}

TEST(NearestPose1d, MinimumOnTheBoundsExactly) {
  const tp::CuttingArcTask cut;
  const tp::DeviationMetric metric(0.01, 5.0 * kDeg);
  tp::TaskPoint scratch;
  const tp::TaskParams window = tp::uniform_window(cut, 0.05);
  tp::TaskParams s = tp::TaskParams::Zero();
  // Before the start of the arc (task bound 0).
  s(0) = -0.02;
  tp::TaskParams s_c = tp::TaskParams::Zero();
  s_c(0) = 0.01;
  tp::NearestPoseResult r = tp::nearest_pose_1d(cut, metric, cut.pose(s), s_c, window, {}, scratch);
  EXPECT_EQ(r.sigma(0), 0.0);
  EXPECT_TRUE(r.converged);
  // Past the end (task bound 0.125).
  s(0) = 0.14;
  s_c(0) = 0.11;
  r = tp::nearest_pose_1d(cut, metric, cut.pose(s), s_c, window, {}, scratch);
  EXPECT_EQ(r.sigma(0), 0.125);
  EXPECT_TRUE(r.converged);
  // Beyond the window's edge (sigma_c + alpha = 0.07; the true point 0.1).
  s(0) = 0.1;
  s_c(0) = 0.02;
  r = tp::nearest_pose_1d(cut, metric, cut.pose(s), s_c, window, {}, scratch);
  EXPECT_EQ(r.sigma(0), 0.07);
  EXPECT_TRUE(r.converged);
  // On the task exactly: psi* = 0 to rounding.
  s(0) = 0.0612345;
  s_c(0) = 0.06;
  r = tp::nearest_pose_1d(cut, metric, cut.pose(s), s_c, window, {}, scratch);
  EXPECT_NEAR(r.sigma(0), s(0), 1e-12);
  EXPECT_LT(r.psi, 1e-12);  // (1 - Q^T Q_d) / m_o of (6) resolves u / m_o = 1.2e-13
  // A collapsed box (sigma_c beyond the bound by more than alpha): the bound, no iteration.
  s_c(0) = 0.5;
  r = tp::nearest_pose_1d(cut, metric, cut.pose(s), s_c, window, {}, scratch);
  EXPECT_EQ(r.sigma(0), 0.125);
  EXPECT_EQ(r.iterations, 0);
  EXPECT_TRUE(r.converged);
}

TEST(NearestPose1d, NearestPoseUsesItForOneParameterTasks) {
  std::mt19937 rng(73);
  const tp::CuttingArcTask cut;
  const tp::DeviationMetric metric(0.01, 5.0 * kDeg);
  const tp::TaskParams window = tp::uniform_window(cut, 0.05);
  for (int k = 0; k < 20; ++k) {
    tp::TaskParams s = tp::TaskParams::Zero();
    s(0) = uniform(rng, 0.0, 0.125);
    const Pose x = perturb(cut.pose(s), random_vec(rng, 0.005), random_vec(rng, 0.03));
    tp::TaskPoint a;
    tp::TaskPoint b;
    const tp::NearestPoseResult r1 = tp::nearest_pose(cut, metric, x, s, window, {}, a);
    const tp::NearestPoseResult r2 = tp::nearest_pose_1d(cut, metric, x, s, window, {}, b);
    EXPECT_EQ(r1.sigma(0), r2.sigma(0));
    EXPECT_EQ(r1.iterations, r2.iterations);
    EXPECT_EQ(r1.psi, r2.psi);
    EXPECT_EQ(a.d_sigma, b.d_sigma);
  }
  // A task with more parameters goes to the LM: the same result as nearest_pose_lm.
  const tp::FoldingPlaneTask plane;
  tp::TaskPoint a;
  tp::TaskPoint b;
  const Pose x =
      perturb(plane.pose(tp::TaskParams::Zero()), Vec3(0.001, 0.002, 0.0), Vec3(0.0, 0.01, 0.0));
  const tp::TaskParams w = tp::uniform_window(plane, 0.025);
  const tp::NearestPoseResult r1 =
      tp::nearest_pose_1d(plane, metric, x, tp::TaskParams::Zero(), w, {}, a);
  const tp::NearestPoseResult r2 =
      tp::nearest_pose_lm(plane, metric, x, tp::TaskParams::Zero(), w, {}, b);
  EXPECT_EQ(r1.sigma, r2.sigma);
  EXPECT_EQ(r1.iterations, r2.iterations);
}

TEST(NearestPose1d, IterationCapIsHonoured) {
  const tp::DeviationMetric metric(0.01, 5.0 * kDeg);
  const tp::CuttingArcTask cut;
  tp::TaskParams s_true = tp::TaskParams::Zero();
  s_true(0) = 0.06;
  // psi about 4 at the minimum and the start 0.03 away: several iterations needed.
  const Pose x = perturb(cut.pose(s_true), Vec3(0.012, -0.009, 0.006), Vec3(0.06, 0.0, -0.09));
  tp::TaskParams s_c = tp::TaskParams::Zero();
  s_c(0) = 0.03;
  const tp::TaskParams window = tp::uniform_window(cut, 0.05);
  tp::TaskPoint scratch;
  const tp::NearestPoseResult full = tp::nearest_pose_1d(cut, metric, x, s_c, window, {}, scratch);
  EXPECT_TRUE(full.converged);
  EXPECT_GE(full.iterations, 3);
  for (int cap = 0; cap < full.iterations; ++cap) {
    tp::NearestPoseSettings set;
    set.max_iterations = cap;
    const tp::NearestPoseResult r = tp::nearest_pose_1d(cut, metric, x, s_c, window, set, scratch);
    EXPECT_EQ(r.iterations, cap);
    EXPECT_FALSE(r.converged);
    EXPECT_GE(r.sigma(0), 0.0);
    EXPECT_LE(r.sigma(0), 0.08);
    // The scratch holds x_d of the returned sigma.
    EXPECT_EQ((scratch.pose.p - cut.pose(r.sigma).p).norm(), 0.0);
  }
  // A cap at the iterations needed changes nothing (deterministic, bit for bit).
  tp::NearestPoseSettings set;
  set.max_iterations = full.iterations;
  const tp::NearestPoseResult same = tp::nearest_pose_1d(cut, metric, x, s_c, window, set, scratch);
  EXPECT_EQ(same.sigma(0), full.sigma(0));
  EXPECT_EQ(same.psi, full.psi);
  EXPECT_TRUE(same.converged);
}

TEST(NearestPose1d, FloatInstantiation) {
  std::mt19937 rng(74);
  const tp::CuttingArcTask cut;
  const tp::CuttingArcTaskT<float> cut_f;
  const tp::DeviationMetric metric(0.01, 5.0 * kDeg);
  const tp::DeviationMetricT<float> metric_f(0.01, 5.0 * kDeg);
  const tp::NearestPoseSettings set;
  const double u = 0.5 * static_cast<double>(std::numeric_limits<float>::epsilon());
  double max_ds = 0.0;
  double max_ds_lm = 0.0;
  int max_iter = 0;
  for (int k = 0; k < 400; ++k) {
    tp::TaskParams s_true = tp::TaskParams::Zero();
    s_true(0) = uniform(rng, -0.02, 0.145);
    Pose x = perturb(cut.pose(s_true), random_vec(rng, 0.005), random_vec(rng, 0.035));
    tp::TaskParams s_c = tp::TaskParams::Zero();
    s_c(0) = cut.clamp(s_true)(0) + uniform(rng, -0.06, 0.06);
    s_c = cut.clamp(s_c);
    // The float query, and the double reference on the same (rounded) data.
    const math::PoseT<float> xf{x.p.cast<float>(), x.q.cast<float>()};
    x.p = xf.p.cast<double>();
    x.q = xf.q.cast<double>();
    const tp::TaskParamsT<float> s_cf = s_c.cast<float>();
    const tp::TaskParamsT<float> window_f = tp::uniform_window(cut_f, 0.05F);
    tp::TaskParamsT<float> lo;
    tp::TaskParamsT<float> hi;
    tp::search_box(cut_f, s_cf, window_f, lo, hi);
    const phri_test::Reference1d ref = phri_test::reference_nearest_1d(
        cut, metric, x, static_cast<double>(lo(0)), static_cast<double>(hi(0)));
    tp::TaskPointT<float> scratch;
    const tp::NearestPoseResultT<float> r =
        tp::nearest_pose_1d(cut_f, metric_f, xf, s_cf, window_f, set, scratch);
    EXPECT_TRUE(r.converged);
    EXPECT_GE(r.q_aligned.dot(scratch.pose.q), 0.0F);
    max_ds = std::max(max_ds, std::fabs(static_cast<double>(r.sigma(0)) - ref.sigma));
    const tp::NearestPoseResultT<float> lm =
        tp::nearest_pose_lm(cut_f, metric_f, xf, s_cf, window_f, set, scratch);
    max_ds_lm = std::max(max_ds_lm, std::fabs(static_cast<double>(lm.sigma(0)) - ref.sigma));
    max_iter = std::max(max_iter, r.iterations);
    // psi to float's resolution: (1 - Q^T Q_d) / m_o of (6) in float is good to a few
    // u / m_o = 6.3e-5 absolute (the cancellation in 1 - Q^T Q_d).
    EXPECT_NEAR(static_cast<double>(r.psi), ref.psi, 4.0 * u / metric.m_o() + 1e-5 * ref.psi);
  }
  std::printf(
      "float: max |dsigma| %.2e against the double reference (the float LM %.2e), iterations "
      "max %d\n",
      max_ds, max_ds_lm, max_iter);
  // The float step tolerance (4 u (1 + |sigma|), search_tolerances<float>) stops a Newton step
  // of up to 2.7e-7 on this box untaken; the rounded task constants and residuals shift the
  // minimum by a few 1e-8 more (each 1e-8 is 12.6 nm of the arc).
  EXPECT_LE(max_ds, 4.0 * u * (1.0 + 0.125) + 1e-7);
  EXPECT_LT(max_ds, max_ds_lm);
  EXPECT_LE(max_iter, 10);
}

}  // namespace

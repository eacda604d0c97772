// Seed 004 compute costs (Google Benchmark):
//  - one control step of the proposed controller (forward kinematics, Jacobian, gravity, the
//    nearest-pose search, the law) on the cutting arc (LM search), folding phase 1 (closed form)
//    and folding phase 2 (LM search), and of the baselines;
//  - the nearest-pose search alone on the problems met along those runs, with this project's
//    bounded LM and its one-parameter search (nearest_pose_1d, what nearest_pose runs on both
//    one-parameter tasks) and, when configured with -DMC_BENCH_WITH_DLIB=ON (libdlib-dev
//    installed), dlib's box-constrained solver (find_min_box_constrained, BFGS) on the same
//    objective psi(sigma) and window: with the seed's stop setting (gradient norm 1e-19, 120
//    iterations) and with a tolerance comparable to ours; and, against the one-parameter search,
//    dlib's L-BFGS (find_min_box_constrained, lbfgs_search_strategy) and its derivative-free
//    find_min_single_variable, both on sigma scaled so that psi'' is about 1 and on
//    psi = |r|^2, with the fastest of a sweep of stop settings that meets the accuracy asked of
//    ours (5e-9 in sigma). After the benchmarks the ratios dlib / ours are printed with the
//    accuracy of each against a reference converged to the last bit
//    (tests/phri/nearest_reference.hpp); times are this thread's CPU time, the median of 7
//    passes over the problem set.
// The arm follows each task with a human-like wobble (a few mm, a degree or two), from a
// damped-least-squares IK made at start-up (not timed).
#include <benchmark/benchmark.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <vector>

#include "control/phri_baselines.hpp"
#include "control/virtual_constraint.hpp"
#include "models/lwr4.hpp"
#include "nearest_reference.hpp"
#include "trajectory/nearest_pose.hpp"
#include "trajectory/phri_tasks.hpp"

#if defined(MC_HAVE_DLIB)
#include <dlib/optimization.h>
#endif

namespace {

using control::JointVector;
using math::Pose;
using math::Vec3;
namespace tp = trajectory::phri;
namespace lwr4 = models::lwr4;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr int kSamples = 2000;  // 2 s at 1 kHz, then back

struct Sample {
  JointVector q;
  JointVector qd;
};

JointVector from_deg(const std::array<double, 7>& d) {
  JointVector q;
  for (int i = 0; i < 7; ++i) q(i) = d[static_cast<std::size_t>(i)] * kDeg;
  return q;
}

/// Joint samples whose tool follows target(t) (damped least squares, a few passes per sample).
template <typename Target>
std::vector<Sample> follow(const lwr4::Model& m, JointVector q, Target target) {
  std::vector<Sample> out;
  out.reserve(2 * kSamples);
  lwr4::Data d;
  lwr4::Jacobian jac;
  JointVector q_prev = q;
  for (int k = 0; k < kSamples; ++k) {
    const Pose goal = target(1e-3 * k);
    for (int pass = 0; pass < 4; ++pass) {
      lwr4::forward_kinematics(m, d, q);
      lwr4::tool_jacobian(d, jac);
      const Pose x = lwr4::tool_pose(d);
      math::Vec6 e;
      e.head<3>() = goal.p - x.p;
      e.tail<3>() = math::quat_log(math::quat_align(
          math::quat_multiply(goal.q, math::quat_conjugate(x.q)), math::quat_identity()));
      const Eigen::Matrix<double, 6, 6> a =
          jac * jac.transpose() + 1e-6 * Eigen::Matrix<double, 6, 6>::Identity();
      q += jac.transpose() * a.ldlt().solve(e);
    }
    out.push_back(Sample{q, (q - q_prev) / 1e-3});
    q_prev = q;
  }
  out.front().qd.setZero();
  // There and back again, so that the benchmark's wrap-around from the last sample to the
  // first is a continuous motion (the nearest-pose window follows it).
  for (int k = kSamples - 1; k >= 0; --k) {
    const auto i = static_cast<std::size_t>(k);
    out.push_back(Sample{out[i].q, -out[i].qd});
  }
  return out;
}

Pose wobble(const Pose& xd, double t, const Vec3& n) {
  Pose x = xd;
  x.p += 0.004 * std::sin(3.1 * t) * n + 0.002 * std::sin(5.3 * t) * Vec3(1.0, 0.0, 0.0);
  x.q = math::quat_multiply(math::quat_exp(Vec3(0.02 * std::sin(2.3 * t), 0.015 * std::cos(1.7 * t),
                                                0.01 * std::sin(4.1 * t))),
                            x.q);
  return x;
}

struct Fixture {
  lwr4::Model cut_model = lwr4::make_lwr4_model();
  lwr4::Model fold_model = lwr4::make_lwr4_model();
  tp::CuttingArcTask cut;
  tp::FoldingTask fold_plane_holder;  // phase 1
  tp::FoldingTask fold_arc_holder;    // switched to phase 2 at x0
  std::vector<Sample> cut_samples;
  std::vector<Sample> plane_samples;
  std::vector<Sample> arc_samples;
  control::VirtualConstraintParams cut_params;
  control::VirtualConstraintParams fold_params;

  Fixture() {
    cut_model.tool.p = Vec3(0.0, 0.0, tp::kCuttingToolLength);
    fold_model.tool.p =
        Vec3(tp::kFoldingToolOffset[0], tp::kFoldingToolOffset[1], tp::kFoldingToolOffset[2]);
    fold_params.r_m = 0.005;
    fold_params.theta_m = 3.0 * kDeg;
    fold_params.alpha = 0.025;
    const Vec3 centre(0.0, 0.5585, -0.0869);
    cut_samples = follow(cut_model, from_deg(tp::kCuttingQ0Deg), [&](double t) {
      tp::TaskParams s = tp::TaskParams::Zero();
      s(0) = 0.005 + 0.11 * t / 2.0;
      const Pose xd = cut.pose(s);
      return wobble(xd, t, (xd.p - centre).normalized());
    });
    const tp::Task& plane = fold_plane_holder.active();
    plane_samples = follow(fold_model, from_deg(tp::kFoldingQ0Deg), [&](double t) {
      tp::TaskParams s = tp::TaskParams::Zero();
      s << 0.02 + 0.05 * t, 0.03 * t, 0.2 * t, 0.0, 0.0, 0.0;
      return wobble(plane.pose(s), t, fold_plane_holder.contact_phase().normal());
    });
    lwr4::Data d;
    lwr4::forward_kinematics(fold_model, d, from_deg(tp::kFoldingQ0Deg));
    fold_arc_holder.switch_to_rotation(lwr4::tool_pose(d));
    const tp::Task& arc = fold_arc_holder.active();
    arc_samples = follow(fold_model, from_deg(tp::kFoldingQ0Deg), [&](double t) {
      tp::TaskParams s = tp::TaskParams::Zero();
      s(0) = 0.25 * t;
      return wobble(arc.pose(s), t, Vec3(0.0, 0.34, 0.93).normalized());
    });
  }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

template <typename Controller>
void run_steps(benchmark::State& state, Controller& c, const std::vector<Sample>& samples) {
  std::size_t k = 0;
  long iterations = 0;
  long calls = 0;
  for (auto _ : state) {
    const control::PhriCommand& cmd = c.step(samples[k].q, samples[k].qd);
    benchmark::DoNotOptimize(cmd.tau.data());
    iterations += cmd.nearest_iterations;
    ++calls;
    if (++k == samples.size()) k = 0;
  }
  state.counters["lm_iter_mean"] = static_cast<double>(iterations) / static_cast<double>(calls);
  state.counters["lm_iter_max"] = c.counters().nearest_iterations_max;
  state.counters["psi_max"] = c.counters().psi_max;
}

void BM_GacStep_Cutting(benchmark::State& state) {
  Fixture& f = fixture();
  control::VirtualConstraintController c(f.cut_model, f.cut_params);
  c.set_task(&f.cut, tp::TaskParams::Zero());
  run_steps(state, c, f.cut_samples);
}
BENCHMARK(BM_GacStep_Cutting);

void BM_GacStep_FoldingPhase1(benchmark::State& state) {
  Fixture& f = fixture();
  control::VirtualConstraintController c(f.fold_model, f.fold_params);
  c.set_task(&f.fold_plane_holder.active(), tp::TaskParams::Zero());
  run_steps(state, c, f.plane_samples);
}
BENCHMARK(BM_GacStep_FoldingPhase1);

void BM_GacStep_FoldingPhase2(benchmark::State& state) {
  Fixture& f = fixture();
  control::VirtualConstraintController c(f.fold_model, f.fold_params);
  c.set_task(&f.fold_arc_holder.active(), tp::TaskParams::Zero());
  run_steps(state, c, f.arc_samples);
}
BENCHMARK(BM_GacStep_FoldingPhase2);

void BM_DcStep_Cutting(benchmark::State& state) {
  Fixture& f = fixture();
  control::DissipativeConstraintController c(f.cut_model, control::DissipativeConstraintParams{});
  c.set_task(&f.cut, tp::TaskParams::Zero());
  run_steps(state, c, f.cut_samples);
}
BENCHMARK(BM_DcStep_Cutting);

void BM_GcStep_Folding(benchmark::State& state) {
  Fixture& f = fixture();
  control::GravityCompensationController c(f.fold_model, control::GravityCompensationParams{});
  c.set_task(&f.fold_plane_holder.active(), tp::TaskParams::Zero());
  run_steps(state, c, f.plane_samples);
}
BENCHMARK(BM_GcStep_Folding);

// ---------------------------------------------------------------------------------------------
// The nearest-pose search alone.
// ---------------------------------------------------------------------------------------------

struct Problem {
  Pose x;
  tp::TaskParams sigma_c;
};

/// The (x, sigma*_{k-1}) pairs the controller meets along a run.
std::vector<Problem> problems(const lwr4::Model& m, const control::VirtualConstraintParams& p,
                              const tp::Task& task, const std::vector<Sample>& samples) {
  control::VirtualConstraintController c(m, p);
  c.set_task(&task, tp::TaskParams::Zero());
  std::vector<Problem> out;
  tp::TaskParams prev = tp::TaskParams::Zero();
  for (const Sample& s : samples) {
    const control::PhriCommand& cmd = c.step(s.q, s.qd);
    out.push_back(Problem{cmd.x, prev});
    prev = cmd.sigma;
  }
  return out;
}

struct ProblemSet {
  std::vector<Problem> cut;
  std::vector<Problem> arc;
};

ProblemSet& problem_set() {
  static ProblemSet ps = [] {
    Fixture& f = fixture();
    ProblemSet s;
    s.cut = problems(f.cut_model, f.cut_params, f.cut, f.cut_samples);
    s.arc = problems(f.fold_model, f.fold_params, f.fold_arc_holder.active(), f.arc_samples);
    return s;
  }();
  return ps;
}

/// One search (`search`: nearest_pose_lm or nearest_pose_1d) per iteration over the problems.
template <typename Search>
void search_alone(benchmark::State& state, Search search, const tp::Task& task,
                  const tp::DeviationMetric& metric, double alpha, const std::vector<Problem>& ps,
                  const tp::NearestPoseSettings& set) {
  const tp::TaskParams window = tp::uniform_window(task, alpha);
  tp::TaskPoint scratch;
  std::size_t k = 0;
  long iterations = 0;
  long calls = 0;
  for (auto _ : state) {
    const tp::NearestPoseResult r =
        search(task, metric, ps[k].x, ps[k].sigma_c, window, set, scratch);
    benchmark::DoNotOptimize(r.psi);
    iterations += r.iterations;
    ++calls;
    if (++k == ps.size()) k = 0;
  }
  state.counters["iter_mean"] = static_cast<double>(iterations) / static_cast<double>(calls);
}

void lm_alone(benchmark::State& state, const tp::Task& task, const tp::DeviationMetric& metric,
              double alpha, const std::vector<Problem>& ps, const tp::NearestPoseSettings& set) {
  search_alone(state, tp::nearest_pose_lm<double>, task, metric, alpha, ps, set);
}

void BM_NearestLm_Cutting(benchmark::State& state) {
  Fixture& f = fixture();
  lm_alone(state, f.cut, tp::DeviationMetric(0.01, 5.0 * kDeg), 0.05, problem_set().cut, {});
}
BENCHMARK(BM_NearestLm_Cutting);

void BM_NearestLm_FoldingPhase2(benchmark::State& state) {
  Fixture& f = fixture();
  lm_alone(state, f.fold_arc_holder.active(), tp::DeviationMetric(0.005, 3.0 * kDeg), 0.025,
           problem_set().arc, {});
}
BENCHMARK(BM_NearestLm_FoldingPhase2);

/// The LM with its tolerances off, run to exactly N iterations: the cost of N iterations.
void BM_NearestLm_FixedIterations(benchmark::State& state) {
  Fixture& f = fixture();
  tp::NearestPoseSettings set;
  set.max_iterations = static_cast<int>(state.range(0));
  set.gradient_tolerance = -1.0;
  set.step_tolerance = -1.0;
  set.decrease_tolerance = -1.0;
  set.rejected_step_tolerance = -1.0;
  set.initial_damping = 1e3;  // slow steps, so none reaches psi = 0 early
  lm_alone(state, f.fold_arc_holder.active(), tp::DeviationMetric(0.005, 3.0 * kDeg), 0.025,
           problem_set().arc, set);
}
BENCHMARK(BM_NearestLm_FixedIterations)->Arg(1)->Arg(10)->Arg(30)->Arg(120);

/// One evaluation of x_d(sigma) and its derivative (the unit of work of every search here).
void BM_TaskEvaluate_Cutting(benchmark::State& state) {
  Fixture& f = fixture();
  const tp::Task& task = f.cut;
  tp::TaskPoint pt;
  tp::TaskParams s = tp::TaskParams::Zero();
  long k = 0;
  for (auto _ : state) {
    s(0) = 1e-5 * static_cast<double>(k % 12500);
    task.evaluate(s, pt);
    benchmark::DoNotOptimize(pt.d_sigma.data());
    ++k;
  }
}
BENCHMARK(BM_TaskEvaluate_Cutting);

/// The one-parameter search alone (nearest_pose_1d), as nearest_pose runs it on these tasks.
void one_d_alone(benchmark::State& state, const tp::Task& task, const tp::DeviationMetric& metric,
                 double alpha, const std::vector<Problem>& ps) {
  search_alone(state, tp::nearest_pose_1d<double>, task, metric, alpha, ps, {});
}

void BM_Nearest1d_Cutting(benchmark::State& state) {
  Fixture& f = fixture();
  one_d_alone(state, f.cut, tp::DeviationMetric(0.01, 5.0 * kDeg), 0.05, problem_set().cut);
}
BENCHMARK(BM_Nearest1d_Cutting);

void BM_Nearest1d_FoldingPhase2(benchmark::State& state) {
  Fixture& f = fixture();
  one_d_alone(state, f.fold_arc_holder.active(), tp::DeviationMetric(0.005, 3.0 * kDeg), 0.025,
              problem_set().arc);
}
BENCHMARK(BM_Nearest1d_FoldingPhase2);

#if defined(MC_HAVE_DLIB)

using column_vector = dlib::matrix<double, 0, 1>;

/// psi(sigma) and its gradient for dlib, same task, metric and window as ours.
struct DlibProblem {
  const tp::Task* task;
  const tp::DeviationMetric* metric;
  Pose x;
  mutable tp::TaskPoint tp_;

  tp::TaskParams sigma_of(const column_vector& s) const {
    tp::TaskParams sg = tp::TaskParams::Zero();
    for (long i = 0; i < s.size(); ++i) sg(i) = s(i);
    return sg;
  }
  double value(const column_vector& s) const {
    task->evaluate(sigma_of(s), tp_);
    Pose xa = x;
    xa.q = math::quat_align(x.q, tp_.pose.q);
    return metric->psi(xa, tp_.pose);
  }
  column_vector gradient(const column_vector& s) const {
    task->evaluate(sigma_of(s), tp_);
    Pose xa = x;
    xa.q = math::quat_align(x.q, tp_.pose.q);
    const math::Vec7 r = metric->residual(xa, tp_.pose);
    column_vector g(s.size());
    for (long i = 0; i < s.size(); ++i) {
      const int c = static_cast<int>(i);
      g(i) = -2.0 * (metric->position_weight() * r.head<3>().dot(tp_.d_sigma.block<3, 1>(0, c)) +
                     metric->orientation_weight() * r.tail<4>().dot(tp_.d_sigma.block<4, 1>(3, c)));
    }
    return g;
  }
};

struct DlibResult {
  double psi;
  double sigma;
};

template <typename Stop>
DlibResult dlib_solve(const tp::Task& task, const tp::DeviationMetric& metric, double alpha,
                      const Problem& pr, Stop stop) {
  tp::TaskParams lo;
  tp::TaskParams hi;
  tp::search_box(task, pr.sigma_c, tp::uniform_window(task, alpha), lo, hi);
  const long m = task.dimension();
  column_vector s(m);
  column_vector l(m);
  column_vector u(m);
  for (long i = 0; i < m; ++i) {
    l(i) = lo(i);
    u(i) = hi(i);
    s(i) = std::min(std::max(pr.sigma_c(i), lo(i)), hi(i));
  }
  DlibProblem p{&task, &metric, pr.x, {}};
  const double psi = dlib::find_min_box_constrained(
      dlib::bfgs_search_strategy(), stop, [&](const column_vector& a) { return p.value(a); },
      [&](const column_vector& a) { return p.gradient(a); }, s, l, u);
  return DlibResult{psi, s(0)};
}

void dlib_alone(benchmark::State& state, const tp::Task& task, const tp::DeviationMetric& metric,
                double alpha, const std::vector<Problem>& ps, bool seed_setting) {
  std::size_t k = 0;
  for (auto _ : state) {
    DlibResult r{};
    if (seed_setting) {
      r = dlib_solve(task, metric, alpha, ps[k], dlib::gradient_norm_stop_strategy(1e-19, 120));
    } else {
      r = dlib_solve(task, metric, alpha, ps[k], dlib::objective_delta_stop_strategy(1e-15, 120));
    }
    benchmark::DoNotOptimize(r.psi);
    if (++k == ps.size()) k = 0;
  }
}

void BM_NearestDlib_Cutting_Seed120(benchmark::State& state) {
  Fixture& f = fixture();
  dlib_alone(state, f.cut, tp::DeviationMetric(0.01, 5.0 * kDeg), 0.05, problem_set().cut, true);
}
BENCHMARK(BM_NearestDlib_Cutting_Seed120);

void BM_NearestDlib_Cutting_Tol(benchmark::State& state) {
  Fixture& f = fixture();
  dlib_alone(state, f.cut, tp::DeviationMetric(0.01, 5.0 * kDeg), 0.05, problem_set().cut, false);
}
BENCHMARK(BM_NearestDlib_Cutting_Tol);

void BM_NearestDlib_FoldingPhase2_Seed120(benchmark::State& state) {
  Fixture& f = fixture();
  dlib_alone(state, f.fold_arc_holder.active(), tp::DeviationMetric(0.005, 3.0 * kDeg), 0.025,
             problem_set().arc, true);
}
BENCHMARK(BM_NearestDlib_FoldingPhase2_Seed120);

void BM_NearestDlib_FoldingPhase2_Tol(benchmark::State& state) {
  Fixture& f = fixture();
  dlib_alone(state, f.fold_arc_holder.active(), tp::DeviationMetric(0.005, 3.0 * kDeg), 0.025,
             problem_set().arc, false);
}
BENCHMARK(BM_NearestDlib_FoldingPhase2_Tol);

/// This thread's CPU time [ns]: on a shared machine the wall clock also counts the time the
/// thread waits for a core (Google Benchmark's "CPU" column is the same clock).
double thread_cpu_ns() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e9 * static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec);
}

/// Median over `repeats` passes of the mean time per problem [ns] of `solve` over all problems.
template <typename F>
double median_ns(const std::vector<Problem>& ps, F solve, int repeats = 7) {
  std::vector<double> reps;
  for (int r = 0; r < repeats; ++r) {
    const double t0 = thread_cpu_ns();
    for (const Problem& p : ps) solve(p);
    const double t1 = thread_cpu_ns();
    reps.push_back((t1 - t0) / static_cast<double>(ps.size()));
  }
  std::sort(reps.begin(), reps.end());
  return reps[reps.size() / 2];
}

void print_ratio(const char* name, const tp::Task& task, const tp::DeviationMetric& metric,
                 double alpha, const std::vector<Problem>& ps) {
  const tp::TaskParams window = tp::uniform_window(task, alpha);
  tp::TaskPoint scratch;
  double max_dpsi_seed = 0.0;
  double max_dpsi_tol = 0.0;
  double max_dsigma = 0.0;
  int ours_max_iter = 0;
  for (const Problem& p : ps) {
    const tp::NearestPoseResult r =
        tp::nearest_pose_lm(task, metric, p.x, p.sigma_c, window, {}, scratch);
    ours_max_iter = std::max(ours_max_iter, r.iterations);
    const DlibResult a =
        dlib_solve(task, metric, alpha, p, dlib::gradient_norm_stop_strategy(1e-19, 120));
    const DlibResult b =
        dlib_solve(task, metric, alpha, p, dlib::objective_delta_stop_strategy(1e-15, 120));
    max_dpsi_seed = std::max(max_dpsi_seed, r.psi - a.psi);
    max_dpsi_tol = std::max(max_dpsi_tol, r.psi - b.psi);
    max_dsigma = std::max(max_dsigma, std::fabs(r.sigma(0) - a.sigma));
  }
  double sink = 0.0;
  const double ours = median_ns(ps, [&](const Problem& p) {
    sink += tp::nearest_pose_lm(task, metric, p.x, p.sigma_c, window, {}, scratch).psi;
  });
  const double seed = median_ns(ps, [&](const Problem& p) {
    sink += dlib_solve(task, metric, alpha, p, dlib::gradient_norm_stop_strategy(1e-19, 120)).psi;
  });
  const double tol = median_ns(ps, [&](const Problem& p) {
    sink += dlib_solve(task, metric, alpha, p, dlib::objective_delta_stop_strategy(1e-15, 120)).psi;
  });
  benchmark::DoNotOptimize(sink);
  std::printf(
      "%s (%zu problems): bounded LM %.0f ns (max %d iterations); dlib BFGS box, seed stop "
      "(|g| < 1e-19, 120 it.) %.0f ns = %.1fx; dlib, delta 1e-15 %.0f ns = %.1fx; "
      "psi(ours) - psi(dlib) max %.1e / %.1e, |dsigma| max %.1e\n",
      name, ps.size(), ours, ours_max_iter, seed, seed / ours, tol, tol / ours, max_dpsi_seed,
      max_dpsi_tol, max_dsigma);
}

// ---- The one-parameter search against dlib's L-BFGS and single-variable minimiser ----------

/// u = c sigma_1 with c = sqrt(2) |Jr| at the middle of the task's box (Jr = -W dx_d/dsigma):
/// psi''(u) is then about 1 near a small-residual minimum, so dlib's first quasi-Newton step
/// (identity Hessian) is a Newton step and its stop tests see O(1) gradients. One constant per
/// task, computed once.
double dlib_scale(const tp::Task& task, const tp::DeviationMetric& metric) {
  tp::TaskParams mid = tp::TaskParams::Zero();
  mid(0) = 0.5 * (task.lower()(0) + task.upper()(0));
  tp::TaskPoint pt;
  task.evaluate(mid, pt);
  const double jp = metric.position_weight() * pt.d_sigma.block<3, 1>(0, 0).norm();
  const double jo = metric.orientation_weight() * pt.d_sigma.block<4, 1>(3, 0).norm();
  return std::sqrt(2.0 * (jp * jp + jo * jo));
}

/// One dlib configuration for the one-parameter problem.
struct Dlib1dConfig {
  enum Kind { kLbfgsDelta, kLbfgsGradient, kSingleVariable } kind;
  double tol;     ///< objective delta, gradient norm (in u) or find_min_single_variable's eps
  double radius;  ///< find_min_single_variable's initial search radius in u
  long memory;    ///< L-BFGS memory
};

void describe(const Dlib1dConfig& c, char* buf, std::size_t n) {
  switch (c.kind) {
    case Dlib1dConfig::kLbfgsDelta:
      std::snprintf(buf, n, "L-BFGS(%ld) box, objective delta %.0e", c.memory, c.tol);
      break;
    case Dlib1dConfig::kLbfgsGradient:
      std::snprintf(buf, n, "L-BFGS(%ld) box, gradient norm %.0e", c.memory, c.tol);
      break;
    case Dlib1dConfig::kSingleVariable:
      std::snprintf(buf, n, "single variable, eps %.0e, radius %.0e", c.tol, c.radius);
      break;
  }
}

struct Dlib1dProblem {
  const tp::Task* task;
  const tp::DeviationMetric* metric;
  double c;
  Pose x;
  mutable tp::TaskPoint tp_;
  mutable long evaluations = 0;

  /// psi(u / c) as |r|^2 (DeviationMetric::residual: the form (6) as printed,
  /// 1 - Q^T Q_d over m_o, carries a rounding of u / m_o = 3e-13 on folding phase 2, which
  /// alone keeps a derivative-free search 2e-8 off in sigma) and, when wanted, dpsi/du.
  double eval(double u, double* dpsi_du) const {
    tp::TaskParams sg = tp::TaskParams::Zero();
    sg(0) = u / c;
    task->evaluate(sg, tp_);
    ++evaluations;
    Pose xa = x;
    xa.q = math::quat_align(x.q, tp_.pose.q);
    const math::Vec7 r = metric->residual(xa, tp_.pose);
    if (dpsi_du != nullptr) {
      *dpsi_du = -2.0 / c *
                 (metric->position_weight() * r.head<3>().dot(tp_.d_sigma.block<3, 1>(0, 0)) +
                  metric->orientation_weight() * r.tail<4>().dot(tp_.d_sigma.block<4, 1>(3, 0)));
    }
    return r.squaredNorm();
  }
};

struct Dlib1dResult {
  double psi;
  double sigma;
  long evaluations;
  bool failed;  ///< find_min_single_variable threw (iteration limit before its eps)
};

/// dlib on psi(u / c) over the same box (task bounds and window) from the same start.
Dlib1dResult dlib_1d(const tp::Task& task, const tp::DeviationMetric& metric, double alpha,
                     double c, const Problem& pr, const Dlib1dConfig& cfg) {
  tp::TaskParams lo;
  tp::TaskParams hi;
  tp::search_box(task, pr.sigma_c, tp::uniform_window(task, alpha), lo, hi);
  const double u0 = c * std::min(std::max(pr.sigma_c(0), lo(0)), hi(0));
  Dlib1dProblem p{&task, &metric, c, pr.x, {}, 0};
  if (cfg.kind == Dlib1dConfig::kSingleVariable) {
    double u = u0;
    double psi = 0.0;
    bool failed = false;
    try {
      psi = dlib::find_min_single_variable([&](double a) { return p.eval(a, nullptr); }, u,
                                           c * lo(0), c * hi(0), cfg.tol, 200, cfg.radius);
    } catch (const dlib::optimize_single_variable_failure&) {
      failed = true;
      psi = p.eval(u, nullptr);
    }
    return Dlib1dResult{psi, u / c, p.evaluations, failed};
  }
  column_vector u(1);
  column_vector l(1);
  column_vector h(1);
  l(0) = c * lo(0);
  h(0) = c * hi(0);
  u(0) = u0;
  const auto f = [&](const column_vector& a) { return p.eval(a(0), nullptr); };
  const auto df = [&](const column_vector& a) {
    column_vector g(1);
    p.eval(a(0), &g(0));
    return g;
  };
  const auto strategy = dlib::lbfgs_search_strategy(static_cast<unsigned long>(cfg.memory));
  double psi = 0.0;
  if (cfg.kind == Dlib1dConfig::kLbfgsDelta) {
    psi = dlib::find_min_box_constrained(
        strategy, dlib::objective_delta_stop_strategy(cfg.tol, 120), f, df, u, l, h);
  } else {
    psi = dlib::find_min_box_constrained(strategy, dlib::gradient_norm_stop_strategy(cfg.tol, 120),
                                         f, df, u, l, h);
  }
  return Dlib1dResult{psi, u(0) / c, p.evaluations, false};
}

/// The settings of the Google Benchmark entries below: the sweep's choice on the cutting
/// problems (print_1d_ratio sweeps again and uses its own choice).
constexpr Dlib1dConfig kLbfgsDefault{Dlib1dConfig::kLbfgsGradient, 1e-6, 0.0, 1};
constexpr Dlib1dConfig kSingleDefault{Dlib1dConfig::kSingleVariable, 1e-5, 1e-3, 0};

void dlib_1d_alone(benchmark::State& state, const Dlib1dConfig& cfg) {
  Fixture& f = fixture();
  const tp::DeviationMetric metric(0.01, 5.0 * kDeg);
  const double c = dlib_scale(f.cut, metric);
  const std::vector<Problem>& ps = problem_set().cut;
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(dlib_1d(f.cut, metric, 0.05, c, ps[k], cfg).psi);
    if (++k == ps.size()) k = 0;
  }
}

void BM_Nearest1dDlibLbfgs_Cutting(benchmark::State& state) { dlib_1d_alone(state, kLbfgsDefault); }
BENCHMARK(BM_Nearest1dDlibLbfgs_Cutting);

void BM_Nearest1dDlibSingleVariable_Cutting(benchmark::State& state) {
  dlib_1d_alone(state, kSingleDefault);
}
BENCHMARK(BM_Nearest1dDlibSingleVariable_Cutting);

struct Accuracy {
  double max_ds = 0.0;    ///< max |sigma - sigma_ref|
  double max_dpsi = 0.0;  ///< max psi - psi_ref
  long evaluations = 0;
  int max_evaluations = 0;
  int failures = 0;

  void add(double sigma, double psi, const phri_test::Reference1d& ref, long evals, bool failed) {
    max_ds = std::max(max_ds, std::fabs(sigma - ref.sigma));
    max_dpsi = std::max(max_dpsi, psi - ref.psi);
    evaluations += evals;
    max_evaluations = std::max(max_evaluations, static_cast<int>(evals));
    if (failed) ++failures;
  }
};

/// The accuracy asked of the one-parameter search (|dsigma| against the reference).
constexpr double kSigmaTarget = 5e-9;

struct Dlib1dChoice {
  Dlib1dConfig cfg{};
  Accuracy acc;
  double ns = 0.0;
  bool found = false;
};

/// Every configuration of `cfgs` on the problem set: accuracy, then the median time of 3
/// passes; returns the fastest that meets kSigmaTarget with no failure (else the most
/// accurate, flagged not found).
Dlib1dChoice sweep(const tp::Task& task, const tp::DeviationMetric& metric, double alpha, double c,
                   const std::vector<Problem>& ps, const std::vector<phri_test::Reference1d>& refs,
                   const std::vector<Dlib1dConfig>& cfgs) {
  Dlib1dChoice best;
  Dlib1dChoice most_accurate;
  most_accurate.acc.max_ds = 1e300;
  for (const Dlib1dConfig& cfg : cfgs) {
    Accuracy acc;
    for (std::size_t i = 0; i < ps.size(); ++i) {
      const Dlib1dResult r = dlib_1d(task, metric, alpha, c, ps[i], cfg);
      acc.add(r.sigma, r.psi, refs[i], r.evaluations, r.failed);
    }
    double sink = 0.0;
    const double ns = median_ns(
        ps, [&](const Problem& p) { sink += dlib_1d(task, metric, alpha, c, p, cfg).psi; }, 3);
    benchmark::DoNotOptimize(sink);
    char buf[96];
    describe(cfg, buf, sizeof buf);
    const bool ok = acc.max_ds <= kSigmaTarget && acc.failures == 0;
    std::printf("    %-44s %7.0f ns, |dsigma| max %.1e, evaluations mean %5.2f, failed %d%s\n", buf,
                ns, acc.max_ds,
                static_cast<double>(acc.evaluations) / static_cast<double>(ps.size()), acc.failures,
                ok ? "" : "  (misses the accuracy)");
    if (ok && (!best.found || ns < best.ns)) best = Dlib1dChoice{cfg, acc, ns, true};
    if (acc.max_ds < most_accurate.acc.max_ds) most_accurate = Dlib1dChoice{cfg, acc, ns, false};
  }
  return best.found ? best : most_accurate;
}

/// The one-parameter search, the LM and dlib's L-BFGS and single-variable minimiser on the same
/// problems: accuracy against the reference; dlib's stop settings swept and the fastest that
/// meets kSigmaTarget kept; then the times of 9 interleaved passes over the set.
void print_1d_ratio(const char* name, const tp::Task& task, const tp::DeviationMetric& metric,
                    double alpha, const std::vector<Problem>& ps) {
  const tp::TaskParams window = tp::uniform_window(task, alpha);
  const double c = dlib_scale(task, metric);
  tp::TaskPoint scratch;
  std::vector<phri_test::Reference1d> refs;
  refs.reserve(ps.size());
  Accuracy ours;
  Accuracy lm;
  int ours_not_converged = 0;
  int ours_max_iter = 0;
  for (const Problem& p : ps) {
    tp::TaskParams lo;
    tp::TaskParams hi;
    tp::search_box(task, p.sigma_c, window, lo, hi);
    refs.push_back(phri_test::reference_nearest_1d(task, metric, p.x, lo(0), hi(0)));
    const tp::NearestPoseResult r =
        tp::nearest_pose_1d(task, metric, p.x, p.sigma_c, window, {}, scratch);
    ours.add(r.sigma(0), r.psi, refs.back(), r.iterations + 1, false);
    ours_max_iter = std::max(ours_max_iter, r.iterations);
    if (!r.converged) ++ours_not_converged;
    const tp::NearestPoseResult q =
        tp::nearest_pose_lm(task, metric, p.x, p.sigma_c, window, {}, scratch);
    lm.add(q.sigma(0), q.psi, refs.back(), q.iterations + 1, false);
  }
  std::printf("%s, one parameter (%zu problems; sigma scaled by %.1f for dlib), dlib settings:\n",
              name, ps.size(), c);
  std::vector<Dlib1dConfig> lbfgs_cfgs;
  for (const long m : {1L, 5L}) {
    for (const double d : {1e-9, 1e-10, 1e-11, 1e-12, 1e-13}) {
      lbfgs_cfgs.push_back(Dlib1dConfig{Dlib1dConfig::kLbfgsDelta, d, 0.0, m});
    }
    for (const double g : {1e-4, 1e-5, 1e-6, 1e-7}) {
      lbfgs_cfgs.push_back(Dlib1dConfig{Dlib1dConfig::kLbfgsGradient, g, 0.0, m});
    }
  }
  std::vector<Dlib1dConfig> single_cfgs;
  for (const double eps : {1e-5, 3e-6, 1e-6, 5e-7, 2e-7}) {
    for (const double radius : {1e-3, 1e-2, 1e-1}) {
      single_cfgs.push_back(Dlib1dConfig{Dlib1dConfig::kSingleVariable, eps, radius, 0});
    }
  }
  const Dlib1dChoice lbfgs = sweep(task, metric, alpha, c, ps, refs, lbfgs_cfgs);
  const Dlib1dChoice single = sweep(task, metric, alpha, c, ps, refs, single_cfgs);

  // The four solvers' passes interleaved, 9 rounds: on a shared machine the load drifts, and
  // it then weighs on all four alike; the ratios are the medians of the per-round ratios.
  double sink = 0.0;
  std::vector<double> t[4];
  std::vector<double> ratio[3];
  for (int round = 0; round < 9; ++round) {
    double ns[4];
    ns[0] = median_ns(
        ps,
        [&](const Problem& p) {
          sink += tp::nearest_pose_1d(task, metric, p.x, p.sigma_c, window, {}, scratch).psi;
        },
        1);
    ns[1] = median_ns(
        ps,
        [&](const Problem& p) {
          sink += tp::nearest_pose_lm(task, metric, p.x, p.sigma_c, window, {}, scratch).psi;
        },
        1);
    ns[2] = median_ns(
        ps, [&](const Problem& p) { sink += dlib_1d(task, metric, alpha, c, p, lbfgs.cfg).psi; },
        1);
    ns[3] = median_ns(
        ps, [&](const Problem& p) { sink += dlib_1d(task, metric, alpha, c, p, single.cfg).psi; },
        1);
    for (int i = 0; i < 4; ++i) t[i].push_back(ns[i]);
    for (int i = 0; i < 3; ++i) ratio[i].push_back(ns[i + 1] / ns[0]);
  }
  const auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  const double t_ours = median(t[0]);
  const double t_lm = median(t[1]);
  const double t_lbfgs = median(t[2]);
  const double t_single = median(t[3]);
  const double r_lm = median(ratio[0]);
  const double r_lbfgs = median(ratio[1]);
  const double r_single = median(ratio[2]);
  benchmark::DoNotOptimize(sink);
  const double n = static_cast<double>(ps.size());
  char lbfgs_name[96];
  char single_name[96];
  describe(lbfgs.cfg, lbfgs_name, sizeof lbfgs_name);
  describe(single.cfg, single_name, sizeof single_name);
  std::printf(
      "  %s, medians of 9 interleaved passes (ratio: median of the per-pass ratios):\n"
      "  nearest_pose_1d  %7.0f ns            |dsigma| max %.1e, psi - psi_ref max %.1e, "
      "evaluations mean %.2f max %d (iterations max %d), not converged %d\n"
      "  bounded LM       %7.0f ns = %5.1fx, |dsigma| max %.1e, psi - psi_ref max %.1e, "
      "evaluations mean %.2f max %d\n"
      "  dlib %-44s %7.0f ns = %5.1fx, |dsigma| max %.1e, psi - psi_ref max %.1e, evaluations "
      "mean %.2f max %d%s\n"
      "  dlib %-44s %7.0f ns = %5.1fx, |dsigma| max %.1e, psi - psi_ref max %.1e, evaluations "
      "mean %.2f max %d, failed %d%s\n",
      name, t_ours, ours.max_ds, ours.max_dpsi, static_cast<double>(ours.evaluations) / n,
      ours.max_evaluations, ours_max_iter, ours_not_converged, t_lm, r_lm, lm.max_ds, lm.max_dpsi,
      static_cast<double>(lm.evaluations) / n, lm.max_evaluations, lbfgs_name, t_lbfgs, r_lbfgs,
      lbfgs.acc.max_ds, lbfgs.acc.max_dpsi, static_cast<double>(lbfgs.acc.evaluations) / n,
      lbfgs.acc.max_evaluations, lbfgs.found ? "" : " (no setting met 5e-9: the most accurate)",
      single_name, t_single, r_single, single.acc.max_ds, single.acc.max_dpsi,
      static_cast<double>(single.acc.evaluations) / n, single.acc.max_evaluations,
      single.acc.failures, single.found ? "" : " (no setting met 5e-9: the most accurate)");
}

#endif  // MC_HAVE_DLIB

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
#if defined(MC_HAVE_DLIB)
  Fixture& f = fixture();
  print_ratio("cutting arc", f.cut, tp::DeviationMetric(0.01, 5.0 * kDeg), 0.05, problem_set().cut);
  print_ratio("folding phase 2", f.fold_arc_holder.active(), tp::DeviationMetric(0.005, 3.0 * kDeg),
              0.025, problem_set().arc);
  print_1d_ratio("cutting arc", f.cut, tp::DeviationMetric(0.01, 5.0 * kDeg), 0.05,
                 problem_set().cut);
  print_1d_ratio("folding phase 2", f.fold_arc_holder.active(),
                 tp::DeviationMetric(0.005, 3.0 * kDeg), 0.025, problem_set().arc);
#else
  std::printf("dlib not found: no comparison\n");
#endif
  return 0;
}

// The seed 004 controllers never allocate: this binary replaces the global allocation functions
// (and, outside the sanitizer build, malloc and friends) with counting versions and runs 10,000
// control steps of each controller - GAC on the cutting arc (LM search; also with the
// sampled-wall damping) and on both folding phases (closed form, then LM after the switch), DC
// and GC - on a moving arm.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <new>

#include "control/phri_baselines.hpp"
#include "control/virtual_constraint.hpp"
#include "models/lwr4.hpp"
#include "trajectory/phri_tasks.hpp"

#define MC_TEST_ALLOC_HOOKS_IMPLEMENTATION  // this binary links no mc_test_alloc_hooks
#include "../common/alloc_hooks.hpp"

using mc_test::g_counting;
using mc_test::g_mallocs;
using mc_test::g_news;

namespace {

using control::JointVector;
namespace tp = trajectory::phri;
namespace lwr4 = models::lwr4;

constexpr double kDeg = 3.14159265358979323846 / 180.0;

JointVector from_deg(const std::array<double, 7>& d) {
  JointVector q;
  for (int i = 0; i < 7; ++i) q(i) = d[static_cast<std::size_t>(i)] * kDeg;
  return q;
}

/// A small joint-space wobble around q0 (moves the tool a few millimetres).
JointVector wobble(const JointVector& q0, int k, JointVector& qd) {
  JointVector q = q0;
  for (int i = 0; i < 7; ++i) {
    const double w = 2.0 + 0.3 * i;
    const double t = 1e-3 * k;
    q(i) += 0.003 * std::sin(w * t + i);
    qd(i) = 0.003 * w * std::cos(w * t + i);
  }
  return q;
}

TEST(PhriNoAlloc, TenThousandStepsOfEachControllerAllocateNothing) {
  lwr4::Model cut_model = lwr4::make_lwr4_model();
  cut_model.tool.p = math::Vec3(0.0, 0.0, tp::kCuttingToolLength);
  lwr4::Model fold_model = lwr4::make_lwr4_model();
  fold_model.tool.p =
      math::Vec3(tp::kFoldingToolOffset[0], tp::kFoldingToolOffset[1], tp::kFoldingToolOffset[2]);
  const JointVector q_cut = from_deg(tp::kCuttingQ0Deg);
  const JointVector q_fold = from_deg(tp::kFoldingQ0Deg);

  const tp::CuttingArcTask cut;
  tp::FoldingTask fold;
  control::VirtualConstraintController gac(cut_model, control::VirtualConstraintParams{});
  control::VirtualConstraintParams wall_params;
  wall_params.wall_damping_gain = 1.0;
  control::VirtualConstraintController gac_wall(cut_model, wall_params);
  control::VirtualConstraintParams fold_params;
  fold_params.r_m = 0.005;
  fold_params.theta_m = 3.0 * kDeg;
  fold_params.alpha = 0.025;
  control::VirtualConstraintController gac_fold(fold_model, fold_params);
  control::DissipativeConstraintController dc(cut_model, control::DissipativeConstraintParams{});
  control::GravityCompensationController gc(fold_model, control::GravityCompensationParams{});
  gac.set_task(&cut, tp::TaskParams::Zero());
  gac_wall.set_task(&cut, tp::TaskParams::Zero());
  gac_fold.set_task(&fold.active(), tp::TaskParams::Zero());
  dc.set_task(&cut, tp::TaskParams::Zero());
  gc.set_task(&fold.active(), tp::TaskParams::Zero());

  double checksum = 0.0;
  int lm_steps = 0;
  g_news = 0;
  g_mallocs = 0;
  g_counting = true;
  for (int k = 0; k < 10000; ++k) {
    JointVector qd;
    const JointVector qc = wobble(q_cut, k, qd);
    checksum += gac.step(qc, qd).tau.sum();
    checksum += gac_wall.step(qc, qd).tau.sum();
    checksum += dc.step(qc, qd).tau.sum();
    const JointVector qf = wobble(q_fold, k, qd);
    if (k == 5000) {
      const tp::TaskParams s0 = fold.switch_to_rotation(gac_fold.command().x);
      gac_fold.set_task(&fold.active(), s0);
    }
    const control::PhriCommand& cf = gac_fold.step(qf, qd);
    if (!cf.nearest_analytic) ++lm_steps;
    checksum += cf.tau.sum();
    checksum += gc.step(qf, qd).tau.sum();
  }
  g_counting = false;
  EXPECT_EQ(g_news.load(), 0U);
  if (MC_COUNTS_MALLOC) {
    EXPECT_EQ(g_mallocs.load(), 0U);
  }
  EXPECT_TRUE(std::isfinite(checksum));
  EXPECT_EQ(lm_steps, 5000);
  EXPECT_GT(gac.counters().nearest_iterations_max, 0);
  EXPECT_EQ(gac.counters().steps, 10000U);

  // The counter works: an allocation is seen.
  g_counting = true;
  int* volatile probe = new int(7);
  g_counting = false;
  EXPECT_EQ(g_news.load(), 1U);
  delete probe;
}

}  // namespace

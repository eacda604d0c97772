// Seed 004's virtual-constraint law (GAC, control/virtual_constraint.hpp) in float beside the
// same law in double (issue 8, item 3), on the cutting task (Section VI-A: the arc (27)-(28),
// r_m = 1 cm, theta_m = 5 deg, k = 0.5, D = 1.1) with the LWR4+ guided by a simulated hand: the
// arm is the firmware's own rigid model (gravity, inertia) integrated at 10 kHz, the hand a
// spring-damper (400 N/m, 30 N s/m; 3 N m/rad, 0.3 N m s/rad) pulling the tool towards a goal
// that runs along the arc and wobbles off it by a few millimetres and about a degree, joint
// friction 2 N m s/rad (the plant of tests/mcu/golden_gen.cpp, 2 s here instead of 0.5 s).
//
// Open loop on the same inputs: the double law runs the closed loop; a float law is fed the same
// measurements (q, qdot rounded to float at its input) every cycle, and the torques are compared.
//
// Bound. u = 2^-24 (float's unit roundoff); the double law's own error (~1e-16) is negligible.
// To first order the float law is the double law evaluated at a perturbed tool pose, plus the
// rounding of the pieces it adds up. Per cycle, from the double run's quantities:
//   pose perturbation dx (position) and dth (angle):
//     forward kinematics: the derivation of tests/scalar/lwr4_scalar_test.cpp with the tool's
//       0.1265 m added to the d_i (sum 1.305 m): |dp| <= 1.305 m * 147u + 8 * 1.31u = 203u m,
//       |dth| <= ||dR||_F <= 144u;
//     the input rounding |dq_i| <= u |q_i|: sum_i |Jv_i| |q_i| u and sum_i |q_i| u;
//     the search: the float search stops on steps of 64u (1 + |sigma|) (search_tolerances) and the
//       arc moves 2 pi r = 1.26 m and turns 2 pi per unit sigma: 1.26 * 64u * 1.125 = 91u m and
//       2 pi * 64u * 1.125 = 452u rad;
//     the task's own rounding (centre 0.56 m, radius 0.2 m, a few products): 4u m and 16u rad.
//   restoring force R = -k T J_T M6 e*: |dR| <= ||K|| sqrt(dx^2 + dth^2) with K its stiffness
//     k J_T^2 (1 + T) g g^T + k T J_T diag(2/m_p, eta/(4 m_o)) (its norm bounded by the sum of
//     the two terms' norms, g = M6 e* of the double run); the rounding of psi itself,
//     dpsi <= 8u / m_o + 3u psi (1 - Q^T Q_d sums 4 products of unit-size terms, the float
//     quaternions are unit to 2u; then divided by m_o = 9.5e-4), through d(T J_T)/dpsi:
//     k J_T^2 (1 + T) |g| dpsi; and R's own products, 8u |R|.
//   damping D v, v = J qdot: D_max (536u + 8u |J_i|) sum_i |qdot_i| (the Jacobian's column bound
//     536u of lwr4_scalar_test.cpp, the input rounding, the product).
//   torque tau_i = g_i + J_i^T u_T: |dg_i| <= 9.3e4u N m (lwr4_scalar_test.cpp) plus the input
//     rounding through dg/dq (<= 17.5 kg 9.81 m/s^2 1.305 m per rad), and
//     (536u + 7u |J_i|) |u_T| + |J_i| |du_T|.
// Asserted with an allowance of 2 for second-order terms, in every cycle away from a switch of
// the law: |tau_f,i - tau_d,i| <= 2 B_i (mcu_scalar/vc_float_bound.hpp evaluates it, for this test
// and for the mcu_scalar_vc image). Switches: the psi guard (psi* >= 0.999, and psi* > 0.99
// near it), the wrench limits, sigma* on a bound of the task's box (where the two searches may
// stop on different sides of the active set). Such cycles are counted and must be under 5 % of
// the run: here the first 9 (sigma* = 0, the arc's start, until the hand's goal has drawn the
// tool past it). Measured (printed): max |dtau| 6.0 mN m, at most 0.98 % of the cycle's bound
// (the largest bound 1.14 N m, where psi* = 0.33 and the restoring stiffness is largest; the
// floor is the gravity model's worst case, 2 * 9.3e4u = 11 mN m); LM iterations at most 2 in
// double and 1 in float (the float search does not run into its cap).
//
// Closed loop: a second copy of the plant driven by the float law (its torques widened to double
// at the output). The two runs are the same physical system with a torque difference of the
// size above; the hand spring (400 N/m) keeps them together. Asserted over the whole run: the
// task deviation |e_p*| of the two within kClosedLoopPosition = 5 um and psi* within
// kClosedLoopPsi = 2e-3 in every cycle, their maxima within 1 % (measured: 0.18 um and 1.9e-4;
// |e_p*| max 2.7753 against 2.7752 mm, psi* max 0.32602 against 0.32598).
//
// Float really computes in float: the float law's command types are float (static_asserts) and
// its torques differ from the double law's on the same inputs. No heap: 2000 float steps with
// the allocation counters of tests/common on.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <type_traits>

#include "../phri/sim_lwr_hand.hpp"
#include "alloc_hooks.hpp"
#include "control/virtual_constraint.hpp"
#include "mcu_scalar/vc_float_bound.hpp"
#include "models/lwr4.hpp"
#include "trajectory/phri_tasks.hpp"

namespace {

namespace lwr4 = models::lwr4;
namespace tp = trajectory::phri;

constexpr double kPeriod = 1e-3;
constexpr int kSteps = 2000;
constexpr double kClosedLoopPosition = 5e-6;  // [m]
constexpr double kClosedLoopPsi = 2e-3;

using VcFloat = control::VirtualConstraintControllerT<float>;
static_assert(std::is_same_v<control::VirtualConstraintController,
                             control::VirtualConstraintControllerT<double>>);
static_assert(std::is_same_v<std::remove_cvref_t<decltype(std::declval<VcFloat&>().step(
                                 lwr4::JointVectorT<float>(), lwr4::JointVectorT<float>()))>,
                             control::PhriCommandT<float>>);
static_assert(std::is_same_v<decltype(control::PhriCommandT<float>{}.psi), float>);
static_assert(
    std::is_same_v<decltype(control::PhriCommandT<float>{}.tau), lwr4::JointVectorT<float>>);

bool near_switch(const control::PhriCommand& c, const tp::Task& task,
                 const control::VirtualConstraintParams& p) {
  const bool flagged =
      (c.flags & (control::kPhriPsiGuard | control::kPhriWrenchSaturated)) != 0 || c.psi > 0.99;
  const bool on_bound =
      c.sigma(0) <= task.lower()(0) + 1e-6 || c.sigma(0) >= task.upper()(0) - 1e-6;
  (void)p;
  return flagged || on_bound;
}

struct Summary {
  double max_diff = 0.0;   ///< max |tau_f - tau_d| [N m]
  double max_ratio = 0.0;  ///< max |tau_f - tau_d| / bound
  double max_bound = 0.0;
  int switch_cycles = 0;
  int first_switch = -1;
  int last_switch = -1;
  int iter_max_d = 0;
  int iter_max_f = 0;
  bool differs = false;
  std::array<double, kSteps> pos_err{};
  std::array<double, kSteps> psi{};
  double psi_max = 0.0;
  double pos_max = 0.0;
  std::uint32_t not_converged = 0;
};

/// The double law in closed loop with the float law fed its measurements (shadow).
Summary run_double_with_shadow() {
  Summary s;
  const control::VirtualConstraintParams params{};
  const tp::CuttingArcTask task_d;
  const tp::CuttingArcTaskT<float> task_f;
  control::VirtualConstraintController law_d(mcu_golden::lwr4_cutting_model(), params);
  VcFloat law_f(mcu_golden::lwr4_cutting_model(), params);
  law_d.set_task(&task_d, tp::TaskParams::Zero());
  law_f.set_task(&task_f, tp::TaskParamsT<float>::Zero());
  phrisim::SimLwrHand plant;
  lwr4::Data d;
  lwr4::Jacobian jac;
  const lwr4::Model model = mcu_golden::lwr4_cutting_model();
  for (int k = 0; k < kSteps; ++k) {
    const lwr4::JointVector q = plant.q;
    const lwr4::JointVector qd = plant.qd;
    const control::PhriCommand& cd = law_d.step(q, qd);
    const control::PhriCommandT<float>& cf = law_f.step(q.cast<float>(), qd.cast<float>());
    lwr4::forward_kinematics(model, d, q);
    lwr4::tool_jacobian(d, jac);
    const lwr4::JointVector diff = (cf.tau.cast<double>() - cd.tau).cwiseAbs();
    if (cf.tau.cast<double>() != cd.tau) s.differs = true;
    s.max_diff = std::max(s.max_diff, diff.maxCoeff());
    if (near_switch(cd, task_d, params)) {
      ++s.switch_cycles;
      if (s.first_switch < 0) s.first_switch = k;
      s.last_switch = k;
    } else {
      const lwr4::JointVector b = mcu_scalar::vc_float_torque_bound(cd, jac, q, qd, params);
      s.max_ratio = std::max(s.max_ratio, diff.cwiseQuotient(b).maxCoeff());
      s.max_bound = std::max(s.max_bound, b.maxCoeff());
      for (int i = 0; i < 7; ++i) {
        EXPECT_LE(diff(i), b(i)) << "cycle " << k << " joint " << i;
      }
    }
    s.pos_err[static_cast<std::size_t>(k)] = cd.pos_error_m;
    s.psi[static_cast<std::size_t>(k)] = cd.psi;
    s.psi_max = std::max(s.psi_max, cd.psi);
    s.pos_max = std::max(s.pos_max, cd.pos_error_m);
    plant.advance(task_d, k * kPeriod, kPeriod, cd.tau);
  }
  s.iter_max_d = law_d.counters().nearest_iterations_max;
  s.iter_max_f = law_f.counters().nearest_iterations_max;
  s.not_converged = law_d.counters().nearest_not_converged + law_f.counters().nearest_not_converged;
  return s;
}

/// The float law alone in closed loop.
Summary run_float() {
  Summary s;
  const control::VirtualConstraintParams params{};
  const tp::CuttingArcTask task_d;  // the hand's goal
  const tp::CuttingArcTaskT<float> task_f;
  VcFloat law_f(mcu_golden::lwr4_cutting_model(), params);
  law_f.set_task(&task_f, tp::TaskParamsT<float>::Zero());
  phrisim::SimLwrHand plant;
  for (int k = 0; k < kSteps; ++k) {
    const control::PhriCommandT<float>& cf =
        law_f.step(plant.q.cast<float>(), plant.qd.cast<float>());
    s.pos_err[static_cast<std::size_t>(k)] = static_cast<double>(cf.pos_error_m);
    s.psi[static_cast<std::size_t>(k)] = static_cast<double>(cf.psi);
    s.psi_max = std::max(s.psi_max, static_cast<double>(cf.psi));
    s.pos_max = std::max(s.pos_max, static_cast<double>(cf.pos_error_m));
    plant.advance(task_d, k * kPeriod, kPeriod, cf.tau.cast<double>());
  }
  s.iter_max_f = law_f.counters().nearest_iterations_max;
  s.not_converged = law_f.counters().nearest_not_converged;
  return s;
}

/// The double run (with its shadow) once for both tests below.
const Summary& double_run() {
  static const Summary s = run_double_with_shadow();
  return s;
}

TEST(VcScalar, FloatLawOnTheDoubleRunsMeasurementsWithinTheDerivedBound) {
  const Summary& s = double_run();
  std::printf(
      "GAC float vs double on the same inputs: max |dtau| %.3g N m, max bound %.3g N m, max "
      "ratio %.3g, %d switch cycles of %d (cycles %d to %d), psi* max %.3f, |e_p*| max %.2f mm, LM "
      "iterations max "
      "%d (double) %d (float)\n",
      s.max_diff, s.max_bound, s.max_ratio, s.switch_cycles, kSteps, s.first_switch, s.last_switch,
      s.psi_max, 1e3 * s.pos_max, s.iter_max_d, s.iter_max_f);
  EXPECT_TRUE(s.differs);  // the float law rounds in float
  EXPECT_LT(s.max_ratio, 1.0);
  EXPECT_LE(s.switch_cycles, kSteps / 20);
  EXPECT_GT(s.psi_max, 0.05);  // the task is exercised: the wall is felt
  EXPECT_EQ(s.not_converged, 0U);
}

TEST(VcScalar, ClosedLoopTaskDeviationAgrees) {
  const Summary& sd = double_run();
  const Summary sf = run_float();
  double dpos = 0.0;
  double dpsi = 0.0;
  for (std::size_t k = 0; k < static_cast<std::size_t>(kSteps); ++k) {
    dpos = std::max(dpos, std::fabs(sf.pos_err[k] - sd.pos_err[k]));
    dpsi = std::max(dpsi, std::fabs(sf.psi[k] - sd.psi[k]));
  }
  std::printf(
      "GAC closed loop, float against double: |e_p*| max %.4f vs %.4f mm, psi* max %.5f vs "
      "%.5f, largest difference in a cycle %.3g um and %.3g in psi*\n",
      1e3 * sf.pos_max, 1e3 * sd.pos_max, sf.psi_max, sd.psi_max, 1e6 * dpos, dpsi);
  EXPECT_LE(dpos, kClosedLoopPosition);
  EXPECT_LE(dpsi, kClosedLoopPsi);
  EXPECT_NEAR(sf.pos_max, sd.pos_max, 0.01 * sd.pos_max);
  EXPECT_NEAR(sf.psi_max, sd.psi_max, 0.01 * sd.psi_max);
  EXPECT_EQ(sf.not_converged, 0U);
}

TEST(VcScalar, FloatLawAllocatesNothing) {
  const control::VirtualConstraintParams params{};
  const tp::CuttingArcTaskT<float> task_f;
  VcFloat law_f(mcu_golden::lwr4_cutting_model(), params);
  law_f.set_task(&task_f, tp::TaskParamsT<float>::Zero());
  const lwr4::JointVectorT<float> q0 = mcu_golden::lwr4_cutting_q0().cast<float>();
  lwr4::JointVectorT<float> qd = lwr4::JointVectorT<float>::Zero();
  float acc = 0.0F;
  const std::uint64_t n = mc_test::allocations_in([&] {
    for (int k = 0; k < 2000; ++k) {
      qd(0) = 0.01F * std::sin(0.01F * static_cast<float>(k));
      const lwr4::JointVectorT<float> q = q0 + 0.001F * static_cast<float>(k % 100) * qd;
      acc += law_f.step(q, qd).tau(0);
    }
  });
  EXPECT_EQ(n, 0U);
  EXPECT_TRUE(std::isfinite(acc));
}

}  // namespace

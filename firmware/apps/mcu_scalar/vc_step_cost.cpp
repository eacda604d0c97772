// Bare-metal image: the cost of seed 004's virtual-constraint step (GAC, the cutting task of
// Section VI-A) in double and in float on the Cortex-M target (issue 8: the M4F's FPU is single
// precision, so its double law runs in libgcc's software double), and the float law checked
// against the double one on the same inputs. Counted with SysTick under qemu-system-arm
// `-icount shift=0` (hal_mcu/instruction_counter.hpp: one instruction per virtual nanosecond,
// 40 per tick); the numbers are instructions, not cycles (see the README's timing section for
// the cycles-per-instruction assumption).
//
// Inputs: 300 cycles of the tool moving along the cutting arc (sigma from 0.005 at 0.055 /s) and
// wobbling off it by a few millimetres and about a degree, the joint angles put there by damped
// least squares (not timed), rates by difference; both laws see the same q, qdot (the float law
// rounded to float at its input). Check, every cycle away from a switch of the law (the psi guard,
// the wrench limits, sigma* on the task's bound; counted): every joint's float torque within the
// per-cycle bound derived in tests/scalar/vc_scalar_test.cpp (mcu_scalar/vc_float_bound.hpp,
// shared with that test, evaluated on the double law's command), and the float torques differ from
// the double ones (the float path is float). Then the cost alone, double and float on the same
// inputs (their torques finite and different), of the folding task's two phases with the folding
// parameters (phase 1: the closed form of the plane and great circle; phase 2: the LM search on the
// arc about the contact line) and of the DC baseline on the cutting arc. Links without a heap
// (hal/mcu wraps malloc). Exit status: the number of failed checks.
#include <Eigen/Cholesky>
#include <array>
#include <cmath>
#include <cstdint>

#include "control/phri_baselines.hpp"
#include "control/virtual_constraint.hpp"
#include "hal/log.hpp"
#include "hal_mcu/entry.hpp"
#include "hal_mcu/instruction_counter.hpp"
#include "hal_mcu/semihosting.hpp"
#include "mcu_scalar/vc_float_bound.hpp"
#include "models/lwr4.hpp"
#include "trajectory/nearest_pose.hpp"
#include "trajectory/phri_tasks.hpp"

namespace {

namespace tp = trajectory::phri;
namespace lwr4 = models::lwr4;
using control::JointVector;

hal_mcu::SemihostingLogSink g_log;

constexpr int kSteps = 300;
constexpr double kPeriodS = 1e-3;
constexpr double kU = 0x1p-24;
constexpr double kDeg = 3.14159265358979323846 / 180.0;

JointVector from_deg(const std::array<double, 7>& d) {
  JointVector q;
  for (int i = 0; i < 7; ++i) q(i) = d[static_cast<std::size_t>(i)] * kDeg;
  return q;
}

/// A goal near the task at time t: the task's pose at sigma(t), off it by a few millimetres
/// and a degree or so (a hand that wobbles).
math::Pose wobble(const math::Pose& xd, double t) {
  math::Pose x = xd;
  x.p +=
      math::Vec3(0.002 * std::sin(5.3 * t), 0.003 * std::sin(3.1 * t), 0.002 * std::cos(4.0 * t));
  x.q = math::quat_multiply(
      math::quat_exp(math::Vec3(0.02 * std::sin(2.3 * t), 0.015 * std::cos(1.7 * t),
                                0.01 * std::sin(4.1 * t))),
      x.q);
  return x;
}

/// Joint angles that put the tool at `goal` (damped least squares from q; not timed).
JointVector reach(const lwr4::Model& m, JointVector q, const math::Pose& goal) {
  lwr4::Data d;
  lwr4::Jacobian jac;
  for (int pass = 0; pass < 4; ++pass) {
    lwr4::forward_kinematics(m, d, q);
    lwr4::tool_jacobian(d, jac);
    const math::Pose x = lwr4::tool_pose(d);
    math::Vec6 e;
    e.head<3>() = goal.p - x.p;
    e.tail<3>() = math::quat_log(math::quat_align(
        math::quat_multiply(goal.q, math::quat_conjugate(x.q)), math::quat_identity()));
    const Eigen::Matrix<double, 6, 6> a =
        jac * jac.transpose() + 1e-6 * Eigen::Matrix<double, 6, 6>::Identity();
    q += jac.transpose() * a.ldlt().solve(e);
  }
  return q;
}

using Cost = hal_mcu::InstructionProbe;  // per step: total, max, mean()

/// n steps of a double and a float controller along `task_d` (sigma(t) = s0 + rate t, the
/// wobbling goal), the same inputs to both; reports their costs; returns 1 when a float torque
/// is not finite or none differs from the double one.
template <typename Ctrl, typename CtrlF>
int cost_only(const char* what, Ctrl& cd, CtrlF& cf, const lwr4::Model& m, const tp::Task& task_d,
              JointVector q, const tp::TaskParams& s0, const tp::TaskParams& rate, int n) {
  Cost cost_d;
  Cost cost_f;
  bool finite = true;
  bool differs = false;
  double max_diff = 0.0;
  JointVector q_prev = q;
  for (int k = 0; k < n; ++k) {
    const double t = kPeriodS * k;
    q = reach(m, q, wobble(task_d.pose(s0 + rate * t), t));
    const JointVector qd = (q - q_prev) / kPeriodS;
    q_prev = q;
    const lwr4::JointVectorT<float> qf = q.cast<float>();
    const lwr4::JointVectorT<float> qdf = qd.cast<float>();
    cost_d.begin();
    const JointVector td = cd.step(q, qd).tau;
    cost_d.end();
    cost_f.begin();
    const JointVector tf = cf.step(qf, qdf).tau.template cast<double>();
    cost_f.end();
    finite = finite && tf.allFinite();
    if (tf != td) differs = true;
    max_diff = std::fmax(max_diff, (tf - td).cwiseAbs().maxCoeff());
  }
  const bool ok = finite && differs;
  hal::LogLine<240> line;
  line.str("vc-step ").str(what).str(": ");
  hal_mcu::append_double_float_cost(line, cost_d, cost_f)
      .str("; LM iterations max ")
      .u64(static_cast<std::uint64_t>(cd.counters().nearest_iterations_max))
      .str(" / ")
      .u64(static_cast<std::uint64_t>(cf.counters().nearest_iterations_max))
      .str("; max|dtau| ")
      .fixed(1e6 * max_diff, 1)
      .str(" uN m")
      .str(ok ? ": PASS" : ": FAIL");
  line.emit(g_log, hal::LogLevel::kInfo);
  return ok ? 0 : 1;
}

}  // namespace

extern "C" int mcu_main() {
  if (!hal_mcu::start_instruction_counter(g_log)) return 3;
  lwr4::Model model = lwr4::make_lwr4_model();
  model.tool.p = math::Vec3(0.0, 0.0, tp::kCuttingToolLength);
  const control::VirtualConstraintParams params{};
  static const tp::CuttingArcTask task_d;
  static const tp::CuttingArcTaskT<float> task_f;
  static control::VirtualConstraintController law_d(model, params);
  static control::VirtualConstraintControllerT<float> law_f(model, params);
  law_d.set_task(&task_d, tp::TaskParams::Zero());
  law_f.set_task(&task_f, tp::TaskParamsT<float>::Zero());

  Cost cost_d;
  Cost cost_f;
  double max_diff = 0.0;
  double max_ratio = 0.0;
  double psi_max = 0.0;
  int switches = 0;
  int violations = 0;
  bool differs = false;
  bool finite = true;
  lwr4::Data d;
  lwr4::Jacobian jac;
  JointVector q = from_deg(tp::kCuttingQ0Deg);
  JointVector q_prev = q;
  for (int k = 0; k < kSteps; ++k) {
    const double t = kPeriodS * k;
    tp::TaskParams s = tp::TaskParams::Zero();
    s(0) = 0.005 + 0.055 * t;
    q = reach(model, q, wobble(task_d.pose(s), t));
    const JointVector qd = (q - q_prev) / kPeriodS;
    q_prev = q;
    const lwr4::JointVectorT<float> qf = q.cast<float>();
    const lwr4::JointVectorT<float> qdf = qd.cast<float>();

    cost_d.begin();
    const control::PhriCommand& cd = law_d.step(q, qd);
    cost_d.end();
    cost_f.begin();
    const control::PhriCommandT<float>& cf = law_f.step(qf, qdf);
    cost_f.end();

    const JointVector tf = cf.tau.cast<double>();
    finite = finite && tf.allFinite();
    if (tf != cd.tau) differs = true;
    const JointVector diff = (tf - cd.tau).cwiseAbs();
    max_diff = std::fmax(max_diff, diff.maxCoeff());
    psi_max = std::fmax(psi_max, cd.psi);
    const bool on_switch =
        (cd.flags & (control::kPhriPsiGuard | control::kPhriWrenchSaturated)) != 0 ||
        cd.psi > 0.99 || cd.sigma(0) <= task_d.lower()(0) + 1e-6 ||
        cd.sigma(0) >= task_d.upper()(0) - 1e-6;
    if (on_switch) {
      ++switches;
      continue;
    }
    lwr4::forward_kinematics(model, d, q);
    lwr4::tool_jacobian(d, jac);
    const JointVector b = mcu_scalar::vc_float_torque_bound(cd, jac, q, qd, params);
    max_ratio = std::fmax(max_ratio, diff.cwiseQuotient(b).maxCoeff());
    for (int i = 0; i < 7; ++i) {
      if (!(diff(i) <= b(i))) ++violations;
    }
  }
  const bool ok = finite && differs && violations == 0 && switches <= kSteps / 20;
  {
    hal::LogLine<240> line;
    line.str("vc-step GAC cutting: ");
    hal_mcu::append_double_float_cost(line, cost_d, cost_f)
        .str("; LM iterations max ")
        .u64(static_cast<std::uint64_t>(law_d.counters().nearest_iterations_max))
        .str(" / ")
        .u64(static_cast<std::uint64_t>(law_f.counters().nearest_iterations_max));
    line.emit(g_log, hal::LogLevel::kInfo);
  }
  {
    hal::LogLine<240> line;
    line.str("vc-step float vs double: max|dtau| ")
        .fixed(1e6 * max_diff, 1)
        .str(" uN m, max ratio to the bound ")
        .fixed(max_ratio, 4)
        .str(", psi* max ")
        .fixed(psi_max, 3)
        .str(", switch cycles ")
        .u64(static_cast<std::uint64_t>(switches))
        .str(", violations ")
        .u64(static_cast<std::uint64_t>(violations))
        .str(ok ? ": PASS" : ": FAIL");
    line.emit(g_log, hal::LogLevel::kInfo);
  }
  int failures = ok ? 0 : 1;

  // Folding, both phases (Section VI-B parameters).
  lwr4::Model fold_model = lwr4::make_lwr4_model();
  fold_model.tool.p =
      math::Vec3(tp::kFoldingToolOffset[0], tp::kFoldingToolOffset[1], tp::kFoldingToolOffset[2]);
  const JointVector q_fold = from_deg(tp::kFoldingQ0Deg);
  control::VirtualConstraintParams fp;
  fp.r_m = 0.005;
  fp.theta_m = 3.0 * kDeg;
  fp.alpha = 0.025;
  static tp::FoldingTask fold_d;
  static tp::FoldingTaskT<float> fold_f;
  static control::VirtualConstraintController fold_law_d(fold_model, fp);
  static control::VirtualConstraintControllerT<float> fold_law_f(fold_model, fp);
  fold_law_d.set_task(&fold_d.active(), tp::TaskParams::Zero());
  fold_law_f.set_task(&fold_f.active(), tp::TaskParamsT<float>::Zero());
  tp::TaskParams s0;
  tp::TaskParams rate;
  s0 << 0.02, 0.0, 0.0, 0.0, 0.0, 0.0;
  rate << 0.05, 0.03, 0.2, 0.0, 0.0, 0.0;
  failures += cost_only("GAC folding phase 1 (closed form)", fold_law_d, fold_law_f, fold_model,
                        fold_d.active(), q_fold, s0, rate, 200);
  lwr4::forward_kinematics(fold_model, d, q_fold);
  const math::Pose x_switch = lwr4::tool_pose(d);
  // switch_to_rotation() before active(): the phase-2 task is then the active one.
  const tp::TaskParams s_sw_d = fold_d.switch_to_rotation(x_switch);
  const tp::TaskParamsT<float> s_sw_f = fold_f.switch_to_rotation(x_switch.cast<float>());
  fold_law_d.set_task(&fold_d.active(), s_sw_d);
  fold_law_f.set_task(&fold_f.active(), s_sw_f);
  s0.setZero();
  rate.setZero();
  rate(0) = 0.25;
  failures += cost_only("GAC folding phase 2 (LM)", fold_law_d, fold_law_f, fold_model,
                        fold_d.active(), q_fold, s0, rate, 200);

  // DC baseline on the cutting arc.
  static control::DissipativeConstraintController dc_d(model,
                                                       control::DissipativeConstraintParams{});
  static control::DissipativeConstraintControllerT<float> dc_f(
      model, control::DissipativeConstraintParams{});
  dc_d.set_task(&task_d, tp::TaskParams::Zero());
  dc_f.set_task(&task_f, tp::TaskParamsT<float>::Zero());
  s0.setZero();
  s0(0) = 0.005;
  rate(0) = 0.055;
  failures += cost_only("DC cutting", dc_d, dc_f, model, task_d, from_deg(tp::kCuttingQ0Deg), s0,
                        rate, 200);

  hal::LogLine<64> line;
  line.str("vc-step: ").u64(static_cast<std::uint64_t>(failures)).str(" failures");
  line.emit(g_log, hal::LogLevel::kInfo);
  return failures;
}

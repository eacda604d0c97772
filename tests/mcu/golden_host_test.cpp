// The committed golden vectors against the host build: every law replays its recorded inputs
// and must give the recorded outputs (the recorder ran the same code on this architecture, so
// the difference is zero unless a law changed since the vectors were written: then regenerate
// them, `cmake --build BUILD --target mcu-golden-update`, and say why in the commit). Also
// checks that the replay notices a wrong output, and the recorded runs' plausibility (the
// vectors are a closed-loop run, not noise).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "mcu_golden/golden_cases.hpp"
#include "mcu_golden/replay.hpp"

#include "golden/computed_torque.inc"
#include "golden/contour_index.inc"
#include "golden/hexapod_cf_ff.inc"
#include "golden/hexapod_p_sm.inc"
#include "golden/impedance_es.inc"
#include "golden/joint_pd.inc"
#include "golden/tn_normal.inc"
#include "golden/torque_impedance.inc"
#include "golden/virtual_constraint.inc"

namespace {

namespace v = mcu_golden::vectors;

template <typename Case>
mcu_golden::ReplayStats run(const double* in, const double* out, std::size_t steps) {
  Case c;
  mcu_golden::NoProbe probe;
  const mcu_golden::ReplayStats s = mcu_golden::replay(c, in, out, steps, probe);
  std::printf("%s host replay: %zu steps, max |err| %.3g (tolerance ratio %.3g), max |out| %.3g\n",
              Case::kName, s.steps, s.max_abs_error, s.max_tol_ratio, s.max_abs_output);
  return s;
}

template <typename Case>
void expect_reproduced(const double* in, const double* out, std::size_t steps) {
  const mcu_golden::ReplayStats s = run<Case>(in, out, steps);
  EXPECT_EQ(s.failures, 0U) << Case::kName << ": the law no longer gives the recorded outputs "
                            << "(worst step " << s.worst_step << "); regenerate the vectors";
  // Same code and arithmetic as the recorder: far inside the tolerance stated for the MCU.
  EXPECT_LT(s.max_tol_ratio, 1e-3) << Case::kName;
  EXPECT_GT(s.max_abs_output, 1.0) << Case::kName << ": outputs of a real run, not zeros";
}

TEST(GoldenVectors, ContourIndexReproducedOnTheHost) {
  expect_reproduced<mcu_golden::ContourIndexCase>(
      v::contour_index::kInput, v::contour_index::kOutput, v::contour_index::kSteps);
}

TEST(GoldenVectors, TnNormalReproducedOnTheHost) {
  expect_reproduced<mcu_golden::TnNormalCase>(v::tn_normal::kInput, v::tn_normal::kOutput,
                                              v::tn_normal::kSteps);
}

TEST(GoldenVectors, ComputedTorqueReproducedOnTheHost) {
  expect_reproduced<mcu_golden::ComputedTorqueCase>(
      v::computed_torque::kInput, v::computed_torque::kOutput, v::computed_torque::kSteps);
}

TEST(GoldenVectors, JointPdReproducedOnTheHost) {
  expect_reproduced<mcu_golden::JointPdCase>(v::joint_pd::kInput, v::joint_pd::kOutput,
                                             v::joint_pd::kSteps);
}

TEST(GoldenVectors, VirtualConstraintReproducedOnTheHost) {
  expect_reproduced<mcu_golden::VirtualConstraintCase>(
      v::virtual_constraint::kInput, v::virtual_constraint::kOutput, v::virtual_constraint::kSteps);
}

TEST(GoldenVectors, HexapodPsmReproducedOnTheHost) {
  expect_reproduced<mcu_golden::HexapodPsmCase>(v::hexapod_p_sm::kInput, v::hexapod_p_sm::kOutput,
                                                v::hexapod_p_sm::kSteps);
}

TEST(GoldenVectors, HexapodCfffReproducedOnTheHost) {
  expect_reproduced<mcu_golden::HexapodCfffCase>(
      v::hexapod_cf_ff::kInput, v::hexapod_cf_ff::kOutput, v::hexapod_cf_ff::kSteps);
}

TEST(GoldenVectors, ImpedanceEsReproducedOnTheHost) {
  expect_reproduced<mcu_golden::ImpedanceEsCase>(v::impedance_es::kInput, v::impedance_es::kOutput,
                                                 v::impedance_es::kSteps);
}

TEST(GoldenVectors, TorqueImpedanceReproducedOnTheHost) {
  expect_reproduced<mcu_golden::TorqueImpedanceCase>(
      v::torque_impedance::kInput, v::torque_impedance::kOutput, v::torque_impedance::kSteps);
}

TEST(GoldenVectors, ReplayCountsAnOutputOutsideTheTolerance) {
  // One output of one step moved by 10x the tolerance at its value: exactly one failure, found
  // at that step.
  namespace ci = v::contour_index;
  std::vector<double> out(ci::kOutput, ci::kOutput + ci::kSteps * ci::kOutputs);
  const std::size_t k = 400;
  const double ref = out[k * 2 + 1];
  const mcu_golden::Tolerance tol = mcu_golden::ContourIndexCase::kTolerance;
  out[k * 2 + 1] = ref + 10.0 * (tol.abs + tol.rel * std::fabs(ref));
  const mcu_golden::ReplayStats s =
      run<mcu_golden::ContourIndexCase>(ci::kInput, out.data(), ci::kSteps);
  EXPECT_EQ(s.failures, 1U);
  EXPECT_EQ(s.worst_step, k);
  EXPECT_EQ(s.worst_output, 1U);
  EXPECT_NEAR(s.max_tol_ratio, 10.0, 1e-3);
}

TEST(GoldenVectors, RecordedRunsAreClosedLoopMotions) {
  // Contour law: the arm starts at rest at (0.21, 0.25) m and follows the 1 Hz circle of radius
  // 0.1 m, so within the 1 s the joints move by tenths of a radian and the velocities reach
  // about 1 rad/s; the joint PD starts hanging down at rest (q1 = -pi/2).
  namespace ci = v::contour_index;
  double q1_min = 1e9;
  double q1_max = -1e9;
  double qd_max = 0.0;
  for (std::size_t k = 0; k < ci::kSteps; ++k) {
    q1_min = std::fmin(q1_min, ci::kInput[k * 4]);
    q1_max = std::fmax(q1_max, ci::kInput[k * 4]);
    qd_max = std::fmax(qd_max, std::fabs(ci::kInput[k * 4 + 2]));
  }
  EXPECT_EQ(ci::kInput[2], 0.0);
  EXPECT_EQ(ci::kInput[3], 0.0);
  EXPECT_GT(q1_max - q1_min, 0.2);
  EXPECT_GT(qd_max, 0.5);
  EXPECT_LT(qd_max, 10.0);
  EXPECT_NEAR(v::joint_pd::kInput[0], -M_PI / 2.0, 1e-12);
  EXPECT_EQ(v::joint_pd::kInput[2], 0.0);
  // The hand guides the LWR4+ along the arc: the joints move, psi* stays small (the replay
  // recomputes it).
  mcu_golden::VirtualConstraintCase c;
  double out[7];
  double psi_max = 0.0;
  namespace vc = v::virtual_constraint;
  for (std::size_t k = 0; k < vc::kSteps; ++k) {
    c.step(k, vc::kInput + k * vc::kInputs, out);
    psi_max = std::fmax(psi_max, c.law.command().psi);
  }
  EXPECT_GT(psi_max, 0.01);
  EXPECT_LT(psi_max, 0.9);
  EXPECT_EQ(c.law.counters().psi_guard, 0U);
  double joint_travel = 0.0;
  for (int i = 0; i < 7; ++i) {
    joint_travel += std::fabs(vc::kInput[(vc::kSteps - 1) * vc::kInputs + i] - vc::kInput[i]);
  }
  EXPECT_GT(joint_travel, 0.01);
}

TEST(GoldenVectors, Seed002And003RunsAreClosedLoopMotions) {
  // Hexapod: the struts start at the home length (0.4-0.5 m) and follow the circle (P-SM) and
  // the square (CF-FF): the lengths move by millimetres within the 0.5 s, the forces reach tens
  // of newtons and stay inside the 300 N limit.
  for (const auto* in : {v::hexapod_p_sm::kInput, v::hexapod_cf_ff::kInput}) {
    double travel = 0.0;
    for (int j = 0; j < 6; ++j) {
      EXPECT_GT(in[j], 0.40);
      EXPECT_LT(in[j], 0.50);
      double lo = 1e9, hi = -1e9;
      for (std::size_t k = 0; k < v::hexapod_p_sm::kSteps; ++k) {
        lo = std::fmin(lo, in[k * 6 + j]);
        hi = std::fmax(hi, in[k * 6 + j]);
      }
      travel = std::fmax(travel, hi - lo);
    }
    EXPECT_GT(travel, 2e-3);
    EXPECT_LT(travel, 0.05);
  }
  for (const auto* out : {v::hexapod_p_sm::kOutput, v::hexapod_cf_ff::kOutput}) {
    double f_max = 0.0;
    for (std::size_t i = 0; i < v::hexapod_p_sm::kSteps * 6; ++i) {
      f_max = std::fmax(f_max, std::fabs(out[i]));
    }
    EXPECT_GT(f_max, 20.0);
    EXPECT_LE(f_max, 300.0);
  }
  // Impedance: the arm starts 3 cm outside the cylinder at rest and is pressed into it; the
  // sensor of the baseline's run reads the contact (about the 100 N of the task) after 0.5 s.
  EXPECT_EQ(v::impedance_es::kInput[2], 0.0);
  EXPECT_EQ(v::torque_impedance::kInput[3], 0.0);
  EXPECT_EQ(v::torque_impedance::kInput[4], 0.0);
  double f_late = 0.0;
  for (std::size_t k = 500; k < v::torque_impedance::kSteps; ++k) {
    const double* x = v::torque_impedance::kInput + k * 6;
    f_late = std::fmax(f_late, std::hypot(x[4], x[5]));
  }
  EXPECT_GT(f_late, 50.0);
  EXPECT_LT(f_late, 300.0);
  // ES runs from 0.3 s: the observer gain it applies moves away from l0 = 1.5e-3.
  mcu_golden::ImpedanceEsCase c;
  double out[2];
  double ell_dev = 0.0;
  for (std::size_t k = 0; k < v::impedance_es::kSteps; ++k) {
    c.step(k, v::impedance_es::kInput + k * 4, out);
    ell_dev = std::fmax(ell_dev, std::fabs(c.law.ell() - 0.0015));
  }
  EXPECT_GT(ell_dev, 1e-5);
}

}  // namespace

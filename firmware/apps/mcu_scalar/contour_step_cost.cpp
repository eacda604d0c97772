// Bare-metal image: the cost of one update() of each seed 000 law and of the joint PD, in double
// and in float, on the Cortex-M target (issue 8: the M4F's FPU is single precision, so its
// double laws run in libgcc's software double). Counted with SysTick under qemu-system-arm
// `-icount shift=0` (hal_mcu/instruction_counter.hpp: one instruction per virtual nanosecond,
// 40 per tick). The laws see the same inputs in both scalar types: 300 cycles of a motion along
// the Section 5.1 circle (the inverse kinematics of the desired point plus a few millimetres of
// wobble, velocities by difference). The image also checks the float efforts against the double
// ones on those inputs, within the smooth-plant bound of tests/scalar (K u max|tau|, K = 1960
// for the VCS laws, 64 for computed torque, 460 for the joint PD), and that they differ at all
// (the float path is float). Exit status: the number of failed checks.
#include <cmath>
#include <cstdint>

#include "control/contour/computed_torque_controller.hpp"
#include "control/contour/contour_index_controller.hpp"
#include "control/joint_pd_gravity_controller.hpp"
#include "hal/log.hpp"
#include "hal_mcu/entry.hpp"
#include "hal_mcu/instruction_counter.hpp"
#include "hal_mcu/semihosting.hpp"
#include "mcu_golden/golden_cases.hpp"
#include "models/arm2_model.hpp"
#include "trajectory/blended_sinusoid.hpp"
#include "trajectory/contour/arm2_kinematics.hpp"
#include "trajectory/contour/contour_reference.hpp"

namespace {

hal_mcu::SemihostingLogSink g_log;

constexpr int kSteps = 300;
constexpr double kPeriodS = 1e-3;
constexpr double kU = 0x1p-24;

struct Inputs {
  double q[kSteps][2];
  double qd[kSteps][2];
};

Inputs g_inputs;
double g_tau_d[kSteps][2];
double g_tau_f[kSteps][2];

void make_inputs() {
  const trajectory::ContourReference c(trajectory::section5_circle());
  const trajectory::Arm2Lengths l{};
  for (int k = 0; k < kSteps; ++k) {
    const double t = kPeriodS * k;
    const Eigen::Vector2d p =
        c.sample(t).p + Eigen::Vector2d(0.003 * std::sin(7.0 * t), 0.002 * std::cos(5.0 * t));
    const Eigen::Vector2d q = trajectory::arm2_inverse_kinematics(l, p, +1).q;
    g_inputs.q[k][0] = q[0];
    g_inputs.q[k][1] = q[1];
  }
  for (int k = 0; k < kSteps; ++k) {
    const int a = k == 0 ? 0 : k - 1;
    const int b = k == 0 ? 1 : k;
    for (int i = 0; i < 2; ++i) {
      g_inputs.qd[k][i] = (g_inputs.q[b][i] - g_inputs.q[a][i]) / kPeriodS;
    }
  }
}

/// update() over the inputs; the efforts into tau; returns the instructions per step.
hal_mcu::InstructionProbe run(runtime::ControlLaw& law, double (*tau)[2]) {
  double q[2];
  double qd[2];
  const double fb[2] = {0.0, 0.0};
  const bool fresh[2] = {true, true};
  double effort[2];
  double telemetry[runtime::kMaxTelemetry] = {};
  hal_mcu::InstructionProbe cost;
  for (int k = 0; k < kSteps; ++k) {
    q[0] = g_inputs.q[k][0];
    q[1] = g_inputs.q[k][1];
    qd[0] = g_inputs.qd[k][0];
    qd[1] = g_inputs.qd[k][1];
    runtime::ControlInput in;
    in.cycle = static_cast<std::uint64_t>(k);
    in.run_cycle = in.cycle;
    in.t_s = kPeriodS * k;
    in.period_s = kPeriodS;
    in.q = q;
    in.qd = qd;
    in.effort = fb;
    in.fresh = fresh;
    effort[0] = effort[1] = 0.0;
    runtime::ControlOutput out{effort, std::span<double>(telemetry, law.telemetry_names().size())};
    if (k == 0) law.start(in);
    cost.begin();
    law.update(in, out);
    cost.end();
    tau[k][0] = effort[0];
    tau[k][1] = effort[1];
  }
  return cost;
}

int compare_and_report(const char* name, runtime::ControlLaw& law_d, runtime::ControlLaw& law_f,
                       double k_tau) {
  const hal_mcu::InstructionProbe cd = run(law_d, g_tau_d);
  const hal_mcu::InstructionProbe cf = run(law_f, g_tau_f);
  double diff = 0.0;
  double ref = 0.0;
  bool finite = true;
  for (int k = 0; k < kSteps; ++k) {
    for (int i = 0; i < 2; ++i) {
      finite = finite && std::isfinite(g_tau_f[k][i]);
      diff = std::fmax(diff, std::fabs(g_tau_f[k][i] - g_tau_d[k][i]));
      ref = std::fmax(ref, std::fabs(g_tau_d[k][i]));
    }
  }
  const double factor = diff / (kU * ref);
  const bool ok = finite && factor <= k_tau && diff > kU * ref;
  hal::LogLine<200> line;
  line.str("scalar-step ").str(name).str(": ");
  hal_mcu::append_double_float_cost(line, cd, cf)
      .str("; float vs double max|dtau| factor ")
      .fixed(factor, 1)
      .str(" u max|tau| (bound ")
      .fixed(k_tau, 0)
      .str("): ")
      .str(ok ? "PASS" : "FAIL");
  line.emit(g_log, hal::LogLevel::kInfo);
  return ok ? 0 : 1;
}

}  // namespace

extern "C" int mcu_main() {
  if (!hal_mcu::start_instruction_counter(g_log)) return 3;
  make_inputs();
  const models::Arm2Model m = models::make_arm2_model(models::Arm2Params{});
  int failures = 0;
  {
    static control::ContourIndexControllerT<double> d(m);
    static control::ContourIndexControllerT<float> f(m);
    failures += compare_and_report("contour-index", d, f, 1960.0);
  }
  {
    static control::TnNormalControllerT<double> d(m);
    static control::TnNormalControllerT<float> f(m);
    failures += compare_and_report("tn-normal", d, f, 1960.0);
  }
  {
    static control::ComputedTorqueControllerT<double> d(m);
    static control::ComputedTorqueControllerT<float> f(m);
    failures += compare_and_report("computed-torque", d, f, 64.0);
  }
  {
    // the joint PD on the same inputs (its own reference: a larger error, a larger effort)
    static control::JointPdGravityControllerT<double> d(
        m, control::JointPdGravityGains{},
        trajectory::BlendedSinusoid(mcu_golden::arm2_track_reference()));
    static control::JointPdGravityControllerT<float> f(
        m, control::JointPdGravityGains{},
        trajectory::BlendedSinusoid(mcu_golden::arm2_track_reference()));
    failures += compare_and_report("joint-pd", d, f, 460.0);
  }
  hal::LogLine<64> line;
  line.str("scalar-step: ").u64(static_cast<std::uint64_t>(failures)).str(" failures");
  line.emit(g_log, hal::LogLevel::kInfo);
  return failures;
}

// Bare-metal image: the cost of one 2 kHz update() of seed 003's hexapod laws in double and in
// float on the Cortex-M target (issue 8: the M4F's FPU is single precision, so its double laws
// run in libgcc's software double). Counted with SysTick under qemu-system-arm `-icount shift=0`
// (hal_mcu/instruction_counter.hpp: one instruction per virtual nanosecond, 40 per tick).
//
// Laws: P-SM (36)-(38) with the observer (16) on the circle, without and with the one-period
// latency compensation of the hexapod image (controller.latency_periods = 1, the in-flight
// commands through the nominal mass matrix), and the CF-FF baseline on the square; gains of
// Table 2 (LawGains' defaults), the nominal model of tests/scalar (p_hat of the default masses,
// p_f_bar = p_f_hat / 2). Inputs, the same for both scalar types: 1000 cycles (0.5 s: the hold
// and the start of the ramp or of the first edge) of the desired motion's strut lengths (the
// inverse kinematics in double) plus a wobble of 40 um per strut, so that the laws see errors of
// the size of a tracking run's.
//
// Float against double on those inputs (the bound of tests/scalar/hexapod_scalar_test.cpp, which
// derives it): |F_f - F_d| <= 4 (S_law q_max + 10 F_ref) u with u = 2^-24, q_max = 0.56 m, F_ref
// the largest double force, S_law = K_P + K_D / T for CF-FF and (K_D + max_j sum_k |A_f(j,k)|
// (rho_k / eps_k) sum_i |A_f(i,k)|) (Lambda_1 + l_D) for P-SM (A_f of the double law's desired
// motion, the largest over the run). Within rounding of a switch of the law (a sign in A_f, the
// boundary layer of (37)) the two types may branch differently: such cycles (those over the
// smooth bound) must be at most 5 % of the run and within the switch's jump, max_j sum_k
// |A_f(j,k)| (2 p_f_bar,k + 2 rho_k), plus the bound. With the latency compensation (h = L T)
// the predicted error e_p = e + h edot + ... and edot = (z - qdot_a,d) + L_D ehat make the
// sensitivity of s1 - s2 to a measured length Lambda_1 + l_D + Lambda_1 h L_D (226.7 instead of
// 222 1/s at L = 1); the in-flight commands' du enter as the law's own state (the allowance).
// The float efforts must also differ from the double ones somewhere (the float path computes in
// float). Exit status: the number of failed checks.
#include <cmath>
#include <cstdint>

#include "control/hexapod/hexapod_laws.hpp"
#include "control/hexapod/hexapod_trajectory.hpp"
#include "hal/log.hpp"
#include "hal_mcu/entry.hpp"
#include "hal_mcu/instruction_counter.hpp"
#include "hal_mcu/semihosting.hpp"
#include "models/hexapod/hexapod_model.hpp"

namespace {

namespace hm = models::hexapod;
namespace hc = control::hexapod;

hal_mcu::SemihostingLogSink g_log;

constexpr int kSteps = 1000;
constexpr double kPeriodS = 5e-4;
constexpr double kU = 0x1p-24;
constexpr double kQMax = 0.56;        // [m], checked
constexpr double kWobbleM = 4e-5;     // [m]
constexpr double kAllowance = 4.0;    // as tests/scalar
constexpr int kMaxSwitchCycles = 50;  // 5 % of kSteps

double g_q[kSteps][6];
hm::FrictionParams g_pf_bar = hm::FrictionParams::Zero();  ///< the nominal model's, for the jump
double g_f_d[kSteps][6];
double g_jump[kSteps];  ///< the largest effort jump a switch can make in that cycle [N]

hc::NominalModel nominal() {
  hc::NominalModel nom;
  nom.p_hat = hm::rigid_parameters(hm::MassModel{}, nom.kin);
  nom.pf_bar = 0.5 * hm::friction_parameters(hm::FrictionModel{});
  return nom;
}

/// The measured lengths: the desired motion's inverse kinematics plus the wobble; returns the
/// longest strut.
double make_inputs(const hc::TaskSpec& spec, const hc::NominalModel& nom) {
  const hc::HexapodTrajectory traj(spec);
  hm::Motion m;
  hm::Vec6 q;
  std::array<hm::Vec3, hm::kStruts> u;
  std::array<hm::Vec3, hm::kStruts> r;
  double q_max = 0.0;
  for (int k = 0; k < kSteps; ++k) {
    const double t = kPeriodS * k;
    traj.at(t, m);
    hm::inverse_kinematics(nom.kin, m.x, q, u, r);
    for (int j = 0; j < 6; ++j) {
      g_q[k][j] = q(j) + kWobbleM * std::sin(37.0 * t + 1.1 * j) * std::sin(5.0 * t + 0.3 * j);
      q_max = std::fmax(q_max, g_q[k][j]);
    }
  }
  return q_max;
}

using Cost = hal_mcu::InstructionProbe;  // per step: total, max, mean()

/// One law over the inputs. Double (law_d != nullptr): the efforts into g_f_d, the switch jump and
/// the P-SM stiffness from its A_f. Float: the largest difference to g_f_d, the number of cycles
/// over the smooth bound and the largest excess over jump + bound there.
struct FloatStats {
  double max_diff = 0.0;
  double worst_switch_ratio = 0.0;  ///< max over the switch cycles of diff / (jump + bound)
  int switch_cycles = 0;
  bool finite = true;
  bool differs = false;
};

template <class S>
Cost run(hc::HexapodControllerT<S>& law, bool record, double bound, FloatStats* fs,
         double* stiff_sm) {
  double q[6];
  double qd[6] = {};
  double fb[6] = {};
  const bool fresh[6] = {true, true, true, true, true, true};
  double effort[6];
  double telemetry[runtime::kMaxTelemetry] = {};
  Cost c;
  const auto& g = law.gains();
  for (int k = 0; k < kSteps; ++k) {
    for (int j = 0; j < 6; ++j) q[j] = g_q[k][j];
    runtime::ControlInput in;
    in.cycle = static_cast<std::uint64_t>(k);
    in.run_cycle = in.cycle;
    in.t_s = kPeriodS * k;
    in.period_s = kPeriodS;
    in.q = q;
    in.qd = qd;
    in.effort = fb;
    in.fresh = fresh;
    for (double& e : effort) e = 0.0;
    runtime::ControlOutput out{effort, std::span<double>(telemetry, law.telemetry_names().size())};
    if (k == 0) law.start(in);
    c.begin();
    law.update(in, out);
    c.end();
    if (record) {
      const auto& af = law.desired().af;
      double jump = 0.0;
      for (int j = 0; j < 6; ++j) {
        g_f_d[k][j] = effort[j];
        double sj = 0.0;
        double st = g.kd;
        for (int kk = 0; kk < hm::kFrictionParams; ++kk) {
          const double a_jk = std::fabs(static_cast<double>(af(j, kk)));
          const double rho =
              law.law() == hc::Law::kCfFf ? 0.0 : g.rho[static_cast<std::size_t>(kk)];
          sj += a_jk * (2.0 * std::fabs(g_pf_bar(kk)) + 2.0 * rho);
          double col = 0.0;
          for (int i = 0; i < 6; ++i) col += std::fabs(static_cast<double>(af(i, kk)));
          st += a_jk *
                (g.rho[static_cast<std::size_t>(kk)] / law.eps()[static_cast<std::size_t>(kk)]) *
                col;
        }
        jump = std::fmax(jump, sj);
        if (stiff_sm != nullptr) *stiff_sm = std::fmax(*stiff_sm, st);
      }
      g_jump[k] = jump;
    } else if (fs != nullptr) {
      double d = 0.0;
      for (int j = 0; j < 6; ++j) {
        fs->finite = fs->finite && std::isfinite(effort[j]);
        d = std::fmax(d, std::fabs(effort[j] - g_f_d[k][j]));
      }
      fs->max_diff = std::fmax(fs->max_diff, d);
      fs->differs = fs->differs || d > 0.0;
      if (d > bound) {
        ++fs->switch_cycles;
        fs->worst_switch_ratio = std::fmax(fs->worst_switch_ratio, d / (g_jump[k] + bound));
      }
    }
  }
  return c;
}

hc::TaskSpec task(hc::TaskKind kind) {
  hc::TaskSpec spec;
  spec.kind = kind;
  return spec;
}

hc::LawGains gains_with_latency(int latency) {
  hc::LawGains g;
  g.latency_periods = latency;
  return g;
}

/// The double and the float instantiation of one law on the same task.
struct Pair {
  Pair(hc::Law law, int latency, hc::TaskKind kind)
      : nom(nominal()),
        spec(task(kind)),
        d(law, gains_with_latency(latency), nom, hc::HexapodTrajectory(spec)),
        f(law, gains_with_latency(latency), nom, hc::HexapodTrajectory(spec)) {}
  hc::NominalModel nom;
  hc::TaskSpec spec;
  hc::HexapodControllerT<double> d;
  hc::HexapodControllerT<float> f;
};

int compare_and_report(const char* name, Pair& p) {
  g_pf_bar = p.nom.pf_bar;
  const double q_max = make_inputs(p.spec, p.nom);
  const hc::Law law = p.d.law();
  const hc::LawGains& gains = p.d.gains();
  auto& d = p.d;
  auto& f = p.f;
  double stiff_sm = 0.0;
  const Cost cd = run(d, true, 0.0, nullptr, &stiff_sm);
  double f_ref = 0.0;
  for (int k = 0; k < kSteps; ++k)
    for (int j = 0; j < 6; ++j) f_ref = std::fmax(f_ref, std::fabs(g_f_d[k][j]));
  // (Lambda_1 + l_D) per metre of a measured length; with the latency compensation e_p = e + h
  // edot and edot = dz + L_D ehat add Lambda_1 h L_D (h = L T, L_D = l_D + Lambda_2)
  const double h = gains.latency_periods * kPeriodS;
  const double per_m = gains.lambda1 + gains.l_d + gains.lambda1 * h * (gains.l_d + gains.lambda2);
  const double stiff = law == hc::Law::kCfFf
                           ? gains.kp + gains.kd_cf / kPeriodS
                           : std::fmax((1400.0 + 880.0 + 390.0), stiff_sm) * per_m;
  const double bound = kAllowance * (stiff * kQMax + 10.0 * f_ref) * kU;
  FloatStats fs;
  const Cost cf = run(f, false, bound, &fs, nullptr);
  const bool ok = (q_max <= kQMax && fs.finite && fs.differs &&
                   fs.switch_cycles <= kMaxSwitchCycles && fs.worst_switch_ratio <= 1.0);
  hal::LogLine<320> line;
  line.str("hexapod-step ").str(name).str(": ");
  hal_mcu::append_double_float_cost(line, cd, cf)
      .str("; float vs double max|dF| ")
      .fixed(fs.max_diff, 4)
      .str(" N (bound ")
      .fixed(bound, 4)
      .str(" N, F_ref ")
      .fixed(f_ref, 1)
      .str(" N), ")
      .u64(static_cast<std::uint64_t>(fs.switch_cycles))
      .str(" switch cycles, ")
      .fixed(fs.worst_switch_ratio, 3)
      .str(" of their jump bound: ")
      .str(ok ? "PASS" : "FAIL");
  line.emit(g_log, hal::LogLevel::kInfo);
  return ok ? 0 : 1;
}

}  // namespace

extern "C" int mcu_main() {
  if (!hal_mcu::start_instruction_counter(g_log)) return 3;
  int failures = 0;
  {
    static Pair p(hc::Law::kPSm, 0, hc::TaskKind::kCircle);
    failures += compare_and_report("p-sm circle", p);
  }
  {
    static Pair p(hc::Law::kPSm, 1, hc::TaskKind::kCircle);
    failures += compare_and_report("p-sm circle, latency compensated", p);
  }
  {
    static Pair p(hc::Law::kCfFf, 0, hc::TaskKind::kSquare);
    failures += compare_and_report("cf-ff square", p);
  }
  hal::LogLine<64> line;
  line.str("hexapod-step: ").u64(static_cast<std::uint64_t>(failures)).str(" failures");
  line.emit(g_log, hal::LogLevel::kInfo);
  return failures;
}

// Seed 002's impedance laws in float beside the same laws in double (issue 8, item 3): the
// proposed law (21) with the disturbance observer (18)-(19) and the CPG reference (2)-(13), with
// extremum seeking of l (impedance-es, from 1 s on) and without (impedance-fixed), and the
// torque-based baseline (torque-impedance), on Case 1's circle at 100 N against the impedance
// tests' simulated arm and contact (tests/impedance/sim_arm.hpp: plant_sim/mechanics with 0.4 kg
// at the tip the model does not know, joint friction, the compliant cylinder of 1e4 N/m and
// 30 N s/m, 10 kHz RK4, encoder-quantised positions, difference-quotient velocities, the force
// sensor's frame one cycle late), 4 s at 1 kHz.
//
// Bound. u = 2^-24 is float's unit roundoff. To first order the float law differs from the double
// one by the rounding of what it reads and of its own states, times the law's sensitivities:
// with Lambda = D_d^-1 P_d = 69.3 1/s and K = K_z + k_g / phi (the boundary layer's slope,
// 320 + 55 N m s/rad; K_z alone for the baseline), |M| <= 8.07 kg m^2 (row sum at cos q2 = 1):
//   d tau / d q_d = d tau / d q = K Lambda (2.6e4 N m/rad), d tau / d qd_d = K + |M| Lambda,
//   d tau / d qdd_d = |M|   (from (17) and (21); the baseline has K_b = K_z Lambda, D_b = K_z).
// The largest term is the CPG in float. Its states x in {r_0, r_j} (w_j and s_j start at their
// targets at rest and stay there) follow x'' = g (g/4 (X - x) - x') by semi-implicit Euler,
// integrated in float as the deviation e = x - X (cpg.hpp; summed as x itself, x stalls up to
// 2 ulp(x) / (g dt) = 100 ulp from X, which made the float reference 10 times worse: 6.6e-6 rad
// and 0.156 N m measured before). Each step rounds e by u |e|, and the recursion's response to a
// position perturbation, (1 + g t / 2) exp(-g t / 2), sums to 4 / (g dt) over the steps: the
// accumulated error is at most 4 u max|e| / (g dt) = 200 u |x0 - X| (g = 20 1/s, 1 ms; x0 the
// start: q0 for r_0, 0 for r_j), plus u |X| for x = X + e: q_d off by that, qd_d by g/4 of it,
// qdd_d by up to g^2/2 of it (and the harmonics' factors Omega_j, Omega_j^2); the phase, formed
// in float as psi_j = j theta + s_j with theta = w1 t mod 2 pi kept in double (cpg.hpp; so it
// does not grow with t), off by 4 u (2 pi j + |S_j| + 1). The inputs' rounding u |q|, u |qd|;
// the observer's y = w_hat - qd / l, of size |w| + |qd| / l, rounds by u of that each step and
// the Euler recursion's contraction (1 - dt / (l lambda(M)) per step) amplifies by at most
// l_max |M| / dt; the model terms (M, C, G, J in float) 10 u tau_ref. All evaluated from the
// double run's scales and the CPG's targets in effort_bound(); times kAllowance = 2 for the
// second-order terms and the extremum-seeking loop (l apart by 2.3e-8 of 1.5e-3 at most,
// measured).
// Asserted, the float law fed the double run's inputs (its measurements, the sensor's force and,
// for the observer, the double law's previous effort as the torque of the last period):
//   max_k |q_d,f - q_d,d| <= the reference's bound (measured 6.2e-7 rad of 7.8e-6 rad),
//   max_k |tau_f - tau_d| <= the effort bound (measured impedance-es 0.0188 N m of 0.688 N m,
//     impedance-fixed 0.0188 of 0.688, torque-impedance 0.0132 of 0.465, over tau_ref 131 .. 138
//     N m; of the sums the CPG's term is 0.23 .. 0.26 N m, the observer's 0.079, the inputs'
//     3.5e-3: the bound is a worst case, 3% of it is reached).
// The reference's bound does not grow with the run's length (the phase is reduced): the float
// and double TaskReference over 60 s stay within it (LongRunReference, measured 6.2e-7 rad in the
// first 10 s, 5.2e-7 rad in the last).
// Switching points: none in this configuration. The law is continuous in its inputs (sat(z / phi)
// with phi = 0.02 rad/s instead of the printed sgn, the tanh of (15), the effort limit never
// reached and |det J| far above the J^-T guard: asserted), so every cycle is compared; 0 cycles
// excluded. With the printed sgn(z) (phi = 0, impedance-fixed; K = K_z in the bound, no layer
// slope) the two types may take different signs where z is within rounding of 0, and the effort
// jumps by 2 k_g on that joint there: such cycles (the signs of z compared, counted) must be under
// 5% of the run and within the bound plus 2 k_g, every other cycle within the bound (measured:
// 12 switch cycles of 4000, at most 2.21 N m of 2.82 N m there, 0.016 N m of 0.62 N m elsewhere).
// In closed loop (each law against its own arm) the efforts' difference moves the arm by about
// dtau / (K Lambda) quasi-statically, times kLoopAllowance = 4 for the loop's sensitivity peak
// (and the friction's velocity reversals); the tracking error is taken against each run's own
// q_d, so its difference per cycle is within that plus the reference's bound (asserted; measured
// 5.8e-4 deg of 6.5e-3 deg). By the triangle inequality the RMS errors differ by no more than that;
// the stated tolerance, asserted, is the tighter claim that float leaves the loop's performance
// unchanged: RMS tracking error within 2%, RMS force error within 3% (measured: impedance-es
// 0.003290 / 0.003291 deg and 0.2226 / 0.2226 N, impedance-fixed 0.003294 / 0.003294 deg and
// 0.2236 / 0.2234 N, torque-impedance 0.006299 / 0.006299 deg and 0.4609 / 0.4603 N, double /
// float; at most 0.13%).
//
// Float really computes in float: the float instantiation's step results and states are float
// (static_asserts); on the same inputs its efforts differ from the double law's by more than one
// float ulp of the run's effort scale (u tau_ref) in every cycle, while the double instantiation
// fed the same inputs reproduces the recorded run exactly (0 N m).
//
// No heap use in the float path: 10,000 update() calls of each float law with the allocation
// counters of tests/common on.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "../impedance/sim_arm.hpp"
#include "alloc_hooks.hpp"
#include "control/impedance/impedance_laws.hpp"

namespace {

namespace ci = control::impedance;

constexpr double kU = 0x1p-24;  // float's unit roundoff
constexpr double kT = 1e-3;     // control period [s]
constexpr double kSeconds = 4.0;
constexpr double kSettle = 1.0;         // the closed-loop errors are taken after this [s]
constexpr double kForce = 100.0;        // F_d [N]
constexpr double kAllowance = 2.0;      // second-order terms, the ES loop's l (see the top)
constexpr double kLoopAllowance = 4.0;  // the loop's sensitivity peak (see the top)
constexpr double kTrackRmsTolerance = 0.02;
constexpr double kForceRmsTolerance = 0.03;
constexpr double kRadToDeg = 57.29577951308232;
constexpr double kTwoPi = 6.283185307179586;
constexpr int kMaxSwitchFraction = 20;  // switch cycles under 5% of the run (sgn variant)

enum class Law { kEs, kFixed, kTorque };
const char* name(Law l) {
  return l == Law::kEs ? "impedance-es"
                       : (l == Law::kFixed ? "impedance-fixed" : "torque-impedance");
}

ci::ImpedanceParams params(double boundary_layer = 0.02) {
  ci::ImpedanceParams p;
  p.task.contact_force = kForce;
  p.boundary_layer = boundary_layer;
  return p;
}

/// One cycle of a closed-loop run: what the law read and what it returned, and the true arm.
struct Cycle {
  Eigen::Vector2d q = Eigen::Vector2d::Zero();    ///< measured (quantised) [rad]
  Eigen::Vector2d qd = Eigen::Vector2d::Zero();   ///< difference quotient [rad/s]
  Eigen::Vector2d f = Eigen::Vector2d::Zero();    ///< the sensor's tip force the law read [N]
  Eigen::Vector2d tau = Eigen::Vector2d::Zero();  ///< the law's effort [N m]
  Eigen::Vector2d w = Eigen::Vector2d::Zero();    ///< w_hat (impedance laws) [N m]
  double ell = 0.0;                               ///< l of the observer (impedance laws)
  Eigen::Vector2d z = Eigen::Vector2d::Zero();    ///< z of (17) (impedance laws) [rad/s]
  Eigen::Vector2d ref = Eigen::Vector2d::Zero();  ///< the law's q_d of this cycle [rad]
  double track_deg = 0.0;                         ///< |q_true - q_d| [deg]
  double force_err = 0.0;                         ///< | |F_true| - F_d | [N]
};

/// The start pose of the impedance tests (3 cm outside the surface at the path's start).
Eigen::Vector2d start_pose(const ci::ImpedanceParams& p) {
  const ci::PathPoint start = ci::task_point(p.task, 0.0);
  Eigen::Vector2d q0;
  ci::inverse_kinematics<double>(p.model, Eigen::Vector2d(start.p + 0.03 * start.n), p.task.elbow,
                                 q0);
  return q0;
}

template <class S>
ci::Vec2<S> to_s(const Eigen::Vector2d& v) {
  return ci::Vec2<S>(static_cast<S>(v[0]), static_cast<S>(v[1]));
}
template <class S>
Eigen::Vector2d to_d(const ci::Vec2<S>& v) {
  return Eigen::Vector2d(static_cast<double>(v[0]), static_cast<double>(v[1]));
}

/// A law of scalar S on its own copy of the impedance tests' arm and cylinder (sim_arm.hpp's
/// loop: 0.4 kg at the tip unknown to the model, joint friction, 10 kHz RK4, encoder-quantised
/// positions, difference-quotient velocities, the sensor's force one cycle late).
template <class S>
struct LawUnderTest {
  ci::ImpedanceParams p;
  Law which;
  ci::ForceMeasurement fm{};
  ci::ImpedanceEsControllerT<S> es;
  ci::TorqueImpedanceControllerT<S> tb;
  LawUnderTest(const ci::ImpedanceParams& params_in, Law w)
      : p(params_in),
        which(w),
        es(p, w == Law::kEs ? ci::ImpedanceEsControllerT<S>::Mode::kEs
                            : ci::ImpedanceEsControllerT<S>::Mode::kFixed),
        tb(p, &fm) {
    const Eigen::Vector2d q0 = start_pose(p);
    es.reset(to_s<S>(q0), ci::Vec2<S>::Zero());
    tb.reset(to_s<S>(q0));
  }
  /// One step on double inputs; `applied` (impedance laws): the torque of the last period.
  Eigen::Vector2d step(const Eigen::Vector2d& q, const Eigen::Vector2d& qd,
                       const Eigen::Vector2d& f, const Eigen::Vector2d* applied) {
    fm.fx = f[0];
    fm.fy = f[1];
    if (which == Law::kTorque) return to_d<S>(tb.step(to_s<S>(q), to_s<S>(qd), kT));
    const ci::Vec2<S> a = applied != nullptr ? to_s<S>(*applied) : ci::Vec2<S>::Zero();
    return to_d<S>(es.step(to_s<S>(q), to_s<S>(qd), kT, applied != nullptr ? &a : nullptr));
  }
  /// z of (17) in the last step (the telemetry idle() copies out once the law has stepped).
  [[nodiscard]] Eigen::Vector2d z() {
    if (which == Law::kTorque) return Eigen::Vector2d::Zero();
    double tel[ci::telemetry::kCount] = {};
    es.idle(runtime::ControlInput{}, tel);
    return Eigen::Vector2d(tel[ci::telemetry::kZ1], tel[ci::telemetry::kZ2]);
  }
  [[nodiscard]] Eigen::Vector2d ref() const {
    return which == Law::kTorque ? to_d<S>(tb.reference().sample().q)
                                 : to_d<S>(es.reference().sample().q);
  }
};

/// The closed loop of sim_arm.hpp's run_loop, every cycle recorded.
template <class S>
std::vector<Cycle> closed_loop(const ci::ImpedanceParams& p, Law which) {
  LawUnderTest<S> law(p, which);
  const plant::Arm2Params arm = imptest::seed002_arm(0.4, true);
  const imptest::Cylinder cyl;
  plant::Arm2State s;
  s.q = start_pose(p);
  const int sub = 10;
  const double res = 2.0 * 3.14159265358979323846 / 1048576.0;
  Eigen::Vector2d q_prev = s.q;
  Eigen::Vector2d f_meas = Eigen::Vector2d::Zero();
  const int cycles = static_cast<int>(std::lround(kSeconds / kT));
  std::vector<Cycle> out(static_cast<std::size_t>(cycles));
  for (int k = 0; k < cycles; ++k) {
    Cycle& c = out[static_cast<std::size_t>(k)];
    c.q = Eigen::Vector2d(std::round(s.q[0] / res) * res, std::round(s.q[1] / res) * res);
    c.qd = k == 0 ? Eigen::Vector2d::Zero() : Eigen::Vector2d((c.q - q_prev) / kT);
    q_prev = c.q;
    c.f = f_meas;
    c.ref = law.ref();
    const Eigen::Vector2d f_now =
        cyl.force(plant::end_effector_position(arm, s.q), imptest::jac(arm, s.q) * s.qd);
    c.tau = law.step(c.q, c.qd, c.f, nullptr);
    c.w = to_d<S>(law.es.w_hat());
    c.ell = static_cast<double>(law.es.ell());
    c.z = law.z();
    f_meas = f_now;
    c.track_deg = 57.29577951308232 * (s.q - c.ref).norm();
    c.force_err = std::fabs(f_now.norm() - kForce);
    for (int j = 0; j < sub; ++j) {
      const Eigen::Vector2d f =
          cyl.force(plant::end_effector_position(arm, s.q), imptest::jac(arm, s.q) * s.qd);
      const Eigen::Vector2d ext = imptest::jac(arm, s.q).transpose() * f;
      (void)plant::step(arm, s, c.tau + ext, kT / sub);
    }
  }
  return out;
}

struct Replay {
  double max_dtau = 0.0;      ///< max_k |tau_f - tau_d| [N m]
  double max_dref = 0.0;      ///< max_k |q_d,f - q_d,d| [rad]
  double tau_ref = 0.0;       ///< max_k |tau_d| [N m]
  int above_ulp = 0;          ///< cycles with |tau_f - tau_d| > u tau_ref
  double max_dell = 0.0;      ///< max_k |l_f - l_d| (impedance laws)
  double min_det = 1e9;       ///< min_k |det J(q)| [m^2]
  std::uint64_t limited = 0;  ///< the law's effort-limited cycles
  int switch_cycles = 0;      ///< cycles where sgn(z) of (21) differs between the types (phi = 0)
  double max_dtau_switch = 0.0;  ///< max |tau_f - tau_d| over those cycles [N m]
};

/// The law in S fed the recorded run's inputs (and, for the observer, the recorded run's
/// previous effort as the torque of the last period).
template <class S>
Replay replay(const ci::ImpedanceParams& p, Law which, const std::vector<Cycle>& run) {
  LawUnderTest<S> law(p, which);
  Replay r;
  for (const Cycle& c : run) r.tau_ref = std::max(r.tau_ref, c.tau.cwiseAbs().maxCoeff());
  for (std::size_t k = 0; k < run.size(); ++k) {
    const Cycle& c = run[k];
    r.max_dref = std::max(r.max_dref, (law.ref() - c.ref).cwiseAbs().maxCoeff());
    const Eigen::Vector2d tau = law.step(c.q, c.qd, c.f, k > 0 ? &run[k - 1].tau : nullptr);
    if (which != Law::kTorque) {
      r.max_dell = std::max(r.max_dell, std::fabs(static_cast<double>(law.es.ell()) - c.ell));
    }
    // |det J| = l1 l2 |sin q2|
    r.min_det = std::min(r.min_det, 0.52 * 0.52 * std::fabs(std::sin(c.q[1])));
    const double d = (tau - c.tau).cwiseAbs().maxCoeff();
    const Eigen::Vector2d z = law.z();
    const bool switched = which != Law::kTorque && !(p.boundary_layer > 0.0) &&
                          ((z[0] > 0.0) != (c.z[0] > 0.0) || (z[1] > 0.0) != (c.z[1] > 0.0));
    if (switched) {
      ++r.switch_cycles;
      r.max_dtau_switch = std::max(r.max_dtau_switch, d);
      continue;
    }
    r.max_dtau = std::max(r.max_dtau, d);
    if (d > kU * r.tau_ref) ++r.above_ulp;
  }
  r.limited =
      which == Law::kTorque ? law.tb.effort_limited_cycles() : law.es.effort_limited_cycles();
  return r;
}

// ---- the bound ---------------------------------------------------------------------------

struct Bound {
  double reference = 0.0;  ///< the CPG's float error through the law [N m]
  double inputs = 0.0;     ///< the rounding of q, qd at entry [N m]
  double observer = 0.0;   ///< the observer's state [N m]
  double model = 0.0;      ///< M, C, G, J in float [N m]
  double effort = 0.0;     ///< kAllowance times their sum [N m]
  double ref = 0.0;        ///< max |q_d,f - q_d,d| [rad]
  double s_q = 0.0;        ///< d tau / d q [N m/rad]
};

/// The bound of the top of the file from the double run's scales and the CPG's targets.
Bound effort_bound(const ci::ImpedanceParams& p, Law which, const std::vector<Cycle>& run) {
  const ci::ImpedanceEsController law(p, ci::ImpedanceEsController::Mode::kFixed);
  const double lam = p.pd[0] / p.dd[0];  // D_d^-1 P_d [1/s]
  // the boundary layer's slope k_g / phi (none for the printed sgn, phi = 0)
  const double k_eff = which == Law::kTorque || !(p.boundary_layer > 0.0)
                           ? p.kz[0]
                           : p.kz[0] + p.kg / p.boundary_layer;
  // |M| (row sum at cos q2 = 1), by hand from seed 002's parameters
  const double m11 =
      3.5 * 0.25 * 0.25 + 1.3 + 1.9 + 3.5 * (0.52 * 0.52 + 0.25 * 0.25 + 2 * 0.52 * 0.25);
  const double m12 = 1.9 + 3.5 * (0.25 * 0.25 + 0.52 * 0.25);
  const double m_norm = m11 + m12;
  Bound b;
  b.s_q = k_eff * lam;                       // d tau / d q_d, d tau / d q
  const double s_qd = k_eff + m_norm * lam;  // d tau / d qd_d, d tau / d qd
  const double s_qdd = m_norm;               // d tau / d qdd_d
  double q_max = 0.0, qd_max = 0.0, tau_ref = 0.0, w_max = 0.0;
  for (const Cycle& c : run) {
    q_max = std::max(q_max, c.q.cwiseAbs().maxCoeff());
    qd_max = std::max(qd_max, c.qd.cwiseAbs().maxCoeff());
    tau_ref = std::max(tau_ref, c.tau.cwiseAbs().maxCoeff());
    w_max = std::max(w_max, c.w.cwiseAbs().maxCoeff());
  }
  const double g = p.cpg_g, g0 = p.cpg_g0;
  double dq = 0.0, dqd = 0.0, dqdd = 0.0;
  for (int i = 0; i < 2; ++i) {
    const auto& cpg = law.reference().cpg(i);
    // the states integrated as deviations from their targets (cpg.hpp): the rounding of x = X + e
    // plus the recursion's accumulated rounding of e, 4 u max |e| / (g dt) (below)
    const double x0 = start_pose(p)[i];
    const double e0 = kU * std::fabs(cpg.offset_target()) +
                      4.0 * kU * std::fabs(x0 - cpg.offset_target()) / (g0 * kT);
    double a = e0, v = g0 / 4.0 * e0, c = g0 * g0 / 2.0 * e0;
    for (std::size_t j = 1; j <= cpg.harmonics(); ++j) {
      const double r = std::fabs(cpg.amplitude_target(j));
      const double om = cpg.frequency_target(j);
      const double ej = kU * r + 4.0 * kU * r / (g * kT);
      // psi_j = j theta + s_j in float, theta = w1 t mod 2 pi (cpg.hpp)
      const double dpsi =
          4.0 * kU * (kTwoPi * static_cast<double>(j) + std::fabs(cpg.phase_target(j)) + 1.0);
      a += ej + r * dpsi;
      v += (g / 4.0 + om) * ej + r * om * dpsi;
      c += (g * g / 2.0 + g * om / 2.0 + om * om) * ej + r * om * om * dpsi;
    }
    dq = std::max(dq, a);
    dqd = std::max(dqd, v);
    dqdd = std::max(dqdd, c);
  }
  b.ref = dq;
  b.reference = b.s_q * dq + s_qd * dqd + s_qdd * dqdd;
  b.inputs = b.s_q * kU * q_max + s_qd * kU * qd_max;
  b.observer = which == Law::kTorque ? 0.0
                                     : 4.0 * kU * (w_max + 2.0 * qd_max / p.es.ell_min) *
                                           (p.es.ell_max * m_norm / kT + 1.0);
  b.model = 10.0 * kU * tau_ref;
  b.effort = kAllowance * (b.reference + b.inputs + b.observer + b.model);
  return b;
}

/// Root mean square of the tracking and force errors after kSettle.
struct Rms {
  double track_deg = 0.0;
  double force_n = 0.0;
};
Rms rms(const std::vector<Cycle>& run) {
  Rms r;
  int n = 0;
  for (std::size_t k = 0; k < run.size(); ++k) {
    if (static_cast<double>(k) * kT < kSettle) continue;
    r.track_deg += run[k].track_deg * run[k].track_deg;
    r.force_n += run[k].force_err * run[k].force_err;
    ++n;
  }
  r.track_deg = std::sqrt(r.track_deg / n);
  r.force_n = std::sqrt(r.force_n / n);
  return r;
}

class ImpedanceScalarLaw : public ::testing::TestWithParam<Law> {};

}  // namespace

TEST(ImpedanceScalar, FloatInstantiationComputesInFloat) {
  using EsF = ci::ImpedanceEsControllerT<float>;
  using TbF = ci::TorqueImpedanceControllerT<float>;
  static_assert(std::is_same_v<EsF::Scalar, float>);
  static_assert(std::is_same_v<TbF::Scalar, float>);
  static_assert(
      std::is_same_v<decltype(std::declval<EsF&>().step(ci::Vec2<float>(), ci::Vec2<float>(), kT)),
                     ci::Vec2<float>>);
  static_assert(
      std::is_same_v<decltype(std::declval<TbF&>().step(ci::Vec2<float>(), ci::Vec2<float>(), kT)),
                     ci::Vec2<float>>);
  static_assert(
      std::is_same_v<std::decay_t<decltype(std::declval<EsF&>().w_hat())>, ci::Vec2<float>>);
  static_assert(std::is_same_v<decltype(std::declval<EsF&>().ell()), float>);
  static_assert(
      std::is_same_v<std::decay_t<decltype(std::declval<EsF&>().reference().sample().qdd)>,
                     ci::Vec2<float>>);
  // the old names are the double instantiation
  static_assert(std::is_same_v<ci::ImpedanceEsController, ci::ImpedanceEsControllerT<double>>);
  static_assert(
      std::is_same_v<ci::TorqueImpedanceController, ci::TorqueImpedanceControllerT<double>>);
  static_assert(std::is_same_v<ci::TaskReference, ci::TaskReferenceT<double>>);
  // the CPG's fit coefficients are the double fit's, rounded once
  const ci::ImpedanceParams p = params();
  const ci::TaskReferenceT<double> rd(p);
  const ci::TaskReferenceT<float> rf(p);
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(rf.fit(i).a0, static_cast<float>(rd.fit(i).a0));
    for (std::size_t j = 0; j < p.harmonics; ++j) {
      EXPECT_EQ(rf.fit(i).a[j], static_cast<float>(rd.fit(i).a[j]));
      EXPECT_EQ(rf.fit(i).b[j], static_cast<float>(rd.fit(i).b[j]));
    }
  }
}

TEST_P(ImpedanceScalarLaw, FloatFedTheDoubleRunsInputsWithinTheDerivedBound) {
  const Law w = GetParam();
  const ci::ImpedanceParams p = params();
  const std::vector<Cycle> d = closed_loop<double>(p, w);
  const Replay rf = replay<float>(p, w, d);
  const Replay rd = replay<double>(p, w, d);
  const Bound b = effort_bound(p, w, d);
  std::printf(
      "%s, same inputs over %.0f s: max |tau_f - tau_d| %.4g N m of bound %.4g (reference %.3g, "
      "inputs %.3g, observer %.3g, model %.3g, times %.0f), tau_ref %.4g N m; max |q_d,f - "
      "q_d,d| %.3g rad of bound %.3g; max |l_f - l_d| %.3g; cycles above one float ulp %d of "
      "%zu; the double law on the same inputs %.3g N m\n",
      name(w), kSeconds, rf.max_dtau, b.effort, b.reference, b.inputs, b.observer, b.model,
      kAllowance, rf.tau_ref, rf.max_dref, b.ref, rf.max_dell, rf.above_ulp, d.size(), rd.max_dtau);
  // the law is continuous in its inputs here: no switching points to exclude
  EXPECT_GT(p.boundary_layer, 0.0);
  EXPECT_EQ(rf.limited, 0U);
  EXPECT_EQ(rd.limited, 0U);
  EXPECT_LT(rf.tau_ref, 0.5 * p.effort_limit);
  EXPECT_GT(rf.min_det, 1e-3);  // far from the F_hat = J^-T w_hat guard (1e-6)
  // the bound
  EXPECT_LE(rf.max_dref, b.ref);
  EXPECT_LE(rf.max_dtau, b.effort);
  // float really float: no double evaluation differs by more than one float ulp of the scale;
  // the double instantiation reproduces the recorded run exactly
  EXPECT_GT(rf.above_ulp, 0);
  EXPECT_EQ(rd.max_dtau, 0.0);
}

TEST_P(ImpedanceScalarLaw, ClosedLoopTrackingAndForceAgree) {
  const Law w = GetParam();
  const ci::ImpedanceParams p = params();
  const std::vector<Cycle> d = closed_loop<double>(p, w);
  const std::vector<Cycle> f = closed_loop<float>(p, w);
  const Bound b = effort_bound(p, w, d);
  const Rms rd = rms(d), rf = rms(f);
  double max_dtrack = 0.0;
  for (std::size_t k = 0; k < d.size(); ++k) {
    if (static_cast<double>(k) * kT < kSettle) continue;
    max_dtrack = std::max(max_dtrack, std::fabs(d[k].track_deg - f[k].track_deg));
  }
  const double track_bound = kRadToDeg * (b.ref + kLoopAllowance * b.effort / b.s_q);
  std::printf(
      "%s, closed loop after %.0f s: RMS tracking error %.6f deg (double) %.6f deg (float), "
      "RMS force error %.4f N / %.4f N; max per-cycle tracking difference %.3g deg of bound "
      "%.3g\n",
      name(w), kSettle, rd.track_deg, rf.track_deg, rd.force_n, rf.force_n, max_dtrack,
      track_bound);
  EXPECT_LE(max_dtrack, track_bound);
  EXPECT_NEAR(rf.track_deg, rd.track_deg, kTrackRmsTolerance * rd.track_deg);
  EXPECT_NEAR(rf.force_n, rd.force_n, kForceRmsTolerance * rd.force_n);
}

TEST(ImpedanceScalar, PrintedSignFunctionSwitchCyclesCounted) {
  // The printed sgn(z) of (21) (phi = 0) on impedance-fixed: where z is within rounding of 0 the
  // two types may take different signs and the effort jumps by 2 k_g on that joint.
  const ci::ImpedanceParams p = params(0.0);
  const std::vector<Cycle> d = closed_loop<double>(p, Law::kFixed);
  const Replay rf = replay<float>(p, Law::kFixed, d);
  const Bound b = effort_bound(p, Law::kFixed, d);
  std::printf(
      "impedance-fixed with sgn(z), same inputs: max |tau_f - tau_d| %.4g N m of bound %.4g away "
      "from the %d switch cycles of %zu; at them %.4g N m of %.4g (the bound plus 2 k_g)\n",
      rf.max_dtau, b.effort, rf.switch_cycles, d.size(), rf.max_dtau_switch, b.effort + 2.0 * p.kg);
  EXPECT_LE(rf.max_dtau, b.effort);
  EXPECT_LE(rf.max_dtau_switch, b.effort + 2.0 * p.kg);
  EXPECT_GT(rf.switch_cycles, 0);  // the sign function does switch differently somewhere
  EXPECT_LT(rf.switch_cycles, static_cast<int>(d.size()) / kMaxSwitchFraction);
}

TEST(ImpedanceScalar, LongRunReference) {
  // The CPG reference alone over 60 s in float and double: the float phase is reduced (cpg.hpp),
  // so the difference stays within the run-length-free bound of the top of the file.
  const ci::ImpedanceParams p = params();
  ci::TaskReferenceT<double> rd(p);
  ci::TaskReferenceT<float> rf(p);
  const Eigen::Vector2d q0 = start_pose(p);
  rd.reset(q0);
  rf.reset(to_s<float>(q0));
  const std::vector<Cycle> run = closed_loop<double>(p, Law::kFixed);  // the bound's scales
  const Bound b = effort_bound(p, Law::kFixed, run);
  double worst_first = 0.0, worst_last = 0.0;
  const int steps = 60000;
  for (int k = 0; k < steps; ++k) {
    const double d = (to_d<float>(rf.sample().q) - rd.sample().q).cwiseAbs().maxCoeff();
    if (k < 10000) worst_first = std::max(worst_first, d);
    if (k >= steps - 10000) worst_last = std::max(worst_last, d);
    rd.step(kT);
    rf.step(kT);
  }
  std::printf(
      "TaskReference float against double: max |q_d,f - q_d,d| %.3g rad in 0-10 s, %.3g "
      "rad in 50-60 s (bound %.3g)\n",
      worst_first, worst_last, b.ref);
  EXPECT_LE(worst_first, b.ref);
  EXPECT_LE(worst_last, b.ref);
}

INSTANTIATE_TEST_SUITE_P(Laws, ImpedanceScalarLaw,
                         ::testing::Values(Law::kEs, Law::kFixed, Law::kTorque),
                         [](const ::testing::TestParamInfo<Law>& i) {
                           return i.param == Law::kEs      ? std::string("ImpedanceEs")
                                  : i.param == Law::kFixed ? std::string("ImpedanceFixed")
                                                           : std::string("TorqueImpedance");
                         });

TEST(ImpedanceScalar, FloatLawsMakeNoHeapAllocation) {
  EXPECT_GE(mc_test::allocations_in([] {
              int* volatile q = new int(7);
              delete q;
            }),
            1U);
  const ci::ImpedanceParams p = params();
  const Eigen::Vector2d q0 = start_pose(p);
  ci::ForceMeasurement fm{20.0, -40.0, 1};
  ci::ImpedanceEsControllerT<float> es(p, ci::ImpedanceEsControllerT<float>::Mode::kEs);
  ci::ImpedanceEsControllerT<float> fixed(p, ci::ImpedanceEsControllerT<float>::Mode::kFixed);
  ci::TorqueImpedanceControllerT<float> tb(p, &fm);
  for (runtime::ControlLaw* law :
       {static_cast<runtime::ControlLaw*>(&es), static_cast<runtime::ControlLaw*>(&fixed),
        static_cast<runtime::ControlLaw*>(&tb)}) {
    double q[2] = {q0[0], q0[1]}, qd[2] = {}, fb[2] = {}, effort[2] = {},
           tel[ci::telemetry::kCount] = {};
    runtime::ControlInput in;
    in.q = std::span<const double>(q, 2);
    in.qd = std::span<const double>(qd, 2);
    in.effort = std::span<const double>(fb, 2);
    in.period_s = kT;
    runtime::ControlOutput out{std::span<double>(effort, 2),
                               std::span<double>(tel, ci::telemetry::kCount)};
    law->idle(in, out.telemetry);
    law->start(in);
    double checksum = 0.0;
    const std::uint64_t n = mc_test::allocations_in([&] {
      for (std::uint64_t k = 0; k < 10'000; ++k) {
        in.cycle = k;
        in.run_cycle = k;
        in.t_s = static_cast<double>(k) * kT;
        q[0] = q0[0] + 1e-3 * std::sin(in.t_s * 3.0);
        q[1] = q0[1] + 1e-3 * std::cos(in.t_s * 2.0);
        qd[0] = 3e-3 * std::cos(in.t_s * 3.0);
        qd[1] = -2e-3 * std::sin(in.t_s * 2.0);
        fb[0] = effort[0];
        fb[1] = effort[1];
        law->update(in, out);
        checksum += effort[0];
      }
    });
    EXPECT_TRUE(std::isfinite(checksum));
    EXPECT_EQ(n, 0U);
  }
}

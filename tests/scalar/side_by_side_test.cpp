// The control laws in float beside the same laws in double (issue 8, item 3): each law's two
// instantiations run in closed loop, each against its own copy of the tests' simulated plant
// (tests/contour/true_arm.hpp: seed 000's true arm, RK4 with 4 substeps, the effort held over
// the 1 ms period; the start poses of the golden vectors of tests/mcu/golden_gen.cpp: the
// contours' start point, the joint PD hanging at rest), and the efforts and the contour (or
// joint tracking) errors of the two runs are compared step by step. Each case runs the plant
// without friction (smooth) and with seed 000's Stribeck friction (38) (the golden runs' plant).
//
// Bound. u = 2^-24 is float's unit roundoff. To first order the float law differs from the
// double one by the rounding of what it reads and computes; for the VCS laws the largest term
// is the rounding of the measured joint angles at entry, |dq| <= u |q| with |q| <= pi, times the
// law's stiffness d tau / d q. On the smooth plant the closed loop carries each step's
// difference on (the plant integrates it, the law answers the state difference with the same
// stiffness) and the runs stay apart by a bounded amount (the loops are stable). Asserted:
//   max_k |tau_f(k) - tau_d(k)| <= K_tau u tau_ref,   tau_ref = max_k |tau_d(k)| (the run's scale)
//   max_k |e_f(k) - e_d(k)|     <= K_e u L,           L = l1 + l2 = 0.46 m (the arm's reach)
// with e the contour error (the shortest distance of the true arm's tool to the desired
// ellipse) and the tracking error |P_d - P_a| for the contour laws, and the joint tracking error
// |q_ref - q| [rad] (L = 1 rad there) for the joint PD. K = the first-order estimate K0 below
// times a closed-loop propagation allowance of 4 (the loops' sensitivity peak to an effort
// disturbance and the accumulation through the laws' integral states w, xi_hat and e_I):
//   contour-index, T-N: inside the boundary layer of (33) (rho_eff = 2 xi_hat T, so xi_hat /
//     rho_eff = 1 / (2 T) = 500 1/s) the VCS normal loop's position gain is
//     (k1 + k2)(k3 + 500) + 1 + k1 k2 + 1 = 10302 1/s^2, taken to the joints through
//     M J^-1 kappa ... kappa^-1 J, i.e. times |M| <= 0.21 kg m^2: d tau / d q <= 2.2e3 N m/rad,
//     |dtau| <= 2.2e3 pi u = 6.8e3 u N m over tau_ref of about 14 N m: K0 = 490, K_tau = 1960.
//   computed torque: M Kp pi u = 0.21 302 pi u = 200 u N m, plus the reference's (39) and J^-1
//     in float (qdd_d up to about 40 rad/s^2 with J^-1 of condition up to 5: 0.21 40 5 u =
//     42 u N m): 240 u N m over tau_ref 15 N m: K0 = 16, K_tau = 64.
//   joint PD: (Kp + dG/dq) pi u = (150 + 10.9) pi u = 505 u N m over 4.4 N m: K0 = 115,
//     K_tau = 460.
//   errors: the rounding of q alone moves the tool by |J| pi u <= 0.46 m pi u (K0 = pi), the
//     effort differences move the state by dtau / stiffness, of the same order: K_e = 4 pi.
// Measured on the smooth plant (factor = max|dtau| / (u tau_ref); printed by each case):
// contour-index circle 436, ellipse 636, T-N circle 446, computed torque circle 21, ellipse 43,
// joint PD 49; K_e factors 0.25 to 0.78. A double law fed its inputs rounded to float (and
// computing in double, RoundedInputs) shows the split: 339 of the 436 of the contour-index law
// are the input rounding (as derived), only 2.2 of the computed torque's 21 (its float (39) and
// J^-1 dominate there).
//
// With friction the plant is not Lipschitz at a velocity reversal: on the Stribeck curve's
// falling branch (|qd| of about ws = 1e-3 rad/s) its slope is about -(fs - fc) 0.86 / ws =
// -13 N m s/rad, far steeper than the joint PD's Kd = 0.5 on joint 2, and RK4 at 0.25 ms
// chatters through the band. Any perturbation of the size of u is amplified there, by the plant:
// the double law with its inputs rounded to float separates from the exact double run as much as
// the float law does (joint PD: factors 3764 and 6747). Asserted there: each difference stays
// within kFrictionAllowance = 8 times the larger of the smooth-plant bound and the rounded-input
// double law's difference (measured ratios up to 3.2, the joint PD's joint error).
//
// Float really computes in float: the efforts differ by more than one float ulp of the run's
// effort scale (u tau_ref) somewhere in the run, which no double evaluation can do (the two
// double implementations of the golden vectors differ by 4e-13 N m); and the float
// instantiation's step results are floats (static_asserts).
//
// No heap use in the float path: 10,000 update() calls of each float law with the allocation
// counters of tests/common on.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <type_traits>
#include <vector>

#include "../contour/true_arm.hpp"
#include "alloc_hooks.hpp"
#include "control/contour/computed_torque_controller.hpp"
#include "control/contour/contour_index_controller.hpp"
#include "control/joint_pd_gravity_controller.hpp"
#include "law_io.hpp"
#include "models/arm2_model.hpp"
#include "trajectory/blended_sinusoid.hpp"

namespace {

using contour_test::ArmState;
using contour_test::LoopConfig;
using contour_test::Sample;
using contour_test::TrueArm;

constexpr double kU = 0x1p-24;  // float's unit roundoff
constexpr double kPi = 3.14159265358979323846;
constexpr double kReach = 0.46;             // l1 + l2 of the true arm [m]
constexpr double kKE = 4 * kPi;             // K_e (header)
constexpr double kFrictionAllowance = 8.0;  // (header)

static_assert(std::is_same_v<decltype(control::VcsLawStepT<float>::tau_eps_n), float>);
static_assert(std::is_same_v<decltype(control::VcsLawStepT<float>::effort)::Scalar, float>);
static_assert(std::is_same_v<decltype(control::ComputedTorqueStepT<float>::effort)::Scalar, float>);
static_assert(std::is_same_v<control::JointPdGravityControllerT<float>::Scalar, float>);
static_assert(
    std::is_same_v<control::ContourIndexController, control::ContourIndexControllerT<double>>);

models::Arm2Model nominal() { return models::make_arm2_model(models::Arm2Params{}); }

Eigen::Vector2d contour_start(const trajectory::ContourSpec& spec) {
  const trajectory::ContourReference c(spec);
  return contour_test::joint_angles(TrueArm{}, c.sample(0.0).p, +1);
}

struct Comparison {
  double tau_max_diff = 0.0;  ///< max_k |tau_f - tau_d| (both axes) [N m]
  double tau_ref = 0.0;       ///< max_k |tau_d| [N m]
  double e_max_diff = 0.0;    ///< contour error (or joint tracking error) [m or rad]
  double track_max_diff = 0.0;
  double e_max = 0.0;  ///< max contour (or joint tracking) error of the double run
};

Comparison compare(const std::vector<Sample>& d, const std::vector<Sample>& f, const TrueArm& arm,
                   const trajectory::ContourReference* contour) {
  Comparison c;
  EXPECT_EQ(d.size(), f.size());
  for (std::size_t k = 0; k < d.size() && k < f.size(); ++k) {
    c.tau_max_diff = std::max(c.tau_max_diff, (f[k].tau - d[k].tau).cwiseAbs().maxCoeff());
    c.tau_ref = std::max(c.tau_ref, d[k].tau.cwiseAbs().maxCoeff());
    double ed = 0.0;
    double ef = 0.0;
    double td = 0.0;
    double tf = 0.0;
    if (contour != nullptr) {
      const Eigen::Vector2d pd = arm.position(d[k].state.q);
      const Eigen::Vector2d pf = arm.position(f[k].state.q);
      ed = contour->distance_to_contour(pd);
      ef = contour->distance_to_contour(pf);
      const Eigen::Vector2d p_ref = contour->sample(d[k].t).p;
      td = (p_ref - pd).norm();
      tf = (p_ref - pf).norm();
    } else {
      // joint PD: telemetry q1_ref, q2_ref (the double reference in both runs)
      const Eigen::Vector2d rd(d[k].telemetry[0], d[k].telemetry[1]);
      const Eigen::Vector2d rf(f[k].telemetry[0], f[k].telemetry[1]);
      ed = (rd - d[k].state.q).norm();
      ef = (rf - f[k].state.q).norm();
      td = ed;
      tf = ef;
    }
    c.e_max_diff = std::max(c.e_max_diff, std::fabs(ef - ed));
    c.track_max_diff = std::max(c.track_max_diff, std::fabs(tf - td));
    c.e_max = std::max(c.e_max, ed);
  }
  return c;
}

/// A double law fed the measured state rounded to float at entry (and computing in double):
/// the first-order term of the float law's error alone, to compare with.
class RoundedInputs final : public runtime::ControlLaw {
 public:
  explicit RoundedInputs(runtime::ControlLaw& law) : law_(law) {}
  [[nodiscard]] std::size_t axis_count() const override { return law_.axis_count(); }
  [[nodiscard]] std::span<const char* const> telemetry_names() const override {
    return law_.telemetry_names();
  }
  void idle(const runtime::ControlInput& in, std::span<double> telemetry) override {
    law_.idle(round(in), telemetry);
  }
  void start(const runtime::ControlInput& in) override { law_.start(round(in)); }
  void update(const runtime::ControlInput& in, runtime::ControlOutput& out) override {
    law_.update(round(in), out);
  }

 private:
  runtime::ControlInput round(const runtime::ControlInput& in) {
    runtime::ControlInput r = in;
    for (std::size_t i = 0; i < 2; ++i) {
      q_[i] = static_cast<double>(static_cast<float>(in.q[i]));
      qd_[i] = static_cast<double>(static_cast<float>(in.qd[i]));
    }
    r.q = q_;
    r.qd = qd_;
    return r;
  }
  runtime::ControlLaw& law_;
  double q_[2] = {0.0, 0.0};
  double qd_[2] = {0.0, 0.0};
};

struct Case {
  const char* name;
  Eigen::Vector2d q0;
  double duration_s;
  const trajectory::ContourReference* contour;  ///< nullptr: joint tracking error
  double k_tau;
  double length_scale;
};

void print(const Case& cs, const char* plant, const char* what, std::size_t steps,
           const Comparison& c) {
  std::printf(
      "%-24s %-9s %-14s %zu steps: max|dtau| %.3g N m (tau_ref %.3g, factor %.1f of K_tau %.0f); "
      "max|de| %.3g (e_max %.3g, factor %.2f of K_e %.1f); max|dtrack| %.3g (factor %.2f)\n",
      cs.name, plant, what, steps, c.tau_max_diff, c.tau_ref, c.tau_max_diff / (kU * c.tau_ref),
      cs.k_tau, c.e_max_diff, c.e_max, c.e_max_diff / (kU * cs.length_scale), kKE, c.track_max_diff,
      c.track_max_diff / (kU * cs.length_scale));
}

/// Runs both instantiations (and the rounded-input double law) against the plant with and
/// without friction and checks the bounds.
template <class LawD, class LawF>
void side_by_side(const Case& cs, const LawD& proto_d, const LawF& proto_f) {
  for (const bool friction : {false, true}) {
    TrueArm arm;
    arm.friction = friction;
    ArmState s0;
    s0.q = cs.q0;
    LoopConfig cfg;
    cfg.duration_s = cs.duration_s;
    LawD law_d = proto_d;
    LawF law_f = proto_f;
    LawD law_r = proto_d;
    RoundedInputs rounded(law_r);
    const std::vector<Sample> d = contour_test::run_closed_loop(law_d, arm, s0, cfg);
    const std::vector<Sample> f = contour_test::run_closed_loop(law_f, arm, s0, cfg);
    const std::vector<Sample> r = contour_test::run_closed_loop(rounded, arm, s0, cfg);
    const Comparison cf = compare(d, f, arm, cs.contour);
    const Comparison cr = compare(d, r, arm, cs.contour);
    const char* plant = friction ? "friction" : "no-fric";
    print(cs, plant, "float", d.size(), cf);
    print(cs, plant, "rounded-input", d.size(), cr);
    const double tau_bound = cs.k_tau * kU * cf.tau_ref;
    const double e_bound = kKE * kU * cs.length_scale;
    if (!friction) {
      EXPECT_LE(cf.tau_max_diff, tau_bound) << cs.name;
      EXPECT_LE(cf.e_max_diff, e_bound) << cs.name;
      EXPECT_LE(cf.track_max_diff, e_bound) << cs.name;
    } else {
      // With Stribeck friction: within kFrictionAllowance times the larger of the smooth-plant
      // bound and what the plant makes of the inputs' rounding alone (header).
      EXPECT_LE(cf.tau_max_diff, kFrictionAllowance * std::max(tau_bound, cr.tau_max_diff))
          << cs.name;
      EXPECT_LE(cf.e_max_diff, kFrictionAllowance * std::max(e_bound, cr.e_max_diff)) << cs.name;
      EXPECT_LE(cf.track_max_diff, kFrictionAllowance * std::max(e_bound, cr.track_max_diff))
          << cs.name;
    }
    // really float: more than a float ulp of the effort scale apart somewhere
    EXPECT_GT(cf.tau_max_diff, kU * cf.tau_ref) << cs.name;
    // the runs are the closed-loop motions they should be (the laws work in float too)
    EXPECT_GT(cf.tau_ref, 1.0) << cs.name;
  }
}

// The K factors: the first-order stiffness estimates of the header times 4.
constexpr double kKTauVcs = 4 * 490.0;
constexpr double kKTauCt = 4 * 16.0;
constexpr double kKTauPd = 4 * 115.0;

TEST(ScalarSideBySide, ContourIndexCircle) {
  const control::VcsLawParams p;
  const trajectory::ContourReference c(p.contour);
  side_by_side(Case{"contour-index circle", contour_start(p.contour), 2.0, &c, kKTauVcs, kReach},
               control::ContourIndexControllerT<double>(nominal(), p),
               control::ContourIndexControllerT<float>(nominal(), p));
}

TEST(ScalarSideBySide, ContourIndexEllipse) {
  control::VcsLawParams p;
  p.contour = trajectory::section5_ellipse();
  const trajectory::ContourReference c(p.contour);
  side_by_side(Case{"contour-index ellipse", contour_start(p.contour), 2.0, &c, kKTauVcs, kReach},
               control::ContourIndexControllerT<double>(nominal(), p),
               control::ContourIndexControllerT<float>(nominal(), p));
}

TEST(ScalarSideBySide, TnNormalCircle) {
  const control::VcsLawParams p;
  const trajectory::ContourReference c(p.contour);
  side_by_side(Case{"tn-normal circle", contour_start(p.contour), 2.0, &c, kKTauVcs, kReach},
               control::TnNormalControllerT<double>(nominal(), p),
               control::TnNormalControllerT<float>(nominal(), p));
}

TEST(ScalarSideBySide, ComputedTorqueCircle) {
  const control::ComputedTorqueParams p;
  const trajectory::ContourReference c(p.contour);
  side_by_side(Case{"computed-torque circle", contour_start(p.contour), 2.0, &c, kKTauCt, kReach},
               control::ComputedTorqueControllerT<double>(nominal(), p),
               control::ComputedTorqueControllerT<float>(nominal(), p));
}

TEST(ScalarSideBySide, ComputedTorqueEllipse) {
  control::ComputedTorqueParams p;
  p.contour = trajectory::section5_ellipse();
  const trajectory::ContourReference c(p.contour);
  side_by_side(Case{"computed-torque ellipse", contour_start(p.contour), 2.0, &c, kKTauCt, kReach},
               control::ComputedTorqueControllerT<double>(nominal(), p),
               control::ComputedTorqueControllerT<float>(nominal(), p));
}

/// The arm2 image's default reference (firmware/apps/arm2, as the golden vectors use it).
trajectory::BlendedSinusoid arm2_track_reference() {
  trajectory::BlendedSinusoidSpec s;
  s.joints = 2;
  s.center[0] = -1.2;
  s.center[1] = 0.6;
  s.amplitude[0] = 0.3;
  s.amplitude[1] = 0.4;
  s.frequency_hz = 0.5;
  s.blend_s = 1.0;
  return trajectory::BlendedSinusoid(s);
}

TEST(ScalarSideBySide, JointPdTrack) {
  side_by_side(
      Case{"joint-pd arm2-track", Eigen::Vector2d(-kPi / 2, 0.0), 4.0, nullptr, kKTauPd, 1.0},
      control::JointPdGravityControllerT<double>(nominal(), control::JointPdGravityGains{},
                                                 arm2_track_reference()),
      control::JointPdGravityControllerT<float>(nominal(), control::JointPdGravityGains{},
                                                arm2_track_reference()));
}

TEST(ScalarSideBySide, DoubleInstantiationIsTheExistingLaw) {
  // The double instantiation and the historical name are one type, so the same step gives the
  // same bits; and the float one differs from it within a float rounding of the inputs.
  control::ContourIndexController a(nominal());
  control::ContourIndexControllerT<double> b(nominal());
  control::ContourIndexControllerT<float> f(nominal());
  const Eigen::Vector2d q(0.17, 1.57);
  const Eigen::Vector2d qd(0.3, -0.2);
  a.reset(q);
  b.reset(q);
  f.reset(q.cast<float>());
  const Eigen::Vector2d ta = a.step(0.1, 0.001, q, qd).effort;
  const Eigen::Vector2d tb = b.step(0.1, 0.001, q, qd).effort;
  const Eigen::Vector2d tf =
      f.step(0.1, 0.001F, q.cast<float>(), qd.cast<float>()).effort.cast<double>();
  EXPECT_EQ(ta, tb);
  EXPECT_NE(tf, ta);
  EXPECT_LT((tf - ta).cwiseAbs().maxCoeff(),
            kKTauVcs * kU * std::max(1.0, ta.cwiseAbs().maxCoeff()));
}

/// update() of a law 10,000 times on a moving state with the allocation counters on.
std::uint64_t allocations_over_updates(runtime::ControlLaw& law) {
  mc_test::LawIo<2> io(law, 0.001);
  io.q[0] = 0.17;
  io.q[1] = 1.57;
  law.idle(io.in, io.out.telemetry);
  law.start(io.in);
  double checksum = 0.0;
  const std::uint64_t n = mc_test::allocations_in([&] {
    for (std::uint64_t k = 0; k < 10'000; ++k) {
      io.at(k);
      const double t = io.in.t_s;
      io.q[0] = 0.17 + 0.05 * std::sin(t);
      io.q[1] = 1.57 + 0.05 * std::cos(t);
      io.qd[0] = 0.05 * std::cos(t);
      io.qd[1] = -0.05 * std::sin(t);
      law.update(io.in, io.out);
      checksum += io.effort[0] + io.effort[1];
    }
  });
  EXPECT_TRUE(std::isfinite(checksum));
  return n;
}

TEST(ScalarNoAlloc, CounterSeesAnAllocation) {
  EXPECT_GE(mc_test::allocations_in([] {
              int* volatile p = new int(7);
              delete p;
            }),
            1U);
}

TEST(ScalarNoAlloc, FloatLawsDoNotAllocate) {
  control::ContourIndexControllerT<float> ci(nominal());
  control::TnNormalControllerT<float> tn(nominal());
  control::ComputedTorqueControllerT<float> ct(nominal());
  control::JointPdGravityControllerT<float> pd(nominal(), control::JointPdGravityGains{},
                                               arm2_track_reference());
  EXPECT_EQ(allocations_over_updates(ci), 0U);
  EXPECT_EQ(allocations_over_updates(tn), 0U);
  EXPECT_EQ(allocations_over_updates(ct), 0U);
  EXPECT_EQ(allocations_over_updates(pd), 0U);
}

}  // namespace

// Seed 002's laws for the 2-joint arm in contact, behind runtime::ControlLaw:
//
//   ImpedanceEsController (mode kEs: controller impedance-es; mode kFixed: impedance-fixed, the
//   same law with extremum seeking off, l = l0). Per control period, with the measured q, qd:
//     reference  q_d, qd_d, qdd_d from the CPG (2)-(6) on the Fourier fit (7)-(13) of the
//                task's raw joint trajectory (task_path.hpp);
//     observer   w_hat from (18)-(19) with Lambda = l I (disturbance_observer.hpp), the tip
//                force estimate F_hat = J^-T w_hat and s_k = |F_hat| (the contact strength of
//                (14)-(15) as the law sees it without a sensor);
//     cost       J (14) over a sliding window, force weight w_force (15);
//     impedance  qd_r = qd_d - D_d^-1 P_d (q - q_d) + D_d^-1 w_hat / w_force   (17)
//                qdd_r = qdd_d - D_d^-1 P_d (qd - qd_d)   (the derivative of the estimate term
//                is left out: w_hat' is not measured, and differencing it would feed the
//                observer's noise into the torque)
//                z = qd - qd_r                                                 (17)
//     law        tau = -K_z z - w_hat - k_g sgn(z) + M qdd_r + C qd_r + G      (21)
//                with sgn(z) optionally replaced by the boundary layer sat(z / phi) (phi > 0;
//                phi = 0 is the printed sign function);
//     ES         l = l_hat + a sin(w t), updated from J (extremum_seeking.hpp), kEs only.
//
//   TorqueImpedanceController (controller torque-impedance): the baseline, a torque-based
//   impedance controller that uses the measured contact force (in the spirit of the paper's
//   [10]): with the sensor's tip force F_s and w_s = J^T F_s,
//     e_imp = P_d^-1 w_s / c2       (the target deflection of (16) at the median weight c2)
//     tau = M qdd_d + C qd_d + G - K_b (q - q_d - e_imp) - D_b (qd - qd_d) - w_s
//   The feedback gains are those of the linearised (21): K_b = K_z D_d^-1 P_d, D_b = K_z, so the
//   two laws differ in what they compensate (the observer's lumped disturbance against the
//   measured contact force), not in their stiffness.
//
// Torques are clamped to +-effort_limit (flagged). Nothing allocates.
//
// Scalar type (issue 8): TaskReferenceT<S>, ImpedanceEsControllerT<S> and
// TorqueImpedanceControllerT<S> compute the law in S (double, or float for an MCU with a
// single-precision FPU); TaskReference, ImpedanceEsController and TorqueImpedanceController are
// the double instantiation, unchanged. The boundary stays double: ImpedanceParams (model, gains,
// task) is given in double and rounded to S once (ImpedanceConstantsT), the task path and its
// Fourier fit are computed in double at construction, the executive's ControlInput/ControlOutput,
// the force sensor's reading and the telemetry are double and converted at entry and exit, and
// the time (the law's, the CPG's and the probe's) stays double. Both instantiations are compiled
// in impedance_laws.cpp. The non-double CPG and extremum-seeking probe differ from the double
// ones in two places, both exact in real arithmetic: their phases are reduced mod 2 pi, and the
// CPG's oscillator states are integrated as deviations from their targets (cpg.hpp,
// extremum_seeking.hpp; float beside double: tests/scalar/impedance_scalar_test.cpp).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include <Eigen/Core>

#include "control/impedance/arm2_dynamics.hpp"
#include "control/impedance/cpg.hpp"
#include "control/impedance/disturbance_observer.hpp"
#include "control/impedance/extremum_seeking.hpp"
#include "control/impedance/task_path.hpp"
#include "runtime/control_law.hpp"

namespace control::impedance {

/// Capacity of the CPG (2) per joint (the rounded triangle's fit needs 48, see the scenarios).
inline constexpr std::size_t kMaxHarmonics = 64;
inline constexpr std::size_t kRawSamples = 512;
inline constexpr std::size_t kMaxCostWindow = 2048;

struct ImpedanceParams {
  Arm2Model<double> model{};  ///< the firmware's nominal model
  TaskGeometry task{};
  std::size_t harmonics = 12;
  double cpg_g = 20.0;   ///< g_j [1/s]
  double cpg_g0 = 20.0;  ///< g_0 [1/s]

  // Case 1 gains (Section 3.2: K_z = 3.2, K_g = 1.1, K_d = 1.3 I, C_d = 0.75 I) in this tree's
  // units: K_z x 100 [N m s/rad] and K_d x 40 as P_d (the printed values give the z loop a
  // bandwidth of K_z / M = 0.7 1/s and the impedance error a time constant C_d / K_d = 0.58 s on
  // seed 002's own inertias, too slow for a 0.5 Hz path); k_g [N m] and C_d as D_d as printed.
  Eigen::Vector2d kz{320.0, 320.0};  ///< K_z diagonal [N m s/rad]
  double kg = 1.1;                   ///< k_g [N m]
  double boundary_layer = 0.02;      ///< phi of sat(z / phi) [rad/s]; 0: sgn(z)
  Eigen::Vector2d pd{52.0, 52.0};    ///< P_d diagonal
  Eigen::Vector2d dd{0.75, 0.75};    ///< D_d diagonal
  /// (15): w_force in [c2 - c1, c2 + c1]; joint stiffness of (16) w_force P_d [N m/rad].
  ForceWeight<double> force_weight{1e5, 2e5, 1e4, 1.0};

  /// l at start [s/(kg m^2)] (the image's default 1.5e-3; the contact scenarios set
  /// l0 = dt / min lambda_min(M) over the task, some 1.1e-3 at 1 kHz, the smallest l whose Euler
  /// step of (18) does not overshoot on M's stiffest direction: the lag of (20), l M w_e', is the
  /// observer's largest error at the triangle's corners. Over the bus, fixed-l runs at 150 N
  /// track better down to 7e-4 (triangle 0.0040, 0.0031, 0.0025 deg at 1.5e-3, 1e-3, 7e-4); the
  /// step is unstable below dt / (2 lambda_min), 5.6e-4: l = 6e-4 diverges on every task).
  double ell0 = 0.0015;
  EsParams<double> es{1e-4, 2.0 * 3.14159265358979323846 * 5.0, 5.0, 10.0, -1000.0, 1e-3, 0.02};
  /// Extremum seeking starts this long after reset() (and once the window of (14) is full):
  /// while the CPG converges and the contact builds up, J rises for reasons l has no part in,
  /// and the loop would read that rise as a gradient.
  double es_start_s = 1.0;
  std::size_t cost_window = 100;  ///< samples of the window of (14)-(15)
  /// lambda of (14): the tracking term is in deg^2 (about 1e-5), the force term in N^2 (about
  /// 1e4): lambda = 1 - 1e-5 weighs them alike.
  double cost_lambda = 0.99999;
  double cost_alpha = 0.0;

  double effort_limit = 400.0;  ///< N m
};

/// The tip force the sensor node reported last (written by the image's bus side).
struct ForceMeasurement {
  double fx = 0.0;  ///< N, force on the tip
  double fy = 0.0;
  std::uint64_t frames = 0;  ///< frames accepted so far
};

namespace telemetry {
enum Column : std::size_t {
  kQ1d = 0,
  kQ2d,
  kQd1d,
  kQd2d,
  kW1,
  kW2,
  kFx,
  kFy,
  kCostJ,
  kEll,
  kOmegaForce,
  kZ1,
  kZ2,
  kEta,
  kXi,
  kSw1,
  kSw2,
  kEffortLimited,
  kCount
};
inline constexpr const char* kNames[kCount] = {
    "q1_d",   "q2_d",   "qd1_d",  "qd2_d",   "w1_hat",      "w2_hat",
    "fx_hat", "fy_hat", "cost_J", "ell",     "omega_force", "z1",
    "z2",     "eta",    "xi",     "tau_sw1", "tau_sw2",     "effort_limited"};
[[nodiscard]] inline std::span<const char* const> names() { return kNames; }
}  // namespace telemetry

/// The CPG of both joints built from the task (shared by all three laws). The raw joint
/// trajectory and its Fourier fit (11)-(13) are computed once in double (task_path.hpp) and the
/// coefficients rounded to S; the oscillators (2)-(6) run in S.
template <class S>
class TaskReferenceT {
 public:
  explicit TaskReferenceT(const ImpedanceParams& p);
  void reset(const Vec2<S>& q0);
  struct Sample {
    Vec2<S> q = Vec2<S>::Zero();
    Vec2<S> qd = Vec2<S>::Zero();
    Vec2<S> qdd = Vec2<S>::Zero();
  };
  [[nodiscard]] Sample sample() const;
  void step(double dt);
  [[nodiscard]] bool reachable() const { return reachable_; }
  [[nodiscard]] const Cpg<S, kMaxHarmonics>& cpg(int joint) const { return cpg_[joint]; }
  [[nodiscard]] const FourierFit<S, kMaxHarmonics>& fit(int joint) const { return fit_[joint]; }

 private:
  FourierFit<S, kMaxHarmonics> fit_[2];
  Cpg<S, kMaxHarmonics> cpg_[2];
  bool reachable_ = true;
};

/// The parameters of ImpedanceParams the laws' step uses, rounded to S once.
template <class S>
struct ImpedanceConstantsT {
  explicit ImpedanceConstantsT(const ImpedanceParams& p);
  Arm2Model<S> model;
  Vec2<S> kz;
  S kg;
  S boundary_layer;
  Vec2<S> pd;
  Vec2<S> dd;
  ForceWeight<S> force_weight;
  S ell0;
  EsParams<S> es;
  S cost_lambda;
  S cost_alpha;
  S effort_limit;
};

template <class S>
class ImpedanceEsControllerT final : public runtime::ControlLaw {
 public:
  using Scalar = S;
  enum class Mode { kEs, kFixed };
  ImpedanceEsControllerT(const ImpedanceParams& p, Mode mode);

  /// The law alone at (q, qd) with period dt; returns the torque. `applied` (may be null) is
  /// the torque that acted on the arm over the last period, for the observer; without it the
  /// observer takes the law's previous command (right when a command acts at once, as in the
  /// unit tests' loop). On the bus a command acts from the next SYNC on, through the drive's
  /// torque response: update() passes the mean of the efforts the drives reported at the two
  /// ends of the period.
  Vec2<S> step(const Vec2<S>& q, const Vec2<S>& qd, double dt, const Vec2<S>* applied = nullptr);
  void reset(const Vec2<S>& q0, const Vec2<S>& qd0);

  [[nodiscard]] const Vec2<S>& w_hat() const { return w_hat_; }
  [[nodiscard]] S ell() const { return ell_; }
  [[nodiscard]] S cost() const { return cost_J_; }
  [[nodiscard]] typename CostWindow<S, kMaxCostWindow>::Terms cost_terms() const {
    return cost_.mean();
  }
  [[nodiscard]] const TaskReferenceT<S>& reference() const { return ref_; }
  [[nodiscard]] std::uint64_t effort_limited_cycles() const { return limited_cycles_; }
  [[nodiscard]] const ImpedanceParams& params() const { return p_; }

  [[nodiscard]] std::size_t axis_count() const override { return 2; }
  [[nodiscard]] std::span<const char* const> telemetry_names() const override {
    return telemetry::names();
  }
  void idle(const runtime::ControlInput& in, std::span<double> telemetry) override;
  void start(const runtime::ControlInput& in) override;
  void update(const runtime::ControlInput& in, runtime::ControlOutput& out) override;

 private:
  ImpedanceParams p_;
  ImpedanceConstantsT<S> k_;
  Mode mode_;
  TaskReferenceT<S> ref_;
  DisturbanceObserver<S> obs_;
  CostWindow<S, kMaxCostWindow> cost_;
  ExtremumSeeking<S> es_;
  Vec2<S> q_prev_ = Vec2<S>::Zero();
  Vec2<S> qd_prev_ = Vec2<S>::Zero();
  Vec2<S> tau_prev_ = Vec2<S>::Zero();
  Eigen::Vector2d effort_prev_ = Eigen::Vector2d::Zero();
  Vec2<S> w_hat_ = Vec2<S>::Zero();
  bool have_prev_ = false;
  bool es_started_ = false;
  S ell_ = S(0.01);
  double t_ = 0.0;
  S cost_J_ = S(0);
  std::uint64_t limited_cycles_ = 0;
  std::array<double, telemetry::kCount> tel_{};
};

template <class S>
class TorqueImpedanceControllerT final : public runtime::ControlLaw {
 public:
  using Scalar = S;
  TorqueImpedanceControllerT(const ImpedanceParams& p, const ForceMeasurement* sensor);

  /// The law alone at (q, qd) with period dt and the sensor's last tip force.
  Vec2<S> step(const Vec2<S>& q, const Vec2<S>& qd, double dt);
  void reset(const Vec2<S>& q0);
  [[nodiscard]] const TaskReferenceT<S>& reference() const { return ref_; }
  [[nodiscard]] std::uint64_t effort_limited_cycles() const { return limited_cycles_; }

  [[nodiscard]] std::size_t axis_count() const override { return 2; }
  [[nodiscard]] std::span<const char* const> telemetry_names() const override {
    return telemetry::names();
  }
  void idle(const runtime::ControlInput& in, std::span<double> telemetry) override;
  void start(const runtime::ControlInput& in) override;
  void update(const runtime::ControlInput& in, runtime::ControlOutput& out) override;

 private:
  ImpedanceParams p_;
  ImpedanceConstantsT<S> k_;
  const ForceMeasurement* sensor_;
  TaskReferenceT<S> ref_;
  std::uint64_t limited_cycles_ = 0;
  std::array<double, telemetry::kCount> tel_{};
};

extern template class TaskReferenceT<double>;
extern template class TaskReferenceT<float>;
extern template struct ImpedanceConstantsT<double>;
extern template struct ImpedanceConstantsT<float>;
extern template class ImpedanceEsControllerT<double>;
extern template class ImpedanceEsControllerT<float>;
extern template class TorqueImpedanceControllerT<double>;
extern template class TorqueImpedanceControllerT<float>;

using TaskReference = TaskReferenceT<double>;
using ImpedanceEsController = ImpedanceEsControllerT<double>;
using TorqueImpedanceController = TorqueImpedanceControllerT<double>;

}  // namespace control::impedance

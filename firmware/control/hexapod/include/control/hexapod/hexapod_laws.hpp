// Seed 003 control laws for the hexapod, one runtime::ControlLaw with the law chosen at
// construction (6 axes, strut lengths in, strut forces out):
//
//   CF-FF: classic feedforward computed force (Section 5.1): u = u_C - K_P e - k_I int(e) -
//          K_D (qdot_num - qdot_a,d), qdot_num the backward difference of the measured lengths.
//   P-FF:  (15) u = u_C - K_D (s1 - s2), with the Berghuis-Nijmeijer observer (16).
//   P-SM:  (36) u = u_C - K_D (s1 - s2) + A_f u_f, u_f from (37) with Y_f from (38).
//   P-SM': P-SM with K_I multiplied by 100 and epsilon divided by 4 (Section 5.2, large initial
//          errors).
//
// Common to all: the desired-dynamics compensation (11) with friction (Section 3.2),
//   u_C = A(x_d, v_d, a_d) p_hat + A_f(x_d, v_d, a_d) p_f_bar,   p_f_bar = scale * p_f_hat
// (the paper's robustness experiment: p_f_bar = p_f_hat / 2), evaluated on the desired motion
// only: the firmware never needs the forward kinematics. e = q_a - q_a,d.
//
// s1 - s2 (below (15)). The paper prints s1 - s2 = qdot_a - Lambda_2 (q_a - qhat_a) - qdot_a,d +
// Lambda_1 (q_a - q_a,d); from s1 = edot + Lambda_1 e and s2 = d/dt(q_a - qhat_a) + Lambda_2
// (q_a - qhat_a) the measured velocity cancels and the first term is the observer's estimate
// qhat_dot_a, not qdot_a (a typo of the paper: with qdot_a the difference would not be
// computable without a velocity sensor). Implemented:
//   s1 - s2 = qhat_dot_a - qdot_a,d + Lambda_1 e - Lambda_2 (q_a - qhat_a).
// Observer (16): qhat_dot = z + L_D (q_a - qhat), L_D = l_D + Lambda_2; z' = qddot_a,d + L_P
// (q_a - qhat), L_P = l_D Lambda_2 (poles of the error dynamics at -l_D and -Lambda_2). It is
// integrated in deviation from the desired motion, dq = qhat - q_a,d and dz = z - qdot_a,d:
//   dq' = dz + L_D ehat,  dz' = L_P ehat,  qhat = q_a,d + dq,  qhat_dot = qdot_a,d + dz + L_D ehat
// (the same system: qddot_a,d cancels). The desired motion then enters exactly and only the
// correction is integrated by explicit Euler at T (T (l_D + Lambda_2) = 0.11 at 2 kHz); a plain
// Euler step of (16) itself lags the fast desired motion by O(T) (3.5 mm/s on the circle).
// (37) per friction parameter k: outside the boundary layer (|Y_f,k| > eps_k) u_f,k =
// -rho_k sgn(Y_f,k) and the integral is held (no windup); inside it u_f,k = -(rho_k / eps_k)
// Y_f,k - K_I,k I_k with I_k += T Y_f,k accumulated only in the cycles inside the layer (the
// paper's int_{t0}^t read as the integral over the in-layer time since the start of RUN).
// Every command is clamped to +-force_limit (and a non-finite one set to 0).
//
// Command latency (a gap of the paper: its dSPACE board samples, computes and outputs within one
// sample, so a command acts over the interval that starts at its own measurement). Over a CiA 402
// bus in cyclic synchronous mode the drives latch the command computed from the feedback of SYNC
// k only at SYNC k+1: it acts over [t_k + L T, t_k + (L + 1) T] with L = 1, one period after the
// measurement it was computed from. LawGains::latency_periods = L > 0 makes every law compute the
// command for the interval in which it will act (L = 0: the seed's convention, no prediction):
//   - the desired motion (u_C of (11), A_f of (36)-(38), q_a,d, qdot_a,d) is evaluated at
//     t_k + h, h = L T, the time the command takes effect;
//   - the strut state is predicted over h in deviation from the desired motion, starting from the
//     error at t_k, e = q_a - q_a,d, and the law's own velocity-error estimate edot (P-FF, P-SM,
//     P-SM': the observer's, edot = qhat_dot_a - qdot_a,d = (z - qdot_a,d) + L_D ehat of (16);
//     CF-FF: the difference quotient's, qdot_num - qdot_a,d). Two predictors
//     (LawGains::latency_prediction):
//     kObserver: the observer (16) propagated over h with its error ehat held (the measurement
//       predicted by the observer's own velocity): e_p = e + h edot, edot_p = edot + h L_P ehat
//       ((z - qdot_a,d)' = L_P ehat is the observer's error acceleration; CF-FF: edot held).
//       For L = 1 exactly one step of the observer's own Euler integration.
//     kModel (default): the L commands already sent and not yet acting ("in flight", the drives
//       latch them in turn) are known, and so is the part of each that is not feedforward, du_i =
//       u_i - u_C,i (u_C,i was computed for the same interval, so by the nominal model it alone
//       gives the desired acceleration): per in-flight command, oldest first, over one period,
//         a_i = M_a^-1 du_i,  e_p += T edot_p + T^2 / 2 a_i,  edot_p += T a_i,
//       with the nominal mass matrix M_a = J^T M_x J of p_hat (M_a^-1 = K M_x^-1 K^T, M_x the
//       platform's 6 x 6 spatial inertia at o from the 10 parameters, at the desired pose; no
//       inverse of K). The same for every law (CF-FF from its difference quotient).
//     Why two: the observer's velocity carries no phase lead above its bandwidth (at high
//     frequency qhat_dot -> L_D q_a, a position), so kObserver does not restore the phase the
//     latency takes at the lightest mode of M_a (about 1.5 kg at home, crossover some 500 rad/s
//     with P-SM's in-layer gains); the in-flight commands do (tests/hexapod/closed_loop_test.cpp).
//   then s1 - s2 = edot_p + Lambda_1 e_p - Lambda_2 ehat (P-FF, P-SM: the observer error itself
//   is not predicted), CF-FF: u_a = -K_P e_p - k_I int(e_p) - K_D edot_p.
//   The observer keeps running on the measurements at t_k (q_a,d and qdot_a,d at t_k), and the
//   telemetry's q_ref, x_ref and qd_hat stay those of the measurement time t_k, so that the
//   recorded error is the true one.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "control/hexapod/hexapod_trajectory.hpp"
#include "models/hexapod/hexapod_model.hpp"
#include "runtime/control_law.hpp"

namespace control::hexapod {

enum class Law : int { kCfFf = 0, kPFf = 1, kPSm = 2, kPSmPrime = 3 };

[[nodiscard]] constexpr const char* to_string(Law l) {
  switch (l) {
    case Law::kCfFf: return "cf-ff";
    case Law::kPFf: return "p-ff";
    case Law::kPSm: return "p-sm";
    case Law::kPSmPrime: return "p-sm-prime";
  }
  return "?";
}

using FrictionArray = std::array<double, models::hexapod::kFrictionParams>;

/// Table 2 (the P-SM rows: rho_k, epsilon_k and K_I,k for k = 1..14, Table 1's order).
/// K_I: the column is headed "K_I [10^3]". Read as thousands (K_I,k = 310 ... 110780), the
/// integral's corner K_I / (rho / eps) is 80 rad/s for P-SM, but P-SM' (K_I x 100) puts it at
/// 2000 rad/s, above the observer's poles (42, 180 rad/s) and near the 2 kHz sampling: the loop
/// is unstable (tests/hexapod/closed_loop_test.cpp shows it), which contradicts Section 5.2.
/// Read as the printed numbers (K_I,k = 0.31 ... 110.78), P-SM and P-SM' are both stable and the
/// paper's findings hold (P-SM better than P-FF; P-SM' with less overshoot from a large initial
/// error). The default is the printed numbers; the image's controller.kis_scale = 1000 gives the
/// other reading.
inline constexpr FrictionArray kTable2Rho = {6.32,   7.15,   99.39,  74.43,  129.05,
                                             72.67,  104.74, 140.78, 210.72, 148.49,
                                             228.80, 151.94, 178.42, 221.57};
inline constexpr FrictionArray kTable2Eps = {0.06, 0.06, 0.16, 0.16, 0.16, 0.16, 0.16,
                                             0.16, 0.16, 0.16, 0.16, 0.16, 0.16, 0.16};
inline constexpr FrictionArray kTable2Ki = {0.31,  0.35,   49.69, 37.21,  64.52, 36.33, 52.37,
                                            70.39, 105.36, 74.24, 114.40, 75.97, 89.21, 110.78};

/// How the strut state is predicted over the command latency (see the top of the file).
enum class LatencyPrediction : int { kObserver = 0, kModel = 1 };

struct LawGains {
  // CF-FF (Table 2)
  double kp = 38000.0;    ///< [N/m]
  double ki = 85000.0;    ///< [N/(m s)]
  double kd_cf = 1000.0;  ///< [N s/m]
  // P-FF and P-SM (Table 2)
  double kd = 1400.0;     ///< K_D [N s/m]
  double lambda1 = 42.0;  ///< [1/s]
  double lambda2 = 42.0;  ///< [1/s]
  double l_d = 180.0;     ///< [1/s]
  // P-SM
  FrictionArray rho = kTable2Rho;
  FrictionArray eps = kTable2Eps;
  FrictionArray ki_sm = kTable2Ki;
  double prime_ki_factor = 100.0;  ///< P-SM': K_I x this
  double prime_eps_divisor = 4.0;  ///< P-SM': epsilon / this
  double force_limit = 300.0;      ///< [N]
  /// Periods between the measurement a command is computed from and the start of the interval in
  /// which it acts (over the bus: 1); 0 = no compensation (the seed's convention). Clamped to
  /// [0, kMaxLatencyPeriods]. See the top of the file.
  int latency_periods = 0;
  LatencyPrediction latency_prediction = LatencyPrediction::kModel;
};

inline constexpr int kMaxLatencyPeriods = 8;

/// The nominal model of the feedforward: geometry, p_hat (10) and p_f_bar (14, already scaled).
struct NominalModel {
  models::hexapod::Kinematics kin = models::hexapod::make_kinematics(models::hexapod::Geometry{});
  models::hexapod::RigidParams p_hat = models::hexapod::RigidParams::Zero();
  models::hexapod::FrictionParams pf_bar = models::hexapod::FrictionParams::Zero();
};

/// Telemetry columns (at most runtime::kMaxTelemetry = 24).
enum Telemetry : std::size_t {
  kQRef = 0,        ///< q1_ref..q6_ref [m]
  kQdHat = 6,       ///< qd1_hat..qd6_hat [m/s]
  kUr = 12,         ///< ur1..ur6: A_f u_f [N]
  kXRef = 18,       ///< x_ref_m, y_ref_m, z_ref_m
  kUf1 = 21,        ///< u_f,1
  kUf10 = 22,       ///< u_f,10
  kLayerMask = 23,  ///< bit k-1: |Y_f,k| <= eps_k
  kTelemetryCount = 24
};

/// Scalar type S (issue 8): the model, the observer, (36)-(38) and every state in S; gains, the
/// nominal model's parameters, time, ControlInput/ControlOutput and telemetry stay double (cast
/// at the boundary). HexapodController is the double instantiation.
template <class S>
class HexapodControllerT final : public runtime::ControlLaw {
 public:
  using V3 = models::hexapod::Vec3T<S>;
  using V6 = models::hexapod::Vec6T<S>;
  using M3 = models::hexapod::Mat3T<S>;
  using M6 = models::hexapod::Mat6T<S>;
  using FP = models::hexapod::FrictionParamsT<S>;

  HexapodControllerT(Law law, const LawGains& gains, const NominalModel& model,
                     const HexapodTrajectory& trajectory);

  [[nodiscard]] std::size_t axis_count() const override { return 6; }
  [[nodiscard]] std::span<const char* const> telemetry_names() const override;
  void idle(const runtime::ControlInput& in, std::span<double> telemetry) override;
  void start(const runtime::ControlInput& in) override;
  void update(const runtime::ControlInput& in, runtime::ControlOutput& out) override;

  [[nodiscard]] Law law() const { return law_; }
  [[nodiscard]] const LawGains& gains() const { return gains_; }
  /// Effective per-parameter values of (37) for this law (P-SM' scaled).
  [[nodiscard]] const FrictionArray& eps() const { return eps_; }
  [[nodiscard]] const FrictionArray& ki_sm() const { return ki_; }
  /// State after the last update (for tests and plots).
  [[nodiscard]] const V6& qhat() const { return qhat_; }
  [[nodiscard]] const V6& qhat_dot() const { return qhat_dot_; }
  /// s1 - s2 as used by the law (predicted over the latency when latency_periods > 0).
  [[nodiscard]] const V6& sigma() const { return sigma_; }
  [[nodiscard]] const FP& y_f() const { return yf_; }
  [[nodiscard]] const FP& u_f() const { return uf_; }
  [[nodiscard]] const FP& integral() const { return integral_; }
  [[nodiscard]] std::uint32_t layer_mask() const { return layer_mask_; }
  [[nodiscard]] const V6& u_c() const { return uc_; }
  /// The model evaluation of the desired motion the law used (at t + latency_periods T).
  [[nodiscard]] const models::hexapod::EvaluationT<S>& desired() const { return ev_; }
  /// Desired strut lengths and velocities at the measurement time t of the last update (equal to
  /// desired().q / .qd when latency_periods = 0): the reference of the recorded error.
  [[nodiscard]] const V6& reference_q() const { return ref_q_; }
  [[nodiscard]] const V6& reference_qd() const { return ref_qd_; }
  /// The compensated latency (LawGains::latency_periods, clamped).
  [[nodiscard]] int latency_periods() const { return latency_; }
  [[nodiscard]] std::uint64_t invalid_model_cycles() const { return invalid_; }

  /// (37)-(38) alone: u_f from Y_f, updating the in-layer integrals by dt (exposed for tests).
  void robust_correction(const FP& yf, S dt);

 private:
  void evaluate_desired(double t);
  /// q_a,d and qdot_a,d at the measurement time t (IK and K only), when latency_ > 0.
  void evaluate_reference(double t);
  /// The error and its rate predicted over the latency (kModel: the in-flight commands).
  void predict(const V6& e, const V6& edot, S dt, V6& ep, V6& edot_p) const;
  void fill_telemetry(std::span<double> tel) const;

  Law law_;
  LawGains gains_;
  models::hexapod::KinematicsT<S> kin_;  ///< the nominal model in S
  models::hexapod::RigidParamsT<S> p_hat_;
  FP pf_bar_;
  HexapodTrajectoryT<S> traj_;
  FrictionArray eps_{};
  FrictionArray ki_{};

  int latency_ = 0;
  /// Commands in flight (their non-feedforward parts du = u - u_C), ring of latency_ entries;
  /// inflight_head_ is the oldest (the one acting next).
  std::array<V6, kMaxLatencyPeriods> inflight_{};
  int inflight_head_ = 0;
  /// Inverse of the platform's spatial inertia at o in P from p_hat (zero when p_hat has no
  /// positive-definite inertia: then the model predictor adds nothing).
  M6 mp_inv_ = M6::Zero();
  models::hexapod::MotionT<S> desired_{};
  models::hexapod::EvaluationT<S> ev_{};
  models::hexapod::MotionT<S> ref_motion_{};  ///< desired motion at the measurement time
  V6 ref_q_ = V6::Zero();
  V6 ref_qd_ = V6::Zero();
  V6 uc_ = V6::Zero();
  V6 ur_ = V6::Zero();
  // observer (16)
  V6 qhat_ = V6::Zero();
  V6 dq_ = V6::Zero();  ///< qhat - q_a,d
  V6 dz_ = V6::Zero();  ///< z - qdot_a,d
  V6 qhat_dot_ = V6::Zero();
  V6 sigma_ = V6::Zero();  ///< s1 - s2
  // CF-FF
  V6 q_prev_ = V6::Zero();
  V6 e_int_ = V6::Zero();
  // P-SM
  FP yf_ = FP::Zero();
  FP uf_ = FP::Zero();
  FP integral_ = FP::Zero();
  std::uint32_t layer_mask_ = 0;
  std::uint64_t invalid_ = 0;
  bool started_ = false;
};

using HexapodController = HexapodControllerT<double>;
extern template class HexapodControllerT<double>;
extern template class HexapodControllerT<float>;

}  // namespace control::hexapod

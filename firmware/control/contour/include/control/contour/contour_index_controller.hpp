// Contour-following control of the vertical 2-link arm in the virtual contouring space (VCS),
// seed 000 (Chen & Peng) Sections 3-4, and its T-N baseline.
//
// Per cycle, from the measured joint state (q, qd) at time t since start():
//  1. P_d, its derivatives and gamma from the contour (trajectory::ContourReference, eq. (4));
//     P_a = h(q), P_a' = J qd (eq. (2), (3)).
//  2. eps = T (T_beta kappa)^-1 (P_d - P_a) and its rate (eq. (6)-(8)).
//  3. The regulated normal variable: the contour index eps_Ind = eps_n - delta_n (eq. (14),
//     ContourIndexController) or eps_n itself (TnNormalController, the T-N approach the paper
//     says over-cuts); |eps_t| >= R is handled by the clamp of vcs_error.hpp.
//  4. Tangential PD, eq. (17) (with the -gamma'' eps_n term of (13), zero at a constant feed rate):
//       tau_eps_t = -K_Vt eps_t' - K_Pt eps_t - 2 g' eps_n' - g'^2 eps_t - g'' eps_n
//  5. Backstepping integral sliding mode on eps_Ind (eq. (19)-(28)), saturated form (33):
//       w' = eps_Ind,  phi1 = -k1 w,  z1 = eps_Ind - phi1,
//       phi2 = -w - k2 z1 + phi1'   (printed "+ phi1" in (24); (26) needs phi1' = -k1 eps_Ind),
//       z2 = eps_Ind' - phi2,
//       phi2' = -w' - k2 z1' + phi1'' = -(1 + k1 k2) eps_Ind - (k1 + k2) eps_Ind'
//               (z1' = eps_Ind' + k1 eps_Ind; (27.c) prints "- phi2" for "- phi2'"),
//       tau_eps_n = -eta1 - eta2 - z1 - k3 z2 + phi2' - xi_hat sat(z2, rho)
//     With it (15) becomes z2' = -z1 - k3 z2 - xi_hat sat(z2, rho) + eta3 + Lambda_n.
//     rho is the boundary layer rho_eff = max(rho, layer_periods xi_hat T) (VcsLawParams).
//  6. Adaptation (31)-(32), explicit Euler after the effort is computed (the effort of cycle k
//     uses xi_hat_k):  xi_hat_{k+1} = xi_hat_k + T Psi |z2|  if |z2| > rho_eff,  unchanged
//     otherwise (z2 sat(z2, rho) = |z2| outside the layer); then w_{k+1} = w_k + T eps_Ind.
//  7. Inverse dynamics compensation (11), tau = Gamma^-1 (Sigma^ - tau_eps), with
//       Gamma^ = T (T_beta kappa)^-1 J M^-1,
//       Sigma^ = T (T_beta kappa)^-1 (P_d'' - J' qd) + Gamma^ (C^ qd + G^)
//     (the print's "C_dot" in Sigma is C: it comes from M^-1 (tau - C qd - G) in (10)).
//     No M^-1 is formed: since T^-1 = T, Gamma^-1 = M^ J^-1 (T_beta kappa) T exactly, so
//     Gamma^-1 Sigma^ = M^ J^-1 (P_d'' - J' qd) + C^ qd + G^ and
//       tau = M^(q) J^-1 [P_d'' - J' qd - (T_beta kappa) T tau_eps] + C^(q, qd) qd + G^(q),
//     i.e. the joint acceleration that gives the work-space error acceleration (T_beta kappa) T
//     tau_eps, through the nominal model (models::Arm2Model: m^1, m^2). J^-1 is the closed-form
//     2x2 inverse with |det J| bounded below (a flag when it is).
//  8. Guards (not in the paper): each effort is clamped to +-effort_limit_nm; a non-finite effort
//     is replaced by 0 and the states are not integrated in that cycle (effort_limited flag).
//
// Telemetry: control::contour_telemetry (desired and actual end-effector position, eps_n, eps_t,
// eps_Ind, xi_hat, z2, z1, w, tau_eps, q_ref of (39), the clamp flags and the count of cycles
// with |eps_t| clamped in (14)).
//
// Scalar type (issue 8): VcsContourControllerT<S>, ContourIndexControllerT<S> and
// TnNormalControllerT<S> compute the law in S (double, or float for an MCU with a
// single-precision FPU); ContourIndexController, TnNormalController, VcsContourController and
// VcsLawStep are the double instantiation, unchanged. The boundary stays double: the model and
// VcsLawParams are given in double and rounded to S once, the executive's ControlInput and
// ControlOutput (and the telemetry) are double and converted at entry and exit, and the time t
// stays double (see trajectory::ContourReferenceT::sample). Both instantiations are compiled in
// contour_index_controller.cpp.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include <Eigen/Core>

#include "control/contour/contour_law_params.hpp"
#include "control/contour/contour_telemetry.hpp"
#include "control/contour/vcs_error.hpp"
#include "models/arm2_model.hpp"
#include "runtime/control_law.hpp"
#include "trajectory/contour/arm2_kinematics.hpp"
#include "trajectory/contour/contour_reference.hpp"

namespace control {

enum class NormalVariable {
  kContourIndex,  ///< eps_Ind of eq. (14): the proposed law
  kNormalError,   ///< eps_n: the T-N baseline
};

/// Everything one step of the VCS law computed.
template <class S>
struct VcsLawStepT {
  trajectory::ContourSampleT<S> ref{};
  trajectory::Vec2T<S> p_a = trajectory::Vec2T<S>::Zero();   ///< [m]
  trajectory::Vec2T<S> pd_a = trajectory::Vec2T<S>::Zero();  ///< [m/s]
  vcs::TransformedErrorT<S> err{};
  vcs::NormalIndexT<S> ni{};
  S eta1 = S(0);       ///< [1/s^2]
  S eta2 = S(0);       ///< [1/s^2]
  S w = S(0);          ///< integral state used in this step [s]
  S z1 = S(0);         ///< [-]
  S z2 = S(0);         ///< [1/s]
  S phi2 = S(0);       ///< [1/s]
  S phi2_dot = S(0);   ///< [1/s^2]
  S xi_hat = S(0);     ///< switching gain used in this step [1/s^2]
  S rho = S(0);        ///< boundary layer used in this step, rho_eff [1/s]
  S tau_eps_n = S(0);  ///< [1/s^2]
  S tau_eps_t = S(0);  ///< [1/s^2]
  trajectory::Vec2T<S> effort = trajectory::Vec2T<S>::Zero();  ///< [N*m]
  trajectory::Vec2T<S> q_ref = trajectory::Vec2T<S>::Zero();   ///< (39) of P_d [rad]
  bool effort_limited = false;
  bool jacobian_clamped = false;
};
using VcsLawStep = VcsLawStepT<double>;

template <class S>
class VcsContourControllerT : public runtime::ControlLaw {
 public:
  using Scalar = S;
  using Vec2 = trajectory::Vec2T<S>;
  using Mat2 = trajectory::Mat2T<S>;

  /// Zero w, xi_hat = xi_hat0, zero counters; the elbow for q_ref from q0 when params.elbow = 0.
  void reset(const Vec2& q0);
  /// The law alone: one step at time t [s] with period dt [s] for the integrals (dt <= 0: no
  /// integration). Returns the step (efforts in .effort).
  const VcsLawStepT<S>& step(double t, S dt, const Vec2& q, const Vec2& qd);

  [[nodiscard]] S xi_hat() const { return xi_hat_; }
  [[nodiscard]] S w() const { return w_; }
  [[nodiscard]] std::uint64_t ci_saturated_cycles() const { return ci_saturated_cycles_; }
  [[nodiscard]] std::uint64_t effort_limited_cycles() const { return effort_limited_cycles_; }
  [[nodiscard]] std::uint64_t jacobian_clamped_cycles() const { return jacobian_clamped_cycles_; }
  [[nodiscard]] NormalVariable normal_variable() const { return variable_; }
  [[nodiscard]] const VcsLawParams& params() const { return params_; }
  [[nodiscard]] const trajectory::ContourReferenceT<S>& contour() const { return contour_; }
  [[nodiscard]] const VcsLawStepT<S>& last_step() const { return step_; }

  // runtime::ControlLaw
  [[nodiscard]] std::size_t axis_count() const override { return 2; }
  [[nodiscard]] std::span<const char* const> telemetry_names() const override {
    return contour_telemetry::names();
  }
  void idle(const runtime::ControlInput& in, std::span<double> telemetry) override;
  void start(const runtime::ControlInput& in) override;
  void update(const runtime::ControlInput& in, runtime::ControlOutput& out) override;

 protected:
  VcsContourControllerT(const models::Arm2Model& model, const VcsLawParams& params,
                        NormalVariable variable);

 private:
  /// The parameters the step uses, rounded to S once.
  struct Constants {
    S vcs_radius;
    S eps_t_limit_ratio;
    S k1;
    S k2;
    S k3;
    S kvt;
    S kpt;
    S xi_hat0;
    S psi;
    S rho;
    S layer_periods;
    S xi_max;
    S effort_limit_nm;
    S min_jacobian_det_m2;
  };

  void passive_step(double t, const Vec2& q, const Vec2& qd);
  void fill_telemetry();

  models::Arm2ModelT<S> model_;
  models::Arm2DataT<S> data_;
  VcsLawParams params_;
  Constants k_;
  NormalVariable variable_;
  trajectory::ContourReferenceT<S> contour_;
  trajectory::Arm2LengthsT<S> lengths_;
  VcsLawStepT<S> step_{};
  std::array<double, contour_telemetry::kCount> telemetry_{};
  S w_ = S(0);
  S xi_hat_ = S(0);
  int elbow_ = 1;
  std::uint64_t ci_saturated_cycles_ = 0;
  std::uint64_t effort_limited_cycles_ = 0;
  std::uint64_t jacobian_clamped_cycles_ = 0;
  bool started_ = false;
};

/// The proposed law: regulates the contour index (14).
template <class S>
class ContourIndexControllerT final : public VcsContourControllerT<S> {
 public:
  explicit ContourIndexControllerT(const models::Arm2Model& model, const VcsLawParams& params = {})
      : VcsContourControllerT<S>(model, params, NormalVariable::kContourIndex) {}
};

/// The T-N baseline: the same law regulating eps_n instead of the contour index.
template <class S>
class TnNormalControllerT final : public VcsContourControllerT<S> {
 public:
  explicit TnNormalControllerT(const models::Arm2Model& model, const VcsLawParams& params = {})
      : VcsContourControllerT<S>(model, params, NormalVariable::kNormalError) {}
};

extern template class VcsContourControllerT<double>;
extern template class VcsContourControllerT<float>;
extern template class ContourIndexControllerT<double>;
extern template class ContourIndexControllerT<float>;
extern template class TnNormalControllerT<double>;
extern template class TnNormalControllerT<float>;

using VcsContourController = VcsContourControllerT<double>;
using ContourIndexController = ContourIndexControllerT<double>;
using TnNormalController = TnNormalControllerT<double>;

}  // namespace control

// Baseline of seed 000's contour experiments: joint-space computed torque on inverse-kinematics
// references, with the same nominal model as the contour laws.
//
//   q_d = (39) of P_d(t), qd_d = J^-1 P_d', qdd_d = J^-1 (P_d'' - J' qd_d)   (J at q_d)
//   e = q_d - q,  e_I' = e  (explicit Euler after the effort, like the contour laws' w)
//   tau = M^(q) (qdd_d + Kv (qd_d - qd) + Kp e + Ki e_I) + C^(q, qd) qd + G^(q)
//
// With the nominal model exact, each joint error obeys e''' + Kv e'' + Kp e' + Ki e = 0; the
// default gains and how they match the contour laws' bandwidth are in ComputedTorqueParams. The
// elbow of (39) is the sign of the measured q2 at start() unless params.elbow sets it.
//
// Telemetry: control::contour_telemetry, the same columns as the contour laws (eps_n, eps_t and
// the contour index of the actual position are computed for the record only; xi_hat, z1, z2,
// w, tau_eps are 0).
//
// Scalar type (issue 8): ComputedTorqueControllerT<S> computes the law in S (double or float);
// ComputedTorqueController and ComputedTorqueStep are the double instantiation. Model and
// parameters in double (rounded to S once), ControlInput/ControlOutput and telemetry in double,
// converted at entry and exit. Both instantiations are compiled in computed_torque_controller.cpp.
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

template <class S>
struct ComputedTorqueStepT {
  trajectory::ContourSampleT<S> ref{};
  trajectory::Arm2JointReferenceT<S> joint_ref{};
  trajectory::Vec2T<S> p_a = trajectory::Vec2T<S>::Zero();
  vcs::TransformedErrorT<S> err{};  ///< for the record
  vcs::NormalIndexT<S> ni{};        ///< for the record
  trajectory::Vec2T<S> effort = trajectory::Vec2T<S>::Zero();
  bool effort_limited = false;
};
using ComputedTorqueStep = ComputedTorqueStepT<double>;

template <class S>
class ComputedTorqueControllerT final : public runtime::ControlLaw {
 public:
  using Scalar = S;
  using Vec2 = trajectory::Vec2T<S>;
  using Mat2 = trajectory::Mat2T<S>;

  explicit ComputedTorqueControllerT(const models::Arm2Model& model,
                                     const ComputedTorqueParams& params = {});

  /// Zero the error integral; the elbow from q0 when params.elbow = 0.
  void reset(const Vec2& q0);
  /// The law alone (see VcsContourControllerT::step).
  const ComputedTorqueStepT<S>& step(double t, S dt, const Vec2& q, const Vec2& qd);

  [[nodiscard]] const Vec2& error_integral() const { return e_int_; }
  [[nodiscard]] int elbow() const { return elbow_; }
  [[nodiscard]] std::uint64_t effort_limited_cycles() const { return effort_limited_cycles_; }
  [[nodiscard]] std::uint64_t jacobian_clamped_cycles() const { return jacobian_clamped_cycles_; }
  [[nodiscard]] const ComputedTorqueParams& params() const { return params_; }
  [[nodiscard]] const trajectory::ContourReferenceT<S>& contour() const { return contour_; }
  [[nodiscard]] const ComputedTorqueStepT<S>& last_step() const { return step_; }

  // runtime::ControlLaw
  [[nodiscard]] std::size_t axis_count() const override { return 2; }
  [[nodiscard]] std::span<const char* const> telemetry_names() const override {
    return contour_telemetry::names();
  }
  void idle(const runtime::ControlInput& in, std::span<double> telemetry) override;
  void start(const runtime::ControlInput& in) override;
  void update(const runtime::ControlInput& in, runtime::ControlOutput& out) override;

 private:
  /// The parameters the step uses, rounded to S once.
  struct Constants {
    S kp;
    S kv;
    S ki;
    S effort_limit_nm;
    S min_jacobian_det_m2;
    S vcs_radius;
    S eps_t_limit_ratio;
  };

  void passive_step(double t, const Vec2& q);
  void fill_telemetry();

  models::Arm2ModelT<S> model_;
  models::Arm2DataT<S> data_;
  ComputedTorqueParams params_;
  Constants k_;
  trajectory::ContourReferenceT<S> contour_;
  trajectory::Arm2LengthsT<S> lengths_;
  ComputedTorqueStepT<S> step_{};
  std::array<double, contour_telemetry::kCount> telemetry_{};
  Vec2 e_int_ = Vec2::Zero();
  int elbow_ = 1;
  std::uint64_t ci_saturated_cycles_ = 0;
  std::uint64_t effort_limited_cycles_ = 0;
  std::uint64_t jacobian_clamped_cycles_ = 0;
  bool started_ = false;
};

extern template class ComputedTorqueControllerT<double>;
extern template class ComputedTorqueControllerT<float>;

using ComputedTorqueController = ComputedTorqueControllerT<double>;

}  // namespace control

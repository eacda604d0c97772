// Joint-space PD control with gravity compensation for the vertical 2-link arm, tracking a
// smooth joint reference (trajectory::BlendedSinusoid):
//
//   tau = Kp (q_ref - q) + Kd (qd_ref - qd) + G^(q)
//
// Kp = diag(kp1, kp2) [N*m/rad], Kd = diag(kd1, kd2) [N*m*s/rad], q and qd the measured joint
// positions and velocities, G^ the gravity vector of the firmware's own model
// (models::Arm2Model, seed 000 Appendix) from the nominal masses, evaluated at the measured q
// (the classical PD-plus-gravity law; with gravity_comp = false the law is plain PD). The
// reference starts from the measured pose of the first RUN cycle (start()).
//
// Telemetry per cycle (record columns): q1_ref, q2_ref, qd1_ref, qd2_ref. Outside RUN (idle())
// the reference shown is the measured pose with zero velocity before the start, and the last
// reference after the run.
//
// Scalar type (issue 8): JointPdGravityControllerT<S> computes the law in S (double, or float
// for an MCU with a single-precision FPU); JointPdGravityController is the double
// instantiation. The boundary stays double: gains and model are given in double (rounded to S
// once), the executive's ControlInput/ControlOutput are double and converted at entry and exit,
// and the reference generator (trajectory::BlendedSinusoid) runs in double, its sample rounded
// to S. Both instantiations are compiled in joint_pd_gravity_controller.cpp.
#pragma once

#include <array>
#include <span>

#include <Eigen/Core>

#include "models/arm2_model.hpp"
#include "runtime/control_law.hpp"
#include "trajectory/blended_sinusoid.hpp"

namespace control {

struct JointPdGravityGains {
  std::array<double, 2> kp{150.0, 15.0};  ///< N*m/rad
  std::array<double, 2> kd{10.0, 0.5};    ///< N*m*s/rad
  bool gravity_comp = true;
};

template <class S>
class JointPdGravityControllerT final : public runtime::ControlLaw {
 public:
  using Scalar = S;
  using Vec2 = models::Vec2T<S>;

  JointPdGravityControllerT(const models::Arm2Model& model, const JointPdGravityGains& gains,
                            const trajectory::BlendedSinusoid& reference);

  /// The law alone: tau for a measured state and a reference.
  [[nodiscard]] Vec2 effort(const Vec2& q, const Vec2& qd, const Vec2& q_ref, const Vec2& qd_ref);

  // runtime::ControlLaw
  [[nodiscard]] std::size_t axis_count() const override { return 2; }
  [[nodiscard]] std::span<const char* const> telemetry_names() const override;
  void idle(const runtime::ControlInput& in, std::span<double> telemetry) override;
  void start(const runtime::ControlInput& in) override;
  void update(const runtime::ControlInput& in, runtime::ControlOutput& out) override;

  [[nodiscard]] const trajectory::BlendedSinusoid& reference() const { return reference_; }
  [[nodiscard]] const JointPdGravityGains& gains() const { return gains_; }

 private:
  models::Arm2ModelT<S> model_;
  models::Arm2DataT<S> data_;
  JointPdGravityGains gains_;
  std::array<S, 2> kp_{};  ///< gains_ in S
  std::array<S, 2> kd_{};
  trajectory::BlendedSinusoid reference_;
  std::array<double, 4> last_telemetry_{};
  bool started_ = false;
};

extern template class JointPdGravityControllerT<double>;
extern template class JointPdGravityControllerT<float>;

using JointPdGravityController = JointPdGravityControllerT<double>;

}  // namespace control

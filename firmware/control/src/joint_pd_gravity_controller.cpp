#include "control/joint_pd_gravity_controller.hpp"

// The float instantiation must compute in float: no silent promotion to double.
#pragma GCC diagnostic error "-Wdouble-promotion"

namespace control {

namespace {
constexpr const char* kTelemetry[] = {"q1_ref", "q2_ref", "qd1_ref", "qd2_ref"};
}  // namespace

template <class S>
JointPdGravityControllerT<S>::JointPdGravityControllerT(
    const models::Arm2Model& model, const JointPdGravityGains& gains,
    const trajectory::BlendedSinusoid& reference)
    : model_(models::cast_model<S>(model)), gains_(gains), reference_(reference) {
  for (std::size_t i = 0; i < 2; ++i) {
    kp_[i] = static_cast<S>(gains.kp[i]);
    kd_[i] = static_cast<S>(gains.kd[i]);
  }
}

template <class S>
std::span<const char* const> JointPdGravityControllerT<S>::telemetry_names() const {
  return kTelemetry;
}

template <class S>
typename JointPdGravityControllerT<S>::Vec2 JointPdGravityControllerT<S>::effort(
    const Vec2& q, const Vec2& qd, const Vec2& q_ref, const Vec2& qd_ref) {
  Vec2 tau;
  for (int i = 0; i < 2; ++i) {
    const auto k = static_cast<std::size_t>(i);
    tau[i] = kp_[k] * (q_ref[i] - q[i]) + kd_[k] * (qd_ref[i] - qd[i]);
  }
  if (gains_.gravity_comp) tau += models::compute_gravity(model_, data_, q);
  return tau;
}

template <class S>
void JointPdGravityControllerT<S>::idle(const runtime::ControlInput& in,
                                        std::span<double> telemetry) {
  if (!started_) {
    last_telemetry_ = {in.q.size() > 0 ? in.q[0] : 0.0, in.q.size() > 1 ? in.q[1] : 0.0, 0.0, 0.0};
  }
  for (std::size_t i = 0; i < telemetry.size() && i < last_telemetry_.size(); ++i) {
    telemetry[i] = last_telemetry_[i];
  }
}

template <class S>
void JointPdGravityControllerT<S>::start(const runtime::ControlInput& in) {
  reference_.start(in.q);
  started_ = true;
}

template <class S>
void JointPdGravityControllerT<S>::update(const runtime::ControlInput& in,
                                          runtime::ControlOutput& out) {
  const trajectory::JointReference r = reference_.sample(in.t_s);
  // Entry: the measured state and the reference rounded to S.
  const Vec2 q(static_cast<S>(in.q[0]), static_cast<S>(in.q[1]));
  const Vec2 qd(static_cast<S>(in.qd[0]), static_cast<S>(in.qd[1]));
  const Vec2 q_ref(static_cast<S>(r.q[0]), static_cast<S>(r.q[1]));
  const Vec2 qd_ref(static_cast<S>(r.qd[0]), static_cast<S>(r.qd[1]));
  const Vec2 tau = effort(q, qd, q_ref, qd_ref);
  // Exit: the efforts back in double.
  out.effort[0] = static_cast<double>(tau[0]);
  out.effort[1] = static_cast<double>(tau[1]);
  last_telemetry_ = {r.q[0], r.q[1], r.qd[0], r.qd[1]};
  for (std::size_t i = 0; i < out.telemetry.size() && i < last_telemetry_.size(); ++i) {
    out.telemetry[i] = last_telemetry_[i];
  }
}

template class JointPdGravityControllerT<double>;
template class JointPdGravityControllerT<float>;

}  // namespace control

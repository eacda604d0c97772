// Seed 003 laws CF-FF, P-FF, P-SM and P-SM': see the header for the equations.
#include "control/hexapod/hexapod_laws.hpp"

#include <Eigen/Cholesky>
#include <cmath>

// The float instantiation must compute in float: no silent promotion to double.
#pragma GCC diagnostic error "-Wdouble-promotion"

namespace control::hexapod {

namespace {

constexpr const char* kNames[kTelemetryCount] = {
    "q1_ref",  "q2_ref",  "q3_ref",  "q4_ref",  "q5_ref",  "q6_ref", "qd1_hat", "qd2_hat",
    "qd3_hat", "qd4_hat", "qd5_hat", "qd6_hat", "ur1",     "ur2",    "ur3",     "ur4",
    "ur5",     "ur6",     "x_ref_m", "y_ref_m", "z_ref_m", "uf1",    "uf10",    "layer_mask"};

}  // namespace

template <class S>
HexapodControllerT<S>::HexapodControllerT(Law law, const LawGains& gains, const NominalModel& model,
                                          const HexapodTrajectory& trajectory)
    : law_(law),
      gains_(gains),
      kin_(model.kin.template cast<S>()),
      p_hat_(model.p_hat.template cast<S>()),
      pf_bar_(model.pf_bar.template cast<S>()),
      traj_(trajectory.spec()) {
  latency_ = gains.latency_periods < 0                    ? 0
             : gains.latency_periods > kMaxLatencyPeriods ? kMaxLatencyPeriods
                                                          : gains.latency_periods;
  // The platform's spatial inertia at o in P from the 10 parameters (10): force m a_o - [h]x
  // alpha, moment [h]x a_o + I_o alpha (the acceleration part of the wrench regressor).
  const models::hexapod::RigidParamsT<S>& p = p_hat_;
  const V3 hp(p(1), p(2), p(3));
  const S z(0);
  M3 sh;
  sh << z, -hp.z(), hp.y(), hp.z(), z, -hp.x(), -hp.y(), hp.x(), z;
  M3 io;
  io << p(4), p(5), p(6), p(5), p(7), p(8), p(6), p(8), p(9);
  M6 mp;
  mp.template topLeftCorner<3, 3>() = p(0) * M3::Identity();
  mp.template topRightCorner<3, 3>() = -sh;
  mp.template bottomLeftCorner<3, 3>() = sh;
  mp.template bottomRightCorner<3, 3>() = io;
  const Eigen::LLT<M6> llt(mp);
  if (p(0) > z && llt.info() == Eigen::Success) {
    // column by column: vector right-hand sides keep Eigen's solves unrolled and heap-free
    // (see models/hexapod evaluate())
    for (int c = 0; c < 6; ++c) {
      mp_inv_.col(c) = llt.solve(V6::Unit(c));
    }
    if (!mp_inv_.allFinite()) mp_inv_.setZero();
  }
  const bool prime = law == Law::kPSmPrime;
  for (std::size_t k = 0; k < eps_.size(); ++k) {
    eps_[k] = prime ? gains.eps[k] / gains.prime_eps_divisor : gains.eps[k];
    ki_[k] = prime ? gains.ki_sm[k] * gains.prime_ki_factor : gains.ki_sm[k];
  }
}

template <class S>
std::span<const char* const> HexapodControllerT<S>::telemetry_names() const {
  return kNames;
}

template <class S>
void HexapodControllerT<S>::evaluate_desired(double t) {
  traj_.at(t, desired_);
  models::hexapod::evaluate<S>(kin_, desired_, ev_);
  if (!ev_.valid) ++invalid_;
}

template <class S>
void HexapodControllerT<S>::evaluate_reference(double t) {
  // Only what the observer and the recorded error need at the measurement time: q_a,d (inverse
  // kinematics) and qdot_a,d = K v_d.
  traj_.at(t, ref_motion_);
  std::array<V3, models::hexapod::kStruts> u;
  std::array<V3, models::hexapod::kStruts> r;
  models::hexapod::inverse_kinematics<S>(kin_, ref_motion_.x, ref_q_, u, r);
  M6 k;
  models::hexapod::strut_velocity_map<S>(u, r, k);
  ref_qd_ = k * ref_motion_.v;
}

template <class S>
void HexapodControllerT<S>::predict(const V6& e, const V6& edot, S dt, V6& ep, V6& edot_p) const {
  // kModel (see the header): the in-flight commands' non-feedforward parts through the nominal
  // M_a^-1 = K M_x^-1 K^T at the desired pose of the action time, one period each, oldest first.
  ep = e;
  edot_p = edot;
  const M3& rot = desired_.x.r;
  for (int n = 0; n < latency_; ++n) {
    const V6& du = inflight_[static_cast<std::size_t>((inflight_head_ + n) % latency_)];
    V6 w = ev_.k.transpose() * du;  // wrench at o in B
    V6 wp;
    wp.template head<3>() = rot.transpose() * w.template head<3>();
    wp.template tail<3>() = rot.transpose() * w.template tail<3>();
    const V6 ap = mp_inv_ * wp;  // twist acceleration in P
    V6 a;
    a.template head<3>() = rot * ap.template head<3>();
    a.template tail<3>() = rot * ap.template tail<3>();
    const V6 acc = ev_.k * a;  // strut accelerations
    ep += dt * edot_p + (S(0.5) * dt * dt) * acc;
    edot_p += dt * acc;
  }
}

template <class S>
void HexapodControllerT<S>::fill_telemetry(std::span<double> tel) const {
  if (tel.size() < kTelemetryCount) return;
  for (int j = 0; j < 6; ++j) {
    const auto i = static_cast<std::size_t>(j);
    tel[kQRef + i] = static_cast<double>(ref_q_(j));
    tel[kQdHat + i] = static_cast<double>(qhat_dot_(j));
    tel[kUr + i] = static_cast<double>(ur_(j));
  }
  const models::hexapod::MotionT<S>& ref = latency_ > 0 ? ref_motion_ : desired_;
  tel[kXRef] = static_cast<double>(ref.x.o.x());
  tel[kXRef + 1] = static_cast<double>(ref.x.o.y());
  tel[kXRef + 2] = static_cast<double>(ref.x.o.z());
  tel[kUf1] = static_cast<double>(uf_(0));
  tel[kUf10] = static_cast<double>(uf_(9));
  tel[kLayerMask] = static_cast<double>(layer_mask_);
}

template <class S>
void HexapodControllerT<S>::idle(const runtime::ControlInput& in, std::span<double> telemetry) {
  if (!started_) {
    evaluate_desired(0.0);
    ref_q_ = ev_.q;
    ref_qd_ = ev_.qd;
    ref_motion_ = desired_;
    for (int j = 0; j < 6 && static_cast<std::size_t>(j) < in.q.size(); ++j) {
      qhat_(j) = static_cast<S>(in.q[static_cast<std::size_t>(j)]);
    }
  }
  fill_telemetry(telemetry);
}

template <class S>
void HexapodControllerT<S>::start(const runtime::ControlInput& in) {
  evaluate_desired(0.0);
  ref_q_ = ev_.q;
  ref_qd_ = ev_.qd;
  ref_motion_ = desired_;
  for (int j = 0; j < 6; ++j) {
    const auto i = static_cast<std::size_t>(j);
    const S q = i < in.q.size() ? static_cast<S>(in.q[i]) : ev_.q(j);
    qhat_(j) = q;
    q_prev_(j) = q;
  }
  // (16) in deviation from the desired motion: qhat - q_d starts on the measurement, z_0 on the
  // desired velocity (z - qdot_d = 0).
  dq_ = qhat_ - ev_.q;
  dz_.setZero();
  qhat_dot_ = ev_.qd;
  e_int_.setZero();
  integral_.setZero();
  uf_.setZero();
  yf_.setZero();
  ur_.setZero();
  for (V6& d : inflight_) d.setZero();
  inflight_head_ = 0;
  layer_mask_ = 0;
  started_ = true;
}

template <class S>
void HexapodControllerT<S>::robust_correction(const FP& yf, S dt) {
  // (37): per friction parameter, saturation outside the boundary layer, linear + integral
  // inside it; the integral runs only inside the layer.
  layer_mask_ = 0;
  for (int k = 0; k < models::hexapod::kFrictionParams; ++k) {
    const auto i = static_cast<std::size_t>(k);
    const S y = yf(k);
    const S rho = static_cast<S>(gains_.rho[i]);
    const S eps = static_cast<S>(eps_[i]);
    if (std::abs(y) > eps) {
      uf_(k) = y > S(0) ? -rho : rho;
    } else {
      integral_(k) += dt * y;
      uf_(k) = -(rho / eps) * y - static_cast<S>(ki_[i]) * integral_(k);
      layer_mask_ |= (1u << static_cast<unsigned>(k));
    }
  }
}

template <class S>
void HexapodControllerT<S>::update(const runtime::ControlInput& in, runtime::ControlOutput& out) {
  if (!started_) start(in);
  const double dt_s = in.period_s > 0.0 ? in.period_s : 5e-4;
  // The desired motion where the command acts: t + L T (see the header; L = 0: at t); time in
  // double, the law in S.
  const double h_s = static_cast<double>(latency_) * dt_s;
  const S dt = static_cast<S>(dt_s);
  const S h = static_cast<S>(h_s);
  evaluate_desired(in.t_s + h_s);
  if (latency_ > 0) {
    evaluate_reference(in.t_s);
  } else {
    ref_q_ = ev_.q;
    ref_qd_ = ev_.qd;
  }

  V6 q;
  for (int j = 0; j < 6; ++j) {
    const auto i = static_cast<std::size_t>(j);
    q(j) = i < in.q.size() ? static_cast<S>(in.q[i]) : ref_q_(j);
  }
  const V6 e = q - ref_q_;  // the error at the measurement time
  // (11) with friction (Section 3.2): desired-dynamics compensation, nominal parameters.
  uc_ = ev_.a * p_hat_ + ev_.af * pf_bar_;
  V6 ua;
  ur_.setZero();
  if (law_ == Law::kCfFf) {
    const S kp = static_cast<S>(gains_.kp);
    const S ki = static_cast<S>(gains_.ki);
    const S kd_cf = static_cast<S>(gains_.kd_cf);
    // CF-FF: PID on the actuator errors, velocity by numerical differentiation.
    qhat_dot_ = (q - q_prev_) / dt;
    q_prev_ = q;
    if (latency_ == 0) {
      e_int_ += dt * e;
      ua = -kp * e - ki * e_int_ - kd_cf * (qhat_dot_ - ev_.qd);
    } else {
      // the error predicted over the latency from the difference quotient (see the header)
      const V6 edot = qhat_dot_ - ref_qd_;
      V6 ep, edot_p;
      if (gains_.latency_prediction == LatencyPrediction::kModel) {
        predict(e, edot, dt, ep, edot_p);
      } else {
        ep = e + h * edot;
        edot_p = edot;
      }
      e_int_ += dt * ep;
      ua = -kp * ep - ki * e_int_ - kd_cf * edot_p;
    }
    qhat_ = q;
  } else {
    // (16) observer output of this cycle, then s1 - s2 (typo of the paper corrected, see header)
    qhat_ = ref_q_ + dq_;
    const V6 ehat = q - qhat_;
    // L_D = l_D I + Lambda_2, L_P = l_D Lambda_2 (formed in double from the gains, then S)
    const S ld = static_cast<S>(gains_.l_d + gains_.lambda2);
    const S lp = static_cast<S>(gains_.l_d * gains_.lambda2);
    const S lambda1 = static_cast<S>(gains_.lambda1);
    const S lambda2 = static_cast<S>(gains_.lambda2);
    qhat_dot_ = ref_qd_ + dz_ + ld * ehat;  // z = qdot_d + (z - qdot_d)
    if (latency_ == 0) {
      sigma_ = qhat_dot_ - ev_.qd + lambda1 * e - lambda2 * ehat;
    } else {
      // the state predicted over h = L T (see the header), then s1 - s2 at the action time
      const V6 edot_hat = dz_ + ld * ehat;
      V6 ep, edot_p;
      if (gains_.latency_prediction == LatencyPrediction::kModel) {
        predict(e, edot_hat, dt, ep, edot_p);
      } else {
        // (16) propagated over h in deviation coordinates with ehat held
        ep = e + h * edot_hat;
        edot_p = edot_hat + (h * lp) * ehat;
      }
      sigma_ = edot_p + lambda1 * ep - lambda2 * ehat;
    }
    // (15): u_a = -K_D (s1 - s2)
    ua = -static_cast<S>(gains_.kd) * sigma_;
    if (law_ == Law::kPSm || law_ == Law::kPSmPrime) {
      // (38) Y_f = A_f^T (s1 - s2); (37) u_f; (36) u_R = A_f u_f
      yf_ = ev_.af.transpose() * sigma_;
      robust_correction(yf_, dt);
      ur_ = ev_.af * uf_;
    }
    // (16) integrated to the next cycle in deviation coordinates: d/dt (qhat - q_d) = (z -
    // qdot_d) + L_D ehat, d/dt (z - qdot_d) = L_P ehat (qddot_a,d cancels, so the desired
    // motion enters exactly and only the correction is integrated by explicit Euler).
    dq_ += dt * (dz_ + ld * ehat);
    dz_ += dt * (lp * ehat);
  }

  const V6 u = uc_ + ua + ur_;  // (2) / (35)
  V6 u_sent;
  const S limit = static_cast<S>(gains_.force_limit);
  for (int j = 0; j < 6; ++j) {
    const auto i = static_cast<std::size_t>(j);
    S f = u(j);
    if (!std::isfinite(f)) f = S(0);
    if (f > limit) f = limit;
    if (f < -limit) f = -limit;
    if (i < out.effort.size()) out.effort[i] = static_cast<double>(f);
    u_sent(j) = f;
  }
  if (latency_ > 0) {
    // this command is in flight for the next latency_ cycles: replaces the oldest entry
    inflight_[static_cast<std::size_t>(inflight_head_)] = u_sent - uc_;
    inflight_head_ = (inflight_head_ + 1) % latency_;
  }
  fill_telemetry(out.telemetry);
}

template class HexapodControllerT<double>;
template class HexapodControllerT<float>;

}  // namespace control::hexapod

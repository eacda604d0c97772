// Seed 003 laws CF-FF, P-FF, P-SM and P-SM': see the header for the equations.
#include "control/hexapod/hexapod_laws.hpp"

#include <Eigen/Cholesky>
#include <cmath>

namespace control::hexapod {

namespace {

using models::hexapod::FrictionParams;
using models::hexapod::Vec6;

constexpr const char* kNames[kTelemetryCount] = {
    "q1_ref",  "q2_ref",  "q3_ref",  "q4_ref",  "q5_ref",  "q6_ref", "qd1_hat", "qd2_hat",
    "qd3_hat", "qd4_hat", "qd5_hat", "qd6_hat", "ur1",     "ur2",    "ur3",     "ur4",
    "ur5",     "ur6",     "x_ref_m", "y_ref_m", "z_ref_m", "uf1",    "uf10",    "layer_mask"};

}  // namespace

HexapodController::HexapodController(Law law, const LawGains& gains, const NominalModel& model,
                                     const HexapodTrajectory& trajectory)
    : law_(law), gains_(gains), model_(model), traj_(trajectory) {
  latency_ = gains.latency_periods < 0                    ? 0
             : gains.latency_periods > kMaxLatencyPeriods ? kMaxLatencyPeriods
                                                          : gains.latency_periods;
  // The platform's spatial inertia at o in P from the 10 parameters (10): force m a_o - [h]x
  // alpha, moment [h]x a_o + I_o alpha (the acceleration part of the wrench regressor).
  const models::hexapod::RigidParams& p = model.p_hat;
  const models::hexapod::Vec3 hp(p(1), p(2), p(3));
  models::hexapod::Mat3 sh;
  sh << 0.0, -hp.z(), hp.y(), hp.z(), 0.0, -hp.x(), -hp.y(), hp.x(), 0.0;
  models::hexapod::Mat3 io;
  io << p(4), p(5), p(6), p(5), p(7), p(8), p(6), p(8), p(9);
  models::hexapod::Mat6 mp;
  mp.topLeftCorner<3, 3>() = p(0) * models::hexapod::Mat3::Identity();
  mp.topRightCorner<3, 3>() = -sh;
  mp.bottomLeftCorner<3, 3>() = sh;
  mp.bottomRightCorner<3, 3>() = io;
  const Eigen::LLT<models::hexapod::Mat6> llt(mp);
  if (p(0) > 0.0 && llt.info() == Eigen::Success) {
    // column by column: vector right-hand sides keep Eigen's solves unrolled and heap-free
    // (see models/hexapod evaluate())
    for (int c = 0; c < 6; ++c) {
      mp_inv_.col(c) = llt.solve(models::hexapod::Vec6::Unit(c));
    }
    if (!mp_inv_.allFinite()) mp_inv_.setZero();
  }
  const bool prime = law == Law::kPSmPrime;
  for (std::size_t k = 0; k < eps_.size(); ++k) {
    eps_[k] = prime ? gains.eps[k] / gains.prime_eps_divisor : gains.eps[k];
    ki_[k] = prime ? gains.ki_sm[k] * gains.prime_ki_factor : gains.ki_sm[k];
  }
}

std::span<const char* const> HexapodController::telemetry_names() const { return kNames; }

void HexapodController::evaluate_desired(double t) {
  traj_.at(t, desired_);
  models::hexapod::evaluate(model_.kin, desired_, ev_);
  if (!ev_.valid) ++invalid_;
}

void HexapodController::evaluate_reference(double t) {
  // Only what the observer and the recorded error need at the measurement time: q_a,d (inverse
  // kinematics) and qdot_a,d = K v_d.
  traj_.at(t, ref_motion_);
  std::array<models::hexapod::Vec3, models::hexapod::kStruts> u;
  std::array<models::hexapod::Vec3, models::hexapod::kStruts> r;
  models::hexapod::inverse_kinematics(model_.kin, ref_motion_.x, ref_q_, u, r);
  models::hexapod::Mat6 k;
  models::hexapod::strut_velocity_map(u, r, k);
  ref_qd_ = k * ref_motion_.v;
}

void HexapodController::predict(const Vec6& e, const Vec6& edot, double dt, Vec6& ep,
                                Vec6& edot_p) const {
  // kModel (see the header): the in-flight commands' non-feedforward parts through the nominal
  // M_a^-1 = K M_x^-1 K^T at the desired pose of the action time, one period each, oldest first.
  ep = e;
  edot_p = edot;
  const models::hexapod::Mat3& rot = desired_.x.r;
  for (int n = 0; n < latency_; ++n) {
    const Vec6& du = inflight_[static_cast<std::size_t>((inflight_head_ + n) % latency_)];
    Vec6 w = ev_.k.transpose() * du;  // wrench at o in B
    Vec6 wp;
    wp.head<3>() = rot.transpose() * w.head<3>();
    wp.tail<3>() = rot.transpose() * w.tail<3>();
    const Vec6 ap = mp_inv_ * wp;  // twist acceleration in P
    Vec6 a;
    a.head<3>() = rot * ap.head<3>();
    a.tail<3>() = rot * ap.tail<3>();
    const Vec6 acc = ev_.k * a;  // strut accelerations
    ep += dt * edot_p + (0.5 * dt * dt) * acc;
    edot_p += dt * acc;
  }
}

void HexapodController::fill_telemetry(std::span<double> tel) const {
  if (tel.size() < kTelemetryCount) return;
  for (int j = 0; j < 6; ++j) {
    const auto i = static_cast<std::size_t>(j);
    tel[kQRef + i] = ref_q_(j);
    tel[kQdHat + i] = qhat_dot_(j);
    tel[kUr + i] = ur_(j);
  }
  const models::hexapod::Motion& ref = latency_ > 0 ? ref_motion_ : desired_;
  tel[kXRef] = ref.x.o.x();
  tel[kXRef + 1] = ref.x.o.y();
  tel[kXRef + 2] = ref.x.o.z();
  tel[kUf1] = uf_(0);
  tel[kUf10] = uf_(9);
  tel[kLayerMask] = static_cast<double>(layer_mask_);
}

void HexapodController::idle(const runtime::ControlInput& in, std::span<double> telemetry) {
  if (!started_) {
    evaluate_desired(0.0);
    ref_q_ = ev_.q;
    ref_qd_ = ev_.qd;
    ref_motion_ = desired_;
    for (int j = 0; j < 6 && static_cast<std::size_t>(j) < in.q.size(); ++j) {
      qhat_(j) = in.q[static_cast<std::size_t>(j)];
    }
  }
  fill_telemetry(telemetry);
}

void HexapodController::start(const runtime::ControlInput& in) {
  evaluate_desired(0.0);
  ref_q_ = ev_.q;
  ref_qd_ = ev_.qd;
  ref_motion_ = desired_;
  for (int j = 0; j < 6; ++j) {
    const auto i = static_cast<std::size_t>(j);
    const double q = i < in.q.size() ? in.q[i] : ev_.q(j);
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
  for (Vec6& d : inflight_) d.setZero();
  inflight_head_ = 0;
  layer_mask_ = 0;
  started_ = true;
}

void HexapodController::robust_correction(const FrictionParams& yf, double dt) {
  // (37): per friction parameter, saturation outside the boundary layer, linear + integral
  // inside it; the integral runs only inside the layer.
  layer_mask_ = 0;
  for (int k = 0; k < models::hexapod::kFrictionParams; ++k) {
    const auto i = static_cast<std::size_t>(k);
    const double y = yf(k);
    const double rho = gains_.rho[i];
    const double eps = eps_[i];
    if (std::abs(y) > eps) {
      uf_(k) = y > 0.0 ? -rho : rho;
    } else {
      integral_(k) += dt * y;
      uf_(k) = -(rho / eps) * y - ki_[i] * integral_(k);
      layer_mask_ |= (1u << static_cast<unsigned>(k));
    }
  }
}

void HexapodController::update(const runtime::ControlInput& in, runtime::ControlOutput& out) {
  if (!started_) start(in);
  const double dt = in.period_s > 0.0 ? in.period_s : 5e-4;
  // The desired motion where the command acts: t + L T (see the header; L = 0: at t).
  const double h = static_cast<double>(latency_) * dt;
  evaluate_desired(in.t_s + h);
  if (latency_ > 0) {
    evaluate_reference(in.t_s);
  } else {
    ref_q_ = ev_.q;
    ref_qd_ = ev_.qd;
  }

  Vec6 q;
  for (int j = 0; j < 6; ++j) {
    const auto i = static_cast<std::size_t>(j);
    q(j) = i < in.q.size() ? in.q[i] : ref_q_(j);
  }
  const Vec6 e = q - ref_q_;  // the error at the measurement time
  // (11) with friction (Section 3.2): desired-dynamics compensation, nominal parameters.
  uc_ = ev_.a * model_.p_hat + ev_.af * model_.pf_bar;
  Vec6 ua;
  ur_.setZero();
  if (law_ == Law::kCfFf) {
    // CF-FF: PID on the actuator errors, velocity by numerical differentiation.
    qhat_dot_ = (q - q_prev_) / dt;
    q_prev_ = q;
    if (latency_ == 0) {
      e_int_ += dt * e;
      ua = -gains_.kp * e - gains_.ki * e_int_ - gains_.kd_cf * (qhat_dot_ - ev_.qd);
    } else {
      // the error predicted over the latency from the difference quotient (see the header)
      const Vec6 edot = qhat_dot_ - ref_qd_;
      Vec6 ep, edot_p;
      if (gains_.latency_prediction == LatencyPrediction::kModel) {
        predict(e, edot, dt, ep, edot_p);
      } else {
        ep = e + h * edot;
        edot_p = edot;
      }
      e_int_ += dt * ep;
      ua = -gains_.kp * ep - gains_.ki * e_int_ - gains_.kd_cf * edot_p;
    }
    qhat_ = q;
  } else {
    // (16) observer output of this cycle, then s1 - s2 (typo of the paper corrected, see header)
    qhat_ = ref_q_ + dq_;
    const Vec6 ehat = q - qhat_;
    const double ld = gains_.l_d + gains_.lambda2;  // L_D = l_D I + Lambda_2
    const double lp = gains_.l_d * gains_.lambda2;  // L_P = l_D Lambda_2
    qhat_dot_ = ref_qd_ + dz_ + ld * ehat;          // z = qdot_d + (z - qdot_d)
    if (latency_ == 0) {
      sigma_ = qhat_dot_ - ev_.qd + gains_.lambda1 * e - gains_.lambda2 * ehat;
    } else {
      // the state predicted over h = L T (see the header), then s1 - s2 at the action time
      const Vec6 edot_hat = dz_ + ld * ehat;
      Vec6 ep, edot_p;
      if (gains_.latency_prediction == LatencyPrediction::kModel) {
        predict(e, edot_hat, dt, ep, edot_p);
      } else {
        // (16) propagated over h in deviation coordinates with ehat held
        ep = e + h * edot_hat;
        edot_p = edot_hat + (h * lp) * ehat;
      }
      sigma_ = edot_p + gains_.lambda1 * ep - gains_.lambda2 * ehat;
    }
    // (15): u_a = -K_D (s1 - s2)
    ua = -gains_.kd * sigma_;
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

  const Vec6 u = uc_ + ua + ur_;  // (2) / (35)
  Vec6 u_sent;
  for (int j = 0; j < 6; ++j) {
    const auto i = static_cast<std::size_t>(j);
    double f = u(j);
    if (!std::isfinite(f)) f = 0.0;
    if (f > gains_.force_limit) f = gains_.force_limit;
    if (f < -gains_.force_limit) f = -gains_.force_limit;
    if (i < out.effort.size()) out.effort[i] = f;
    u_sent(j) = f;
  }
  if (latency_ > 0) {
    // this command is in flight for the next latency_ cycles: replaces the oldest entry
    inflight_[static_cast<std::size_t>(inflight_head_)] = u_sent - uc_;
    inflight_head_ = (inflight_head_ + 1) % latency_;
  }
  fill_telemetry(out.telemetry);
}

}  // namespace control::hexapod

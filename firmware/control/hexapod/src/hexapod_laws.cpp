// Seed 003 laws CF-FF, P-FF, P-SM and P-SM': see the header for the equations.
#include "control/hexapod/hexapod_laws.hpp"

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

void HexapodController::fill_telemetry(std::span<double> tel) const {
  if (tel.size() < kTelemetryCount) return;
  for (int j = 0; j < 6; ++j) {
    const auto i = static_cast<std::size_t>(j);
    tel[kQRef + i] = ev_.q(j);
    tel[kQdHat + i] = qhat_dot_(j);
    tel[kUr + i] = ur_(j);
  }
  tel[kXRef] = desired_.x.o.x();
  tel[kXRef + 1] = desired_.x.o.y();
  tel[kXRef + 2] = desired_.x.o.z();
  tel[kUf1] = uf_(0);
  tel[kUf10] = uf_(9);
  tel[kLayerMask] = static_cast<double>(layer_mask_);
}

void HexapodController::idle(const runtime::ControlInput& in, std::span<double> telemetry) {
  if (!started_) {
    evaluate_desired(0.0);
    for (int j = 0; j < 6 && static_cast<std::size_t>(j) < in.q.size(); ++j) {
      qhat_(j) = in.q[static_cast<std::size_t>(j)];
    }
  }
  fill_telemetry(telemetry);
}

void HexapodController::start(const runtime::ControlInput& in) {
  evaluate_desired(0.0);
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
  evaluate_desired(in.t_s);

  Vec6 q;
  for (int j = 0; j < 6; ++j) {
    const auto i = static_cast<std::size_t>(j);
    q(j) = i < in.q.size() ? in.q[i] : ev_.q(j);
  }
  const Vec6 e = q - ev_.q;
  // (11) with friction (Section 3.2): desired-dynamics compensation, nominal parameters.
  uc_ = ev_.a * model_.p_hat + ev_.af * model_.pf_bar;
  Vec6 ua;
  ur_.setZero();
  if (law_ == Law::kCfFf) {
    // CF-FF: PID on the actuator errors, velocity by numerical differentiation.
    qhat_dot_ = (q - q_prev_) / dt;
    q_prev_ = q;
    e_int_ += dt * e;
    ua = -gains_.kp * e - gains_.ki * e_int_ - gains_.kd_cf * (qhat_dot_ - ev_.qd);
    qhat_ = q;
  } else {
    // (16) observer output of this cycle, then s1 - s2 (typo of the paper corrected, see header)
    qhat_ = ev_.q + dq_;
    const Vec6 ehat = q - qhat_;
    const double ld = gains_.l_d + gains_.lambda2;  // L_D = l_D I + Lambda_2
    const double lp = gains_.l_d * gains_.lambda2;  // L_P = l_D Lambda_2
    qhat_dot_ = ev_.qd + dz_ + ld * ehat;           // z = qdot_d + (z - qdot_d)
    sigma_ = qhat_dot_ - ev_.qd + gains_.lambda1 * e - gains_.lambda2 * ehat;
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
  for (int j = 0; j < 6; ++j) {
    const auto i = static_cast<std::size_t>(j);
    double f = u(j);
    if (!std::isfinite(f)) f = 0.0;
    if (f > gains_.force_limit) f = gains_.force_limit;
    if (f < -gains_.force_limit) f = -gains_.force_limit;
    if (i < out.effort.size()) out.effort[i] = f;
  }
  fill_telemetry(out.telemetry);
}

}  // namespace control::hexapod

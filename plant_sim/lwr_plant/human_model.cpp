// Simulated human hand and virtual sphere (see human_model.hpp).
#include "human_model.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace lwr_plant {

namespace {

constexpr double kPi = std::numbers::pi;

/// Rotation vector of a unit quaternion (angle in [0, pi]).
Eigen::Vector3d rotation_vector(Eigen::Quaterniond q) {
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const Eigen::Vector3d v = q.vec();
  const double s = v.norm();
  if (s < 1e-12) return 2.0 * v;
  const double angle = 2.0 * std::atan2(s, q.w());
  return (angle / s) * v;
}

/// 0 -> 1 over [t0, t0 + 0.5 s], smooth.
double ramp(double t, double t0) { return minimum_jerk(t, t0, 0.5); }

}  // namespace

double minimum_jerk(double t, double t0, double duration) {
  if (!(duration > 0.0)) return t >= t0 ? 1.0 : 0.0;
  const double u = std::clamp((t - t0) / duration, 0.0, 1.0);
  return u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
}

HumanHand::HumanHand(const HumanParams& params, const TaskGeometry& geometry, std::uint64_t seed)
    : p_(params), g_(geometry), rng_(seed ^ 0x68756D616E68616EULL) {
  u1_ = g_.v1.normalized();
  u2_ = (g_.v2 - g_.v2.dot(u1_) * u1_).normalized();
  k_ = u1_.cross(u2_);
  n_ = g_.v.cross(g_.lambda).normalized();
  g_.q_start.normalize();
  g_.q_d0.normalize();
  // The seeded parts of the person: the wobble's phases and rotation axis.
  std::uniform_real_distribution<double> phase(0.0, 2.0 * kPi);
  for (double& ph : phi_) ph = phase(rng_);
  Eigen::Vector3d axis(normal_(rng_), normal_(rng_), normal_(rng_));
  u_r_ = axis.norm() > 1e-9 ? axis.normalized() : Eigen::Vector3d::UnitX();
}

void HumanHand::target(double t, const Eigen::Vector3d& p, const Eigen::Quaterniond& r) {
  Eigen::Vector3d off_dir = k_;
  double t_wobble = p_.start_s;
  if (p_.task == TaskKind::kCutting) {
    const double s = g_.s_max * minimum_jerk(t, p_.start_s, p_.move_s);
    const double a = 2.0 * kPi * s;
    p_t_ = g_.p_c + (g_.r - p_.depth_m) * (u1_ * std::cos(a) + u2_ * std::sin(a));
    r_t_ = Eigen::Quaterniond(Eigen::AngleAxisd(a, k_)) * g_.q_start;
  } else if (t < p_.phase2_s) {
    const double m = minimum_jerk(t, p_.start_s, p_.move_s);
    p_t_ = g_.p0 + m * p_.fold_s1 * g_.v + m * p_.fold_s2 * g_.lambda;
    r_t_ = Eigen::Quaterniond(Eigen::AngleAxisd(m * p_.fold_s3, n_)) * g_.q_d0;
    off_dir = n_;
  } else {
    if (!phase2_started_) {
      phase2_started_ = true;
      p_0b_ = p;
      r_0b_ = r;
    }
    const double b = p_.fold_rad * minimum_jerk(t, p_.phase2_s, p_.move2_s);
    const Eigen::AngleAxisd rot(b, g_.lambda.normalized());
    p_t_ = g_.p_lambda + rot * (p_0b_ - g_.p_lambda);
    r_t_ = Eigen::Quaterniond(rot) * r_0b_;
    off_dir = g_.lambda.normalized();
  }
  const double w = 2.0 * kPi * p_.wobble_hz * t;
  const double e = ramp(t, t_wobble);
  const double lateral =
      p_.wobble_m * e * (std::sin(w + phi_[0]) + 0.5 * std::sin(1.7 * w + phi_[1]));
  const double turn =
      p_.wobble_rad * e * (std::sin(w + phi_[2]) + 0.5 * std::sin(1.3 * w + phi_[3]));
  p_t_ += lateral * off_dir;
  r_t_ = Eigen::Quaterniond(Eigen::AngleAxisd(turn, u_r_)) * r_t_;
  pushing_ = p_.push_start_s >= 0.0 && t >= p_.push_start_s && t < p_.push_start_s + p_.push_s;
  if (pushing_) {
    p_t_ += 1.0 * off_dir;
    r_t_ = Eigen::Quaterniond(Eigen::AngleAxisd(0.5 * kPi, u_r_)) * r_t_;
  }
  r_t_.normalize();
}

void HumanHand::update(double t, double dt, const Eigen::Vector3d& p, const Eigen::Quaterniond& r,
                       const Eigen::Vector3d& v, const Eigen::Vector3d& omega) {
  target(t, p, r);
  // First-order low-pass of white noise with stationary std 1: n+ = a n + sqrt(1 - a^2) xi.
  const double a = std::exp(-2.0 * kPi * p_.noise_hz * dt);
  const double b = std::sqrt(std::max(0.0, 1.0 - a * a));
  for (int i = 0; i < 6; ++i) noise_(i) = a * noise_(i) + b * normal_(rng_);
  Eigen::Vector3d f =
      p_.stiffness * (p_t_ - p) - p_.damping * v + p_.noise_force * noise_.head<3>();
  Eigen::Vector3d m = p_.rot_stiffness * rotation_vector(r_t_ * r.conjugate()) -
                      p_.rot_damping * omega + p_.noise_torque * noise_.tail<3>();
  saturated_ = false;
  const double fn = f.norm();
  if (fn > p_.max_force) {
    f *= p_.max_force / fn;
    saturated_ = true;
  }
  const double mn = m.norm();
  if (mn > p_.max_torque) {
    m *= p_.max_torque / mn;
    saturated_ = true;
  }
  force_ = f;
  torque_ = m;
}

Eigen::Vector3d sphere_force(const SphereParams& s, const Eigen::Vector3d& p, double* energy) {
  *energy = 0.0;
  if (!s.enabled) return Eigen::Vector3d::Zero();
  const Eigen::Vector3d d = p - s.centre;
  const double dist = d.norm();
  if (dist >= s.radius || dist < 1e-9) return Eigen::Vector3d::Zero();
  const double depth = s.radius - dist;
  *energy = 0.5 * s.stiffness * depth * depth;
  return (s.stiffness * depth / dist) * d;
}

}  // namespace lwr_plant

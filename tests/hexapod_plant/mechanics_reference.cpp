// Test-only reference: a verbatim copy of the plant mechanics (mechanics.cpp) as of the
// unoptimised implementation (see mechanics_reference.hpp).
#include "mechanics_reference.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Cholesky>
#include <Eigen/LU>

namespace hexapod_plant_reference {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kBiasStep = 1e-6;  ///< time step of the central difference of J_b v [s]

/// Rotation exp([w] t) for the angular displacement w t.
Mat3 rotation_of(const Vec3& wt) {
  const double angle = wt.norm();
  if (angle < 1e-300) return Mat3::Identity();
  return Eigen::AngleAxisd(angle, wt / angle).toRotationMatrix();
}

Mat3 axisymmetric(double it, double ia, const Vec3& u) {
  return it * (Mat3::Identity() - u * u.transpose()) + ia * (u * u.transpose());
}

}  // namespace

Mat3 rotation_zyx(double yaw, double pitch, double roll) {
  return (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch, Vec3::UnitY()) *
          Eigen::AngleAxisd(roll, Vec3::UnitX()))
      .toRotationMatrix();
}

Vec3 zyx_from_rotation(const Mat3& R) {
  // R = Rz(y) Ry(p) Rx(r): R(2,0) = -sin p, R(1,0)/R(0,0) = tan y, R(2,1)/R(2,2) = tan r.
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  const double roll = std::atan2(R(2, 1), R(2, 2));
  return {yaw, pitch, roll};
}

Hexapod::Hexapod(const Params& p) : p_(p) {
  const Geometry& g = p_.geometry;
  for (int j = 0; j < kStruts; ++j) {
    const double bj = g.b_angle_deg[static_cast<std::size_t>(j)] * kDeg;
    const double pj = g.p_angle_deg[static_cast<std::size_t>(j)] * kDeg;
    b_[static_cast<std::size_t>(j)] = Vec3(g.r_b * std::cos(bj), g.r_b * std::sin(bj), 0.0);
    pp_[static_cast<std::size_t>(j)] = Vec3(g.r_p * std::cos(pj), g.r_p * std::sin(pj), 0.0);
  }
}

PoseKinematics Hexapod::kinematics(const Mat3& R, const Vec3& r) const {
  PoseKinematics k;
  k.R = R;
  k.r = r;
  const MassModel& m = p_.mass;
  k.com_p = R * m.com_p;
  k.inertia_p = R * m.inertia_p.asDiagonal() * R.transpose();
  const Vec3 ez = Vec3::UnitZ();
  for (std::size_t j = 0; j < static_cast<std::size_t>(kStruts); ++j) {
    const auto ji = static_cast<Eigen::Index>(j);
    k.b[j] = b_[j];
    k.s[j] = R * pp_[j];
    const Vec3 d = r + k.s[j] - b_[j];
    k.length[ji] = d.norm();
    k.u[j] = d / k.length[ji];
    const double bj = p_.geometry.b_angle_deg[j] * kDeg;
    k.a[j] = Vec3(-std::sin(bj), std::cos(bj), 0.0);
    k.e_r[j] = Vec3(std::cos(bj), std::sin(bj), 0.0);
    // u = cos(beta) (cos(alpha) e_z + sin(alpha) e_r) - sin(beta) a  (GEOMETRY.md)
    k.alpha[ji] = std::atan2(k.u[j].dot(k.e_r[j]), k.u[j].dot(ez));
    k.beta[ji] = -std::asin(std::clamp(k.u[j].dot(k.a[j]), -1.0, 1.0));
    k.c[j] = std::cos(k.alpha[ji]) * k.e_r[j] - std::sin(k.alpha[ji]) * ez;
  }
  return k;
}

BodyVelocities Hexapod::velocities(const PoseKinematics& k, const Vec6& v) const {
  BodyVelocities out;
  const Vec3 rd = v.head<3>();
  const Vec3 w = v.tail<3>();
  out.v[0] = rd + w.cross(k.com_p);
  out.w[0] = w;
  const Vec3 ez = Vec3::UnitZ();
  const MassModel& m = p_.mass;
  for (std::size_t j = 0; j < static_cast<std::size_t>(kStruts); ++j) {
    const auto ji = static_cast<Eigen::Index>(j);
    const Vec3 pd = rd + w.cross(k.s[j]);  // platform joint velocity
    const double L = k.length[ji];
    const double Ld = k.u[j].dot(pd);
    const Vec3 ud = (pd - Ld * k.u[j]) / L;
    const double wr = k.u[j].dot(k.e_r[j]);
    const double wz = k.u[j].dot(ez);
    const double cb2 = wr * wr + wz * wz;  // cos(beta)^2
    const double alpha_d = (wz * ud.dot(k.e_r[j]) - wr * ud.dot(ez)) / cb2;
    const double beta_d = -ud.dot(k.a[j]) / std::sqrt(cb2);
    const Vec3 ws = alpha_d * k.a[j] + beta_d * k.c[j];
    out.length_rate[ji] = Ld;
    out.alpha_rate[ji] = alpha_d;
    out.beta_rate[ji] = beta_d;
    out.v[1 + 2 * j] = m.stator_com * ud;
    out.w[1 + 2 * j] = ws;
    out.v[2 + 2 * j] = pd - m.slider_com * ud;
    out.w[2 + 2 * j] = ws;
  }
  return out;
}

Dynamics Hexapod::dynamics(const Mat3& R, const Vec3& r, const Vec6& v) const {
  Dynamics d;
  const PoseKinematics k = kinematics(R, r);
  d.vel = velocities(k, v);
  // Body Jacobians from unit twists (everything is linear in the twist).
  std::array<Eigen::Matrix<double, 6, 6>, kBodies> J;
  for (int i = 0; i < 6; ++i) {
    const BodyVelocities e = velocities(k, Vec6::Unit(i));
    for (std::size_t b = 0; b < static_cast<std::size_t>(kBodies); ++b) {
      J[b].block<3, 1>(0, i) = e.v[b];
      J[b].block<3, 1>(3, i) = e.w[b];
    }
    d.Jq.col(i) = e.length_rate;
    d.Ja.col(i) = e.alpha_rate;
    d.Jb.col(i) = e.beta_rate;
  }
  // Bias accelerations (dJ_b/dt) v along the constant-twist motion.
  const Vec3 w = v.tail<3>();
  const double hs = kBiasStep;
  const PoseKinematics kp = kinematics(rotation_of(w * hs) * R, r + hs * v.head<3>());
  const PoseKinematics km = kinematics(rotation_of(-w * hs) * R, r - hs * v.head<3>());
  const BodyVelocities vp = velocities(kp, v);
  const BodyVelocities vm = velocities(km, v);
  const MassModel& m = p_.mass;
  const Vec3 g(0.0, 0.0, -p_.gravity);
  for (std::size_t b = 0; b < static_cast<std::size_t>(kBodies); ++b) {
    double mass = 0.0;
    Mat3 I;
    if (b == 0) {
      mass = m.m_p;
      I = k.inertia_p;
    } else {
      const std::size_t j = (b - 1) / 2;
      const bool stator = (b - 1) % 2 == 0;
      mass = stator ? m.m_stator : m.m_slider;
      I = stator ? axisymmetric(m.stator_it, m.stator_ia, k.u[j])
                 : axisymmetric(m.slider_it, m.slider_ia, k.u[j]);
    }
    const Vec3 bias_v = (vp.v[b] - vm.v[b]) / (2.0 * hs);
    const Vec3 bias_w = (vp.w[b] - vm.w[b]) / (2.0 * hs);
    const Vec3 wb = d.vel.w[b];
    Eigen::Matrix<double, 6, 1> f;
    f.head<3>() = mass * (bias_v - g);
    f.tail<3>() = I * bias_w + wb.cross(I * wb);
    const auto& Jv = J[b].topRows<3>();
    const auto& Jw = J[b].bottomRows<3>();
    d.M.noalias() += mass * Jv.transpose() * Jv + Jw.transpose() * I * Jw;
    d.h.noalias() += J[b].transpose() * f;
  }
  return d;
}

Vec6 Hexapod::actuator_friction(const Dynamics& d) const {
  const Friction& f = p_.friction;
  Vec6 F = Vec6::Zero();
  if (!f.enabled) return F;
  for (int j = 0; j < kStruts; ++j) {
    const double qd = d.vel.length_rate[j];
    const auto js = static_cast<std::size_t>(j);
    F[j] = f.f1[js] * std::tanh(qd / f.width_lin) + f.f2[js] * qd;  // (33), active joint
  }
  return F;
}

Vec6 Hexapod::friction_generalised(const Dynamics& d) const {
  const Friction& f = p_.friction;
  if (!f.enabled) return Vec6::Zero();
  Vec6 ta;
  Vec6 tb;
  for (int j = 0; j < kStruts; ++j) {
    ta[j] = f.f1_alpha * std::tanh(d.vel.alpha_rate[j] / f.width_ang);  // (33), passive alpha
    tb[j] = f.f1_beta * std::tanh(d.vel.beta_rate[j] / f.width_ang);    // (33), passive beta
  }
  return d.Jq.transpose() * actuator_friction(d) + d.Ja.transpose() * ta + d.Jb.transpose() * tb;
}

Vec6 Hexapod::acceleration(const Mat3& R, const Vec3& r, const Vec6& v, const Vec6& Q) const {
  const Dynamics d = dynamics(R, r, v);
  const Vec6 rhs = d.Jq.transpose() * Q - friction_generalised(d) - d.h;
  return d.M.ldlt().solve(rhs);
}

Vec6 Hexapod::inverse_dynamics(const Mat3& R, const Vec3& r, const Vec6& v, const Vec6& a,
                               bool with_friction) const {
  const Dynamics d = dynamics(R, r, v);
  Vec6 gen = d.M * a + d.h;
  if (with_friction) gen += friction_generalised(d);
  return d.Jq.transpose().partialPivLu().solve(gen);
}

double Hexapod::kinetic_energy(const Mat3& R, const Vec3& r, const Vec6& v) const {
  const Dynamics d = dynamics(R, r, v);
  return 0.5 * v.dot(d.M * v);
}

double Hexapod::potential_energy(const Mat3& R, const Vec3& r) const {
  const PoseKinematics k = kinematics(R, r);
  const MassModel& m = p_.mass;
  double z = m.m_p * (r + k.com_p).z();
  for (std::size_t j = 0; j < static_cast<std::size_t>(kStruts); ++j) {
    const Vec3 p = r + k.s[j];
    z += m.m_stator * (k.b[j] + m.stator_com * k.u[j]).z();
    z += m.m_slider * (p - m.slider_com * k.u[j]).z();
  }
  return p_.gravity * z;
}

int Hexapod::forward_kinematics(const Vec6& lengths, Mat3& R, Vec3& r, double tol,
                                int max_iter) const {
  for (int it = 0; it <= max_iter; ++it) {
    const PoseKinematics k = kinematics(R, r);
    const Vec6 err = lengths - k.length;
    if (err.cwiseAbs().maxCoeff() < tol) return it;
    if (it == max_iter) break;
    Mat6 Jq;
    for (int j = 0; j < kStruts; ++j) {
      const auto js = static_cast<std::size_t>(j);
      Jq.block<1, 3>(j, 0) = k.u[js].transpose();
      Jq.block<1, 3>(j, 3) = k.s[js].cross(k.u[js]).transpose();
    }
    const Vec6 dx = Jq.partialPivLu().solve(err);
    r += dx.head<3>();
    R = rotation_of(dx.tail<3>()) * R;
  }
  return -1;
}

namespace {

struct Deriv {
  Vec3 rd;
  Vec3 w;
  Vec6 vd;
};

Deriv derivative(const Hexapod& model, const Vec3& r, const Eigen::Quaterniond& q, const Vec6& v,
                 const Vec6& Q) {
  return {v.head<3>(), v.tail<3>(), model.acceleration(q.toRotationMatrix(), r, v, Q)};
}

Eigen::Quaterniond advance(const Eigen::Quaterniond& q, const Vec3& w, double h) {
  // qdot = 1/2 (0, w) * q (w in B); first-order increment for the RK4 stages, normalised.
  Eigen::Quaterniond dq(0.0, w.x(), w.y(), w.z());
  Eigen::Quaterniond out = q;
  out.coeffs() += 0.5 * h * (dq * q).coeffs();
  return out.normalized();
}

}  // namespace

void step_rk4(const Hexapod& model, State& s, const Vec6& Q, double h) {
  // RK4 on (r, q, v). The orientation stages use qdot = 1/2 (0, w) q; the final update combines
  // the stage rates like RK4 and renormalises the quaternion.
  const Deriv k1 = derivative(model, s.r, s.q, s.v, Q);
  const Vec3 r2 = s.r + 0.5 * h * k1.rd;
  const Eigen::Quaterniond q2 = advance(s.q, k1.w, 0.5 * h);
  const Vec6 v2 = s.v + 0.5 * h * k1.vd;
  const Deriv k2 = derivative(model, r2, q2, v2, Q);
  const Vec3 r3 = s.r + 0.5 * h * k2.rd;
  const Eigen::Quaterniond q3 = advance(s.q, k2.w, 0.5 * h);
  const Vec6 v3 = s.v + 0.5 * h * k2.vd;
  const Deriv k3 = derivative(model, r3, q3, v3, Q);
  const Vec3 r4 = s.r + h * k3.rd;
  const Eigen::Quaterniond q4 = advance(s.q, k3.w, h);
  const Vec6 v4 = s.v + h * k3.vd;
  const Deriv k4 = derivative(model, r4, q4, v4, Q);
  s.r += h / 6.0 * (k1.rd + 2.0 * k2.rd + 2.0 * k3.rd + k4.rd);
  // Quaternion: qdot_i = 1/2 (0, w_i) q_i with the stage quaternions.
  auto qdot = [](const Vec3& w, const Eigen::Quaterniond& q) {
    return Eigen::Quaterniond(0.0, w.x(), w.y(), w.z()) * q;
  };
  const Eigen::Vector4d dq = 0.5 * (qdot(k1.w, s.q).coeffs() + 2.0 * qdot(k2.w, q2).coeffs() +
                                    2.0 * qdot(k3.w, q3).coeffs() + qdot(k4.w, q4).coeffs());
  s.q.coeffs() += h / 6.0 * dq;
  s.q.normalize();
  s.v += h / 6.0 * (k1.vd + 2.0 * k2.vd + 2.0 * k3.vd + k4.vd);
}

Vec6 pose_vector(const State& s) {
  Vec6 x;
  x.head<3>() = s.r;
  x.tail<3>() = zyx_from_rotation(s.q.toRotationMatrix());
  return x;
}

State state_from_pose(const Vec6& x, const Vec6& v) {
  State s;
  s.r = x.head<3>();
  s.q = Eigen::Quaterniond(rotation_zyx(x[3], x[4], x[5]));
  s.v = v;
  return s;
}

Vec6 inverse_dynamics(const Params& p, const Vec6& x, const Vec6& v, const Vec6& a,
                      bool with_friction) {
  const Hexapod model(p);
  return model.inverse_dynamics(rotation_zyx(x[3], x[4], x[5]), x.head<3>(), v, a, with_friction);
}

Vec6 inverse_dynamics(const Vec6& x, const Vec6& v, const Vec6& a, bool with_friction) {
  return inverse_dynamics(Params{}, x, v, a, with_friction);
}

}  // namespace hexapod_plant_reference

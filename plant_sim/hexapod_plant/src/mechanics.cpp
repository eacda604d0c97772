// Mechanics of the hexapod plant (see mechanics.hpp and GEOMETRY.md).
#include "hexapod_plant/mechanics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Cholesky>
#include <Eigen/LU>

namespace hexapod_plant {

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

// The strut rates run once per strut and twist, nine twists per dynamics(): they are computed for
// the six struts at once, one lane of an Eigen array per strut (SIMD). Every lane does the
// operations of the scalar formulas in their order (Eigen's 3-vector dot product sums
// (x0 y0 + x1 y1) + x2 y2, the cross product is Eigen's), so the results are those of the scalar
// code bit for bit; tests/hexapod_plant/mechanics_bitexact_test.cpp checks it.
using Lanes = Eigen::Array<double, kStruts, 1>;
using Lanes3 = std::array<Lanes, 3>;  ///< x, y, z of a vector per strut

/// What the rates read from the pose, per strut.
struct StrutLanes {
  Vec3 com_p;
  Lanes3 s, u, e_r, a, c;
  Lanes length;
  Lanes wr, wz;    ///< u.e_r, u.e_z: cos(beta) (sin(alpha), cos(alpha))
  Lanes cb2;       ///< cos(beta)^2
  Lanes sqrt_cb2;  ///< cos(beta)
};

StrutLanes strut_lanes(const PoseKinematics& k) {
  StrutLanes l;
  l.com_p = k.com_p;
  const Vec3 ez = Vec3::UnitZ();
  for (std::size_t j = 0; j < static_cast<std::size_t>(kStruts); ++j) {
    const auto ji = static_cast<Eigen::Index>(j);
    for (std::size_t i = 0; i < 3; ++i) {
      const auto ii = static_cast<Eigen::Index>(i);
      l.s[i][ji] = k.s[j][ii];
      l.u[i][ji] = k.u[j][ii];
      l.e_r[i][ji] = k.e_r[j][ii];
      l.a[i][ji] = k.a[j][ii];
      l.c[i][ji] = k.c[j][ii];
    }
    l.length[ji] = k.length[ji];
    l.wr[ji] = k.u[j].dot(k.e_r[j]);
    l.wz[ji] = k.u[j].dot(ez);
  }
  l.cb2 = l.wr * l.wr + l.wz * l.wz;
  l.sqrt_cb2 = l.cb2.sqrt();
  return l;
}

/// Rates of the struts' bodies and joints for the twist v, per strut.
struct StrutRates {
  Vec3 v_platform;            ///< platform CoM velocity
  Lanes3 v_stator, v_slider;  ///< CoM velocities
  Lanes3 w;                   ///< angular velocity of stator and slider
  Lanes length_rate, alpha_rate, beta_rate;
};

/// Eigen's x.dot(y) for 3-vectors given per lane.
Lanes dot(const Lanes3& x, const Lanes3& y) { return (x[0] * y[0] + x[1] * y[1]) + x[2] * y[2]; }

StrutRates strut_rates(const StrutLanes& l, const Vec6& v, const MassModel& m) {
  StrutRates out;
  const Vec3 rd = v.head<3>();
  const Vec3 w = v.tail<3>();
  out.v_platform = rd + w.cross(l.com_p);
  // Platform joint velocities pd = rd + w x s.
  const Lanes3 pd{rd.x() + (w.y() * l.s[2] - w.z() * l.s[1]),
                  rd.y() + (w.z() * l.s[0] - w.x() * l.s[2]),
                  rd.z() + (w.x() * l.s[1] - w.y() * l.s[0])};
  const Lanes Ld = dot(l.u, pd);
  const Lanes3 ud{(pd[0] - Ld * l.u[0]) / l.length, (pd[1] - Ld * l.u[1]) / l.length,
                  (pd[2] - Ld * l.u[2]) / l.length};
  // ud.e_z as the dot product with (0, 0, 1) (it keeps the signs of zeros).
  const Lanes ud_ez = (ud[0] * 0.0 + ud[1] * 0.0) + ud[2] * 1.0;
  const Lanes alpha_d = (l.wz * dot(ud, l.e_r) - l.wr * ud_ez) / l.cb2;
  const Lanes beta_d = -dot(ud, l.a) / l.sqrt_cb2;
  for (std::size_t i = 0; i < 3; ++i) {
    out.w[i] = alpha_d * l.a[i] + beta_d * l.c[i];
    out.v_stator[i] = m.stator_com * ud[i];
    out.v_slider[i] = pd[i] - m.slider_com * ud[i];
  }
  out.length_rate = Ld;
  out.alpha_rate = alpha_d;
  out.beta_rate = beta_d;
  return out;
}

Vec3 strut_vector(const Lanes3& x, std::size_t j) {
  const auto ji = static_cast<Eigen::Index>(j);
  return {x[0][ji], x[1][ji], x[2][ji]};
}

BodyVelocities body_velocities(const StrutRates& r, const Vec6& v) {
  BodyVelocities out;
  out.v[0] = r.v_platform;
  out.w[0] = v.tail<3>();
  for (std::size_t j = 0; j < static_cast<std::size_t>(kStruts); ++j) {
    out.v[1 + 2 * j] = strut_vector(r.v_stator, j);
    out.w[1 + 2 * j] = strut_vector(r.w, j);
    out.v[2 + 2 * j] = strut_vector(r.v_slider, j);
    out.w[2 + 2 * j] = out.w[1 + 2 * j];
  }
  out.length_rate = r.length_rate.matrix();
  out.alpha_rate = r.alpha_rate.matrix();
  out.beta_rate = r.beta_rate.matrix();
  return out;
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
  for (std::size_t j = 0; j < static_cast<std::size_t>(kStruts); ++j) {
    const double bj = g.b_angle_deg[j] * kDeg;
    const double pj = g.p_angle_deg[j] * kDeg;
    b_[j] = Vec3(g.r_b * std::cos(bj), g.r_b * std::sin(bj), 0.0);
    pp_[j] = Vec3(g.r_p * std::cos(pj), g.r_p * std::sin(pj), 0.0);
    a_[j] = Vec3(-std::sin(bj), std::cos(bj), 0.0);
    e_r_[j] = Vec3(std::cos(bj), std::sin(bj), 0.0);
  }
}

void Hexapod::pose_kinematics(const Mat3& R, const Vec3& r, bool complete,
                              PoseKinematics& k) const {
  k.R = R;
  k.r = r;
  const MassModel& m = p_.mass;
  k.com_p = R * m.com_p;
  if (complete) k.inertia_p = R * m.inertia_p.asDiagonal() * R.transpose();
  const Vec3 ez = Vec3::UnitZ();
  for (std::size_t j = 0; j < static_cast<std::size_t>(kStruts); ++j) {
    const auto ji = static_cast<Eigen::Index>(j);
    k.b[j] = b_[j];
    k.s[j] = R * pp_[j];
    const Vec3 d = r + k.s[j] - b_[j];
    k.length[ji] = d.norm();
    k.u[j] = d / k.length[ji];
    k.a[j] = a_[j];
    k.e_r[j] = e_r_[j];
    // u = cos(beta) (cos(alpha) e_z + sin(alpha) e_r) - sin(beta) a  (GEOMETRY.md)
    k.alpha[ji] = std::atan2(k.u[j].dot(k.e_r[j]), k.u[j].dot(ez));
    if (complete) k.beta[ji] = -std::asin(std::clamp(k.u[j].dot(k.a[j]), -1.0, 1.0));
    k.c[j] = std::cos(k.alpha[ji]) * k.e_r[j] - std::sin(k.alpha[ji]) * ez;
  }
}

PoseKinematics Hexapod::kinematics(const Mat3& R, const Vec3& r) const {
  PoseKinematics k;
  pose_kinematics(R, r, true, k);
  return k;
}

BodyVelocities Hexapod::velocities(const PoseKinematics& k, const Vec6& v) const {
  return body_velocities(strut_rates(strut_lanes(k), v, p_.mass), v);
}

Dynamics Hexapod::dynamics(const Mat3& R, const Vec3& r, const Vec6& v) const {
  Dynamics d;
  const MassModel& m = p_.mass;
  PoseKinematics k;
  pose_kinematics(R, r, true, k);
  const StrutLanes lk = strut_lanes(k);
  d.vel = body_velocities(strut_rates(lk, v, m), v);
  // Body Jacobians from unit twists (everything is linear in the twist).
  std::array<Mat6, kBodies> J;
  for (int i = 0; i < 6; ++i) {
    const Vec6 ei = Vec6::Unit(i);
    const StrutRates e = strut_rates(lk, ei, m);
    J[0].block<3, 1>(0, i) = e.v_platform;
    J[0].block<3, 1>(3, i) = ei.tail<3>();
    for (std::size_t j = 0; j < static_cast<std::size_t>(kStruts); ++j) {
      const auto ji = static_cast<Eigen::Index>(j);
      for (std::size_t c = 0; c < 3; ++c) {
        const auto ci = static_cast<Eigen::Index>(c);
        J[1 + 2 * j](ci, i) = e.v_stator[c][ji];
        J[1 + 2 * j](3 + ci, i) = e.w[c][ji];
        J[2 + 2 * j](ci, i) = e.v_slider[c][ji];
        J[2 + 2 * j](3 + ci, i) = e.w[c][ji];
      }
    }
    d.Jq.col(i) = e.length_rate.matrix();
    d.Ja.col(i) = e.alpha_rate.matrix();
    d.Jb.col(i) = e.beta_rate.matrix();
  }
  // Bias accelerations (dJ_b/dt) v along the constant-twist motion.
  const Vec3 w = v.tail<3>();
  const double hs = kBiasStep;
  PoseKinematics kp;
  PoseKinematics km;
  pose_kinematics(rotation_of(w * hs) * R, r + hs * v.head<3>(), false, kp);
  pose_kinematics(rotation_of(-w * hs) * R, r - hs * v.head<3>(), false, km);
  const StrutRates vp = strut_rates(strut_lanes(kp), v, m);
  const StrutRates vm = strut_rates(strut_lanes(km), v, m);
  const Vec3 bias_v_platform = (vp.v_platform - vm.v_platform) / (2.0 * hs);
  const Vec3 bias_w_platform = (w - w) / (2.0 * hs);
  Lanes3 bias_v_stator;
  Lanes3 bias_v_slider;
  Lanes3 bias_w_strut;
  for (std::size_t c = 0; c < 3; ++c) {
    bias_v_stator[c] = (vp.v_stator[c] - vm.v_stator[c]) / (2.0 * hs);
    bias_v_slider[c] = (vp.v_slider[c] - vm.v_slider[c]) / (2.0 * hs);
    bias_w_strut[c] = (vp.w[c] - vm.w[c]) / (2.0 * hs);
  }
  const Vec3 g(0.0, 0.0, -p_.gravity);
  for (std::size_t b = 0; b < static_cast<std::size_t>(kBodies); ++b) {
    double mass = 0.0;
    Mat3 I;
    Vec3 bias_v;
    Vec3 bias_w;
    if (b == 0) {
      mass = m.m_p;
      I = k.inertia_p;
      bias_v = bias_v_platform;
      bias_w = bias_w_platform;
    } else {
      const std::size_t j = (b - 1) / 2;
      const bool stator = (b - 1) % 2 == 0;
      mass = stator ? m.m_stator : m.m_slider;
      I = stator ? axisymmetric(m.stator_it, m.stator_ia, k.u[j])
                 : axisymmetric(m.slider_it, m.slider_ia, k.u[j]);
      bias_v = strut_vector(stator ? bias_v_stator : bias_v_slider, j);
      bias_w = strut_vector(bias_w_strut, j);
    }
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

}  // namespace hexapod_plant

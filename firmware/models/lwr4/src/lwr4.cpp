#include "models/lwr4.hpp"

#include <cmath>

namespace models::lwr4 {
namespace {

constexpr double kHalfPi = 0.5 * math::kPi;
constexpr double kDeg = math::kPi / 180.0;

/// Inertia about the centre of a solid cylinder (mass m, radius r, length l) whose axis is the
/// link frame's axis `axis` (0 = x, 1 = y, 2 = z).
math::Mat3 cylinder_inertia(double m, double r, double l, int axis) {
  const double axial = 0.5 * m * r * r;
  const double transverse = m * (3.0 * r * r + l * l) / 12.0;
  math::Mat3 i = math::Mat3::Zero();
  for (int k = 0; k < 3; ++k) i(k, k) = (k == axis) ? axial : transverse;
  return i;
}

LinkInertia link(double m, const math::Vec3& com, double r, double l, int axis) {
  LinkInertia li;
  li.mass = m;
  li.com = com;
  li.inertia = cylinder_inertia(m, r, l, axis);
  return li;
}

/// Rz(theta) Tz(d) Tx(a) Rx(alpha): rotation and translation of one DH step.
void dh_step(const DhRow& row, double q, math::Mat3& r, math::Vec3& p) {
  const double th = q + row.theta_offset;
  const double ct = std::cos(th);
  const double st = std::sin(th);
  const double ca = std::cos(row.alpha);
  const double sa = std::sin(row.alpha);
  r << ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0.0, sa, ca;
  p << row.a * ct, row.a * st, row.d;
}

}  // namespace

Model make_lwr4_model() {
  Model m;
  const double d[kDof] = {0.3105, 0.0, 0.4, 0.0, 0.39, 0.0, 0.078};
  const double alpha[kDof] = {kHalfPi, -kHalfPi, -kHalfPi, kHalfPi, kHalfPi, -kHalfPi, 0.0};
  for (int i = 0; i < kDof; ++i) {
    m.dh[static_cast<std::size_t>(i)] = DhRow{0.0, alpha[i], d[i], 0.0};
  }
  // Masses: public estimates (README). Centres of mass / inertias: this project's estimates (see
  // the header for the reasoning behind each number).
  m.links[0] = link(4.0, math::Vec3(0.0, -0.10, 0.0), 0.06, 0.2, 1);
  m.links[1] = link(4.0, math::Vec3(0.0, 0.0, 0.10), 0.06, 0.2, 2);
  m.links[2] = link(3.0, math::Vec3(0.0, 0.10, 0.0), 0.06, 0.2, 1);
  m.links[3] = link(2.7, math::Vec3(0.0, 0.0, 0.10), 0.06, 0.2, 2);
  m.links[4] = link(1.7, math::Vec3(0.0, -0.09, 0.0), 0.06, 0.2, 1);
  m.links[5] = link(1.8, math::Vec3(0.0, 0.0, 0.01), 0.06, 0.1, 2);
  m.links[6] = link(0.3, math::Vec3(0.0, 0.0, -0.015), 0.04, 0.03, 2);
  for (int i = 0; i < kDof; ++i) {
    const double lim = (i % 2 == 0 ? 170.0 : 120.0) * kDeg;
    m.q_min(i) = -lim;
    m.q_max(i) = lim;
  }
  return m;
}

void forward_kinematics(const Model& model, Data& data, const JointVector& q) {
  data.r[0].setIdentity();
  data.o[0].setZero();
  math::Mat3 r;
  math::Vec3 p;
  for (int i = 0; i < kDof; ++i) {
    const auto k = static_cast<std::size_t>(i);
    dh_step(model.dh[k], q(i), r, p);
    data.o[k + 1] = data.o[k] + data.r[k] * p;
    data.r[k + 1] = data.r[k] * r;
  }
  const math::Mat3& rf = data.r[kDof];
  data.p_tool = data.o[kDof] + rf * model.tool.p;
  data.r_tool = rf * math::quat_to_rotation(model.tool.q);
}

math::Pose tool_pose(const Data& data) { return math::make_pose(data.r_tool, data.p_tool); }

math::Pose flange_pose(const Data& data) { return math::make_pose(data.r[kDof], data.o[kDof]); }

void tool_jacobian(const Data& data, Jacobian& jac) {
  for (int i = 0; i < kDof; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const math::Vec3 z = data.r[k].col(2);
    jac.block<3, 1>(0, i) = z.cross(data.p_tool - data.o[k]);
    jac.block<3, 1>(3, i) = z;
  }
}

namespace {

/// Linear-velocity Jacobian (3 x 7) of a point p attached to link `link` (1-based): only the
/// joints 1..link move it.
Eigen::Matrix<double, 3, kDof> point_jacobian(const Data& data, int link, const math::Vec3& p) {
  Eigen::Matrix<double, 3, kDof> j = Eigen::Matrix<double, 3, kDof>::Zero();
  for (int i = 0; i < link; ++i) {
    const auto k = static_cast<std::size_t>(i);
    j.col(i) = data.r[k].col(2).cross(p - data.o[k]);
  }
  return j;
}

}  // namespace

JointVector gravity_torque(const Model& model, Data& data, const JointVector& q) {
  forward_kinematics(model, data, q);
  JointVector tau = JointVector::Zero();
  // tau = dU/dq = sum_i m_i Jv_i^T (-gravity), U = sum_i m_i (-gravity)^T c_i.
  for (int i = 0; i < kDof; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const LinkInertia& li = model.links[k];
    const math::Vec3 c = data.o[k + 1] + data.r[k + 1] * li.com;
    tau += li.mass * point_jacobian(data, i + 1, c).transpose() * (-model.gravity);
  }
  if (model.payload_mass > 0.0) {
    const math::Vec3 c = data.o[kDof] + data.r[kDof] * model.payload_com;
    tau += model.payload_mass * point_jacobian(data, kDof, c).transpose() * (-model.gravity);
  }
  return tau;
}

double potential_energy(const Model& model, Data& data, const JointVector& q) {
  forward_kinematics(model, data, q);
  double u = 0.0;
  for (int i = 0; i < kDof; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const LinkInertia& li = model.links[k];
    const math::Vec3 c = data.o[k + 1] + data.r[k + 1] * li.com;
    u += li.mass * (-model.gravity).dot(c);
  }
  if (model.payload_mass > 0.0) {
    const math::Vec3 c = data.o[kDof] + data.r[kDof] * model.payload_com;
    u += model.payload_mass * (-model.gravity).dot(c);
  }
  return u;
}

void mass_matrix(const Model& model, Data& data, const JointVector& q, JointMatrix& m) {
  forward_kinematics(model, data, q);
  m.setZero();
  for (int i = 0; i < kDof; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const LinkInertia& li = model.links[k];
    const math::Vec3 c = data.o[k + 1] + data.r[k + 1] * li.com;
    const Eigen::Matrix<double, 3, kDof> jv = point_jacobian(data, i + 1, c);
    Eigen::Matrix<double, 3, kDof> jw = Eigen::Matrix<double, 3, kDof>::Zero();
    for (int j = 0; j <= i; ++j) jw.col(j) = data.r[static_cast<std::size_t>(j)].col(2);
    const math::Mat3 i_world = data.r[k + 1] * li.inertia * data.r[k + 1].transpose();
    m.noalias() += li.mass * jv.transpose() * jv;
    m.noalias() += jw.transpose() * i_world * jw;
  }
  if (model.payload_mass > 0.0) {
    const math::Vec3 c = data.o[kDof] + data.r[kDof] * model.payload_com;
    const Eigen::Matrix<double, 3, kDof> jv = point_jacobian(data, kDof, c);
    m.noalias() += model.payload_mass * jv.transpose() * jv;
  }
  m.diagonal() += model.rotor_inertia;
}

bool within_limits(const Model& model, const JointVector& q) {
  for (int i = 0; i < kDof; ++i) {
    if (!(q(i) >= model.q_min(i) && q(i) <= model.q_max(i))) return false;
  }
  return true;
}

JointVector clamp_to_limits(const Model& model, const JointVector& q) {
  return q.cwiseMax(model.q_min).cwiseMin(model.q_max);
}

}  // namespace models::lwr4

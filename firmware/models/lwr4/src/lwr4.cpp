#include "models/lwr4.hpp"

#include <cmath>

// The float instantiation must compute in float: no silent promotion to double.
#pragma GCC diagnostic error "-Wdouble-promotion"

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
template <class S>
void dh_step(const DhRowT<S>& row, S q, math::Mat3T<S>& r, math::Vec3T<S>& p) {
  const S th = q + row.theta_offset;
  const S ct = std::cos(th);
  const S st = std::sin(th);
  const S ca = std::cos(row.alpha);
  const S sa = std::sin(row.alpha);
  r << ct, -st * ca, st * sa, st, ct * ca, -ct * sa, S(0), sa, ca;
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

template <class S>
void forward_kinematics(const ModelT<S>& model, DataT<S>& data, const JointArg<S>& q) {
  data.r[0].setIdentity();
  data.o[0].setZero();
  math::Mat3T<S> r;
  math::Vec3T<S> p;
  for (int i = 0; i < kDof; ++i) {
    const auto k = static_cast<std::size_t>(i);
    dh_step(model.dh[k], q(i), r, p);
    data.o[k + 1] = data.o[k] + data.r[k] * p;
    data.r[k + 1] = data.r[k] * r;
  }
  const math::Mat3T<S>& rf = data.r[kDof];
  data.p_tool = data.o[kDof] + rf * model.tool.p;
  data.r_tool = rf * math::quat_to_rotation<S>(model.tool.q);
}

template <class S>
math::PoseT<S> tool_pose(const DataT<S>& data) {
  return math::make_pose<S>(data.r_tool, data.p_tool);
}

template <class S>
math::PoseT<S> flange_pose(const DataT<S>& data) {
  return math::make_pose<S>(data.r[kDof], data.o[kDof]);
}

template <class S>
void tool_jacobian(const DataT<S>& data, JacobianT<S>& jac) {
  for (int i = 0; i < kDof; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const math::Vec3T<S> z = data.r[k].col(2);
    jac.template block<3, 1>(0, i) = z.cross(data.p_tool - data.o[k]);
    jac.template block<3, 1>(3, i) = z;
  }
}

namespace {

/// Linear-velocity Jacobian (3 x 7) of a point p attached to link `link` (1-based): only the
/// joints 1..link move it.
template <class S>
Eigen::Matrix<S, 3, kDof> point_jacobian(const DataT<S>& data, int link, const math::Vec3T<S>& p) {
  Eigen::Matrix<S, 3, kDof> j = Eigen::Matrix<S, 3, kDof>::Zero();
  for (int i = 0; i < link; ++i) {
    const auto k = static_cast<std::size_t>(i);
    j.col(i) = data.r[k].col(2).cross(p - data.o[k]);
  }
  return j;
}

}  // namespace

template <class S>
JointVectorT<S> gravity_torque(const ModelT<S>& model, DataT<S>& data, const JointArg<S>& q) {
  forward_kinematics(model, data, q);
  JointVectorT<S> tau = JointVectorT<S>::Zero();
  // tau = dU/dq = sum_i m_i Jv_i^T (-gravity), U = sum_i m_i (-gravity)^T c_i.
  for (int i = 0; i < kDof; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const LinkInertiaT<S>& li = model.links[k];
    const math::Vec3T<S> c = data.o[k + 1] + data.r[k + 1] * li.com;
    tau += li.mass * point_jacobian(data, i + 1, c).transpose() * (-model.gravity);
  }
  if (model.payload_mass > S(0)) {
    const math::Vec3T<S> c = data.o[kDof] + data.r[kDof] * model.payload_com;
    tau += model.payload_mass * point_jacobian(data, kDof, c).transpose() * (-model.gravity);
  }
  return tau;
}

template <class S>
S potential_energy(const ModelT<S>& model, DataT<S>& data, const JointArg<S>& q) {
  forward_kinematics(model, data, q);
  S u = S(0);
  for (int i = 0; i < kDof; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const LinkInertiaT<S>& li = model.links[k];
    const math::Vec3T<S> c = data.o[k + 1] + data.r[k + 1] * li.com;
    u += li.mass * (-model.gravity).dot(c);
  }
  if (model.payload_mass > S(0)) {
    const math::Vec3T<S> c = data.o[kDof] + data.r[kDof] * model.payload_com;
    u += model.payload_mass * (-model.gravity).dot(c);
  }
  return u;
}

template <class S>
void mass_matrix(const ModelT<S>& model, DataT<S>& data, const JointArg<S>& q, JointMatrixT<S>& m) {
  forward_kinematics(model, data, q);
  m.setZero();
  for (int i = 0; i < kDof; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const LinkInertiaT<S>& li = model.links[k];
    const math::Vec3T<S> c = data.o[k + 1] + data.r[k + 1] * li.com;
    const Eigen::Matrix<S, 3, kDof> jv = point_jacobian(data, i + 1, c);
    Eigen::Matrix<S, 3, kDof> jw = Eigen::Matrix<S, 3, kDof>::Zero();
    for (int j = 0; j <= i; ++j) jw.col(j) = data.r[static_cast<std::size_t>(j)].col(2);
    const math::Mat3T<S> i_world = data.r[k + 1] * li.inertia * data.r[k + 1].transpose();
    m.noalias() += li.mass * jv.transpose() * jv;
    m.noalias() += jw.transpose() * i_world * jw;
  }
  if (model.payload_mass > S(0)) {
    const math::Vec3T<S> c = data.o[kDof] + data.r[kDof] * model.payload_com;
    const Eigen::Matrix<S, 3, kDof> jv = point_jacobian(data, kDof, c);
    m.noalias() += model.payload_mass * jv.transpose() * jv;
  }
  m.diagonal() += model.rotor_inertia;
}

template <class S>
bool within_limits(const ModelT<S>& model, const JointArg<S>& q) {
  for (int i = 0; i < kDof; ++i) {
    if (!(q(i) >= model.q_min(i) && q(i) <= model.q_max(i))) return false;
  }
  return true;
}

template <class S>
JointVectorT<S> clamp_to_limits(const ModelT<S>& model, const JointArg<S>& q) {
  return q.cwiseMax(model.q_min).cwiseMin(model.q_max);
}

#define MC_LWR4_INSTANTIATE(S)                                                                     \
  template void forward_kinematics<S>(const ModelT<S>&, DataT<S>&, const JointArg<S>&);            \
  template math::PoseT<S> tool_pose<S>(const DataT<S>&);                                           \
  template math::PoseT<S> flange_pose<S>(const DataT<S>&);                                         \
  template void tool_jacobian<S>(const DataT<S>&, JacobianT<S>&);                                  \
  template JointVectorT<S> gravity_torque<S>(const ModelT<S>&, DataT<S>&, const JointArg<S>&);     \
  template void mass_matrix<S>(const ModelT<S>&, DataT<S>&, const JointArg<S>&, JointMatrixT<S>&); \
  template S potential_energy<S>(const ModelT<S>&, DataT<S>&, const JointArg<S>&);                 \
  template bool within_limits<S>(const ModelT<S>&, const JointArg<S>&);                            \
  template JointVectorT<S> clamp_to_limits<S>(const ModelT<S>&, const JointArg<S>&);

MC_LWR4_INSTANTIATE(double)
MC_LWR4_INSTANTIATE(float)
#undef MC_LWR4_INSTANTIATE

}  // namespace models::lwr4

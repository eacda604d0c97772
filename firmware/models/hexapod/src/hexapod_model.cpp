// Seed 003 hexapod model: see the header for the formulation and the simplification.
#include "models/hexapod/hexapod_model.hpp"

#include <cmath>

// The float instantiation must compute in float: no silent promotion to double.
#pragma GCC diagnostic error "-Wdouble-promotion"

namespace models::hexapod {

namespace {

constexpr double kPi = 3.14159265358979323846;

template <class S>
Mat3T<S> skew(const Vec3T<S>& w) {
  const S z(0);
  Mat3T<S> s;
  s << z, -w.z(), w.y(), w.z(), z, -w.x(), -w.y(), w.x(), z;
  return s;
}

/// I w for the inertia vector [Ixx, Ixy, Ixz, Iyy, Iyz, Izz]: I w = L(w) Ivec.
template <class S>
Eigen::Matrix<S, 3, 6> inertia_map(const Vec3T<S>& w) {
  const S z(0);
  Eigen::Matrix<S, 3, 6> l;
  l << w.x(), w.y(), w.z(), z, z, z,  //
      z, w.x(), z, w.y(), w.z(), z,   //
      z, z, w.x(), z, w.y(), w.z();
  return l;
}

template <class S>
S sgn(S v) {
  return v > S(0) ? S(1) : (v < S(0) ? S(-1) : S(0));
}

}  // namespace

Kinematics make_kinematics(const Geometry& g) {
  Kinematics k;
  k.z_home = g.z_home;
  for (int j = 0; j < kStruts; ++j) {
    const double b = g.b_angle_deg[static_cast<std::size_t>(j)] * kPi / 180.0;
    const double p = g.p_angle_deg[static_cast<std::size_t>(j)] * kPi / 180.0;
    k.b[static_cast<std::size_t>(j)] = Vec3(g.r_b * std::cos(b), g.r_b * std::sin(b), 0.0);
    k.pp[static_cast<std::size_t>(j)] = Vec3(g.r_p * std::cos(p), g.r_p * std::sin(p), 0.0);
    k.alpha_axis[static_cast<std::size_t>(j)] = Vec3(-std::sin(b), std::cos(b), 0.0);
  }
  return k;
}

Mat3 rotation_zyx(double yaw, double pitch, double roll) {
  const double cy = std::cos(yaw), sy = std::sin(yaw);
  const double cp = std::cos(pitch), sp = std::sin(pitch);
  const double cr = std::cos(roll), sr = std::sin(roll);
  Mat3 rz, ry, rx;
  rz << cy, -sy, 0.0, sy, cy, 0.0, 0.0, 0.0, 1.0;
  ry << cp, 0.0, sp, 0.0, 1.0, 0.0, -sp, 0.0, cp;
  rx << 1.0, 0.0, 0.0, 0.0, cr, -sr, 0.0, sr, cr;
  return rz * ry * rx;
}

double lumped_strut_mass(const MassModel& m, const Kinematics& k, int j) {
  const auto i = static_cast<std::size_t>(j);
  const double q0 = (Vec3(0.0, 0.0, k.z_home) + k.pp[i] - k.b[i]).norm();
  const double ds = q0 - m.slider_com;
  return (m.stator_it + m.m_stator * m.stator_com * m.stator_com + m.slider_it +
          m.m_slider * ds * ds) /
         (q0 * q0);
}

RigidParams rigid_parameters(const MassModel& m, const Kinematics& k) {
  // Platform: first moment and inertia about P's origin (parallel axes), then the six lumped
  // strut masses as point masses at the platform joints.
  const Vec3 c(m.com_px, m.com_py, m.com_pz);
  Mat3 io = Vec3(m.ixx_p, m.iyy_p, m.izz_p).asDiagonal();
  io += m.m_p * (c.squaredNorm() * Mat3::Identity() - c * c.transpose());
  double mass = m.m_p;
  Vec3 h = m.m_p * c;
  for (int j = 0; j < kStruts; ++j) {
    const Vec3& p = k.pp[static_cast<std::size_t>(j)];
    const double ml = lumped_strut_mass(m, k, j);
    mass += ml;
    h += ml * p;
    io += ml * (p.squaredNorm() * Mat3::Identity() - p * p.transpose());
  }
  RigidParams out;
  out << mass, h.x(), h.y(), h.z(), io(0, 0), io(0, 1), io(0, 2), io(1, 1), io(1, 2), io(2, 2);
  return out;
}

FrictionParams friction_parameters(const FrictionModel& f) {
  FrictionParams p;
  p(0) = f.f1_alpha;
  p(1) = f.f1_beta;
  for (int j = 0; j < kStruts; ++j) {
    p(2 + j) = f.f1[static_cast<std::size_t>(j)];
    p(8 + j) = f.f2[static_cast<std::size_t>(j)];
  }
  return p;
}

template <class S>
void inverse_kinematics(const KinematicsT<S>& k, const PoseT<S>& x, Vec6T<S>& q,
                        std::array<Vec3T<S>, kStruts>& u, std::array<Vec3T<S>, kStruts>& r) {
  using V3 = Vec3T<S>;
  for (std::size_t j = 0; j < kStruts; ++j) {
    r[j] = x.r * k.pp[j];
    const V3 l = x.o + r[j] - k.b[j];
    const S n = l.norm();
    q(static_cast<Eigen::Index>(j)) = n;
    u[j] = n > S(0) ? V3(l / n) : V3::UnitZ();
  }
}

template <class S>
void strut_velocity_map(const std::array<Vec3T<S>, kStruts>& u,
                        const std::array<Vec3T<S>, kStruts>& r, Mat6T<S>& k) {
  for (std::size_t j = 0; j < kStruts; ++j) {
    const auto row = static_cast<Eigen::Index>(j);
    k.template block<1, 3>(row, 0) = u[j].transpose();
    k.template block<1, 3>(row, 3) = r[j].cross(u[j]).transpose();
  }
}

template <class S>
void wrench_regressor(const MotionT<S>& m, RigidRegressorT<S>& w) {
  using V3 = Vec3T<S>;
  using M3 = Mat3T<S>;
  const V3 omega = m.v.template tail<3>();
  const V3 ao = m.a.template head<3>();
  const V3 alpha = m.a.template tail<3>();
  const V3 ag = ao + V3(S(0), S(0), static_cast<S>(kGravity));  // a_o - g
  const M3 so = skew<S>(omega);
  const M3& rot = m.x.r;
  const V3 op = rot.transpose() * omega;
  const V3 ap = rot.transpose() * alpha;
  w.setZero();
  // mass: F = m (a_o - g)
  w.template block<3, 1>(0, 0) = ag;
  // first moment h (in P): F += ([alpha]x + [omega]x^2) R h, N += (R h) x (a_o - g)
  w.template block<3, 3>(0, 1) = (skew<S>(alpha) + so * so) * rot;
  w.template block<3, 3>(3, 1) = -skew<S>(ag) * rot;
  // inertia about o (in P): N += R (I alpha_P + omega_P x I omega_P)
  w.template block<3, 6>(3, 4) = rot * (inertia_map<S>(ap) + skew<S>(op) * inertia_map<S>(op));
}

template <class S>
void evaluate(const KinematicsT<S>& k, const MotionT<S>& m, EvaluationT<S>& out) {
  using V3 = Vec3T<S>;
  using V6 = Vec6T<S>;
  inverse_kinematics<S>(k, m.x, out.q, out.u, out.r);
  strut_velocity_map<S>(out.u, out.r, out.k);
  const V3 vo = m.v.template head<3>();
  const V3 omega = m.v.template tail<3>();
  const V3 ao = m.a.template head<3>();
  const V3 alpha = m.a.template tail<3>();
  bool ok = true;

  // Twist-space rows of the passive joint rates (alphadot = g_a . v, betadot = g_b . v) and the
  // strut velocities and accelerations.
  V6 ga_sum = V6::Zero();
  V6 gb_sum = V6::Zero();
  for (std::size_t j = 0; j < kStruts; ++j) {
    const auto i = static_cast<Eigen::Index>(j);
    const V3& u = out.u[j];
    const V3& r = out.r[j];
    const S q = out.q(i);
    const V3 ld = vo + omega.cross(r);
    const V3 ldd = ao + alpha.cross(r) + omega.cross(omega.cross(r));
    const S qd = u.dot(ld);
    out.qd(i) = qd;
    out.qdd(i) = u.dot(ldd) + (ld.squaredNorm() - qd * qd) / q;

    const V3 ua = u.cross(k.alpha_axis[j]);
    const S ua2 = ua.squaredNorm();
    if (q < S(1e-6) || ua2 < S(1e-12)) {
      ok = false;
      continue;
    }
    const V3 eb = ua / std::sqrt(ua2);
    // w . l' = [w^T, (r x w)^T] v
    const V3 wa = -ua / (q * ua2);
    const V3 wb = eb.cross(u) / q;
    // (block copies rather than a comma initializer: gcc 12 misreads the latter's float SSE
    // loads of a 3-vector as out of bounds)
    V6 ga, gb;
    ga.template head<3>() = wa;
    ga.template tail<3>() = r.cross(wa);
    gb.template head<3>() = wb;
    gb.template tail<3>() = r.cross(wb);
    out.alpha_rate(i) = ga.dot(m.v);
    out.beta_rate(i) = gb.dot(m.v);
    ga_sum += sgn(out.alpha_rate(i)) * ga;
    gb_sum += sgn(out.beta_rate(i)) * gb;
  }

  // J^T (.) = K^-T (.): one LU of K^T for the 10 rigid columns and the 2 passive-joint columns.
  RigidRegressorT<S> w;
  wrench_regressor<S>(m, w);
  Eigen::Matrix<S, 6, kRigidParams + 2> rhs;
  rhs.template leftCols<kRigidParams>() = w;
  rhs.col(kRigidParams) = ga_sum;
  rhs.col(kRigidParams + 1) = gb_sum;
  const Eigen::PartialPivLU<Mat6T<S>> lu(out.k.transpose());
  const S det = std::abs(lu.determinant());
  if (!(det > S(1e-9))) ok = false;
  // One solve per column: a fixed-size vector right-hand side takes Eigen's completely unrolled
  // triangular solves, while a matrix one goes through the blocked solver, whose fallback for a
  // missing work buffer references malloc (dead with fixed sizes, but the MCU images' link-time
  // heap check cannot tell).
  Eigen::Matrix<S, 6, kRigidParams + 2> sol;
  for (int c = 0; c < kRigidParams + 2; ++c) sol.col(c) = lu.solve(rhs.col(c));
  out.a = sol.template leftCols<kRigidParams>();
  out.af.setZero();
  out.af.col(0) = sol.col(kRigidParams);
  out.af.col(1) = sol.col(kRigidParams + 1);
  for (int j = 0; j < kStruts; ++j) {
    out.af(j, 2 + j) = sgn(out.qd(j));
    out.af(j, 8 + j) = out.qd(j);
  }
  out.valid = ok && out.a.allFinite() && out.af.allFinite();
}

template void inverse_kinematics<double>(const Kinematics&, const Pose&, Vec6&,
                                         std::array<Vec3, kStruts>&, std::array<Vec3, kStruts>&);
template void strut_velocity_map<double>(const std::array<Vec3, kStruts>&,
                                         const std::array<Vec3, kStruts>&, Mat6&);
template void evaluate<double>(const Kinematics&, const Motion&, Evaluation&);
template void wrench_regressor<double>(const Motion&, RigidRegressor&);

template void inverse_kinematics<float>(const KinematicsT<float>&, const PoseT<float>&,
                                        Vec6T<float>&, std::array<Vec3T<float>, kStruts>&,
                                        std::array<Vec3T<float>, kStruts>&);
template void strut_velocity_map<float>(const std::array<Vec3T<float>, kStruts>&,
                                        const std::array<Vec3T<float>, kStruts>&, Mat6T<float>&);
template void evaluate<float>(const KinematicsT<float>&, const MotionT<float>&,
                              EvaluationT<float>&);
template void wrench_regressor<float>(const MotionT<float>&, RigidRegressorT<float>&);

}  // namespace models::hexapod

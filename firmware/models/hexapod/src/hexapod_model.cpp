// Seed 003 hexapod model: see the header for the formulation and the simplification.
#include "models/hexapod/hexapod_model.hpp"

#include <cmath>

namespace models::hexapod {

namespace {

constexpr double kPi = 3.14159265358979323846;

Mat3 skew(const Vec3& w) {
  Mat3 s;
  s << 0.0, -w.z(), w.y(), w.z(), 0.0, -w.x(), -w.y(), w.x(), 0.0;
  return s;
}

/// I w for the inertia vector [Ixx, Ixy, Ixz, Iyy, Iyz, Izz]: I w = L(w) Ivec.
Eigen::Matrix<double, 3, 6> inertia_map(const Vec3& w) {
  Eigen::Matrix<double, 3, 6> l;
  l << w.x(), w.y(), w.z(), 0.0, 0.0, 0.0,  //
      0.0, w.x(), 0.0, w.y(), w.z(), 0.0,   //
      0.0, 0.0, w.x(), 0.0, w.y(), w.z();
  return l;
}

double sgn(double v) { return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0); }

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

void inverse_kinematics(const Kinematics& k, const Pose& x, Vec6& q, std::array<Vec3, kStruts>& u,
                        std::array<Vec3, kStruts>& r) {
  for (std::size_t j = 0; j < kStruts; ++j) {
    r[j] = x.r * k.pp[j];
    const Vec3 l = x.o + r[j] - k.b[j];
    const double n = l.norm();
    q(static_cast<Eigen::Index>(j)) = n;
    u[j] = n > 0.0 ? Vec3(l / n) : Vec3::UnitZ();
  }
}

void strut_velocity_map(const std::array<Vec3, kStruts>& u, const std::array<Vec3, kStruts>& r,
                        Mat6& k) {
  for (std::size_t j = 0; j < kStruts; ++j) {
    const auto row = static_cast<Eigen::Index>(j);
    k.block<1, 3>(row, 0) = u[j].transpose();
    k.block<1, 3>(row, 3) = r[j].cross(u[j]).transpose();
  }
}

void wrench_regressor(const Motion& m, RigidRegressor& w) {
  const Vec3 omega = m.v.tail<3>();
  const Vec3 ao = m.a.head<3>();
  const Vec3 alpha = m.a.tail<3>();
  const Vec3 ag = ao + Vec3(0.0, 0.0, kGravity);  // a_o - g
  const Mat3 so = skew(omega);
  const Mat3& rot = m.x.r;
  const Vec3 op = rot.transpose() * omega;
  const Vec3 ap = rot.transpose() * alpha;
  w.setZero();
  // mass: F = m (a_o - g)
  w.block<3, 1>(0, 0) = ag;
  // first moment h (in P): F += ([alpha]x + [omega]x^2) R h, N += (R h) x (a_o - g)
  w.block<3, 3>(0, 1) = (skew(alpha) + so * so) * rot;
  w.block<3, 3>(3, 1) = -skew(ag) * rot;
  // inertia about o (in P): N += R (I alpha_P + omega_P x I omega_P)
  w.block<3, 6>(3, 4) = rot * (inertia_map(ap) + skew(op) * inertia_map(op));
}

void evaluate(const Kinematics& k, const Motion& m, Evaluation& out) {
  inverse_kinematics(k, m.x, out.q, out.u, out.r);
  strut_velocity_map(out.u, out.r, out.k);
  const Vec3 vo = m.v.head<3>();
  const Vec3 omega = m.v.tail<3>();
  const Vec3 ao = m.a.head<3>();
  const Vec3 alpha = m.a.tail<3>();
  bool ok = true;

  // Twist-space rows of the passive joint rates (alphadot = g_a . v, betadot = g_b . v) and the
  // strut velocities and accelerations.
  Vec6 ga_sum = Vec6::Zero();
  Vec6 gb_sum = Vec6::Zero();
  for (std::size_t j = 0; j < kStruts; ++j) {
    const auto i = static_cast<Eigen::Index>(j);
    const Vec3& u = out.u[j];
    const Vec3& r = out.r[j];
    const double q = out.q(i);
    const Vec3 ld = vo + omega.cross(r);
    const Vec3 ldd = ao + alpha.cross(r) + omega.cross(omega.cross(r));
    const double qd = u.dot(ld);
    out.qd(i) = qd;
    out.qdd(i) = u.dot(ldd) + (ld.squaredNorm() - qd * qd) / q;

    const Vec3 ua = u.cross(k.alpha_axis[j]);
    const double ua2 = ua.squaredNorm();
    if (q < 1e-6 || ua2 < 1e-12) {
      ok = false;
      continue;
    }
    const Vec3 eb = ua / std::sqrt(ua2);
    // w . l' = [w^T, (r x w)^T] v
    const Vec3 wa = -ua / (q * ua2);
    const Vec3 wb = eb.cross(u) / q;
    Vec6 ga, gb;
    ga << wa, r.cross(wa);
    gb << wb, r.cross(wb);
    out.alpha_rate(i) = ga.dot(m.v);
    out.beta_rate(i) = gb.dot(m.v);
    ga_sum += sgn(out.alpha_rate(i)) * ga;
    gb_sum += sgn(out.beta_rate(i)) * gb;
  }

  // J^T (.) = K^-T (.): one LU of K^T for the 10 rigid columns and the 2 passive-joint columns.
  RigidRegressor w;
  wrench_regressor(m, w);
  Eigen::Matrix<double, 6, kRigidParams + 2> rhs;
  rhs.leftCols<kRigidParams>() = w;
  rhs.col(kRigidParams) = ga_sum;
  rhs.col(kRigidParams + 1) = gb_sum;
  const Eigen::PartialPivLU<Mat6> lu(out.k.transpose());
  const double det = std::abs(lu.determinant());
  if (!(det > 1e-9)) ok = false;
  // One solve per column: a fixed-size vector right-hand side takes Eigen's completely unrolled
  // triangular solves, while a matrix one goes through the blocked solver, whose fallback for a
  // missing work buffer references malloc (dead with fixed sizes, but the MCU images' link-time
  // heap check cannot tell).
  Eigen::Matrix<double, 6, kRigidParams + 2> sol;
  for (int c = 0; c < kRigidParams + 2; ++c) sol.col(c) = lu.solve(rhs.col(c));
  out.a = sol.leftCols<kRigidParams>();
  out.af.setZero();
  out.af.col(0) = sol.col(kRigidParams);
  out.af.col(1) = sol.col(kRigidParams + 1);
  for (int j = 0; j < kStruts; ++j) {
    out.af(j, 2 + j) = sgn(out.qd(j));
    out.af(j, 8 + j) = out.qd(j);
  }
  out.valid = ok && out.a.allFinite() && out.af.allFinite();
}

}  // namespace models::hexapod

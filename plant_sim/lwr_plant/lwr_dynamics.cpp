// LWR4+ mechanics on Orocos KDL (see lwr_dynamics.hpp).
#include "lwr_dynamics.hpp"

#include <cmath>
#include <numbers>

namespace lwr_plant {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

// Standard DH of the LWR4+ (a = 0 everywhere).
constexpr std::array<double, kJoints> kD = {0.3105, 0.0, 0.4, 0.0, 0.39, 0.0, 0.078};
constexpr std::array<double, kJoints> kAlpha = {kPi / 2, -kPi / 2, -kPi / 2, kPi / 2,
                                                kPi / 2, -kPi / 2, 0.0};

// The plant's own mass distribution (link frame = DH frame i). At q = 0 the frames 1, 3, 5 have
// their y axis along the vertical (up, down, up), 2, 4, 6 are parallel to the base. Centre of
// mass of each housing from its shape: links 1, 3, 5 hang below the next joint, 2 and 4 rise
// above their joint; the wrist and flange are short. Cylinder radius 0.065 m (0.045 m for the
// flange), length 0.2 m (wrist 0.12 m, flange 0.04 m); the cylinder axis is the link's long
// direction (y for links 1, 3, 5, z for the others).
struct LinkShape {
  double cx, cy, cz;  // centre of mass [m]
  double radius, length;
  bool axis_y;
};
constexpr std::array<LinkShape, kJoints> kShapes = {{
    {0.0, -0.085, 0.012, 0.065, 0.2, true},
    {0.0, 0.012, 0.115, 0.065, 0.2, false},
    {0.0, 0.085, -0.010, 0.065, 0.2, true},
    {0.0, -0.010, 0.110, 0.065, 0.2, false},
    {0.0, -0.075, 0.008, 0.065, 0.2, true},
    {0.0, 0.004, 0.0, 0.065, 0.12, false},
    {0.0, 0.0, -0.020, 0.045, 0.04, false},
}};

KDL::RigidBodyInertia link_inertia(double m, const LinkShape& s) {
  const double i_axis = 0.5 * m * s.radius * s.radius;
  const double i_perp = m * (3.0 * s.radius * s.radius + s.length * s.length) / 12.0;
  const KDL::RotationalInertia rot = s.axis_y ? KDL::RotationalInertia(i_perp, i_axis, i_perp)
                                              : KDL::RotationalInertia(i_perp, i_perp, i_axis);
  return KDL::RigidBodyInertia(m, KDL::Vector(s.cx, s.cy, s.cz), rot);
}

}  // namespace

ArmParams ArmParams::lwr4() {
  ArmParams p;
  for (int i = 0; i < kJoints; ++i) {
    const double lim = (i % 2 == 0 ? 170.0 : 120.0) * kDeg;
    p.q_min(i) = -lim;
    p.q_max(i) = lim;
  }
  return p;
}

LwrArm::LwrArm(const ArmParams& params) : p_(params) {
  for (int i = 0; i < kJoints; ++i) {
    const auto iu = static_cast<std::size_t>(i);
    const KDL::RigidBodyInertia in = link_inertia(p_.mass[iu], kShapes[iu]);
    chain_.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::RotZ),
                                   KDL::Frame::DH(0.0, kAlpha[iu], kD[iu], 0.0), in));
    cog_[iu] = KDL::Vector(kShapes[iu].cx, kShapes[iu].cy, kShapes[iu].cz);
    seg_mass_[iu] = p_.mass[iu];
  }
  // Tool: fixed segment flange -> tool centre point, carrying the tool mass at its tip.
  const KDL::Frame tool(KDL::Vector(p_.tool.x(), p_.tool.y(), p_.tool.z()));
  chain_.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::None), tool,
                                 KDL::RigidBodyInertia(p_.tool_mass, KDL::Vector::Zero())));
  cog_[kJoints] = KDL::Vector::Zero();
  seg_mass_[kJoints] = p_.tool_mass;
  const KDL::Vector g(p_.gravity.x(), p_.gravity.y(), p_.gravity.z());
  dyn_ = std::make_unique<KDL::ChainDynParam>(chain_, g);
  fk_ = std::make_unique<KDL::ChainFkSolverPos_recursive>(chain_);
  jac_ = std::make_unique<KDL::ChainJntToJacSolver>(chain_);
}

void LwrArm::tool_pose(const Vec7& q, Eigen::Vector3d& p, Eigen::Quaterniond& r) {
  for (int i = 0; i < kJoints; ++i) kq_(static_cast<unsigned>(i)) = q(i);
  KDL::Frame f;
  (void)fk_->JntToCart(kq_, f);
  p = Eigen::Vector3d(f.p.x(), f.p.y(), f.p.z());
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;
  double w = 1.0;
  f.M.GetQuaternion(x, y, z, w);
  r = Eigen::Quaterniond(w, x, y, z);
  r.normalize();
}

void LwrArm::tool_jacobian(const Vec7& q, Jac6& jac) {
  for (int i = 0; i < kJoints; ++i) kq_(static_cast<unsigned>(i)) = q(i);
  (void)jac_->JntToJac(kq_, kjac_);
  jac = kjac_.data;
}

Vec7 LwrArm::loss_torque(const Vec7& q, const Vec7& qd) const {
  Vec7 t = Vec7::Zero();
  if (p_.friction) {
    for (int i = 0; i < kJoints; ++i) {
      t(i) = p_.viscous(i) * qd(i) + p_.coulomb(i) * std::tanh(qd(i) / p_.friction_vel);
    }
  }
  for (int i = 0; i < kJoints; ++i) {
    if (q(i) > p_.q_max(i)) {
      t(i) += p_.limit_stiffness * (q(i) - p_.q_max(i)) + p_.limit_damping * qd(i);
    } else if (q(i) < p_.q_min(i)) {
      t(i) += p_.limit_stiffness * (q(i) - p_.q_min(i)) + p_.limit_damping * qd(i);
    }
  }
  return t;
}

void LwrArm::accel(const Vec7& q, const Vec7& qd, const Vec7& tau, Vec7& qdd, double& loss_power) {
  for (int i = 0; i < kJoints; ++i) {
    kq_(static_cast<unsigned>(i)) = q(i);
    kqd_(static_cast<unsigned>(i)) = qd(i);
  }
  (void)dyn_->JntToMass(kq_, km_);
  (void)dyn_->JntToCoriolis(kq_, kqd_, kc_);
  (void)dyn_->JntToGravity(kq_, kg_);
  const Vec7 loss = loss_torque(q, qd);
  loss_power = loss.dot(qd);
  const Vec7 rhs = tau - kc_.data - kg_.data - loss;
  Mat7 m = km_.data;
  m.diagonal() += p_.armature;
  ldlt_.compute(m);
  qdd = ldlt_.solve(rhs);
}

void LwrArm::step(ArmState& s, const Vec7& tau_motor, const Vec7& tau_hand, const Vec7& tau_sphere,
                  double h, ArmWork& work) {
  const Vec7 tau = tau_motor + tau_hand + tau_sphere;
  Vec7 a1;
  Vec7 a2;
  Vec7 a3;
  Vec7 a4;
  double l1 = 0.0;
  double l2 = 0.0;
  double l3 = 0.0;
  double l4 = 0.0;
  const Vec7 v1 = s.qd;
  accel(s.q, v1, tau, a1, l1);
  const Vec7 v2 = s.qd + 0.5 * h * a1;
  accel(s.q + 0.5 * h * v1, v2, tau, a2, l2);
  const Vec7 v3 = s.qd + 0.5 * h * a2;
  accel(s.q + 0.5 * h * v2, v3, tau, a3, l3);
  const Vec7 v4 = s.qd + h * a3;
  accel(s.q + h * v3, v4, tau, a4, l4);
  const Vec7 dq = (h / 6.0) * (v1 + 2.0 * v2 + 2.0 * v3 + v4);
  s.q += dq;
  s.qd += (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
  // Held torques: their work over the step is exactly tau^T (q(t+h) - q(t)).
  work.motor += tau_motor.dot(dq);
  work.hand += tau_hand.dot(dq);
  work.sphere += tau_sphere.dot(dq);
  work.loss += (h / 6.0) * (l1 + 2.0 * l2 + 2.0 * l3 + l4);
}

double LwrArm::kinetic_energy(const ArmState& s) {
  for (int i = 0; i < kJoints; ++i) kq_(static_cast<unsigned>(i)) = s.q(i);
  (void)dyn_->JntToMass(kq_, km_);
  Mat7 m = km_.data;
  m.diagonal() += p_.armature;
  return 0.5 * s.qd.dot(m * s.qd);
}

double LwrArm::potential_energy(const Vec7& q) {
  for (int i = 0; i < kJoints; ++i) kq_(static_cast<unsigned>(i)) = q(i);
  double u = 0.0;
  const KDL::Vector g(p_.gravity.x(), p_.gravity.y(), p_.gravity.z());
  for (int seg = 0; seg <= kJoints; ++seg) {
    const auto su = static_cast<std::size_t>(seg);
    if (seg_mass_[su] == 0.0) continue;
    KDL::Frame f;
    (void)fk_->JntToCart(kq_, f, seg + 1);
    const KDL::Vector c = f * cog_[su];
    u -= seg_mass_[su] * KDL::dot(g, c);
  }
  return u;
}

Vec7 LwrArm::gravity_torque(const Vec7& q) {
  for (int i = 0; i < kJoints; ++i) kq_(static_cast<unsigned>(i)) = q(i);
  (void)dyn_->JntToGravity(kq_, kg_);
  return kg_.data;
}

unsigned LwrArm::limit_mask(const Vec7& q) const {
  unsigned m = 0;
  for (int i = 0; i < kJoints; ++i) {
    if (q(i) > p_.q_max(i) || q(i) < p_.q_min(i)) m |= 1U << i;
  }
  return m;
}

}  // namespace lwr_plant

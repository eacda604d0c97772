// The firmware's LWR4+ model (models/lwr4.hpp) as an Orocos KDL chain built from the Model's own
// numbers, for bench_lwr4_kdl and lwr4_kdl_test: the same arm in both, so that the two compute
// the same quantities and can be compared term by term.
//
// Chain: one segment per joint, Segment(Joint(RotZ, scale 1, offset 0, rotor inertia),
// Frame::DH(a, alpha, d, theta_offset), link inertia). KDL's Frame::DH is the Model's step
// Rz(theta) Tz(d) Tx(a) Rx(alpha), and a segment's tip frame after the joint is the Model's
// frame i, in which both express the link's centre of mass and its inertia about it (KDL's
// RigidBodyInertia(m, c, I_c) takes the inertia about the centre of mass as the Model does). The
// payload point mass is added to the last link's inertia (it is in the flange frame in both). A
// fixed segment flange -> tool centre point follows only when the Model's tool is not the
// identity: KDL's solvers work on the tip of the chain, the Model's FK and Jacobian on the tool.
// Gravity: ChainDynParam takes the Model's gravity vector (base frame), and both give the torques
// that hold the arm, g(q) = dU/dq. Jacobian: KDL's reference point is the chain tip, expressed in
// the base, rows [v; omega], as the Model's tool_jacobian().
//
// Everything KDL needs (chain, solvers, joint array, results) is allocated in the constructor;
// the chain is held here because KDL's solvers keep a reference to it (not copyable, not
// movable).
#pragma once

#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/frames.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>
#include <kdl/jntspaceinertiamatrix.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <random>
#include <vector>

#include "models/lwr4.hpp"

namespace lwr4_kdl {

namespace lwr4 = models::lwr4;

inline KDL::Vector to_kdl(const math::Vec3& v) { return KDL::Vector(v.x(), v.y(), v.z()); }

inline KDL::Rotation to_kdl(const math::Mat3& r) {
  // KDL::Rotation's constructor takes the matrix row by row.
  return KDL::Rotation(r(0, 0), r(0, 1), r(0, 2), r(1, 0), r(1, 1), r(1, 2), r(2, 0), r(2, 1),
                       r(2, 2));
}

inline KDL::RigidBodyInertia to_kdl(const lwr4::LinkInertia& li) {
  const math::Mat3& i = li.inertia;
  return KDL::RigidBodyInertia(
      li.mass, to_kdl(li.com),
      KDL::RotationalInertia(i(0, 0), i(1, 1), i(2, 2), i(0, 1), i(0, 2), i(1, 2)));
}

/// True when the Model's tool transform is exactly the identity (no tool segment needed).
inline bool tool_is_identity(const lwr4::Model& m) {
  return m.tool.p == math::Vec3::Zero() && m.tool.q == math::quat_identity<double>();
}

/// The KDL chain of the Model (see the file comment).
inline KDL::Chain make_chain(const lwr4::Model& m) {
  KDL::Chain chain;
  for (int i = 0; i < lwr4::kDof; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const lwr4::DhRow& dh = m.dh[k];
    KDL::RigidBodyInertia inertia = to_kdl(m.links[k]);
    if (i == lwr4::kDof - 1 && m.payload_mass > 0.0) {
      inertia = inertia + KDL::RigidBodyInertia(m.payload_mass, to_kdl(m.payload_com));
    }
    const KDL::Joint joint(KDL::Joint::RotZ, 1.0, 0.0, m.rotor_inertia(i));
    chain.addSegment(
        KDL::Segment(joint, KDL::Frame::DH(dh.a, dh.alpha, dh.d, dh.theta_offset), inertia));
  }
  if (!tool_is_identity(m)) {
    const KDL::Frame tool(to_kdl(math::quat_to_rotation<double>(m.tool.q)), to_kdl(m.tool.p));
    chain.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::Fixed), tool));
  }
  return chain;
}

/// The chain, KDL's solvers on it and their preallocated arguments and results.
struct Lwr4Kdl {
  explicit Lwr4Kdl(const lwr4::Model& m)
      : chain(make_chain(m)),
        fk(chain),
        jac_solver(chain),
        dyn(chain, to_kdl(m.gravity)),
        q(chain.getNrOfJoints()),
        jac(chain.getNrOfJoints()),
        gravity(chain.getNrOfJoints()),
        mass(chain.getNrOfJoints()) {}
  Lwr4Kdl(const Lwr4Kdl&) = delete;
  Lwr4Kdl& operator=(const Lwr4Kdl&) = delete;
  Lwr4Kdl(Lwr4Kdl&&) = delete;
  Lwr4Kdl& operator=(Lwr4Kdl&&) = delete;
  ~Lwr4Kdl() = default;

  void set_q(const lwr4::JointVector& qv) { q.data = qv; }

  KDL::Chain chain;
  KDL::ChainFkSolverPos_recursive fk;
  KDL::ChainJntToJacSolver jac_solver;
  KDL::ChainDynParam dyn;
  KDL::JntArray q;
  KDL::Frame pose;
  KDL::Jacobian jac;
  KDL::JntArray gravity;
  KDL::JntSpaceInertiaMatrix mass;
};

/// n configurations drawn uniformly within the Model's joint limits from a std::mt19937 seeded
/// with `seed` (its output is fixed by the standard; the mapping to [q_min, q_max] is done here
/// rather than by a distribution, whose output the standard leaves to the library).
inline std::vector<lwr4::JointVector> seeded_configurations(const lwr4::Model& m, int n,
                                                            std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<lwr4::JointVector> qs(static_cast<std::size_t>(n));
  for (lwr4::JointVector& q : qs) {
    for (int i = 0; i < lwr4::kDof; ++i) {
      const double u = static_cast<double>(rng()) / 4294967296.0;  // [0, 1)
      q(i) = m.q_min(i) + u * (m.q_max(i) - m.q_min(i));
    }
  }
  return qs;
}

/// Largest absolute differences between the Model and KDL at one configuration.
struct Difference {
  double position = 0.0;  ///< tool position [m]
  double rotation = 0.0;  ///< tool rotation matrix, element-wise
  double jacobian = 0.0;  ///< element-wise [m/rad, 1]
  double gravity = 0.0;   ///< [N m]
  double mass = 0.0;      ///< [kg m^2]
  int status = 0;         ///< first non-zero status a KDL solver returned (0: all succeeded)

  void merge(const Difference& o) {
    position = std::max(position, o.position);
    rotation = std::max(rotation, o.rotation);
    jacobian = std::max(jacobian, o.jacobian);
    gravity = std::max(gravity, o.gravity);
    mass = std::max(mass, o.mass);
    if (status == 0) status = o.status;
  }
};

/// Both models at q (the Model's functions against KDL's solvers).
inline Difference compare(const lwr4::Model& m, lwr4::Data& d, Lwr4Kdl& k,
                          const lwr4::JointVector& q) {
  Difference r;
  lwr4::forward_kinematics(m, d, q);
  lwr4::Jacobian jac;
  lwr4::tool_jacobian(d, jac);
  const lwr4::JointVector g = lwr4::gravity_torque(m, d, q);
  lwr4::JointMatrix mm;
  lwr4::mass_matrix(m, d, q, mm);

  k.set_q(q);
  const int st[4] = {k.fk.JntToCart(k.q, k.pose), k.jac_solver.JntToJac(k.q, k.jac),
                     k.dyn.JntToGravity(k.q, k.gravity), k.dyn.JntToMass(k.q, k.mass)};
  for (const int s : st) {
    if (r.status == 0) r.status = s;
  }
  for (int i = 0; i < 3; ++i) {
    r.position = std::max(r.position, std::fabs(d.p_tool(i) - k.pose.p(i)));
    for (int j = 0; j < 3; ++j) {
      r.rotation = std::max(r.rotation, std::fabs(d.r_tool(i, j) - k.pose.M(i, j)));
    }
  }
  r.jacobian = (jac - k.jac.data).cwiseAbs().maxCoeff();
  r.gravity = (g - k.gravity.data).cwiseAbs().maxCoeff();
  r.mass = (mm - k.mass.data).cwiseAbs().maxCoeff();
  return r;
}

}  // namespace lwr4_kdl

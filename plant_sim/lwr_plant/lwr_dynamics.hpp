// Mechanics of the 7-joint KUKA LWR4+ for the plant simulator, built on Orocos KDL and written
// independently of the firmware's model (firmware/models/lwr4 is never used by the plant).
//
// Chain: standard DH (public figures, ../shared/seeds/README.md) as KDL segments
// Segment(Joint(RotZ), Frame::DH(a, alpha, d, 0)), plus a fixed tool segment (flange -> tool
// centre point). KDL's ChainDynParam gives M(q), C(q, qd) qd and g(q); the forward dynamics solve
//   M(q) qdd = tau_motor + tau_ext - C(q, qd) qd - g(q) - tau_friction(qd) - tau_limits(q, qd)
// with an LDLT of M, integrated with classic RK4 at plant.dt (default 0.1 ms, 10 kHz).
//
// Mass properties: the public link masses (about 4, 4, 3, 2.7, 1.7, 1.8, 0.3 kg) with the
// plant's own centres of mass and inertias, a second estimate deliberately different from the
// firmware's (so that the firmware's gravity compensation has a model error, as on a real arm):
// each link a solid cylinder along the part of the arm it occupies, the centre of mass placed
// by the housing shape (values in lwr_dynamics.cpp, frame = the link's DH frame).
//
// Friction per joint: viscous b_i qd_i plus Coulomb f_c,i tanh(qd_i / v_c) (smoothed: a
// continuous model the explicit integrator can take at 10 kHz; v_c = plant.friction_vel).
// Joint limits: a stiff one-sided spring-damper past each limit (plant.limit_stiffness,
// plant.limit_damping), counted in the ground truth.
// The tool carries an optional point mass (plant.tool_mass) at the tool centre point. Each
// drive adds its reflected rotor inertia (ArmParams::armature, plant.armature_scale) to the
// diagonal of M(q).
//
// External wrench: a wrench F = [f; m] at the tool centre point, in the base frame, maps to
// joint torques J^T F with KDL's Jacobian (reference point the tool centre point, base frame);
// it is held constant over one integration step (its sources - the hand, the virtual sphere -
// are evaluated at the start of each step, 10 kHz).
//
// Energy bookkeeping (exact for the held torques, RK4 for the state-dependent ones): the plant
// integrates the work of the motor torques, of the external wrench (hand and sphere separately)
// and of friction + limit stops, so that the ground truth can show the energy balance
// T + U = E0 + W_motor + W_hand + W_sphere - W_loss.
//
// Nothing here allocates after construction.
#pragma once

#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <memory>

namespace lwr_plant {

inline constexpr int kJoints = 7;
using Vec7 = Eigen::Matrix<double, kJoints, 1>;
using Mat7 = Eigen::Matrix<double, kJoints, kJoints>;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Jac6 = Eigen::Matrix<double, 6, kJoints>;

struct ArmParams {
  std::array<double, kJoints> mass{4.0, 4.0, 3.0, 2.7, 1.7, 1.8, 0.3};
  Eigen::Vector3d tool = Eigen::Vector3d(0.0, 0.0, 0.1265);  ///< TCP in the flange frame [m]
  double tool_mass = 0.0;                                    ///< point mass at the TCP [kg]
  /// Reflected rotor inertia of each drive (motor through its gear, added to the diagonal of
  /// M(q)) [kg m^2]: a harmonic-drive joint's motor dominates the inertia its joint axis sees,
  /// most of all at the wrist (the link inertia about joint 7 alone is a few 1e-4 kg m^2).
  Vec7 armature = (Vec7() << 0.4, 0.4, 0.25, 0.25, 0.12, 0.12, 0.08).finished();
  Vec7 viscous = (Vec7() << 1.5, 1.5, 0.8, 0.8, 0.4, 0.3, 0.15).finished();   ///< N m s/rad
  Vec7 coulomb = (Vec7() << 0.5, 0.5, 0.3, 0.3, 0.15, 0.1, 0.05).finished();  ///< N m
  double friction_vel = 0.02;  ///< rad/s, tanh smoothing of the Coulomb term
  bool friction = true;
  Vec7 q_min = Vec7::Zero();
  Vec7 q_max = Vec7::Zero();
  double limit_stiffness = 2000.0;  ///< N m/rad past a limit
  double limit_damping = 20.0;      ///< N m s/rad past a limit
  Eigen::Vector3d gravity = Eigen::Vector3d(0.0, 0.0, -9.81);

  /// Limits +-170 deg (joints 1, 3, 5, 7), +-120 deg (2, 4, 6).
  static ArmParams lwr4();
};

struct ArmState {
  Vec7 q = Vec7::Zero();
  Vec7 qd = Vec7::Zero();
};

/// Work integrals since the start [J].
struct ArmWork {
  double motor = 0.0;   ///< int tau_motor^T qd
  double hand = 0.0;    ///< int F_hand^T v
  double sphere = 0.0;  ///< int F_sphere^T v
  double loss = 0.0;    ///< int (tau_friction + tau_limits)^T qd (dissipated by friction >= 0)
};

class LwrArm {
 public:
  explicit LwrArm(const ArmParams& params);

  [[nodiscard]] const ArmParams& params() const { return p_; }

  /// Tool centre point pose and the geometric Jacobian at q (base frame; rows v, omega).
  void tool_pose(const Vec7& q, Eigen::Vector3d& p, Eigen::Quaterniond& r);
  void tool_jacobian(const Vec7& q, Jac6& jac);

  /// One RK4 step of length h with the motor torques and the joint torques of the external
  /// wrenches held (tau_hand = J^T F_hand, tau_sphere = J^T F_sphere). Updates `work`.
  void step(ArmState& s, const Vec7& tau_motor, const Vec7& tau_hand, const Vec7& tau_sphere,
            double h, ArmWork& work);

  [[nodiscard]] double kinetic_energy(const ArmState& s);
  /// -sum m_i g^T c_i (the base at zero height), tool mass included.
  [[nodiscard]] double potential_energy(const Vec7& q);
  /// g(q) of the plant's own model (for tests and the log).
  [[nodiscard]] Vec7 gravity_torque(const Vec7& q);
  /// Joints currently past a limit (bit i = joint i).
  [[nodiscard]] unsigned limit_mask(const Vec7& q) const;

 private:
  /// qdd and the loss power for (q, qd) under the held torques.
  void accel(const Vec7& q, const Vec7& qd, const Vec7& tau, Vec7& qdd, double& loss_power);
  [[nodiscard]] Vec7 loss_torque(const Vec7& q, const Vec7& qd) const;

  ArmParams p_;
  KDL::Chain chain_;
  std::unique_ptr<KDL::ChainDynParam> dyn_;
  std::unique_ptr<KDL::ChainFkSolverPos_recursive> fk_;
  std::unique_ptr<KDL::ChainJntToJacSolver> jac_;
  KDL::JntArray kq_{kJoints};
  KDL::JntArray kqd_{kJoints};
  KDL::JntArray kc_{kJoints};
  KDL::JntArray kg_{kJoints};
  KDL::JntSpaceInertiaMatrix km_{kJoints};
  KDL::Jacobian kjac_{kJoints};
  std::array<KDL::Vector, kJoints + 1> cog_{};  ///< centre of mass of segment i in its frame
  std::array<double, kJoints + 1> seg_mass_{};
  Eigen::LDLT<Mat7> ldlt_;
};

}  // namespace lwr_plant

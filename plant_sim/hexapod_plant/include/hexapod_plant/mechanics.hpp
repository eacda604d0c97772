// Mechanics of the 6-UPS hexapod plant (seed 003, PaLiDA-like): geometry, strut kinematics,
// full rigid-body dynamics of the platform and the 12 strut bodies, friction of (33)-(34) with
// Table 1's values, forward kinematics by Newton's method, RK4 integrator. Frames, angles, the
// mass model and the formulation are documented in plant_sim/hexapod_plant/GEOMETRY.md.
//
// Formulation (the plant's own, independent of the firmware's model): projected Newton-Euler
// (Kane). Generalised speeds: the platform twist v = (rdot, omega) in B. Every body's centre-of-
// mass velocity and angular velocity is linear in v, (v_b, w_b) = J_b(x) v, through the strut
// kinematics (the closure constraints are eliminated, not enforced). Then
//   M(x) vdot + h(x, v) = J_q^T (Q_a - F_act) - J_alpha^T tau_alpha - J_beta^T tau_beta,
//   M = sum_b J_b^T diag(m_b 1, I_b) J_b,
//   h = sum_b J_b^T [ m_b (bias_v,b - g) ; I_b bias_w,b + w_b x I_b w_b ],
// with bias_b = (d/dt J_b) v, evaluated by a central difference of J_b(x(t)) v along the
// constant-twist rigid motion x(t) (exact motion of the pose; truncation O(h^2) at h = 1e-6 s).
// J_q = d qdot_a / d v (the actuator Jacobian), J_alpha and J_beta the passive joint rates.
//
// Nothing here allocates (fixed-size Eigen only); every function may run once per control cycle.
#pragma once

#include <array>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace hexapod_plant {

using Vec3 = Eigen::Vector3d;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat3 = Eigen::Matrix3d;
using Mat6 = Eigen::Matrix<double, 6, 6>;

constexpr int kStruts = 6;
constexpr int kBodies = 1 + 2 * kStruts;  ///< platform, then stator j, slider j for j = 1..6

struct Geometry {
  double r_b = 0.30;     ///< radius of the base joints [m]
  double r_p = 0.12;     ///< radius of the platform joints [m]
  double z_home = 0.45;  ///< home height of P's origin [m]
  std::array<double, kStruts> b_angle_deg{-12.0, 12.0, 108.0, 132.0, 228.0, 252.0};
  std::array<double, kStruts> p_angle_deg{-48.0, 48.0, 72.0, 168.0, 192.0, 288.0};
  double stroke_min = 0.35;  ///< [m]
  double stroke_max = 0.65;  ///< [m]
};

struct MassModel {
  double m_p = 4.0;                  ///< platform mass [kg]
  Vec3 com_p{0.0, 0.0, -0.02};       ///< platform centre of mass in P [m]
  Vec3 inertia_p{0.04, 0.04, 0.07};  ///< platform inertia about its CoM, diagonal in P
  double m_stator = 1.5;             ///< [kg]
  double stator_com = 0.10;          ///< CoM distance from the base joint along the strut [m]
  double stator_it = 0.006;          ///< transverse inertia about the CoM [kg m^2]
  double stator_ia = 0.0005;         ///< axial inertia [kg m^2]
  double m_slider = 0.8;             ///< [kg]
  double slider_com = 0.12;          ///< CoM distance short of the platform joint [m]
  double slider_it = 0.003;          ///< [kg m^2]
  double slider_ia = 0.0002;         ///< [kg m^2]
};

/// (33)-(34) with Table 1 (k = 1..14: f1_alpha, f1_beta, f1_1..6, f2_1..6).
struct Friction {
  bool enabled = true;
  double f1_alpha = 0.654;  ///< dry friction of every alpha joint [N m]
  double f1_beta = 0.675;   ///< dry friction of every beta joint [N m]
  std::array<double, kStruts> f1{8.148, 5.288, 16.574, 7.743, 6.295, 9.525};     ///< dry [N]
  std::array<double, kStruts> f2{18.774, 16.092, 4.428, 17.444, 17.915, 3.454};  ///< [N s/m]
  double width_lin = 1e-3;  ///< sgn(q) ~ tanh(q / width) for the actuators [m/s]
  double width_ang = 1e-2;  ///< ... and for the passive joints [rad/s]
};

struct Params {
  Geometry geometry{};
  MassModel mass{};
  Friction friction{};
  double gravity = 9.81;  ///< along -z of B [m/s^2]
};

/// ZYX Euler angles (yaw, pitch, roll) <-> rotation matrix R = Rz(yaw) Ry(pitch) Rx(roll).
[[nodiscard]] Mat3 rotation_zyx(double yaw, double pitch, double roll);
[[nodiscard]] Vec3 zyx_from_rotation(const Mat3& R);

/// Everything that depends on the pose only.
struct PoseKinematics {
  Mat3 R = Mat3::Identity();
  Vec3 r = Vec3::Zero();
  Vec3 com_p = Vec3::Zero();        ///< R * com_p (platform CoM relative to P's origin, in B)
  Mat3 inertia_p = Mat3::Zero();    ///< platform inertia about its CoM, in B
  std::array<Vec3, kStruts> b{};    ///< base joints
  std::array<Vec3, kStruts> s{};    ///< R * pP_j
  std::array<Vec3, kStruts> u{};    ///< strut unit vectors
  std::array<Vec3, kStruts> a{};    ///< alpha axes
  std::array<Vec3, kStruts> e_r{};  ///< radial base directions
  std::array<Vec3, kStruts> c{};    ///< beta axes
  Vec6 length = Vec6::Zero();
  Vec6 alpha = Vec6::Zero();
  Vec6 beta = Vec6::Zero();
};

/// Velocities of every body and joint for one twist (linear in the twist).
struct BodyVelocities {
  std::array<Vec3, kBodies> v{};  ///< centre-of-mass velocities
  std::array<Vec3, kBodies> w{};  ///< angular velocities
  Vec6 length_rate = Vec6::Zero();
  Vec6 alpha_rate = Vec6::Zero();
  Vec6 beta_rate = Vec6::Zero();
};

/// Terms of the equations of motion at one state (see the top of this file).
struct Dynamics {
  Mat6 M = Mat6::Zero();
  Vec6 h = Vec6::Zero();   ///< velocity products and gravity
  Mat6 Jq = Mat6::Zero();  ///< actuator Jacobian: qdot_a = Jq v
  Mat6 Ja = Mat6::Zero();  ///< alphadot = Ja v
  Mat6 Jb = Mat6::Zero();  ///< betadot = Jb v
  BodyVelocities vel{};
};

class Hexapod {
 public:
  explicit Hexapod(const Params& p = Params{});

  [[nodiscard]] const Params& params() const { return p_; }

  [[nodiscard]] PoseKinematics kinematics(const Mat3& R, const Vec3& r) const;
  [[nodiscard]] BodyVelocities velocities(const PoseKinematics& k, const Vec6& v) const;
  [[nodiscard]] Dynamics dynamics(const Mat3& R, const Vec3& r, const Vec6& v) const;

  /// Friction mapped to generalised forces (the right-hand side's friction part, sign: it is
  /// subtracted): J_q^T F_act + J_alpha^T tau_alpha + J_beta^T tau_beta.
  [[nodiscard]] Vec6 friction_generalised(const Dynamics& d) const;
  /// Actuator friction forces F_act (33) and the passive joint torques at the state of `d`.
  [[nodiscard]] Vec6 actuator_friction(const Dynamics& d) const;

  /// Twist derivative for actuator forces Q (forward dynamics).
  [[nodiscard]] Vec6 acceleration(const Mat3& R, const Vec3& r, const Vec6& v, const Vec6& Q) const;

  /// Actuator forces that produce the acceleration a = dv/dt (inverse dynamics; friction of the
  /// state added when `with_friction`).
  [[nodiscard]] Vec6 inverse_dynamics(const Mat3& R, const Vec3& r, const Vec6& v, const Vec6& a,
                                      bool with_friction) const;

  /// Kinetic and potential energy (potential zero at z = 0).
  [[nodiscard]] double kinetic_energy(const Mat3& R, const Vec3& r, const Vec6& v) const;
  [[nodiscard]] double potential_energy(const Mat3& R, const Vec3& r) const;

  /// Forward kinematics: the pose with the given strut lengths, Newton's method on the pose from
  /// the initial guess (R, r), updated in place. Returns the iterations used, or -1 when it did
  /// not converge to |length error| < tol within max_iter.
  int forward_kinematics(const Vec6& lengths, Mat3& R, Vec3& r, double tol = 1e-12,
                         int max_iter = 30) const;

 private:
  /// kinematics(); without `complete` only what velocities() reads (no beta, no inertia_p).
  void pose_kinematics(const Mat3& R, const Vec3& r, bool complete, PoseKinematics& k) const;

  Params p_;
  std::array<Vec3, kStruts> b_{};    ///< base joints in B
  std::array<Vec3, kStruts> pp_{};   ///< platform joints in P
  std::array<Vec3, kStruts> a_{};    ///< alpha axes (constant)
  std::array<Vec3, kStruts> e_r_{};  ///< radial base directions (constant)
};

/// Plant state: platform position, orientation (unit quaternion, P in B) and twist.
struct State {
  Vec3 r{0.0, 0.0, 0.45};
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  Vec6 v = Vec6::Zero();
};

/// One classical RK4 step of length h with constant actuator forces Q.
void step_rk4(const Hexapod& model, State& s, const Vec6& Q, double h);

/// Pose vector x = (r, yaw, pitch, roll) of a state, and a state at rest from one.
[[nodiscard]] Vec6 pose_vector(const State& s);
[[nodiscard]] State state_from_pose(const Vec6& x, const Vec6& v = Vec6::Zero());

/// Inverse dynamics for the firmware owner's agreement test: the six actuator forces Q_a [N]
/// for the pose x = (r [m], yaw, pitch, roll [rad], ZYX), the twist v = (rdot [m/s], omega in B
/// [rad/s]) and its time derivative a = (rddot [m/s^2], omegadot in B [rad/s^2]), with the model
/// `p` (mass model, gravity; friction of (33)-(34) with the state's velocities when
/// `with_friction`, smoothed sign as in the plant).
[[nodiscard]] Vec6 inverse_dynamics(const Params& p, const Vec6& x, const Vec6& v, const Vec6& a,
                                    bool with_friction = false);
/// The same with the default (contract) parameters.
[[nodiscard]] Vec6 inverse_dynamics(const Vec6& x, const Vec6& v, const Vec6& a,
                                    bool with_friction = false);

}  // namespace hexapod_plant

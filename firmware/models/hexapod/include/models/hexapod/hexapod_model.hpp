// The firmware's model of the seed 003 hexapod (a PaLiDA-like 6-6 Stewart platform with linear
// direct drives): inverse kinematics, the Jacobian, and the actuator-space dynamics in
// linear-in-parameters form A(x, v, a) p (seed 003 (10)) with the friction regressor A_f
// ((33)-(34)), both meant to be evaluated on the desired motion only (11).
//
// Frames (the hexapod contract): base frame B, z up, gravity -9.81 m/s^2 along z; platform frame
// P at the centre of the platform joints. Pose x = (position o of P in B, rotation R of P in B);
// twist v = (do/dt, omega), both in B; acceleration a = dv/dt (not the Euler-rate derivative).
// Strut j runs from the base joint b_j (universal, axes alpha and beta) to the platform joint
// p_j = o + R pP_j (spherical). Actuator coordinate q_a,j = |p_j - b_j|, force Q_a,j along the
// unit vector u_j (positive extends).
//
// Jacobian. The paper's J = dv/dq_a. The model forms its inverse, the strut-velocity map
//   qdot_a = K v,  K row j = [u_j^T, (r_j x u_j)^T],  r_j = R pP_j,
// and never inverts it explicitly: J^T w = K^-T w is an LU solve with K^T (fixed size).
// Actuator accelerations: qddot_a,j = u_j . l''_j + (|l'_j|^2 - (u_j . l'_j)^2) / q_a,j with
// l'_j = do/dt + omega x r_j and l''_j = a_o + alpha x r_j + omega x (omega x r_j).
//
// Rigid-body parameters (10): the simplification. The platform has the 10 standard inertial
// parameters p = [m, m c_x, m c_y, m c_z, I_xx, I_xy, I_xz, I_yy, I_yz, I_zz] (first moment in P,
// inertia about P's origin, in P). The two bodies of strut j are replaced by one point mass m_l,j
// at its platform joint (a point fixed in P, so it only adds to the platform's 10 parameters):
// the strut's effective mass for a transverse motion of the platform joint at the home length
// q0_j, where both bodies turn about the base joint,
//   m_l,j = (I_st + m_st s_st^2 + I_sl + m_sl (q0_j - d_sl)^2) / q0_j^2
// (stator centre s_st from the base joint, slider centre d_sl short of the platform joint,
// transverse inertias I_st, I_sl). Neglected: the change of m_l with the strut length, the
// axial/transverse difference (axially the slider moves with its full mass m_sl), the strut
// bodies' own gravity moments and their spin. For struts with the masses at the joints and no
// inertia (stator at the base joint, slider at the platform joint) m_l = m_sl and the model is
// exact; with the contract's struts m_l = 0.56 kg (of 0.8 kg) and the residual against the
// plant's full dynamics is measured in tests/hexapod/plant_agreement_test.cpp (not hidden).
//   wrench at o (force, moment, in B) needed for the motion:
//     F = m (a_o - g) + ([alpha]x + [omega]x^2) R h
//     N = R (I_P alpha_P + omega_P x I_P omega_P) + (R h) x (a_o - g),  h = m c_P,
//   (omega_P = R^T omega, alpha_P = R^T alpha), linear in p: w = W(x, v, a) p; the actuator forces
//   follow from the power balance Q^T qdot_a = w^T v: K^T Q = w, so A(x, v, a) = K^-T W.
//
// Friction parameters (14), Table 1 order: p_f = [f1_alpha, f1_beta, f1_1..f1_6, f2_1..f2_6].
//   (33): every joint i: Q_f,i = f1_i sgn(qdot_i) + f2_i qdot_i (the passive joints dry only);
//   (34): F_a = (d qdot / d qdot_a)^T Q_f = A_f p_f. Passive joint rates from the strut kinematics:
//   with the alpha axis a_j = (-sin b_j, cos b_j, 0) and the beta axis e_b = (u x a)/|u x a|
//   (perpendicular to alpha and to the strut), the strut turns with omega_s = alphadot a +
//   betadot e_b and du/dt = omega_s x u = (1 - u u^T) l' / q, which gives
//     alphadot_j = -((u_j x a_j) . l'_j) / (q_j |u_j x a_j|^2),  betadot_j = ((e_b x u_j) . l'_j) /
//     q_j.
//   Both are linear in the twist (rows g_alpha,j, g_beta,j); their map to the actuators is J^T g.
//   The sign convention of alpha and beta does not matter: sgn(qdot_i) (d qdot_i / d qdot_a) is
//   the same for either sign. sgn(0) = 0.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <array>
#include <cstddef>

namespace models::hexapod {

inline constexpr int kStruts = 6;
inline constexpr int kRigidParams = 10;
inline constexpr int kFrictionParams = 14;
inline constexpr double kGravity = 9.81;

// Scalar type S (issue 8): every type below is a template on S with the old name its double
// instantiation (bit-identical); the geometry, mass and friction descriptions and the parameter
// functions stay double (the runtime boundary), a float model is cast from them.
template <class S>
using Vec3T = Eigen::Matrix<S, 3, 1>;
template <class S>
using Vec6T = Eigen::Matrix<S, 6, 1>;
template <class S>
using Mat3T = Eigen::Matrix<S, 3, 3>;
template <class S>
using Mat6T = Eigen::Matrix<S, 6, 6>;
template <class S>
using RigidParamsT = Eigen::Matrix<S, kRigidParams, 1>;
template <class S>
using FrictionParamsT = Eigen::Matrix<S, kFrictionParams, 1>;
template <class S>
using RigidRegressorT = Eigen::Matrix<S, 6, kRigidParams>;
template <class S>
using FrictionRegressorT = Eigen::Matrix<S, 6, kFrictionParams>;

using Vec3 = Vec3T<double>;
using Vec6 = Vec6T<double>;
using Mat3 = Mat3T<double>;
using Mat6 = Mat6T<double>;
using RigidParams = RigidParamsT<double>;
using FrictionParams = FrictionParamsT<double>;
using RigidRegressor = RigidRegressorT<double>;
using FrictionRegressor = FrictionRegressorT<double>;

/// Geometry (contract defaults).
struct Geometry {
  double r_b = 0.30;     ///< base joint circle radius [m]
  double r_p = 0.12;     ///< platform joint circle radius [m]
  double z_home = 0.45;  ///< home height of P's origin [m]
  std::array<double, kStruts> b_angle_deg = {-12, 12, 108, 132, 228, 252};
  std::array<double, kStruts> p_angle_deg = {-48, 48, 72, 168, 192, 288};
};

/// Mass model (contract defaults).
struct MassModel {
  double m_p = 4.0;     ///< platform mass [kg]
  double com_px = 0.0;  ///< platform centre of mass in P [m]
  double com_py = 0.0;
  double com_pz = -0.02;
  double ixx_p = 0.04;  ///< platform inertia about its centre of mass, in P
  double iyy_p = 0.04;
  double izz_p = 0.07;
  double m_stator = 1.5;     ///< stator mass [kg]
  double stator_com = 0.10;  ///< its centre's distance from the base joint [m]
  double stator_it = 0.006;  ///< its transverse inertia about its centre [kg m^2]
  double m_slider = 0.8;     ///< slider mass [kg]
  double slider_com = 0.12;  ///< its centre's distance short of the platform joint [m]
  double slider_it = 0.003;  ///< its transverse inertia about its centre [kg m^2]
};

/// Friction (Table 1: the identified estimate p_f_hat).
struct FrictionModel {
  double f1_alpha = 0.654;  ///< dry friction of every alpha joint [N m]
  double f1_beta = 0.675;   ///< dry friction of every beta joint [N m]
  std::array<double, kStruts> f1 = {8.148, 5.288, 16.574, 7.743, 6.295, 9.525};     ///< [N]
  std::array<double, kStruts> f2 = {18.774, 16.092, 4.428, 17.444, 17.915, 3.454};  ///< [N s/m]
};

/// Joint positions: base joints b_j in B, platform joints pP_j in P, alpha axes in B.
template <class S>
struct KinematicsT {
  S z_home = S(0.45);  ///< home height (the strut lengths q0_j of the lumped masses)
  std::array<Vec3T<S>, kStruts> b;
  std::array<Vec3T<S>, kStruts> pp;
  std::array<Vec3T<S>, kStruts> alpha_axis;

  /// The same joints in scalar type T (each coordinate rounded once).
  template <class T>
  [[nodiscard]] KinematicsT<T> cast() const {
    KinematicsT<T> k;
    k.z_home = static_cast<T>(z_home);
    for (std::size_t j = 0; j < kStruts; ++j) {
      k.b[j] = b[j].template cast<T>();
      k.pp[j] = pp[j].template cast<T>();
      k.alpha_axis[j] = alpha_axis[j].template cast<T>();
    }
    return k;
  }
};

template <class S>
struct PoseT {
  Vec3T<S> o = Vec3T<S>::Zero();
  Mat3T<S> r = Mat3T<S>::Identity();
};

/// A motion sample: pose, twist (do/dt, omega) and its time derivative, all in B.
template <class S>
struct MotionT {
  PoseT<S> x;
  Vec6T<S> v = Vec6T<S>::Zero();
  Vec6T<S> a = Vec6T<S>::Zero();
};

/// Everything the laws need from one model evaluation (preallocated by the caller).
template <class S>
struct EvaluationT {
  Vec6T<S> q = Vec6T<S>::Zero();      ///< strut lengths [m]
  Vec6T<S> qd = Vec6T<S>::Zero();     ///< strut velocities K v [m/s]
  Vec6T<S> qdd = Vec6T<S>::Zero();    ///< strut accelerations [m/s^2]
  std::array<Vec3T<S>, kStruts> u{};  ///< strut unit vectors
  std::array<Vec3T<S>, kStruts> r{};  ///< R pP_j
  Mat6T<S> k = Mat6T<S>::Zero();      ///< qdot_a = K v (the inverse of the paper's J)
  RigidRegressorT<S> a = RigidRegressorT<S>::Zero();         ///< A(x, v, a) of (10)
  FrictionRegressorT<S> af = FrictionRegressorT<S>::Zero();  ///< A_f(x, v, a) of (34)
  Vec6T<S> alpha_rate = Vec6T<S>::Zero();  ///< passive joint rates alphadot_j [rad/s]
  Vec6T<S> beta_rate = Vec6T<S>::Zero();   ///< betadot_j [rad/s]
  bool valid = false;  ///< false when K is (near) singular or a strut is degenerate
};

using Kinematics = KinematicsT<double>;
using Pose = PoseT<double>;
using Motion = MotionT<double>;
using Evaluation = EvaluationT<double>;

/// The 10 rigid-body parameters identified against the machine (the image's default p_hat,
/// model.p_hat_identified = 1): least squares of A(x, v, a) against the actuator forces of the
/// simulated machine (plant_sim/hexapod_plant's inverse dynamics, noise-free) along a periodic
/// exciting trajectory, Table 1's friction subtracted. Method, trajectory and the check that
/// these numbers are its result: tests/hexapod/identification.hpp and identification_test.cpp.
/// Order as RigidParams: m, m c_x, m c_y, m c_z, I_xx, I_xy, I_xz, I_yy, I_yz, I_zz (in P).
inline constexpr std::array<double, kRigidParams> kIdentifiedRigidParams = {
    7.574057362,      -0.0002065327939, -0.001533328195, -0.04983710626, 0.07605300722,
    -0.0007027315545, -0.0005646509868, 0.07758112838,   0.001465964398, 0.123226848};

[[nodiscard]] Kinematics make_kinematics(const Geometry& g);
/// Rotation Rz(yaw) Ry(pitch) Rx(roll).
[[nodiscard]] Mat3 rotation_zyx(double yaw, double pitch, double roll);
/// The 10 rigid-body parameters of the documented simplification.
[[nodiscard]] RigidParams rigid_parameters(const MassModel& m, const Kinematics& k);
/// The lumped strut mass m_l,j at the platform joint (see the top of the file).
[[nodiscard]] double lumped_strut_mass(const MassModel& m, const Kinematics& k, int j);
/// Table 1 order: f1_alpha, f1_beta, f1_1..6, f2_1..6.
[[nodiscard]] FrictionParams friction_parameters(const FrictionModel& f);

/// Strut lengths, unit vectors and r_j of a pose (inverse kinematics).
template <class S>
void inverse_kinematics(const KinematicsT<S>& k, const PoseT<S>& x, Vec6T<S>& q,
                        std::array<Vec3T<S>, kStruts>& u, std::array<Vec3T<S>, kStruts>& r);
/// Strut velocity map K (qdot_a = K v) from unit vectors and r_j.
template <class S>
void strut_velocity_map(const std::array<Vec3T<S>, kStruts>& u,
                        const std::array<Vec3T<S>, kStruts>& r, Mat6T<S>& k);

/// Full evaluation on one motion sample: IK, K, actuator velocities and accelerations, the rigid
/// regressor A (6 x 10) and the friction regressor A_f (6 x 14). No allocation.
template <class S>
void evaluate(const KinematicsT<S>& k, const MotionT<S>& m, EvaluationT<S>& out);

/// Rigid-body wrench regressor W (6 x 10) at P's origin (force, moment in B): w = W p.
template <class S>
void wrench_regressor(const MotionT<S>& m, RigidRegressorT<S>& w);

// Instantiated for double and float in hexapod_model.cpp.
extern template void inverse_kinematics<double>(const Kinematics&, const Pose&, Vec6&,
                                                std::array<Vec3, kStruts>&,
                                                std::array<Vec3, kStruts>&);
extern template void strut_velocity_map<double>(const std::array<Vec3, kStruts>&,
                                                const std::array<Vec3, kStruts>&, Mat6&);
extern template void evaluate<double>(const Kinematics&, const Motion&, Evaluation&);
extern template void wrench_regressor<double>(const Motion&, RigidRegressor&);

}  // namespace models::hexapod

// The firmware's model of the vertical 2-link arm of seed 000 (Chen & Peng), from the nominal
// parameters the controller believes in. Written from the seed's Appendix, independently of the
// plant simulator (plant_sim/mechanics), so that a modelling error shows up as tracking error.
//
// Conventions (seed 000, Fig. 3 and Appendix): the arm moves in the vertical x-y plane with y
// up and gravity g along -y; q1 is the angle of link 1 from the horizontal x axis
// (counter-clockwise positive), q2 the angle of link 2 relative to link 1. Links are uniform
// rods: centre of mass at lc_i = l_i / 2, inertia about it I_i = m_i l_i^2 / 12 (Appendix).
//
// Dynamics (seed 000 eq. (1)): M(q) qdd + C(q, qd) qd + G(q) = tau (- friction), with
// (Appendix; the printed "+ l1 + l2" in M11 and "+ l2" in M12, M21, M22 are the link inertias
// I1 + I2 and I2: an inertia must be added there for the units to agree):
//   M11 = m1 lc1^2 + m2 (l1^2 + lc2^2 + 2 l1 lc2 cos q2) + I1 + I2
//   M12 = M21 = m2 (l1 lc2 cos q2 + lc2^2) + I2
//   M22 = m2 lc2^2 + I2
//   C   = [ -2 h qd2   -h qd2 ]      h = m2 l1 lc2 sin q2
//         [   h qd1       0   ]
//   G   = [ m1 g lc1 cos q1 + m2 g (l1 cos q1 + lc2 cos(q1 + q2)) ]
//         [ m2 g lc2 cos(q1 + q2)                                 ]
// Forward kinematics (eq. (2), Appendix h(theta)): x = l1 cos q1 + l2 cos(q1 + q2),
// y = l1 sin q1 + l2 sin(q1 + q2).
// Scalar type (issue 8): the model is templated on its scalar S (double, or float for an MCU with
// a single-precision FPU); Arm2Model, Arm2Data and the functions on them are the double
// instantiation, as before. The parameters stay double (configuration); a float model is the
// double one rounded once (cast_model), so that both evaluate the same nominal arm. Both
// instantiations are compiled in arm2_model.cpp (no definitions in this header).
#pragma once

#include <type_traits>

#include <Eigen/Core>

namespace models {

template <class S>
using Vec2T = Eigen::Matrix<S, 2, 1>;
template <class S>
using Mat2T = Eigen::Matrix<S, 2, 2>;

/// Nominal parameters (seed 000 Section 5: m^1 = 7.8 kg, m^2 = 0.37 kg; lengths of the true arm).
struct Arm2Params {
  double m1 = 7.8;   ///< link 1 mass [kg]
  double m2 = 0.37;  ///< link 2 mass [kg]
  double l1 = 0.25;  ///< link 1 length [m]
  double l2 = 0.21;  ///< link 2 length [m]
  double g = 9.81;   ///< gravity [m/s^2]
};

/// Constant model: the parameters and the terms derived from them.
template <class S>
struct Arm2ModelT {
  S m1 = S(0);
  S m2 = S(0);
  S l1 = S(0);
  S l2 = S(0);
  S lc1 = S(0);  ///< l1 / 2
  S lc2 = S(0);  ///< l2 / 2
  S i1 = S(0);   ///< m1 l1^2 / 12
  S i2 = S(0);   ///< m2 l2^2 / 12
  S g = S(0);
};
using Arm2Model = Arm2ModelT<double>;

[[nodiscard]] Arm2Model make_arm2_model(const Arm2Params& p);
/// The double model with every term rounded to S (the identity for S = double).
template <class S>
[[nodiscard]] Arm2ModelT<S> cast_model(const Arm2Model& m);

/// Scratch of the model functions (preallocated by the owner, written by them).
template <class S>
struct Arm2DataT {
  Mat2T<S> mass = Mat2T<S>::Zero();
  Vec2T<S> gravity = Vec2T<S>::Zero();
  Vec2T<S> coriolis = Vec2T<S>::Zero();  ///< C(q, qd) qd
};
using Arm2Data = Arm2DataT<double>;

// S is deduced from the model alone (the vector arguments convert, as with the non-template
// functions these were).
template <class S>
using Vec2Arg = std::type_identity_t<Vec2T<S>>;

/// G(q) into data.gravity [N*m].
template <class S>
const Vec2T<S>& compute_gravity(const Arm2ModelT<S>& m, Arm2DataT<S>& data, const Vec2Arg<S>& q);
/// M(q) into data.mass [kg*m^2] (symmetric).
template <class S>
const Mat2T<S>& compute_mass_matrix(const Arm2ModelT<S>& m, Arm2DataT<S>& data,
                                    const Vec2Arg<S>& q);
/// C(q, qd) qd into data.coriolis [N*m].
template <class S>
const Vec2T<S>& compute_coriolis(const Arm2ModelT<S>& m, Arm2DataT<S>& data, const Vec2Arg<S>& q,
                                 const Vec2Arg<S>& qd);
/// End-effector position (x, y) [m].
template <class S>
[[nodiscard]] Vec2T<S> forward_kinematics(const Arm2ModelT<S>& m, const Vec2Arg<S>& q);

}  // namespace models

// The firmware's LWR4+ model (models/lwr4.hpp, seed 004's arm) in float beside double (issue 8,
// item 3): forward kinematics, the tool Jacobian, gravity torques and the joint-space inertia of
// ModelT<float> (the double model rounded by Model::cast<float>()) against ModelT<double>, at
// random joint angles within the limits, rounded to float first so that both see the same q.
// The double results are the reference (their error ~1e-16 is negligible here). u = 2^-24.
//
// Bounds (Frobenius norms; fl(A B) - A B has ||.||_F <= gamma_3 ||A||_F ||B||_F for 3 x 3
// factors, and a rotation has ||R||_F = sqrt(3), so one product of rotations rounds by at most
// 3u * 3 = 9u; rotations do not amplify an error already there):
//   one DH step's rotation: entries ct, st (1u each from cos, sin) and products of two of them
//     (2u + the float's cos(alpha) = -4.4e-8 = 0.73u where double's is 6e-17 for alpha = pi/2):
//     at most 3u on each of 9 entries, ||.||_F <= 9u. With the product 9u: 18u per joint, 7
//     joints and the tool's rotation (9u more): ||dR_tool||_F <= 7 * 18u + 9u + 9u = 144u.
//   tool position: o_{k+1} = o_k + R_k p_k with |p_k| = d_k, sum d_k = 1.1785 m: each term
//     carries ||dR_k|| d_k <= 144u d_k, its own rounding 3u d_k and the addition u |o| <= 1.18u m
//     per joint: |dp| <= 1.1785 (144 + 3) u + 7 * 1.18u = 182u m.
//   Jacobian column [z x (p - o); z]: |dz| <= 144u, |d(p - o)| <= 2 * 182u, |p - o| <= 1.18 m:
//     |d col| <= 144u * 1.18 + 364u + 2u (cross product rounding on terms <= 1.18) = 536u.
//   gravity torque: tau = sum_l m_l Jv_l(c_l)^T (-g) with Jv_l like the Jacobian above (536u per
//     column, c_l a point like p): |dtau_i| <= sum_l m_l 9.81 (536u + 3u) = 17.5 kg 9.81 539u
//     = 9.3e4 u N m (plus the rounding of the masses, 1u relative each, inside it).
//   inertia: m Jv^T Jv + Jw^T R I R^T Jw; |Jv| <= 1.18 m per column, |dJv| <= 536u per column:
//     |d(m Jv^T Jv)_ij| <= m (2 * 1.18 * 536u + 7 * 1.18^2 u) = m 1.3e3 u; the rotational part
//     with |I| <= 0.02 kg m^2 adds m-independent 0.02 * (4 * 144u + 9u) < 12u. Sum over the
//     links (17.5 kg): 2.3e4 u kg m^2.
// These are worst cases over every rounding; the measured maxima (printed; 6.3u, 2.6u m, 4.8u,
// 186u N m, 18u kg m^2) are 20 to 1300 times below them. The float path really rounds in float: its
// results differ from double.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <type_traits>
#include <utility>

#include "models/lwr4.hpp"

namespace {

namespace lwr4 = models::lwr4;
constexpr double kU = 0x1p-24;

lwr4::JointVector random_q(std::mt19937& rng, const lwr4::Model& m) {
  lwr4::JointVector q;
  for (int i = 0; i < lwr4::kDof; ++i) {
    q(i) = std::uniform_real_distribution<double>(m.q_min(i), m.q_max(i))(rng);
  }
  return q.cast<float>().cast<double>();
}

TEST(Lwr4Scalar, FloatModelIsFloat) {
  static_assert(
      std::is_same_v<decltype(lwr4::make_lwr4_model().cast<float>()), lwr4::ModelT<float>>);
  static_assert(
      std::is_same_v<decltype(lwr4::gravity_torque(std::declval<const lwr4::ModelT<float>&>(),
                                                   std::declval<lwr4::DataT<float>&>(),
                                                   lwr4::JointVectorT<float>())),
                     lwr4::JointVectorT<float>>);
  SUCCEED();
}

TEST(Lwr4Scalar, FloatAgainstDoubleWithinDerivedBounds) {
  const lwr4::Model md = lwr4::make_lwr4_model();
  const lwr4::ModelT<float> mf = md.cast<float>();
  lwr4::Data dd;
  lwr4::DataT<float> df;
  std::mt19937 rng(21);
  double e_r = 0.0;
  double e_p = 0.0;
  double e_j = 0.0;
  double e_g = 0.0;
  double e_m = 0.0;
  bool differs = false;
  for (int n = 0; n < 500; ++n) {
    const lwr4::JointVector q = random_q(rng, md);
    const lwr4::JointVectorT<float> qf = q.cast<float>();
    lwr4::forward_kinematics(md, dd, q);
    lwr4::forward_kinematics(mf, df, qf);
    e_r = std::max(e_r, (df.r_tool.cast<double>() - dd.r_tool).norm());
    e_p = std::max(e_p, (df.p_tool.cast<double>() - dd.p_tool).norm());
    lwr4::Jacobian jd;
    lwr4::JacobianT<float> jf;
    lwr4::tool_jacobian(dd, jd);
    lwr4::tool_jacobian(df, jf);
    e_j = std::max(e_j, (jf.cast<double>() - jd).colwise().norm().maxCoeff());
    const lwr4::JointVector gd = lwr4::gravity_torque(md, dd, q);
    const lwr4::JointVectorT<float> gf = lwr4::gravity_torque(mf, df, qf);
    e_g = std::max(e_g, (gf.cast<double>() - gd).cwiseAbs().maxCoeff());
    if (gf.cast<double>() != gd) differs = true;
    lwr4::JointMatrix mmd;
    lwr4::JointMatrixT<float> mmf;
    lwr4::mass_matrix(md, dd, q, mmd);
    lwr4::mass_matrix(mf, df, qf, mmf);
    e_m = std::max(e_m, (mmf.cast<double>() - mmd).cwiseAbs().maxCoeff());
  }
  std::printf(
      "LWR4+ float vs double: R_tool %.1f u (bound 144), p_tool %.1f u m (182), J column %.1f u "
      "(536), gravity %.1f u N m (9.3e4), inertia %.1f u kg m^2 (2.3e4)\n",
      e_r / kU, e_p / kU, e_j / kU, e_g / kU, e_m / kU);
  EXPECT_TRUE(differs);
  EXPECT_LE(e_r, 144.0 * kU);
  EXPECT_LE(e_p, 182.0 * kU);
  EXPECT_LE(e_j, 536.0 * kU);
  EXPECT_LE(e_g, 9.3e4 * kU);
  EXPECT_LE(e_m, 2.3e4 * kU);
}

TEST(Lwr4Scalar, LimitsInFloat) {
  const lwr4::ModelT<float> mf = lwr4::make_lwr4_model().cast<float>();
  lwr4::JointVectorT<float> q = lwr4::JointVectorT<float>::Zero();
  EXPECT_TRUE(lwr4::within_limits(mf, q));
  q(1) = 2.2F;  // 126 deg > 120 deg
  EXPECT_FALSE(lwr4::within_limits(mf, q));
  EXPECT_EQ(lwr4::clamp_to_limits(mf, q)(1), mf.q_max(1));
}

}  // namespace

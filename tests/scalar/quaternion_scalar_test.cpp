// The quaternion and pose tools of seed 004 (math/quaternion.hpp, math/se3.hpp) in float beside
// double (issue 8, item 3; the first step towards the virtual-constraint law in float).
//
// Inputs: unit quaternions and unit axes drawn from a fixed-seed generator, rounded to float
// first so that both instantiations see the same numbers; the double results are the reference
// (their own error, ~1e-16, is negligible at float's scale). u = 2^-24.
//
// Bounds (standard rounding analysis, |fl(sum_{i<=n} a_i b_i) - sum a_i b_i| <= gamma_n
// sum |a_i b_i|, gamma_n = n u / (1 - n u)):
//   quat_multiply: each component of Q2 * Q1 is a signed sum of 4 products of one component of
//     Q2 and one of Q1, so sum |a_i b_i| <= |Q2| |Q1| = 1 (Cauchy-Schwarz); the cross product and
//     the sums of eta2 eps1 + eta1 eps2 + eps2 x eps1 take 4 additions at most: gamma_4 <= 4.01u.
//   quat_to_rotation: 1 - 2 (y^2 + z^2) and 2 (xy - wz): 2 products, 2 additions, times 2 (exact):
//     3 roundings on terms of size <= 1, plus 1 on the subtraction from 1: 2 (3u) + u = 7u.
//   rotation_to_quat of quat_to_rotation(Q) gives +-Q back: the rotation's entries carry 7u
//     (above) and rotation_to_quat divides differences of two entries by s >= 2 (s = 4 eta on
//     the branch taken, eta >= 1/2) then normalises: 7u + 7u over s (<= 7u) plus the sqrt, the
//     division and the normalisation (3u, 2u, 3u): 22u on each component.
//   great_circle_nearest: 2 atan2(a, b) with a = dQ0^T Q1, b = Q0^T Q1 sums of ~16 products of
//     unit-size terms (J_Q0 w first: 3 products, 2 additions); atan2's sensitivity is 1 /
//     sqrt(a^2 + b^2) <= 1 / rho; rho >= 0.3 in the draws (asserted): |d gamma| <= 2 (20u / rho
//     + u) <= 140u rad.
//   quat_exp_jacobian across its float switch a = 0.02 (SmallArg<float>): the series' truncation
//     a^2/960 = 4.2e-7 on c, times |phi|^2 = 4e-4 in the entry c phi phi^T: 1.7e-10, plus
//     rounding of entries of size 1/2: 4u. Asserted 8u absolute on each entry, for a from 1e-6
//     to 0.2 (both branches; the direct formula in float loses 2^-24/a^2 relative to c, i.e.
//     u |phi|^2 / a^2 = u on the entry).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <type_traits>

#include "math/quaternion.hpp"
#include "math/se3.hpp"

namespace {

constexpr double kU = 0x1p-24;

struct Draw {
  math::Quat q;
  math::Vec3 w;
};

// A unit quaternion and a unit axis, rounded to float and renormalised in double (the float
// rounding of the unit vector is then the input both paths share).
Draw draw(std::mt19937_64& gen) {
  std::normal_distribution<double> n(0.0, 1.0);
  math::Quat q(n(gen), n(gen), n(gen), n(gen));
  q = q.normalized().cast<float>().cast<double>();
  math::Vec3 w(n(gen), n(gen), n(gen));
  w = w.normalized().cast<float>().cast<double>();
  return {q, w};
}

TEST(QuaternionScalar, FloatResultsAreFloat) {
  static_assert(std::is_same_v<decltype(math::quat_multiply<float>(math::QuatT<float>(),
                                                                   math::QuatT<float>())),
                               math::QuatT<float>>);
  static_assert(
      std::is_same_v<decltype(math::great_circle_nearest<float>(
                         math::QuatT<float>(), math::QuatT<float>(), math::Vec3T<float>())),
                     float>);
  static_assert(
      std::is_same_v<decltype(math::compose<float>(math::PoseT<float>(), math::PoseT<float>())),
                     math::PoseT<float>>);
  SUCCEED();
}

TEST(QuaternionScalar, DoubleNamesAreTheDoubleTemplate) {
  // The untemplated names call the S = double template: identical to the last bit.
  std::mt19937_64 gen(11);
  for (int i = 0; i < 200; ++i) {
    const Draw a = draw(gen);
    const Draw b = draw(gen);
    EXPECT_EQ(math::quat_multiply(a.q, b.q), math::quat_multiply<double>(a.q, b.q));
    EXPECT_EQ(math::quat_to_rotation(a.q), math::quat_to_rotation<double>(a.q));
    EXPECT_EQ(math::great_circle_nearest(a.q, b.q, a.w),
              math::great_circle_nearest<double>(a.q, b.q, a.w));
  }
}

TEST(QuaternionScalar, MultiplyRotationRoundTripWithinBounds) {
  std::mt19937_64 gen(3);
  double e_mul = 0.0;
  double e_rot = 0.0;
  double e_back = 0.0;
  bool float_differs = false;
  for (int i = 0; i < 2000; ++i) {
    const Draw a = draw(gen);
    const Draw b = draw(gen);
    const math::QuatT<float> af = a.q.cast<float>();
    const math::QuatT<float> bf = b.q.cast<float>();
    const math::Quat md = math::quat_multiply(a.q, b.q);
    const math::QuatT<float> mf = math::quat_multiply<float>(af, bf);
    e_mul = std::max(e_mul, (mf.cast<double>() - md).cwiseAbs().maxCoeff());
    if (mf.cast<double>() != md) float_differs = true;

    const math::Mat3 rd = math::quat_to_rotation(a.q);
    const math::Mat3T<float> rf = math::quat_to_rotation<float>(af);
    e_rot = std::max(e_rot, (rf.cast<double>() - rd).cwiseAbs().maxCoeff());

    // Round trip in float against the input itself (its sign: eta >= 0).
    const math::QuatT<float> back = math::rotation_to_quat<float>(rf);
    const math::Quat ref = a.q(0) >= 0.0 ? a.q : math::Quat(-a.q);
    e_back = std::max(e_back, (back.cast<double>() - ref).cwiseAbs().maxCoeff());
  }
  std::printf("quat_multiply %.2f u, quat_to_rotation %.2f u, rotation_to_quat round trip %.2f u\n",
              e_mul / kU, e_rot / kU, e_back / kU);
  EXPECT_TRUE(float_differs);  // the float path really rounds in float
  EXPECT_LE(e_mul, 4.01 * kU);
  EXPECT_LE(e_rot, 7.0 * kU);
  EXPECT_LE(e_back, 22.0 * kU);
}

TEST(QuaternionScalar, GreatCircleNearestWithinBound) {
  std::mt19937_64 gen(5);
  double e = 0.0;
  int used = 0;
  for (int i = 0; i < 2000; ++i) {
    const Draw a = draw(gen);
    const Draw b = draw(gen);
    const math::Quat dq0 = math::quat_jacobian(b.q) * a.w;
    const double rho = std::hypot(dq0.dot(a.q), b.q.dot(a.q));
    if (rho < 0.3) continue;  // the bound's premise (atan2's sensitivity 1 / rho)
    ++used;
    const double gd = math::great_circle_nearest(a.q, b.q, a.w);
    const float gf =
        math::great_circle_nearest<float>(a.q.cast<float>(), b.q.cast<float>(), a.w.cast<float>());
    double d = std::fabs(static_cast<double>(gf) - gd);
    d = std::min(d, std::fabs(d - 4.0 * math::kPi));  // the same point across the cut at 2 pi
    e = std::max(e, d);
  }
  std::printf("great_circle_nearest %.2f u over %d draws\n", e / kU, used);
  EXPECT_GT(used, 1000);
  EXPECT_LE(e, 140.0 * kU);
}

TEST(QuaternionScalar, ExpJacobianAcrossTheFloatSwitch) {
  std::mt19937_64 gen(9);
  double e = 0.0;
  for (int k = 0; k <= 60; ++k) {
    const double a = 1e-6 * std::pow(10.0, k * (std::log10(0.2) + 6.0) / 60.0);
    const Draw d = draw(gen);
    const math::Vec3 phi = (a * d.w).cast<float>().cast<double>();
    const auto jd = math::quat_exp_jacobian(phi);
    const auto jf = math::quat_exp_jacobian<float>(phi.cast<float>());
    e = std::max(e, (jf.cast<double>() - jd).cwiseAbs().maxCoeff());
  }
  std::printf("quat_exp_jacobian %.2f u\n", e / kU);
  EXPECT_LE(e, 8.0 * kU);
}

TEST(QuaternionScalar, ComposeInFloat) {
  // compose<float>: the product's position R(a) b.p + a.p with |b.p| <= 1 (7u per entry of R,
  // 3 products and 3 additions) and the normalised quaternion product: 12u on each entry.
  std::mt19937_64 gen(13);
  double e = 0.0;
  for (int i = 0; i < 500; ++i) {
    const Draw a = draw(gen);
    const Draw b = draw(gen);
    math::Pose pa{a.w * 0.5, a.q};
    math::Pose pb{b.w * 0.5, b.q};
    pa.p = pa.p.cast<float>().cast<double>();
    pb.p = pb.p.cast<float>().cast<double>();
    const math::Pose cd = math::compose(pa, pb);
    const math::PoseT<float> cf = math::compose<float>(pa.cast<float>(), pb.cast<float>());
    e = std::max(e, (math::pose_vector<float>(cf).cast<double>() - math::pose_vector(cd))
                        .cwiseAbs()
                        .maxCoeff());
  }
  std::printf("compose %.2f u\n", e / kU);
  EXPECT_LE(e, 12.0 * kU);
}

}  // namespace

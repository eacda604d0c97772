// Poses as position + unit quaternion (the generalised pose x = [p^T Q^T]^T of seed 004,
// Section II, in T = R^3 x S^3) and the 6-D velocity / wrench vectors that go with them.
// Templated on the scalar like quaternion.hpp (PoseT<S>, compose<S>(a, b), ...); the untemplated
// names are the double versions of before. Header-only, heap-free.
#pragma once

#include <Eigen/Core>

#include "math/quaternion.hpp"

namespace math {

/// Generalised velocity v = [pdot^T omega^T]^T (world frame) or wrench [f^T m^T]^T.
template <class S>
using Vec6T = Eigen::Matrix<S, 6, 1>;
/// x = [p^T Q^T]^T as one 7-vector (seed 004 eq. (2)).
template <class S>
using Vec7T = Eigen::Matrix<S, 7, 1>;
using Vec6 = Vec6T<double>;
using Vec7 = Vec7T<double>;

/// Pose of a frame in the world: position p and orientation Q (scalar-first unit quaternion).
template <class S>
struct PoseT {
  Vec3T<S> p = Vec3T<S>::Zero();
  QuatT<S> q = quat_identity<S>();

  /// The same pose in another scalar type (each component rounded to T).
  template <class T>
  [[nodiscard]] PoseT<T> cast() const {
    PoseT<T> x;
    x.p = p.template cast<T>();
    x.q = q.template cast<T>();
    return x;
  }
};
using Pose = PoseT<double>;

template <class S>
[[nodiscard]] inline Vec7T<S> pose_vector(const NoDeduce<PoseT<S>>& x) {
  Vec7T<S> v;
  v.template head<3>() = x.p;
  v.template tail<4>() = x.q;
  return v;
}

/// a * b: the frame b given in a, expressed in the world of a.
template <class S>
[[nodiscard]] inline PoseT<S> compose(const NoDeduce<PoseT<S>>& a, const NoDeduce<PoseT<S>>& b) {
  PoseT<S> c;
  c.p = a.p + quat_to_rotation<S>(a.q) * b.p;
  c.q = quat_normalized<S>(quat_multiply<S>(a.q, b.q));
  return c;
}

/// Pose from a rotation matrix and a position.
template <class S>
[[nodiscard]] inline PoseT<S> make_pose(const NoDeduce<Mat3T<S>>& r, const NoDeduce<Vec3T<S>>& p) {
  PoseT<S> x;
  x.p = p;
  x.q = rotation_to_quat<S>(r);
  return x;
}

/// J_x = diag(I3, 1/2 J_Q) of seed 004 eq. (1): xdot = J_x v.
template <class S>
[[nodiscard]] inline Eigen::Matrix<S, 7, 6> pose_rate_jacobian(const NoDeduce<QuatT<S>>& q) {
  Eigen::Matrix<S, 7, 6> j = Eigen::Matrix<S, 7, 6>::Zero();
  j.template topLeftCorner<3, 3>().setIdentity();
  j.template bottomRightCorner<4, 3>() = S(0.5) * quat_jacobian<S>(q);
  return j;
}

// ---- The double names of before. ----

[[nodiscard]] inline Vec7 pose_vector(const Pose& x) { return pose_vector<double>(x); }
[[nodiscard]] inline Pose compose(const Pose& a, const Pose& b) { return compose<double>(a, b); }
[[nodiscard]] inline Pose make_pose(const Mat3& r, const Vec3& p) {
  return make_pose<double>(r, p);
}
[[nodiscard]] inline Eigen::Matrix<double, 7, 6> pose_rate_jacobian(const Quat& q) {
  return pose_rate_jacobian<double>(q);
}

}  // namespace math

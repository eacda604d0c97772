// Task parameterisations of seed 004 (Papageorgiou et al.): Examples II.1-II.5 and the two
// experiments of Section VI (cutting arc (27)-(28); folding phase 1 plane + great circle and
// phase 2 arc about the contact line, with the phase switch). Each gives x_d(sigma) and
// d x_d / d sigma; those whose nearest pose has a closed form give it too.
//
// Orientation conventions are those of math/quaternion.hpp (scalar first, Hamilton products,
// world-frame axes): the great circle Q_gc(gamma; Q0, w) of eq. (35) is Rot(w, gamma) * Q0.
//
// Scalar type (issue 8): the experiments' tasks, which the controllers run (CuttingArcTaskT<S>,
// FoldingPlaneTaskT<S>, FoldingArcTaskT<S>, FoldingTaskT<S>), are templates on the scalar,
// instantiated for double and float in phri_tasks.cpp; CuttingArcTask, FoldingPlaneTask, ...
// are the double versions, unchanged. Their geometry is given in double (CuttingArcParams,
// FoldingParams) and the derived constants (orthonormalised axes, normalised quaternions) are
// computed in double and rounded to S once. Examples II.1-II.5 stay double tasks.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstddef>

#include "math/se3.hpp"
#include "trajectory/phri_task.hpp"

namespace trajectory::phri {

// ----------------------------------------------------------------------------------------------
// Example II.1: a 1-D oriented curve through K key frames.
// ----------------------------------------------------------------------------------------------

inline constexpr int kMaxKeyframes = 16;

/// Example II.1 (surface cutting along a known curve): sigma_1 in [0, K - 1] runs through K key
/// poses, x_d(i) = key frame i. Position: cubic Hermite segments with Catmull-Rom tangents
/// (one-sided at the ends), C1 in the path and its tangent as the example asks. Orientation: the
/// same Hermite blend of the key quaternions (made hemisphere-consistent) in R^4, normalised back
/// onto S^3 - C1 as well and with a closed-form derivative, dQ = (I - Q Q^T) h' / |h| (an
/// alternative to the SQUAD or great-arc Hermite schemes the example mentions).
class KeyframeCurveTask final : public Task {
 public:
  KeyframeCurveTask() = default;
  /// count in [2, kMaxKeyframes]; poses beyond count are ignored. Returns false (and keeps the
  /// task empty) for a bad count.
  bool set_keyframes(const math::Pose* poses, int count);
  [[nodiscard]] int keyframe_count() const { return count_; }

  void evaluate(const TaskParams& sigma, TaskPoint& out) const override;

 private:
  std::array<math::Vec3, kMaxKeyframes> p_{};
  std::array<math::Quat, kMaxKeyframes> q_{};
  std::array<math::Vec3, kMaxKeyframes> dp_{};  // tangents per unit sigma
  std::array<math::Quat, kMaxKeyframes> dq_{};
  int count_ = 0;
};

// ----------------------------------------------------------------------------------------------
// Example II.2: milling along a path on a curved surface, free rotation about the normal.
// ----------------------------------------------------------------------------------------------

/// What a path on a surface supplies at sigma_1: the point, the unit normal n and its derivative,
/// and the allowable orientation Q0 whose rotation matrix is R0 = [xi x n, xi, n] (xi the unit
/// tangent) with its world-frame rate w0 (dQ0/dsigma_1 = 1/2 J_Q0 w0).
struct SurfacePathFrame {
  math::Vec3 p = math::Vec3::Zero();
  math::Vec3 dp = math::Vec3::Zero();
  math::Vec3 n = math::Vec3::UnitZ();
  math::Vec3 dn = math::Vec3::Zero();
  math::Quat q0 = math::quat_identity();
  math::Vec3 w0 = math::Vec3::Zero();
};

/// A circle of latitude on a sphere: centre c, polar axis k (unit), reference direction e (unit,
/// orthogonal to k), ring radius rho at height h along k:
/// p(s) = c + rho (e cos s + (k x e) sin s) + h k, outward normal n = (p - c) / |p - c|.
/// Every vector turns about k at unit rate, so R0(s) = Rot(k, s) R0(0) and w0 = k.
class LatitudeCirclePath {
 public:
  LatitudeCirclePath(const math::Vec3& centre, const math::Vec3& axis, const math::Vec3& ref,
                     double ring_radius, double height, double s_min, double s_max);
  [[nodiscard]] SurfacePathFrame frame(double s) const;
  [[nodiscard]] double s_min() const { return s_min_; }
  [[nodiscard]] double s_max() const { return s_max_; }

 private:
  math::Vec3 c_;
  math::Vec3 k_;
  math::Vec3 e_;
  math::Vec3 b_;  // k x e
  double rho_;
  double h_;
  double radius_;
  math::Quat q00_;  // Q0(0)
  double s_min_;
  double s_max_;
};

/// Example II.2: p_d(sigma_1) on the path, Q_d(sigma_1, sigma_2) = Q0(sigma_1) cos(pi sigma_2) +
/// J_Q0 n(sigma_1) sin(pi sigma_2) = Rot(n, 2 pi sigma_2) * Q0 (the geodesic circle of the
/// example), sigma_2 in [0, 1] for a full turn about the normal. Path: any type with
/// frame(s), s_min(), s_max() as LatitudeCirclePath.
template <typename Path>
class SurfacePathMillingTask final : public Task {
 public:
  explicit SurfacePathMillingTask(const Path& path) : path_(path) {
    TaskParams lo = TaskParams::Zero();
    TaskParams hi = TaskParams::Zero();
    lo(0) = path.s_min();
    hi(0) = path.s_max();
    hi(1) = 1.0;
    set_bounds(2, lo, hi);
  }

  void evaluate(const TaskParams& sigma, TaskPoint& out) const override {
    const SurfacePathFrame f = path_.frame(sigma(0));
    const double c = std::cos(math::kPi * sigma(1));
    const double s = std::sin(math::kPi * sigma(1));
    const math::QuatJacobian j0 = math::quat_jacobian(f.q0);
    const math::Quat dq0 = 0.5 * j0 * f.w0;
    out.pose.p = f.p;
    out.pose.q = c * f.q0 + s * (j0 * f.n);
    out.d_sigma.setZero();
    out.d_sigma.block<3, 1>(0, 0) = f.dp;
    // J_Q is linear in Q: d(J_Q0 n) = J_dQ0 n + J_Q0 dn.
    out.d_sigma.block<4, 1>(3, 0) = c * dq0 + s * (math::quat_jacobian(dq0) * f.n + j0 * f.dn);
    out.d_sigma.block<4, 1>(3, 1) = math::kPi * (-s * f.q0 + c * (j0 * f.n));
  }

  [[nodiscard]] const Path& path() const { return path_; }

 private:
  Path path_;
};

// ----------------------------------------------------------------------------------------------
// Example II.3: engraving on a surface of revolution, tool along the normal.
// ----------------------------------------------------------------------------------------------

/// A planar profile f(s) = rho(s) e + h(s) k in the plane (e, k): a "vase",
/// rho(s) = r0 + a sin(w s), h(s) = s.
struct VaseProfile {
  double r0 = 0.1;
  double amplitude = 0.02;
  double wavenumber = 10.0;
  double s_min = 0.0;
  double s_max = 0.3;

  [[nodiscard]] double rho(double s) const { return r0 + amplitude * std::sin(wavenumber * s); }
  [[nodiscard]] double d_rho(double s) const {
    return amplitude * wavenumber * std::cos(wavenumber * s);
  }
  [[nodiscard]] double dd_rho(double s) const {
    return -amplitude * wavenumber * wavenumber * std::sin(wavenumber * s);
  }
  [[nodiscard]] double h(double s) const { return s; }
  [[nodiscard]] double d_h(double /*s*/) const { return 1.0; }
  [[nodiscard]] double dd_h(double /*s*/) const { return 0.0; }
};

/// Example II.3: p_d(sigma_1, sigma_2) = c + R(k, sigma_2) f(sigma_1); the tool z axis along the
/// outward surface normal n, its y axis along the meridian tangent xi = dp/dsigma_1 / |.|,
/// R0 = [xi x n, xi, n]; Q_d = Rot(n, 2 pi sigma_3) * Q0(sigma_1, sigma_2), sigma_3 in [0, 1].
/// With phi = atan2(h', rho') the meridian angle, xi = cos(phi) e' + sin(phi) k and
/// n = sin(phi) e' - cos(phi) k (e' = R(k, sigma_2) e), so Q0 = Rot(k, sigma_2) * Rot(b, -phi) *
/// Q_ref with b = k x e and R_ref = [b, e, -k]; dphi/ds = (rho' h'' - h' rho'') / (rho'^2 + h'^2).
/// sigma_2 in [-pi, pi] (a full revolution).
template <typename Profile>
class RevolvedSurfaceEngravingTask final : public Task {
 public:
  RevolvedSurfaceEngravingTask(const Profile& profile, const math::Vec3& centre,
                               const math::Vec3& axis, const math::Vec3& ref)
      : f_(profile), c_(centre), k_(axis.normalized()) {
    e_ = (ref - ref.dot(k_) * k_).normalized();
    b_ = k_.cross(e_);
    math::Mat3 r_ref;
    r_ref.col(0) = b_;
    r_ref.col(1) = e_;
    r_ref.col(2) = -k_;
    q_ref_ = math::rotation_to_quat(r_ref);
    TaskParams lo = TaskParams::Zero();
    TaskParams hi = TaskParams::Zero();
    lo(0) = profile.s_min;
    hi(0) = profile.s_max;
    lo(1) = -math::kPi;
    hi(1) = math::kPi;
    hi(2) = 1.0;
    set_bounds(3, lo, hi);
  }

  void evaluate(const TaskParams& sigma, TaskPoint& out) const override {
    const double s = sigma(0);
    const double c2 = std::cos(sigma(1));
    const double s2 = std::sin(sigma(1));
    const math::Vec3 e2 = c2 * e_ + s2 * b_;   // R(k, sigma_2) e
    const math::Vec3 b2 = -s2 * e_ + c2 * b_;  // R(k, sigma_2) b
    const double rho = f_.rho(s);
    const double drho = f_.d_rho(s);
    const double dh = f_.d_h(s);
    const double phi = std::atan2(dh, drho);
    const double dphi = (drho * f_.dd_h(s) - dh * f_.dd_rho(s)) / (drho * drho + dh * dh);
    const math::Vec3 xi = std::cos(phi) * e2 + std::sin(phi) * k_;
    const math::Vec3 n = std::sin(phi) * e2 - std::cos(phi) * k_;
    const math::Quat q0 =
        math::quat_multiply(math::quat_from_axis_angle(k_, sigma(1)),
                            math::quat_multiply(math::quat_from_axis_angle(b_, -phi), q_ref_));
    const math::QuatJacobian j0 = math::quat_jacobian(q0);
    const math::Quat dq0_1 = 0.5 * j0 * (-dphi * b2);  // d Q0 / d sigma_1
    const math::Quat dq0_2 = 0.5 * j0 * k_;            // d Q0 / d sigma_2
    const math::Vec3 dn_1 = dphi * xi;
    const math::Vec3 dn_2 = k_.cross(n);
    const double c3 = std::cos(math::kPi * sigma(2));
    const double s3 = std::sin(math::kPi * sigma(2));

    out.pose.p = c_ + rho * e2 + f_.h(s) * k_;
    out.pose.q = c3 * q0 + s3 * (j0 * n);
    out.d_sigma.setZero();
    out.d_sigma.block<3, 1>(0, 0) = drho * e2 + dh * k_;
    out.d_sigma.block<3, 1>(0, 1) = rho * b2;
    out.d_sigma.block<4, 1>(3, 0) = c3 * dq0_1 + s3 * (math::quat_jacobian(dq0_1) * n + j0 * dn_1);
    out.d_sigma.block<4, 1>(3, 1) = c3 * dq0_2 + s3 * (math::quat_jacobian(dq0_2) * n + j0 * dn_2);
    out.d_sigma.block<4, 1>(3, 2) = math::kPi * (-s3 * q0 + c3 * (j0 * n));
  }

 private:
  Profile f_;
  math::Vec3 c_;
  math::Vec3 k_;
  math::Vec3 e_ = math::Vec3::UnitX();
  math::Vec3 b_ = math::Vec3::UnitY();
  math::Quat q_ref_ = math::quat_identity();
};

// ----------------------------------------------------------------------------------------------
// Example II.4: tool above a surface, orientation free.
// ----------------------------------------------------------------------------------------------

/// Example II.4 on a paraboloid cap: f(s1, s2) = o + s1 t1 + s2 t2 + kappa/2 (s1^2 + s2^2) n0
/// (t1, t2 orthonormal, n0 = t1 x t2; kappa = 0 is a plane), unit normal n = N / |N|,
/// N = n0 - kappa (s1 t1 + s2 t2); p_d = f + sigma_3 n with sigma_3 in [0, height_max] (above
/// the surface); Q_d(sigma_4..6) = exp of the rotation vector (sigma_4, sigma_5, sigma_6) in
/// [-pi, pi]^3. The example asks for bounds that cover all of S^3; since measured quaternions
/// are sign-aligned before they are compared (math::quat_align), covering SO(3) is the same,
/// and the ball |phi| <= pi inside this box does; the box also stays clear of |phi| = 2 pi,
/// where the exponential map's derivative degenerates. The nearest orientation is Q itself;
/// for kappa = 0 the nearest position is a box projection, so the whole solution is analytic.
class SurfaceOffsetTask final : public Task {
 public:
  SurfaceOffsetTask(const math::Vec3& origin, const math::Vec3& t1, const math::Vec3& t2,
                    double kappa, double half_width_1, double half_width_2, double height_max);

  void evaluate(const TaskParams& sigma, TaskPoint& out) const override;
  [[nodiscard]] bool has_analytic_nearest() const override { return kappa_ == 0.0; }
  bool nearest_analytic(const math::Pose& x, const DeviationMetric& metric,
                        const TaskParams& sigma_prev, TaskParams& sigma) const override;

 private:
  math::Vec3 o_;
  math::Vec3 t1_;
  math::Vec3 t2_;
  math::Vec3 n0_;
  double kappa_;
};

// ----------------------------------------------------------------------------------------------
// Example II.5: rectangular peg in a hole.
// ----------------------------------------------------------------------------------------------

/// Example II.5: p_d = o + t1 sigma_1 + t2 sigma_2 + (t1 x t2) sigma_3 (a box above the hole;
/// the example's formula with an origin o added), Q_d(sigma_4) = Q0 cos(pi sigma_4) +
/// J_Q0 (t1 x t2) sin(pi sigma_4) with R0 = [t1 t2 t1 x t2], sigma_4 in [0, 1]. Decoupled and
/// linear: the nearest position is the box projection (t1, t2 orthonormalised), the nearest
/// orientation Appendix A's great-circle formula.
class PegInHoleTask final : public Task {
 public:
  /// lower/upper: bounds of sigma_1..3 [m] (entries 0..2 used).
  PegInHoleTask(const math::Vec3& origin, const math::Vec3& t1, const math::Vec3& t2,
                const math::Vec3& lower, const math::Vec3& upper);

  void evaluate(const TaskParams& sigma, TaskPoint& out) const override;
  [[nodiscard]] bool has_analytic_nearest() const override { return true; }
  bool nearest_analytic(const math::Pose& x, const DeviationMetric& metric,
                        const TaskParams& sigma_prev, TaskParams& sigma) const override;

 private:
  math::Vec3 o_;
  math::Vec3 t1_;
  math::Vec3 t2_;
  math::Vec3 n_;
  math::Quat q0_;
};

// ----------------------------------------------------------------------------------------------
// Cutting experiment (Section VI-A).
// ----------------------------------------------------------------------------------------------

/// The seed's cutting task (Section VI-A and ../shared/seeds/README.md).
struct CuttingArcParams {
  math::Vec3 centre = math::Vec3(0.0, 0.5585, -0.0869);  ///< p_c [m]
  double radius = 0.2;                                   ///< r [m]
  math::Vec3 v1 = math::Vec3(0.0, 0.0, 1.0);
  math::Vec3 v2 = math::Vec3(0.5736, -0.8192, 0.0);
  math::Quat q_start = math::Quat(-0.0001, 0.8870, -0.4618, 0.0);  ///< right factor of (28)
  double sigma_min = 0.0;
  double sigma_max = 0.125;
  /// Sense of the orientation turn about k = v1 x v2: +1 keeps the tool perpendicular to the
  /// sphere (derived, see CuttingArcTask); -1 is the sign as printed in (28). Only the sign of
  /// the value is used.
  double orientation_turn_sign = 1.0;
};

/// Cutting arc, seed 004 eq. (27): p_d(sigma) = p_c + r (v1 cos 2 pi sigma + v2 sin 2 pi sigma),
/// sigma in [0, 0.125] (an eighth of a great circle of the sphere, 0.157 m; the text's
/// "0.2 pi r" would be sigma_max = 0.1 - the README's bound 0.125 is kept; the window alpha =
/// 0.05 is then the text's +-6.2 cm of curve).
/// Orientation, eq. (28): Q_d = [cos(pi sigma); s sin(pi sigma) k] * Q_start, k = v1 x v2 /
/// (|v1| |v2|). As printed, s = -1. Derivation of the sign used here (s = +1): Q_start is a
/// half turn about (0.887, -0.462, 0), which maps the tool z axis to -z: at sigma = 0 the tool
/// points into the sphere along -v1 (perpendicular to the surface, as the text requires). The
/// position turns by +2 pi sigma about k (k x v1 = v2), so the tool keeps pointing along
/// -(p_d - p_c) only if the orientation turns by +2 pi sigma about k too, i.e. the left factor
/// Rot(k, +2 pi sigma) = [cos(pi sigma); +sin(pi sigma) k] under the product (29). With the
/// printed sign the tool would tilt away from the normal by 4 pi sigma (90 deg at the arc's
/// end). Tested: the tool z axis stays antiparallel to the radius along the arc.
/// v2 is orthonormalised against v1 (|v2| = 1.00005 as printed) so that (27) is a circle.
template <class S>
class CuttingArcTaskT final : public TaskT<S> {
 public:
  using typename TaskT<S>::Params;
  using typename TaskT<S>::Point;

  explicit CuttingArcTaskT(const CuttingArcParams& params = CuttingArcParams{});

  void evaluate(const Params& sigma, Point& out) const override;
  [[nodiscard]] const CuttingArcParams& params() const { return params_; }
  /// The unit axis k of the arc.
  [[nodiscard]] const math::Vec3T<S>& axis() const { return k_; }

 private:
  CuttingArcParams params_;
  math::Vec3T<S> centre_;
  S radius_;
  S turn_sign_;
  math::Vec3T<S> u1_;
  math::Vec3T<S> u2_;
  math::Vec3T<S> k_;
  math::QuatT<S> q_start_;
  math::QuatT<S> dq_start_;  // J_Qstart k, the great circle's direction (35)
};
using CuttingArcTask = CuttingArcTaskT<double>;

// ----------------------------------------------------------------------------------------------
// Folding experiment (Section VI-B).
// ----------------------------------------------------------------------------------------------

/// The seed's folding task geometry (Section VI-B).
struct FoldingParams {
  math::Vec3 p0 = math::Vec3(-0.294, 0.6308, 0.167);  ///< plane origin = x_0 position [m]
  math::Vec3 v = math::Vec3(0.0, -0.34, 0.93);        ///< in-plane direction, 70 deg inclined
  math::Vec3 lambda = math::Vec3(1.0, 0.0, 0.0);      ///< contact line direction
  math::Quat q_d0 = math::Quat(0.0607, 0.0073, 0.9846, 0.1631);  ///< Q_d0 = x_0 orientation
  math::Vec3 p_lambda = math::Vec3(0.0, 0.69, 0.005);  ///< a point of the contact line [m]
  double sigma1_min = 0.0;
  double sigma1_max = 2.0;
  double sigma2_min = -0.6;
  double sigma2_max = 0.6;
  double sigma3_min = -math::kPi;
  double sigma3_max = math::kPi;
  double arc_min = -math::kPi;  ///< phase 2 bounds of sigma_1
  double arc_max = math::kPi;
};

/// Folding phase 1 (contact): p_d(sigma_1, sigma_2) = p0 + sigma_1 v + sigma_2 lambda,
/// Q_d(sigma_3) = Q_gc(sigma_3; Q_d0, n) (eq. (35)) with n the unit normal of the plane, taken
/// as v x lambda / |v x lambda| (the text does not fix its sense; the bounds +-pi are symmetric).
/// Decoupled, so the nearest pose is analytic: the position is projected onto the bounded plane
/// (an exact 2-D box-constrained least squares; v is not quite unit as printed), the orientation
/// by Appendix A's gamma* = 2 atan2(dQ0^T Q, Q0^T Q), bounded, either sign of Q.
template <class S>
class FoldingPlaneTaskT final : public TaskT<S> {
 public:
  using typename TaskT<S>::Params;
  using typename TaskT<S>::Point;

  explicit FoldingPlaneTaskT(const FoldingParams& params = FoldingParams{});

  void evaluate(const Params& sigma, Point& out) const override;
  [[nodiscard]] bool has_analytic_nearest() const override { return true; }
  bool nearest_analytic(const math::PoseT<S>& x, const DeviationMetricT<S>& metric,
                        const Params& sigma_prev, Params& sigma) const override;
  [[nodiscard]] const math::Vec3T<S>& normal() const { return n_; }

 private:
  math::Vec3T<S> p0_;
  math::Vec3T<S> v_;
  math::Vec3T<S> lambda_;
  math::Vec3T<S> n_;
  math::QuatT<S> q_d0_;
};
using FoldingPlaneTask = FoldingPlaneTaskT<double>;

/// Folding phase 2 (rotation about the contact line): p_d(sigma) = p_lambda + Rot(lambda, sigma)
/// (p_0b - p_lambda), Q_d(sigma) = Q_gc(sigma; Q_0b, lambda), with (p_0b, Q_0b) the tool pose at
/// the phase switch, so x_d(0) = x at the switch (psi* = 0). Position and orientation share
/// sigma with different frequencies (1 and 1/2 in sigma): no closed form, the bounded LM search
/// solves it (as the seed did, with dlib).
template <class S>
class FoldingArcTaskT final : public TaskT<S> {
 public:
  using typename TaskT<S>::Params;
  using typename TaskT<S>::Point;

  explicit FoldingArcTaskT(const FoldingParams& params = FoldingParams{});

  /// Sets p_0b, Q_0b.
  void set_start(const math::PoseT<S>& x_switch);
  void evaluate(const Params& sigma, Point& out) const override;

 private:
  math::Vec3T<S> p_lambda_;
  math::Vec3T<S> lambda_;
  math::Vec3T<S> p_0b_;
  math::QuatT<S> q_0b_;
};
using FoldingArcTask = FoldingArcTaskT<double>;

/// The two phases of the folding task and the switch between them (a command of the operator:
/// a key press in the seed).
template <class S>
class FoldingTaskT {
 public:
  explicit FoldingTaskT(const FoldingParams& params = FoldingParams{});

  /// 1 (contact) or 2 (rotation about the contact line).
  [[nodiscard]] int phase() const { return phase_; }
  [[nodiscard]] const TaskT<S>& active() const;
  [[nodiscard]] const FoldingPlaneTaskT<S>& contact_phase() const { return plane_; }
  [[nodiscard]] const FoldingArcTaskT<S>& rotation_phase() const { return arc_; }

  /// Switches to phase 2 from the current tool pose; returns sigma_0 of phase 2 (zero), the
  /// parameter at which x_d = x_switch.
  TaskParamsT<S> switch_to_rotation(const math::PoseT<S>& x_switch);
  /// Back to phase 1; returns the phase 1 start sigma (zero: x_d = x_0).
  TaskParamsT<S> switch_to_contact();

 private:
  FoldingPlaneTaskT<S> plane_;
  FoldingArcTaskT<S> arc_;
  int phase_ = 1;
};
using FoldingTask = FoldingTaskT<double>;

extern template class CuttingArcTaskT<double>;
extern template class CuttingArcTaskT<float>;
extern template class FoldingPlaneTaskT<double>;
extern template class FoldingPlaneTaskT<float>;
extern template class FoldingArcTaskT<double>;
extern template class FoldingArcTaskT<float>;
extern template class FoldingTaskT<double>;
extern template class FoldingTaskT<float>;

// ----------------------------------------------------------------------------------------------
// Experiment set-ups: initial joint angles and tool frames.
// ----------------------------------------------------------------------------------------------

/// Cutting: q_0 = [90 -45 0 90 0 -45 -35] deg (Section VI-A). With the firmware's DH model the
/// flange is then at (0, 0.5586, 0.2396) m with the orientation Q_start of (28) (up to sign), so
/// the tool centre point of x_0 = (0, 0.5586, 0.1131) m lies 0.1265 m along the flange z axis
/// (derived, checked by a test).
inline constexpr std::array<double, 7> kCuttingQ0Deg = {90.0, -45.0, 0.0, 90.0, 0.0, -45.0, -35.0};
inline constexpr double kCuttingToolLength = 0.1265;  ///< flange -> tool edge along z7 [m]

/// Folding: q_0 as printed, "134.248 -73.44 -71.88 85.197 77.4 -54.8652 .52", read as joint 6 =
/// -54.865 and joint 7 = 52.52 deg: with that reading the flange orientation equals Q_d0 of the
/// text to 1e-4 (with 2.52 deg it is off by a 50 deg turn about z7). The position x_0 is then
/// reached with a tool point at (0.2628, 0.0013, 0.0503) m in the flange frame (the grasped
/// board's edge; derived, checked by a test).
inline constexpr std::array<double, 7> kFoldingQ0Deg = {134.248, -73.44,  -71.88, 85.197,
                                                        77.4,    -54.865, 52.52};
inline constexpr std::array<double, 3> kFoldingToolOffset = {0.2628, 0.0013, 0.0503};

}  // namespace trajectory::phri

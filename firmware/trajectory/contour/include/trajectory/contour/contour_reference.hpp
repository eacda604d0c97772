// Desired contour of seed 000 (Chen & Peng), generated in the virtual contouring space (VCS).
//
// seed 000 eq. (4): P_d = T_beta kappa P_bar_d + c_o, with
//   P_bar_d = [sin(theta), cos(theta)]^T,  theta(t) = 2 pi f t + theta_0     (the VCS unit circle)
//   T_beta  = [cos b  -sin b; sin b  cos b]  (rotation by the inclination beta of the profile)
//   kappa   = diag(kappa_x, kappa_y)         (semi-axes of the profile along the rotated axes)
//   c_o     = [c_xo, c_yo]^T                 (centre)
// so the work-space profile is an ellipse (a circle for kappa_x = kappa_y) travelled once per
// 1 / f seconds; theta_0 = 0 starts at the top of the VCS circle, P_bar_d(0) = (0, 1), and moves
// clockwise in the VCS (for f > 0).
//
// Inclination gamma (seed 000 eq. (7), Fig. 5). The projection T(gamma) of eq. (7) splits a VCS
// vector into a normal part along n = (-sin g, cos g) and a tangential part along
// t = (cos g, sin g) (first and second rows). The contour index (14) is zero on the VCS circle
// only if n is the outward radial direction at P_bar_d, i.e. n = P_bar_d = (sin theta, cos theta);
// this fixes gamma = -theta (derived here, the paper only says "instantaneous inclination of the
// tangential direction"). Then t = (cos theta, -sin theta) = dP_bar_d / dtheta, the direction of
// motion for f > 0, and
//   gamma = -(2 pi f t + theta_0),  gamma_dot = -2 pi f,  gamma_ddot = 0
// (a constant f is the paper's "constant feed rate", for which it uses gamma_ddot = 0; the VCS
// circle is travelled at a constant rate for the ellipse too, where the work-space speed varies).
// Feed rate: the work-space speed |dP_d/dt| = 2 pi |f| |T_beta kappa t|, in [m/s].
//
// Units: work space in metres; the VCS is dimensionless (work-space lengths divided by kappa).
//
// Scalar type (issue 8): ContourReferenceT<S> and ContourSampleT<S> compute in S (double, or
// float for an MCU with a single-precision FPU); ContourReference and ContourSample are the
// double instantiation. The spec stays double; the shape matrices are formed in double and
// rounded to S once. Time stays double: sample(t) takes the whole turns out of f t in double
// (a float t would lose the phase within hours: its ulp at t = 1 h is 0.24 ms) and rounds only
// the fraction of a turn to S. distance_to_contour() is a metric (tests, records), not part of a
// law's step: it computes in double for every S. Both instantiations are compiled in
// contour_reference.cpp.
#pragma once

#include <type_traits>

#include <Eigen/Core>

namespace trajectory {

template <class S>
using Vec2T = Eigen::Matrix<S, 2, 1>;
template <class S>
using Mat2T = Eigen::Matrix<S, 2, 2>;
/// A vector argument from which S is not deduced (it converts, e.g. from a braced list).
template <class S>
using Vec2Arg = std::type_identity_t<Vec2T<S>>;

/// Contour shape and speed (seed 000 eq. (4) and Section 5).
struct ContourSpec {
  double beta_rad = 0.0;      ///< beta: inclination of the profile's first axis [rad]
  double kappa_x_m = 0.1;     ///< kappa_x: semi-axis along the rotated x axis [m]
  double kappa_y_m = 0.1;     ///< kappa_y: semi-axis along the rotated y axis [m]
  double center_x_m = 0.21;   ///< c_xo [m]
  double center_y_m = 0.15;   ///< c_yo [m]
  double frequency_hz = 1.0;  ///< f: turns of the VCS unit circle per second [Hz]
  double phase_rad = 0.0;     ///< theta_0: VCS angle at t = 0 [rad] (0: P_bar_d = (0, 1))
};

/// Section 5.1: circle, beta = 0, kappa_x = kappa_y = 0.1 m, f = 1 Hz, c_o = (0.21, 0.15) m.
[[nodiscard]] ContourSpec section5_circle();
/// Section 5.2: the same except beta = pi / 3, kappa_x = 0.15 m, kappa_y = 0.1 m.
[[nodiscard]] ContourSpec section5_ellipse();

/// The desired point and its inclination at one instant.
template <class S>
struct ContourSampleT {
  Vec2T<S> p = Vec2T<S>::Zero();        ///< P_d [m]
  Vec2T<S> pd = Vec2T<S>::Zero();       ///< dP_d/dt [m/s]
  Vec2T<S> pdd = Vec2T<S>::Zero();      ///< d2P_d/dt2 [m/s^2]
  Vec2T<S> p_bar = Vec2T<S>::Zero();    ///< P_bar_d (VCS) [-]
  Vec2T<S> pd_bar = Vec2T<S>::Zero();   ///< dP_bar_d/dt [1/s]
  Vec2T<S> pdd_bar = Vec2T<S>::Zero();  ///< d2P_bar_d/dt2 [1/s^2]
  S theta = S(0);                       ///< VCS angle [rad]
  S gamma = S(0);                       ///< inclination of eq. (7) [rad]
  S gamma_d = S(0);                     ///< [rad/s]
  S gamma_dd = S(0);                    ///< [rad/s^2]
  S feed_rate_mps = S(0);               ///< |dP_d/dt| [m/s]
};
using ContourSample = ContourSampleT<double>;

/// T_beta of seed 000's Appendix: rotation by beta.
[[nodiscard]] Eigen::Matrix2d rotation(double beta_rad);

template <class S>
class ContourReferenceT {
 public:
  using Scalar = S;
  using Vec2 = Vec2T<S>;
  using Mat2 = Mat2T<S>;

  /// The Section 5 circle.
  ContourReferenceT();
  explicit ContourReferenceT(const ContourSpec& spec);

  /// P_d and its derivatives at time t [s] (seed 000 eq. (4) and its time derivatives).
  [[nodiscard]] ContourSampleT<S> sample(double t) const;

  /// T_beta kappa [m].
  [[nodiscard]] const Mat2& shape() const { return shape_; }
  /// (T_beta kappa)^-1 = kappa^-1 T_beta^T [1/m] (closed form, no general inverse).
  [[nodiscard]] const Mat2& shape_inverse() const { return shape_inverse_; }
  [[nodiscard]] Vec2 center() const { return center_; }
  /// A work-space point in the VCS: (T_beta kappa)^-1 (P - c_o) (seed 000 eq. (8), with c_o
  /// taken out so that the desired contour is the unit circle).
  [[nodiscard]] Vec2 to_vcs(const Vec2& p) const;
  /// A VCS point back in the work space: T_beta kappa P_bar + c_o.
  [[nodiscard]] Vec2 from_vcs(const Vec2& p_bar) const;

  /// The true contour error (seed 000 Section 1.1): the shortest work-space distance [m] from p
  /// to the whole desired ellipse (exact up to rounding; see contour_distance(); in double).
  [[nodiscard]] double distance_to_contour(const Vec2& p) const;

  [[nodiscard]] const ContourSpec& spec() const { return spec_; }

 private:
  ContourSpec spec_{};
  Mat2 shape_ = Mat2::Identity();
  Mat2 shape_inverse_ = Mat2::Identity();
  Vec2 center_ = Vec2::Zero();
  S omega_ = S(0);  ///< 2 pi f [rad/s]
  S phase_ = S(0);  ///< theta_0 [rad]
};

extern template class ContourReferenceT<double>;
extern template class ContourReferenceT<float>;

using ContourReference = ContourReferenceT<double>;

/// Shortest distance [m] from the point (u, v), given in the ellipse's own frame (centre at the
/// origin, semi-axes a along u and b along v, a, b > 0), to the ellipse u^2/a^2 + v^2/b^2 = 1.
/// The closest point x satisfies x = (a^2 u / (s + a^2), b^2 v / (s + b^2)) for the root s of
/// F(s) = (a u / (s + a^2))^2 + (b v / (s + b^2))^2 - 1, which is monotonic on s > -min(a,b)^2;
/// the root is bracketed and bisected to the last bit (at most 160 halvings), with the
/// degenerate cases on the axes handled in closed form. Absolute accuracy about 1e-16 m for the
/// Section 5 sizes (tests: against dense sampling, and by hand).
[[nodiscard]] double contour_distance(double a, double b, double u, double v);

}  // namespace trajectory

#include "trajectory/contour/contour_reference.hpp"

#include <cmath>

// The float instantiation must compute in float: no silent promotion to double.
#pragma GCC diagnostic error "-Wdouble-promotion"

namespace trajectory {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2.0 * kPi;

}  // namespace

ContourSpec section5_circle() { return ContourSpec{}; }

ContourSpec section5_ellipse() {
  ContourSpec s;
  s.beta_rad = kPi / 3.0;
  s.kappa_x_m = 0.15;
  s.kappa_y_m = 0.1;
  return s;
}

Eigen::Matrix2d rotation(double beta_rad) {
  const double c = std::cos(beta_rad);
  const double s = std::sin(beta_rad);
  Eigen::Matrix2d r;
  r << c, -s, s, c;
  return r;
}

template <class S>
ContourReferenceT<S>::ContourReferenceT() : ContourReferenceT(section5_circle()) {}

template <class S>
ContourReferenceT<S>::ContourReferenceT(const ContourSpec& spec) : spec_(spec) {
  const Eigen::Matrix2d r = rotation(spec_.beta_rad);
  // seed 000 Appendix: T_beta kappa, and its inverse kappa^-1 T_beta^T (formed in double).
  Eigen::Matrix2d shape;
  Eigen::Matrix2d shape_inverse;
  shape.col(0) = r.col(0) * spec_.kappa_x_m;
  shape.col(1) = r.col(1) * spec_.kappa_y_m;
  shape_inverse.row(0) = r.col(0).transpose() / spec_.kappa_x_m;
  shape_inverse.row(1) = r.col(1).transpose() / spec_.kappa_y_m;
  shape_ = shape.cast<S>();
  shape_inverse_ = shape_inverse.cast<S>();
  center_ << static_cast<S>(spec_.center_x_m), static_cast<S>(spec_.center_y_m);
  omega_ = static_cast<S>(kTwoPi * spec_.frequency_hz);
  phase_ = static_cast<S>(spec_.phase_rad);
}

// seed 000 eq. (4) and its first two time derivatives.
template <class S>
ContourSampleT<S> ContourReferenceT<S>::sample(double t) const {
  // theta = 2 pi f t + theta_0, with the whole turns taken out first (in double: keeps sin/cos
  // accurate, and the phase of a long run).
  const double turns = spec_.frequency_hz * t;
  const S theta = static_cast<S>(kTwoPi) * static_cast<S>(turns - std::floor(turns)) + phase_;
  const S s = std::sin(theta);
  const S c = std::cos(theta);
  ContourSampleT<S> out;
  out.theta = theta;
  out.p_bar << s, c;
  out.pd_bar << omega_ * c, -omega_ * s;
  out.pdd_bar = -omega_ * omega_ * out.p_bar;
  out.p = shape_ * out.p_bar + center_;
  out.pd = shape_ * out.pd_bar;
  out.pdd = shape_ * out.pdd_bar;
  // Inclination of eq. (7): gamma = -theta (see the header for the derivation).
  out.gamma = -theta;
  out.gamma_d = -omega_;
  out.gamma_dd = S(0);
  out.feed_rate_mps = out.pd.norm();
  return out;
}

template <class S>
typename ContourReferenceT<S>::Vec2 ContourReferenceT<S>::to_vcs(const Vec2& p) const {
  return shape_inverse_ * (p - center_);
}

template <class S>
typename ContourReferenceT<S>::Vec2 ContourReferenceT<S>::from_vcs(const Vec2& p_bar) const {
  return shape_ * p_bar + center_;
}

template <class S>
double ContourReferenceT<S>::distance_to_contour(const Vec2& p) const {
  // Into the ellipse's own frame: u along the kappa_x axis, v along the kappa_y axis.
  const Eigen::Vector2d c(spec_.center_x_m, spec_.center_y_m);
  const Eigen::Vector2d d = rotation(spec_.beta_rad).transpose() * (p.template cast<double>() - c);
  return contour_distance(spec_.kappa_x_m, spec_.kappa_y_m, d[0], d[1]);
}

template class ContourReferenceT<double>;
template class ContourReferenceT<float>;

double contour_distance(double a, double b, double u, double v) {
  // First quadrant with the major semi-axis e0 on the first coordinate (the ellipse is
  // symmetric about both axes, so the distance is unchanged).
  double y0 = std::fabs(u);
  double y1 = std::fabs(v);
  double e0 = std::fabs(a);
  double e1 = std::fabs(b);
  if (e0 < e1) {
    const double te = e0;
    e0 = e1;
    e1 = te;
    const double ty = y0;
    y0 = y1;
    y1 = ty;
  }
  // Coordinates below 1e-14 of the semi-axis are put on the axis (moves the result by less than
  // that; keeps the bracket below away from the pole s = -e1^2).
  if (y0 < 1e-14 * e0) y0 = 0.0;
  if (y1 < 1e-14 * e1) y1 = 0.0;
  if (y1 == 0.0) {
    // On the major axis. Inside e0 y0 < e0^2 - e1^2 the closest point leaves the axis
    // (the multiplier s = -e1^2): x0 = e0^2 y0 / (e0^2 - e1^2), x1 = e1 sqrt(1 - (x0/e0)^2).
    const double denom = e0 * e0 - e1 * e1;
    if (e0 * y0 < denom) {
      const double x0_over_e0 = e0 * y0 / denom;
      const double x0 = e0 * x0_over_e0;
      const double x1 = e1 * std::sqrt(1.0 - x0_over_e0 * x0_over_e0);
      return std::hypot(x0 - y0, x1);
    }
    return std::fabs(y0 - e0);
  }
  if (y0 == 0.0) return std::fabs(y1 - e1);  // on the minor axis: closest point (0, e1)
  // General case: F(s) = (e0 y0 / (s + e0^2))^2 + (e1 y1 / (s + e1^2))^2 - 1 decreases from
  // +inf to -1 on s > -e1^2. Bracket: F(-e1^2 + e1 y1) >= 0 and
  // F(-e1^2 + |(e0 y0, e1 y1)|) <= 0.
  const double p0 = e0 * y0;
  const double p1 = e1 * y1;
  double lo = -e1 * e1 + p1;
  double hi = -e1 * e1 + std::hypot(p0, p1);
  double s = 0.5 * (lo + hi);
  for (int i = 0; i < 160; ++i) {
    s = 0.5 * (lo + hi);
    if (s <= lo || s >= hi) break;  // the bracket is down to adjacent doubles
    const double r0 = p0 / (s + e0 * e0);
    const double r1 = p1 / (s + e1 * e1);
    const double f = r0 * r0 + r1 * r1 - 1.0;
    if (f > 0.0) {
      lo = s;
    } else if (f < 0.0) {
      hi = s;
    } else {
      break;
    }
  }
  // Closest point x = (e0^2 y0 / (s + e0^2), e1^2 y1 / (s + e1^2)). Near the major axis inside
  // the ellipse s + e1^2 is tiny and known only to a few digits, so x1 comes from the ellipse
  // equation there instead (s + e0^2 >= s + e1^2 is the better conditioned denominator).
  const double x0 = e0 * e0 * y0 / (s + e0 * e0);
  double x1 = 0.0;
  if (s + e1 * e1 >= 0.5 * e1 * e1) {
    x1 = e1 * e1 * y1 / (s + e1 * e1);
  } else {
    const double r = x0 / e0;
    x1 = e1 * std::sqrt(r < 1.0 ? 1.0 - r * r : 0.0);
  }
  return std::hypot(x0 - y0, x1 - y1);
}

}  // namespace trajectory

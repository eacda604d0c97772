#include "trajectory/phri_tasks.hpp"

#include <algorithm>
#include <cmath>

// The float instantiations must compute in float: no silent promotion to double.
#pragma GCC diagnostic error "-Wdouble-promotion"

namespace trajectory::phri {
namespace {

template <class S>
S clampd(S v, S lo, S hi) {
  return std::min(std::max(v, lo), hi);
}

/// Exact minimiser of |d - a s1 - b s2|^2 over the box [lo1, hi1] x [lo2, hi2] (a, b linearly
/// independent): the unconstrained solution when it lies in the box, otherwise (the objective is
/// a convex quadratic) the best of the four edge minimisers, each a clamped 1-D projection.
template <class S>
void box_least_squares_2(const math::Vec3T<S>& d, const math::Vec3T<S>& a, const math::Vec3T<S>& b,
                         S lo1, S hi1, S lo2, S hi2, S& s1, S& s2) {
  const S aa = a.dot(a);
  const S bb = b.dot(b);
  const S ab = a.dot(b);
  const S ad = a.dot(d);
  const S bd = b.dot(d);
  const S det = aa * bb - ab * ab;
  const S u1 = (bb * ad - ab * bd) / det;
  const S u2 = (aa * bd - ab * ad) / det;
  if (u1 >= lo1 && u1 <= hi1 && u2 >= lo2 && u2 <= hi2) {
    s1 = u1;
    s2 = u2;
    return;
  }
  S best = S(0.0);
  bool first = true;
  const auto consider = [&](S c1, S c2) {
    const S f = (d - a * c1 - b * c2).squaredNorm();
    if (first || f < best) {
      best = f;
      s1 = c1;
      s2 = c2;
      first = false;
    }
  };
  for (const S e1 : {lo1, hi1}) consider(e1, clampd<S>((bd - ab * e1) / bb, lo2, hi2));
  for (const S e2 : {lo2, hi2}) consider(clampd<S>((ad - ab * e2) / aa, lo1, hi1), e2);
}

/// Cubic Hermite basis on t in [0, 1] and its derivative.
void hermite(double t, double h[4], double dh[4]) {
  const double t2 = t * t;
  const double t3 = t2 * t;
  h[0] = 2.0 * t3 - 3.0 * t2 + 1.0;
  h[1] = t3 - 2.0 * t2 + t;
  h[2] = -2.0 * t3 + 3.0 * t2;
  h[3] = t3 - t2;
  dh[0] = 6.0 * t2 - 6.0 * t;
  dh[1] = 3.0 * t2 - 4.0 * t + 1.0;
  dh[2] = -6.0 * t2 + 6.0 * t;
  dh[3] = 3.0 * t2 - 2.0 * t;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Example II.1
// ---------------------------------------------------------------------------------------------

bool KeyframeCurveTask::set_keyframes(const math::Pose* poses, int count) {
  if (poses == nullptr || count < 2 || count > kMaxKeyframes) {
    count_ = 0;
    return false;
  }
  count_ = count;
  for (int i = 0; i < count; ++i) {
    const auto k = static_cast<std::size_t>(i);
    p_[k] = poses[i].p;
    q_[k] = math::quat_normalized(poses[i].q);
    if (i > 0) q_[k] = math::quat_align(q_[k], q_[k - 1]);  // one hemisphere along the curve
  }
  const auto last = static_cast<std::size_t>(count - 1);
  for (std::size_t k = 0; k <= last; ++k) {
    // Catmull-Rom tangents per unit sigma (key frames one unit apart), one-sided at the ends.
    const std::size_t a = (k == 0) ? 0 : k - 1;
    const std::size_t b = (k == last) ? last : k + 1;
    const double span = static_cast<double>(b - a);
    dp_[k] = (p_[b] - p_[a]) / span;
    dq_[k] = (q_[b] - q_[a]) / span;
  }
  TaskParams lo = TaskParams::Zero();
  TaskParams hi = TaskParams::Zero();
  hi(0) = static_cast<double>(count - 1);
  set_bounds(1, lo, hi);
  return true;
}

void KeyframeCurveTask::evaluate(const TaskParams& sigma, TaskPoint& out) const {
  out.d_sigma.setZero();
  if (count_ < 2) {
    out.pose = math::Pose{};
    return;
  }
  const double s = clampd(sigma(0), 0.0, static_cast<double>(count_ - 1));
  int seg = static_cast<int>(std::floor(s));
  seg = std::min(std::max(seg, 0), count_ - 2);
  const double t = s - static_cast<double>(seg);
  double h[4];
  double dh[4];
  hermite(t, h, dh);
  const auto i0 = static_cast<std::size_t>(seg);
  const auto i1 = i0 + 1;
  out.pose.p = h[0] * p_[i0] + h[1] * dp_[i0] + h[2] * p_[i1] + h[3] * dp_[i1];
  out.d_sigma.block<3, 1>(0, 0) =
      dh[0] * p_[i0] + dh[1] * dp_[i0] + dh[2] * p_[i1] + dh[3] * dp_[i1];
  const math::Quat hq = h[0] * q_[i0] + h[1] * dq_[i0] + h[2] * q_[i1] + h[3] * dq_[i1];
  const math::Quat dhq = dh[0] * q_[i0] + dh[1] * dq_[i0] + dh[2] * q_[i1] + dh[3] * dq_[i1];
  const double nh = hq.norm();
  out.pose.q = hq / nh;
  // d (h / |h|) = (I - Q Q^T) h' / |h|.
  out.d_sigma.block<4, 1>(3, 0) = (dhq - out.pose.q * out.pose.q.dot(dhq)) / nh;
}

// ---------------------------------------------------------------------------------------------
// Example II.2 path
// ---------------------------------------------------------------------------------------------

LatitudeCirclePath::LatitudeCirclePath(const math::Vec3& centre, const math::Vec3& axis,
                                       const math::Vec3& ref, double ring_radius, double height,
                                       double s_min, double s_max)
    : c_(centre),
      k_(axis.normalized()),
      rho_(ring_radius),
      h_(height),
      radius_(std::sqrt(ring_radius * ring_radius + height * height)),
      s_min_(s_min),
      s_max_(s_max) {
  e_ = (ref - ref.dot(k_) * k_).normalized();
  b_ = k_.cross(e_);
  // At s = 0: xi = b (tangent), n = (rho e + h k) / R; R0 = [xi x n, xi, n].
  const math::Vec3 n = (rho_ * e_ + h_ * k_) / radius_;
  math::Mat3 r0;
  r0.col(0) = b_.cross(n);
  r0.col(1) = b_;
  r0.col(2) = n;
  q00_ = math::rotation_to_quat(r0);
}

SurfacePathFrame LatitudeCirclePath::frame(double s) const {
  SurfacePathFrame f;
  const double c = std::cos(s);
  const double sn = std::sin(s);
  const math::Vec3 radial = c * e_ + sn * b_;
  f.p = c_ + rho_ * radial + h_ * k_;
  f.dp = rho_ * (-sn * e_ + c * b_);
  f.n = (rho_ * radial + h_ * k_) / radius_;
  f.dn = k_.cross(f.n);
  f.q0 = math::quat_multiply(math::quat_from_axis_angle(k_, s), q00_);
  f.w0 = k_;
  return f;
}

// ---------------------------------------------------------------------------------------------
// Example II.4
// ---------------------------------------------------------------------------------------------

SurfaceOffsetTask::SurfaceOffsetTask(const math::Vec3& origin, const math::Vec3& t1,
                                     const math::Vec3& t2, double kappa, double half_width_1,
                                     double half_width_2, double height_max)
    : o_(origin), kappa_(kappa) {
  t1_ = t1.normalized();
  t2_ = (t2 - t2.dot(t1_) * t1_).normalized();
  n0_ = t1_.cross(t2_);
  TaskParams lo;
  TaskParams hi;
  lo << -half_width_1, -half_width_2, 0.0, -math::kPi, -math::kPi, -math::kPi;
  hi << half_width_1, half_width_2, height_max, math::kPi, math::kPi, math::kPi;
  set_bounds(6, lo, hi);
}

void SurfaceOffsetTask::evaluate(const TaskParams& sigma, TaskPoint& out) const {
  const double s1 = sigma(0);
  const double s2 = sigma(1);
  const double s3 = sigma(2);
  const math::Vec3 big_n = n0_ - kappa_ * (s1 * t1_ + s2 * t2_);
  const double len = big_n.norm();
  const math::Vec3 n = big_n / len;
  const math::Mat3 proj = (math::Mat3::Identity() - n * n.transpose()) / len;
  const math::Vec3 dn1 = proj * (-kappa_ * t1_);
  const math::Vec3 dn2 = proj * (-kappa_ * t2_);
  out.pose.p = o_ + s1 * t1_ + s2 * t2_ + 0.5 * kappa_ * (s1 * s1 + s2 * s2) * n0_ + s3 * n;
  const math::Vec3 phi = sigma.segment<3>(3);
  out.pose.q = math::quat_exp(phi);
  out.d_sigma.setZero();
  out.d_sigma.block<3, 1>(0, 0) = t1_ + kappa_ * s1 * n0_ + s3 * dn1;
  out.d_sigma.block<3, 1>(0, 1) = t2_ + kappa_ * s2 * n0_ + s3 * dn2;
  out.d_sigma.block<3, 1>(0, 2) = n;
  out.d_sigma.block<4, 3>(3, 3) = math::quat_exp_jacobian(phi);
}

bool SurfaceOffsetTask::nearest_analytic(const math::Pose& x, const DeviationMetric& /*metric*/,
                                         const TaskParams& sigma_prev, TaskParams& sigma) const {
  if (kappa_ != 0.0) return false;
  const math::Vec3 d = x.p - o_;
  sigma.setZero();
  // Orthonormal axes: the box projection is a per-axis clamp.
  sigma(0) = clampd(t1_.dot(d), lower()(0), upper()(0));
  sigma(1) = clampd(t2_.dot(d), lower()(1), upper()(1));
  sigma(2) = clampd(n0_.dot(d), lower()(2), upper()(2));
  // The orientation error vanishes (either sign of Q) at every rotation vector
  // (a + 2 pi n) u of the orientation, a u = log(Q) with a in [0, pi]; take the one in the box
  // nearest to the previous solution (continuity of sigma).
  const math::Vec3 phi0 = math::quat_log(math::quat_align(x.q, math::quat_identity()));
  const double a = phi0.norm();
  const math::Vec3 u = a > 1e-12 ? math::Vec3(phi0 / a) : math::Vec3::UnitX();
  const math::Vec3 prev = sigma_prev.segment<3>(3);
  math::Vec3 best = phi0;
  double best_d = (phi0 - prev).squaredNorm();
  for (int n = -2; n <= 2; ++n) {
    const math::Vec3 c = (a + 2.0 * math::kPi * n) * u;
    const bool inside = (c.array() >= lower().segment<3>(3).array()).all() &&
                        (c.array() <= upper().segment<3>(3).array()).all();
    const double dist = (c - prev).squaredNorm();
    if (inside && dist < best_d) {
      best = c;
      best_d = dist;
    }
  }
  sigma.segment<3>(3) = best;
  return true;
}

// ---------------------------------------------------------------------------------------------
// Example II.5
// ---------------------------------------------------------------------------------------------

PegInHoleTask::PegInHoleTask(const math::Vec3& origin, const math::Vec3& t1, const math::Vec3& t2,
                             const math::Vec3& lower, const math::Vec3& upper)
    : o_(origin) {
  t1_ = t1.normalized();
  t2_ = (t2 - t2.dot(t1_) * t1_).normalized();
  n_ = t1_.cross(t2_);
  math::Mat3 r0;
  r0.col(0) = t1_;
  r0.col(1) = t2_;
  r0.col(2) = n_;
  q0_ = math::rotation_to_quat(r0);
  TaskParams lo = TaskParams::Zero();
  TaskParams hi = TaskParams::Zero();
  lo.head<3>() = lower;
  hi.head<3>() = upper;
  hi(3) = 1.0;
  set_bounds(4, lo, hi);
}

void PegInHoleTask::evaluate(const TaskParams& sigma, TaskPoint& out) const {
  out.pose.p = o_ + sigma(0) * t1_ + sigma(1) * t2_ + sigma(2) * n_;
  // Q0 cos(pi s4) + J_Q0 n sin(pi s4) = Q_gc(2 pi s4; Q0, n).
  const double g = 2.0 * math::kPi * sigma(3);
  out.pose.q = math::great_circle(g, q0_, n_);
  out.d_sigma.setZero();
  out.d_sigma.block<3, 1>(0, 0) = t1_;
  out.d_sigma.block<3, 1>(0, 1) = t2_;
  out.d_sigma.block<3, 1>(0, 2) = n_;
  out.d_sigma.block<4, 1>(3, 3) = 2.0 * math::kPi * math::great_circle_derivative(g, q0_, n_);
}

bool PegInHoleTask::nearest_analytic(const math::Pose& x, const DeviationMetric& /*metric*/,
                                     const TaskParams& /*sigma_prev*/, TaskParams& sigma) const {
  const math::Vec3 d = x.p - o_;
  sigma.setZero();
  sigma(0) = clampd(t1_.dot(d), lower()(0), upper()(0));
  sigma(1) = clampd(t2_.dot(d), lower()(1), upper()(1));
  sigma(2) = clampd(n_.dot(d), lower()(2), upper()(2));
  const double two_pi = 2.0 * math::kPi;
  sigma(3) =
      math::great_circle_nearest_unsigned(x.q, q0_, n_, two_pi * lower()(3), two_pi * upper()(3)) /
      two_pi;
  return true;
}

// ---------------------------------------------------------------------------------------------
// Cutting arc, seed 004 eq. (27)-(28)
// ---------------------------------------------------------------------------------------------

template <class S>
CuttingArcTaskT<S>::CuttingArcTaskT(const CuttingArcParams& params) : params_(params) {
  // The axes in double, rounded to S once.
  const math::Vec3 u1 = params.v1.normalized();
  const math::Vec3 u2 = (params.v2 - params.v2.dot(u1) * u1).normalized();
  u1_ = u1.cast<S>();
  u2_ = u2.cast<S>();
  k_ = u1.cross(u2).cast<S>();
  const math::Quat q_start = math::quat_normalized(params.q_start);
  q_start_ = q_start.cast<S>();
  dq_start_ = (math::quat_jacobian(q_start) * u1.cross(u2)).cast<S>();
  centre_ = params.centre.cast<S>();
  radius_ = static_cast<S>(params.radius);
  turn_sign_ = params.orientation_turn_sign < 0.0 ? S(-1.0) : S(1.0);
  Params lo = Params::Zero();
  Params hi = Params::Zero();
  lo(0) = static_cast<S>(params.sigma_min);
  hi(0) = static_cast<S>(params.sigma_max);
  this->set_bounds(1, lo, hi);
}

template <class S>
void CuttingArcTaskT<S>::evaluate(const Params& sigma, Point& out) const {
  // One sine and cosine, of the half angle a = pi sigma: the position turns by 2 a (27), the
  // orientation's quaternion by a (28); cos 2a = 1 - 2 sin^2 a, sin 2a = 2 sin a cos a.
  const S pi = S(math::kPi);
  const S a = pi * sigma(0);
  const S ca = std::cos(a);
  const S sa = std::sin(a);
  const S c = S(1.0) - S(2.0) * sa * sa;
  const S s = S(2.0) * sa * ca;
  const S r = radius_;
  out.pose.p = centre_ + r * (c * u1_ + s * u2_);  // seed 004 eq. (27)
  // seed 004 eq. (28), sign derived (see the header): [cos(pi s), sign sin(pi s) k] * Q_start
  // = Q_gc(sign 2 pi sigma; Q_start, k) = Q_start cos a + sign sin a J_Qstart k (eq. (35)).
  const S sg = turn_sign_;
  out.pose.q = ca * q_start_ + (sg * sa) * dq_start_;
  out.d_sigma.setZero();
  out.d_sigma.template block<3, 1>(0, 0) = (S(2.0) * pi * r) * (-s * u1_ + c * u2_);
  out.d_sigma.template block<4, 1>(3, 0) = pi * (-sa * q_start_ + (sg * ca) * dq_start_);
}

// ---------------------------------------------------------------------------------------------
// Folding, Section VI-B
// ---------------------------------------------------------------------------------------------

template <class S>
FoldingPlaneTaskT<S>::FoldingPlaneTaskT(const FoldingParams& params)
    : p0_(params.p0.cast<S>()),
      v_(params.v.cast<S>()),
      lambda_(params.lambda.normalized().cast<S>()) {
  n_ = params.v.cross(params.lambda.normalized()).normalized().cast<S>();
  q_d0_ = math::quat_normalized(params.q_d0).cast<S>();
  Params lo = Params::Zero();
  Params hi = Params::Zero();
  lo(0) = static_cast<S>(params.sigma1_min);
  hi(0) = static_cast<S>(params.sigma1_max);
  lo(1) = static_cast<S>(params.sigma2_min);
  hi(1) = static_cast<S>(params.sigma2_max);
  lo(2) = static_cast<S>(params.sigma3_min);
  hi(2) = static_cast<S>(params.sigma3_max);
  this->set_bounds(3, lo, hi);
}

template <class S>
void FoldingPlaneTaskT<S>::evaluate(const Params& sigma, Point& out) const {
  out.pose.p = p0_ + sigma(0) * v_ + sigma(1) * lambda_;
  out.pose.q = math::great_circle<S>(sigma(2), q_d0_, n_);  // Q_gc(sigma_3; Q_d0, n), eq. (35)
  out.d_sigma.setZero();
  out.d_sigma.template block<3, 1>(0, 0) = v_;
  out.d_sigma.template block<3, 1>(0, 1) = lambda_;
  out.d_sigma.template block<4, 1>(3, 2) = math::great_circle_derivative<S>(sigma(2), q_d0_, n_);
}

template <class S>
bool FoldingPlaneTaskT<S>::nearest_analytic(const math::PoseT<S>& x,
                                            const DeviationMetricT<S>& /*metric*/,
                                            const Params& /*sigma_prev*/, Params& sigma) const {
  sigma.setZero();
  S s1 = S(0.0);
  S s2 = S(0.0);
  box_least_squares_2<S>(x.p - p0_, v_, lambda_, this->lower()(0), this->upper()(0),
                         this->lower()(1), this->upper()(1), s1, s2);
  sigma(0) = s1;
  sigma(1) = s2;
  // Appendix A: gamma* = 2 atan2(dQ0^T Q, Q0^T Q), bounded to [sigma3_min, sigma3_max].
  sigma(2) =
      math::great_circle_nearest_unsigned<S>(x.q, q_d0_, n_, this->lower()(2), this->upper()(2));
  return true;
}

template <class S>
FoldingArcTaskT<S>::FoldingArcTaskT(const FoldingParams& params)
    : p_lambda_(params.p_lambda.cast<S>()),
      lambda_(params.lambda.normalized().cast<S>()),
      p_0b_(params.p0.cast<S>()),
      q_0b_(math::quat_normalized(params.q_d0).cast<S>()) {
  Params lo = Params::Zero();
  Params hi = Params::Zero();
  lo(0) = static_cast<S>(params.arc_min);
  hi(0) = static_cast<S>(params.arc_max);
  this->set_bounds(1, lo, hi);
}

template <class S>
void FoldingArcTaskT<S>::set_start(const math::PoseT<S>& x_switch) {
  p_0b_ = x_switch.p;
  q_0b_ = math::quat_normalized<S>(x_switch.q);
}

template <class S>
void FoldingArcTaskT<S>::evaluate(const Params& sigma, Point& out) const {
  const S s = sigma(0);
  const math::QuatT<S> rot = math::quat_from_axis_angle<S>(lambda_, s);
  const math::Vec3T<S> arm = math::quat_to_rotation<S>(rot) * (p_0b_ - p_lambda_);
  out.pose.p = p_lambda_ + arm;  // p_lambda + Rot(lambda, sigma) (p_0b - p_lambda)
  out.pose.q = math::great_circle<S>(s, q_0b_, lambda_);  // Q_gc(sigma; Q_0b, lambda)
  out.d_sigma.setZero();
  out.d_sigma.template block<3, 1>(0, 0) = lambda_.cross(arm);
  out.d_sigma.template block<4, 1>(3, 0) = math::great_circle_derivative<S>(s, q_0b_, lambda_);
}

template <class S>
FoldingTaskT<S>::FoldingTaskT(const FoldingParams& params) : plane_(params), arc_(params) {}

template <class S>
const TaskT<S>& FoldingTaskT<S>::active() const {
  if (phase_ == 2) return arc_;
  return plane_;
}

template <class S>
TaskParamsT<S> FoldingTaskT<S>::switch_to_rotation(const math::PoseT<S>& x_switch) {
  arc_.set_start(x_switch);
  phase_ = 2;
  return TaskParamsT<S>::Zero();
}

template <class S>
TaskParamsT<S> FoldingTaskT<S>::switch_to_contact() {
  phase_ = 1;
  return TaskParamsT<S>::Zero();
}

template class CuttingArcTaskT<double>;
template class CuttingArcTaskT<float>;
template class FoldingPlaneTaskT<double>;
template class FoldingPlaneTaskT<float>;
template class FoldingArcTaskT<double>;
template class FoldingArcTaskT<float>;
template class FoldingTaskT<double>;
template class FoldingTaskT<float>;

}  // namespace trajectory::phri

#include "control/contour/vcs_error.hpp"

#include <cmath>

// The float instantiation must compute in float: no silent promotion to double.
#pragma GCC diagnostic error "-Wdouble-promotion"

namespace control::vcs {

// seed 000 eq. (7)
template <class S>
Mat2T<S> projection(S gamma) {
  const S s = std::sin(gamma);
  const S c = std::cos(gamma);
  Mat2T<S> t;
  t << -s, c, c, s;
  return t;
}

template <class S>
Mat2T<S> projection_rate(S gamma, std::type_identity_t<S> gamma_d) {
  const S s = std::sin(gamma);
  const S c = std::cos(gamma);
  Mat2T<S> t;
  t << -c, -s, -s, c;
  return gamma_d * t;
}

// seed 000 eq. (6)-(8) and their time derivative
template <class S>
TransformedErrorT<S> transform_error(const trajectory::ContourReferenceT<S>& contour,
                                     const trajectory::ContourSampleT<S>& s,
                                     const trajectory::Vec2Arg<S>& p_a,
                                     const trajectory::Vec2Arg<S>& pd_a) {
  const Mat2T<S>& a = contour.shape_inverse();  // (T_beta kappa)^-1
  const Vec2T<S> e_bar = a * (s.p - p_a);       // E
  const Vec2T<S> de_bar = a * (s.pd - pd_a);    // E_dot
  const Vec2T<S> eps = projection(s.gamma) * e_bar;
  const Vec2T<S> deps = projection_rate(s.gamma, s.gamma_d) * e_bar + projection(s.gamma) * de_bar;
  TransformedErrorT<S> e;
  e.eps_n = eps[0];
  e.eps_t = eps[1];
  e.deps_n = deps[0];
  e.deps_t = deps[1];
  return e;
}

// seed 000 eq. (14), with |eps_t| clamped to limit_ratio R (see the header)
template <class S>
NormalIndexT<S> contour_index(const TransformedErrorT<S>& e, std::type_identity_t<S> radius,
                              std::type_identity_t<S> limit_ratio) {
  NormalIndexT<S> ni;
  const S limit = limit_ratio * radius;
  S et = e.eps_t;
  if (!(std::fabs(et) <= limit)) {
    ni.saturated = true;
    et = et < S(0) ? -limit : limit;  // a NaN eps_t is clamped as well
  }
  ni.sigma = radius * radius - et * et;
  const S root = std::sqrt(ni.sigma);
  ni.delta_n = radius - root;
  ni.value = e.eps_n - ni.delta_n;
  ni.curved = !ni.saturated;
  ni.coupling = ni.curved ? -et / root : S(0);
  ni.rate = e.deps_n + ni.coupling * e.deps_t;
  return ni;
}

template <class S>
NormalIndexT<S> normal_error(const TransformedErrorT<S>& e) {
  NormalIndexT<S> ni;
  ni.value = e.eps_n;
  ni.rate = e.deps_n;
  return ni;
}

// seed 000 eq. (15), eta1 as printed
template <class S>
S eta1(const TransformedErrorT<S>& e, const NormalIndexT<S>& ni, std::type_identity_t<S> gamma_d,
       std::type_identity_t<S> gamma_dd) {
  // The eps_n'' part of (13): present for every normal variable.
  S v = -S(2) * gamma_d * e.deps_t + gamma_d * gamma_d * e.eps_n - gamma_dd * e.eps_t;
  if (ni.curved) {
    const S inv_root = S(1) / std::sqrt(ni.sigma);  // sigma^-1/2
    const S ete = e.eps_t * e.deps_t;
    v -= ete * ete * inv_root * inv_root * inv_root;  // (eps_t eps_t')^2 sigma^-3/2
    v -= (e.deps_t * e.deps_t + e.eps_t * (S(2) * gamma_d * e.deps_n + gamma_dd * e.eps_n +
                                           gamma_d * gamma_d * e.eps_t)) *
         inv_root;
  }
  return v;
}

// seed 000 eq. (15), eta2
template <class S>
S eta2(const NormalIndexT<S>& ni, std::type_identity_t<S> tau_eps_t) {
  return ni.coupling * tau_eps_t;
}

// seed 000 eq. (34)
template <class S>
S sat(S z, std::type_identity_t<S> rho) {
  if (std::fabs(z) > rho) return z > S(0) ? S(1) : S(-1);
  return rho > S(0) ? z / rho : S(0);
}

#define MC_VCS_INSTANTIATE(S)                                                                      \
  template Mat2T<S> projection<S>(S);                                                              \
  template Mat2T<S> projection_rate<S>(S, std::type_identity_t<S>);                                \
  template TransformedErrorT<S> transform_error<S>(                                                \
      const trajectory::ContourReferenceT<S>&, const trajectory::ContourSampleT<S>&,               \
      const trajectory::Vec2Arg<S>&, const trajectory::Vec2Arg<S>&);                               \
  template NormalIndexT<S> contour_index<S>(const TransformedErrorT<S>&, std::type_identity_t<S>,  \
                                            std::type_identity_t<S>);                              \
  template NormalIndexT<S> normal_error<S>(const TransformedErrorT<S>&);                           \
  template S eta1<S>(const TransformedErrorT<S>&, const NormalIndexT<S>&, std::type_identity_t<S>, \
                     std::type_identity_t<S>);                                                     \
  template S eta2<S>(const NormalIndexT<S>&, std::type_identity_t<S>);                             \
  template S sat<S>(S, std::type_identity_t<S>);
MC_VCS_INSTANTIATE(double)
MC_VCS_INSTANTIATE(float)
#undef MC_VCS_INSTANTIATE

}  // namespace control::vcs

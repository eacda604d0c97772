// Error transform of seed 000 (Chen & Peng) into the virtual contouring space (VCS), the contour
// index and the terms of its dynamics. Free functions, heap-free; used by the contour laws.
//
// seed 000 eq. (6)-(8): eps = [eps_n, eps_t]^T = T(gamma) (T_beta kappa)^-1 (P_d - P_a)
//                              = T(gamma) E,  E = P_bar_d - P_bar_a (VCS error vector)
// seed 000 eq. (7):     T(gamma) = [-sin g  cos g; cos g  sin g]: symmetric, T T = I (so
//                       T^-1 = T^T = T, an orthogonal reflection with det T = -1).
// Rate: d eps/dt = T_dot E + T E_dot with T_dot = gamma_dot [-cos g  -sin g; -sin g  cos g].
// seed 000 eq. (9), (13): with T T_dot = gamma_dot [0 1; -1 0] and
//   T T_ddot = [-gamma_dot^2  gamma_ddot; -gamma_ddot  -gamma_dot^2] (differentiate T T = I),
//   eps_n'' + 2 gamma' eps_t' - gamma'^2 eps_n + gamma'' eps_t = Lambda_n + tau_eps_n
//   eps_t'' - 2 gamma' eps_n' - gamma'' eps_n - gamma'^2 eps_t = Lambda_t + tau_eps_t
//
// seed 000 eq. (14), contour index: eps_Ind = eps_n - delta_n, delta_n = R - sqrt(R^2 - eps_t^2)
// with R the radius of the desired profile in the VCS: R = 1, the unit circle of eq. (4).
// On that circle (a lag of angle a behind P_bar_d): eps_n = 1 - cos a, eps_t = sin a, so
// eps_Ind = 0 there for |a| < pi/2, while eps_n (the T-N error) is not.
//
// seed 000 eq. (15): eps_Ind'' = tau_eps_n + eta1 + eta2 + eta3 + Lambda_n with sigma = R^2 -
// eps_t^2 and (u_t of the print is the tangential control tau_eps_t)
//   eta1 = -2 g' eps_t' + g'^2 eps_n - g'' eps_t - (eps_t eps_t')^2 sigma^-3/2
//          - [eps_t'^2 + eps_t (2 g' eps_n' + g'' eps_n + g'^2 eps_t)] sigma^-1/2
//   eta2 = -eps_t tau_eps_t sigma^-1/2,   eta3 = -eps_t Lambda_t sigma^-1/2
// Derivation (checked by the tests): eps_Ind = eps_n - R + sqrt(sigma), so with
// c = d eps_Ind / d eps_t = -eps_t sigma^-1/2 and d2 eps_Ind / d eps_t2 = -R^2 sigma^-3/2,
//   eps_Ind' = eps_n' + c eps_t',  eps_Ind'' = eps_n'' + c eps_t'' - R^2 sigma^-3/2 eps_t'^2;
// substituting eps_n'' and eps_t'' from (13) gives exactly the three eta terms above.
//
// |eps_t| >= R (eq. (14) undefined): the index is evaluated with eps_t clamped to
// +-limit_ratio R (default 0.95 R, where sigma >= 0.0975 R^2). It stays continuous in eps_t; past
// the limit delta_n is constant, so c = 0, the curvature term vanishes (eta1 keeps only the eps_n''
// terms, eta2 = eta3 = 0) and the law regulates eps_n - delta_n(limit) like the T-N law until the
// tangential error is back inside. `saturated` reports it (the controllers count those cycles).
//
// Scalar type (issue 8): everything here is templated on the scalar S (double, or float);
// TransformedError and NormalIndex are the double instantiation, and S is deduced from the first
// argument alone. Both instantiations are compiled in vcs_error.cpp.
#pragma once

#include <type_traits>

#include <Eigen/Core>

#include "trajectory/contour/contour_reference.hpp"

namespace control::vcs {

template <class S>
using Vec2T = trajectory::Vec2T<S>;
template <class S>
using Mat2T = trajectory::Mat2T<S>;

/// T(gamma), seed 000 eq. (7).
template <class S>
[[nodiscard]] Mat2T<S> projection(S gamma);
/// dT/dt for gamma_dot.
template <class S>
[[nodiscard]] Mat2T<S> projection_rate(S gamma, std::type_identity_t<S> gamma_d);

/// The transformed error and its rate.
template <class S>
struct TransformedErrorT {
  S eps_n = S(0);   ///< normal tracking error, VCS [-]
  S eps_t = S(0);   ///< tangential tracking error, VCS [-]
  S deps_n = S(0);  ///< [1/s]
  S deps_t = S(0);  ///< [1/s]
};
using TransformedError = TransformedErrorT<double>;

/// seed 000 eq. (6)-(8) for the actual position p_a [m] and velocity pd_a [m/s].
template <class S>
[[nodiscard]] TransformedErrorT<S> transform_error(const trajectory::ContourReferenceT<S>& contour,
                                                   const trajectory::ContourSampleT<S>& s,
                                                   const trajectory::Vec2Arg<S>& p_a,
                                                   const trajectory::Vec2Arg<S>& pd_a);

/// The regulated normal variable (the contour index, or eps_n for the T-N law) and the
/// coefficients of its dynamics.
template <class S>
struct NormalIndexT {
  S value = S(0);          ///< eps_Ind (14) (or eps_n) [-]
  S rate = S(0);           ///< d/dt [1/s]
  S delta_n = S(0);        ///< over-cut correction of (14) [-]
  S sigma = S(0);          ///< R^2 - eps_t^2 with eps_t clamped [-] (0 for the T-N law)
  S coupling = S(0);       ///< d value / d eps_t = -eps_t sigma^-1/2 (0 when saturated, T-N)
  bool curved = false;     ///< the delta_n terms of (15) are active (CI and not saturated)
  bool saturated = false;  ///< |eps_t| > limit_ratio R: eps_t was clamped in (14)
};
using NormalIndex = NormalIndexT<double>;

/// seed 000 eq. (14) with the clamp described above. radius = R > 0, limit_ratio in (0, 1).
template <class S>
[[nodiscard]] NormalIndexT<S> contour_index(const TransformedErrorT<S>& e,
                                            std::type_identity_t<S> radius,
                                            std::type_identity_t<S> limit_ratio);
/// The T-N variable: eps_n itself (delta_n = 0).
template <class S>
[[nodiscard]] NormalIndexT<S> normal_error(const TransformedErrorT<S>& e);

/// eta1 of seed 000 eq. (15) (only its first three terms when !ni.curved).
template <class S>
[[nodiscard]] S eta1(const TransformedErrorT<S>& e, const NormalIndexT<S>& ni,
                     std::type_identity_t<S> gamma_d, std::type_identity_t<S> gamma_dd);
/// eta2 = -eps_t u_t sigma^-1/2 = coupling * tau_eps_t (0 when !ni.curved).
template <class S>
[[nodiscard]] S eta2(const NormalIndexT<S>& ni, std::type_identity_t<S> tau_eps_t);

/// sat(z, rho) of seed 000 eq. (34): sgn(z) outside the layer |z| <= rho, z / rho inside.
template <class S>
[[nodiscard]] S sat(S z, std::type_identity_t<S> rho);

}  // namespace control::vcs

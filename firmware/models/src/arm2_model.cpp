#include "models/arm2_model.hpp"

#include <cmath>

// The float instantiation must compute in float: no silent promotion to double.
#pragma GCC diagnostic error "-Wdouble-promotion"

namespace models {

Arm2Model make_arm2_model(const Arm2Params& p) {
  Arm2Model m;
  m.m1 = p.m1;
  m.m2 = p.m2;
  m.l1 = p.l1;
  m.l2 = p.l2;
  m.lc1 = 0.5 * p.l1;
  m.lc2 = 0.5 * p.l2;
  m.i1 = p.m1 * p.l1 * p.l1 / 12.0;
  m.i2 = p.m2 * p.l2 * p.l2 / 12.0;
  m.g = p.g;
  return m;
}

template <class S>
Arm2ModelT<S> cast_model(const Arm2Model& m) {
  Arm2ModelT<S> r;
  r.m1 = static_cast<S>(m.m1);
  r.m2 = static_cast<S>(m.m2);
  r.l1 = static_cast<S>(m.l1);
  r.l2 = static_cast<S>(m.l2);
  r.lc1 = static_cast<S>(m.lc1);
  r.lc2 = static_cast<S>(m.lc2);
  r.i1 = static_cast<S>(m.i1);
  r.i2 = static_cast<S>(m.i2);
  r.g = static_cast<S>(m.g);
  return r;
}

// seed 000 Appendix, G(theta)
template <class S>
const Vec2T<S>& compute_gravity(const Arm2ModelT<S>& m, Arm2DataT<S>& data, const Vec2Arg<S>& q) {
  const S c1 = std::cos(q[0]);
  const S c12 = std::cos(q[0] + q[1]);
  data.gravity[1] = m.m2 * m.g * m.lc2 * c12;
  data.gravity[0] = m.m1 * m.g * m.lc1 * c1 + m.m2 * m.g * m.l1 * c1 + data.gravity[1];
  return data.gravity;
}

// seed 000 Appendix, M(theta), with the link inertias I1, I2 where the print has l1, l2
template <class S>
const Mat2T<S>& compute_mass_matrix(const Arm2ModelT<S>& m, Arm2DataT<S>& data,
                                    const Vec2Arg<S>& q) {
  const S c2 = std::cos(q[1]);
  const S m22 = m.m2 * m.lc2 * m.lc2 + m.i2;
  const S m12 = m.m2 * (m.l1 * m.lc2 * c2 + m.lc2 * m.lc2) + m.i2;
  const S m11 = m.m1 * m.lc1 * m.lc1 +
                m.m2 * (m.l1 * m.l1 + m.lc2 * m.lc2 + S(2) * m.l1 * m.lc2 * c2) + m.i1 + m.i2;
  data.mass << m11, m12, m12, m22;
  return data.mass;
}

// seed 000 Appendix, C(theta, theta_dot) theta_dot
template <class S>
const Vec2T<S>& compute_coriolis(const Arm2ModelT<S>& m, Arm2DataT<S>& data, const Vec2Arg<S>& q,
                                 const Vec2Arg<S>& qd) {
  const S h = m.m2 * m.l1 * m.lc2 * std::sin(q[1]);
  data.coriolis[0] = -S(2) * h * qd[1] * qd[0] - h * qd[1] * qd[1];
  data.coriolis[1] = h * qd[0] * qd[0];
  return data.coriolis;
}

// seed 000 eq. (2), Appendix h(theta)
template <class S>
Vec2T<S> forward_kinematics(const Arm2ModelT<S>& m, const Vec2Arg<S>& q) {
  const S a = q[0] + q[1];
  return {m.l1 * std::cos(q[0]) + m.l2 * std::cos(a), m.l1 * std::sin(q[0]) + m.l2 * std::sin(a)};
}

#define MC_ARM2_MODEL_INSTANTIATE(S)                                                   \
  template Arm2ModelT<S> cast_model<S>(const Arm2Model&);                              \
  template const Vec2T<S>& compute_gravity<S>(const Arm2ModelT<S>&, Arm2DataT<S>&,     \
                                              const Vec2Arg<S>&);                      \
  template const Mat2T<S>& compute_mass_matrix<S>(const Arm2ModelT<S>&, Arm2DataT<S>&, \
                                                  const Vec2Arg<S>&);                  \
  template const Vec2T<S>& compute_coriolis<S>(const Arm2ModelT<S>&, Arm2DataT<S>&,    \
                                               const Vec2Arg<S>&, const Vec2Arg<S>&);  \
  template Vec2T<S> forward_kinematics<S>(const Arm2ModelT<S>&, const Vec2Arg<S>&);
MC_ARM2_MODEL_INSTANTIATE(double)
MC_ARM2_MODEL_INSTANTIATE(float)
#undef MC_ARM2_MODEL_INSTANTIATE

}  // namespace models

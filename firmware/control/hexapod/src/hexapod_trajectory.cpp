// Seed 003 desired motions: see the header.
#include "control/hexapod/hexapod_trajectory.hpp"

#include <cmath>

// The float instantiation must compute in float: no silent promotion to double.
#pragma GCC diagnostic error "-Wdouble-promotion"

namespace control::hexapod {

template <class S>
void HexapodTrajectoryT<S>::at(double t, models::hexapod::MotionT<S>& out) const {
  using Vec3 = models::hexapod::Vec3T<S>;
  const S kPi = static_cast<S>(3.14159265358979323846);
  out.x.r.setIdentity();
  out.v.setZero();
  out.a.setZero();
  const Vec3 home(S(0), S(0), static_cast<S>(spec_.z_home));
  const S tm = static_cast<S>(t - spec_.hold_s);  // motion time
  if (spec_.kind == TaskKind::kCircle) {
    const S rad = S(0.5) * static_cast<S>(spec_.circle_diameter_m);
    const S omega = S(2) * kPi * static_cast<S>(spec_.circle_frequency_hz);
    S phi = S(0), phid = S(0), phidd = S(0);
    if (tm > S(0)) {
      const S tr = static_cast<S>(spec_.ramp_s);
      if (tr > S(0) && tm < tr) {
        const S s = tm / tr;
        const S s3 = s * s * s;
        phid = omega * s3 * (S(10) - S(15) * s + S(6) * s * s);
        phidd = omega * S(30) * s * s * (S(1) - s) * (S(1) - s) / tr;
        phi = omega * tr * s3 * s * (S(2.5) - S(3) * s + s * s);
      } else {
        phi = omega * (S(0.5) * tr + (tm - tr));
        phid = omega;
      }
    }
    const S c = std::cos(phi), s = std::sin(phi);
    out.x.o = home + Vec3(-rad + rad * c, rad * s, S(0));
    out.v.template head<3>() = rad * phid * Vec3(-s, c, S(0));
    out.a.template head<3>() =
        rad * phidd * Vec3(-s, c, S(0)) - rad * phid * phid * Vec3(c, s, S(0));
    return;
  }
  const S a = static_cast<S>(spec_.square_edge_m);
  const S te = static_cast<S>(spec_.square_edge_time_s);
  const S z(0);
  const Vec3 corners[4] = {Vec3(z, z, z), Vec3(a, z, z), Vec3(a, a, z), Vec3(z, a, z)};
  Vec3 base = home;
  if (spec_.kind == TaskKind::kSquareOffset) base += spec_.offset.template cast<S>();
  if (tm <= S(0) || te <= S(0)) {
    out.x.o = base;
    return;
  }
  const S edges = tm / te;
  const S fl = std::floor(edges);
  const int edge = static_cast<int>(std::fmod(fl, S(4)));
  const S tau = edges - fl;
  const Vec3 p0 = corners[edge];
  const Vec3 d = corners[(edge + 1) % 4] - p0;
  const S w = S(2) * kPi * tau;
  const S sp = tau - std::sin(w) / (S(2) * kPi);
  const S spd = (S(1) - std::cos(w)) / te;
  const S spdd = S(2) * kPi * std::sin(w) / (te * te);
  out.x.o = base + p0 + sp * d;
  out.v.template head<3>() = spd * d;
  out.a.template head<3>() = spdd * d;
}

template class HexapodTrajectoryT<double>;
template class HexapodTrajectoryT<float>;

}  // namespace control::hexapod

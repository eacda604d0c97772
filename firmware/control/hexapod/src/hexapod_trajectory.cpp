// Seed 003 desired motions: see the header.
#include "control/hexapod/hexapod_trajectory.hpp"

#include <cmath>

namespace control::hexapod {

namespace {
constexpr double kPi = 3.14159265358979323846;
using models::hexapod::Vec3;
}  // namespace

void HexapodTrajectory::at(double t, models::hexapod::Motion& out) const {
  out.x.r.setIdentity();
  out.v.setZero();
  out.a.setZero();
  const Vec3 home(0.0, 0.0, spec_.z_home);
  const double tm = t - spec_.hold_s;  // motion time
  if (spec_.kind == TaskKind::kCircle) {
    const double rad = 0.5 * spec_.circle_diameter_m;
    const double omega = 2.0 * kPi * spec_.circle_frequency_hz;
    double phi = 0.0, phid = 0.0, phidd = 0.0;
    if (tm > 0.0) {
      const double tr = spec_.ramp_s;
      if (tr > 0.0 && tm < tr) {
        const double s = tm / tr;
        const double s3 = s * s * s;
        phid = omega * s3 * (10.0 - 15.0 * s + 6.0 * s * s);
        phidd = omega * 30.0 * s * s * (1.0 - s) * (1.0 - s) / tr;
        phi = omega * tr * s3 * s * (2.5 - 3.0 * s + s * s);
      } else {
        phi = omega * (0.5 * tr + (tm - tr));
        phid = omega;
      }
    }
    const double c = std::cos(phi), s = std::sin(phi);
    out.x.o = home + Vec3(-rad + rad * c, rad * s, 0.0);
    out.v.head<3>() = rad * phid * Vec3(-s, c, 0.0);
    out.a.head<3>() = rad * phidd * Vec3(-s, c, 0.0) - rad * phid * phid * Vec3(c, s, 0.0);
    return;
  }
  const double a = spec_.square_edge_m;
  const double te = spec_.square_edge_time_s;
  const Vec3 corners[4] = {Vec3(0, 0, 0), Vec3(a, 0, 0), Vec3(a, a, 0), Vec3(0, a, 0)};
  Vec3 base = home;
  if (spec_.kind == TaskKind::kSquareOffset) base += spec_.offset;
  if (tm <= 0.0 || te <= 0.0) {
    out.x.o = base;
    return;
  }
  const double edges = tm / te;
  const double fl = std::floor(edges);
  const int edge = static_cast<int>(std::fmod(fl, 4.0));
  const double tau = edges - fl;
  const Vec3 p0 = corners[edge];
  const Vec3 d = corners[(edge + 1) % 4] - p0;
  const double w = 2.0 * kPi * tau;
  const double sp = tau - std::sin(w) / (2.0 * kPi);
  const double spd = (1.0 - std::cos(w)) / te;
  const double spdd = 2.0 * kPi * std::sin(w) / (te * te);
  out.x.o = base + p0 + sp * d;
  out.v.head<3>() = spd * d;
  out.a.head<3>() = spdd * d;
}

}  // namespace control::hexapod

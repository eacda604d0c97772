#include "control/impedance/task_path.hpp"

#include <cmath>
#include <numbers>

namespace control::impedance {

namespace {

constexpr double kPi = std::numbers::pi;

Eigen::Vector2d unit(double angle) { return {std::cos(angle), std::sin(angle)}; }

}  // namespace

PathPoint task_point(const TaskGeometry& g, double u) {
  const double delta = g.stiffness > 0.0 ? g.contact_force / g.stiffness : 0.0;
  u -= std::floor(u);
  PathPoint pt;
  switch (g.shape) {
    case TaskShape::kCircle: {
      // start on the side facing the base (angle pi), counter-clockwise
      const Eigen::Vector2d n = unit(kPi + 2.0 * kPi * u);
      pt.n = n;
      pt.p = g.center + (g.size - delta) * n;
      break;
    }
    case TaskShape::kTriangle: {
      // rounded prism: core triangle of circumradius R (vertices v_k at 210 + 120 k degrees)
      // grown by the corner radius rho; the path at depth delta runs at r = rho - delta from the
      // core: three edges of length R sqrt 3 shifted by r along their outward normals (at
      // 270 + 120 k degrees) and three arcs of radius r (120 degrees each) about the vertices,
      // at constant speed along the perimeter
      const double r = g.corner_radius - delta;
      const double len = g.size * std::sqrt(3.0);
      const double perim = 3.0 * len + 2.0 * kPi * r;
      double s = u * perim;
      const double a0 = 210.0 * kPi / 180.0;
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector2d v0 = g.center + g.size * unit(a0 + 2.0 * kPi / 3.0 * k);
        const Eigen::Vector2d v1 = g.center + g.size * unit(a0 + 2.0 * kPi / 3.0 * (k + 1));
        const double na = (270.0 + 120.0 * k) * kPi / 180.0;
        if (s <= len) {
          pt.n = unit(na);
          pt.p = v0 + r * pt.n + (s / len) * (v1 - v0);
          return pt;
        }
        s -= len;
        const double arc = 2.0 * kPi / 3.0 * r;
        if (s <= arc || k == 2) {
          const double phi = na + (r > 0.0 ? s / r : 0.0);
          pt.n = unit(phi);
          pt.p = v1 + r * pt.n;
          return pt;
        }
        s -= arc;
      }
      break;
    }
    case TaskShape::kSine: {
      const double k = 2.0 * kPi / g.wavelength;
      const double x = g.center[0] + g.travel * std::sin(2.0 * kPi * u);
      const double y = g.center[1] + g.size * std::sin(k * (x - g.center[0]));
      const double dy = g.size * k * std::cos(k * (x - g.center[0]));
      pt.n = Eigen::Vector2d(-dy, 1.0).normalized();
      pt.p = Eigen::Vector2d(x, y) - delta * pt.n;
      break;
    }
  }
  return pt;
}

bool raw_joint_trajectory(const Arm2Model<double>& m, const TaskGeometry& g, std::span<double> q1,
                          std::span<double> q2) {
  const std::size_t n = q1.size() < q2.size() ? q1.size() : q2.size();
  bool ok = true;
  for (std::size_t k = 0; k < n; ++k) {
    const PathPoint pt = task_point(g, static_cast<double>(k) / static_cast<double>(n));
    Vec2<double> q;
    ok = inverse_kinematics<double>(m, pt.p, g.elbow, q) && ok;
    if (k > 0) {  // unwrap against the previous sample
      for (int i = 0; i < 2; ++i) {
        const double prev = i == 0 ? q1[k - 1] : q2[k - 1];
        while (q[i] - prev > kPi) q[i] -= 2.0 * kPi;
        while (q[i] - prev < -kPi) q[i] += 2.0 * kPi;
      }
    }
    q1[k] = q[0];
    q2[k] = q[1];
  }
  return ok;
}

}  // namespace control::impedance

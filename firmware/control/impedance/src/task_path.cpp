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
      // inner triangle at depth delta: inradius R/2 - delta, circumradius R - 2 delta
      const double rin = g.size - 2.0 * delta;
      const double a0 = 210.0 * kPi / 180.0;
      const double s = 3.0 * u;
      const int i = static_cast<int>(std::floor(s)) % 3;
      const double f = s - std::floor(s);
      const Eigen::Vector2d v0 = g.center + rin * unit(a0 + 2.0 * kPi / 3.0 * i);
      const Eigen::Vector2d v1 = g.center + rin * unit(a0 + 2.0 * kPi / 3.0 * (i + 1));
      pt.p = v0 + f * (v1 - v0);
      pt.n = (0.5 * (v0 + v1) - g.center).normalized();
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

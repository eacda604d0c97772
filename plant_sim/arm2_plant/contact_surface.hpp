// The compliant surface of the seed 002 contact scenarios (plant.contact != 0), the plant's own
// geometry (independent of the firmware's task paths). The arm's tip is a point (a thin stylus:
// only the tip touches); the surface is the boundary of an obstacle in the arm's plane:
//   1 circle    cylinder of radius R about (c_x, c_y)
//   2 triangle  equilateral triangular prism with rounded edges: the core triangle of
//               circumradius R about c (vertices at 210, 330 and 90 degrees, edges at distance
//               R/2 from c) grown by the corner radius rho
//   3 sine      corrugated floor y = c_y + R sin(2 pi (x - c_x) / lambda), obstacle below
// Contact law (Kelvin-Voigt, no adhesion): with the penetration depth d > 0 along the outward
// unit normal n at the nearest surface point and the tip velocity v,
//   f_n = max(0, K d - D (n . v)),  F = f_n n - mu f_n v_t / sqrt(|v_t|^2 + v_eps^2)
// (v_t the tangential velocity; the friction is regularised over v_eps = 1 mm/s). F acts on the
// tip; the joints get J^T F. Zero outside the obstacle.
#pragma once

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Core>

namespace arm2_plant {

struct ContactConfig {
  int shape = 0;  ///< 0 off, 1 circle, 2 triangle, 3 sine
  Eigen::Vector2d center{0.6, 0.0};
  double size = 0.12;           ///< R [m]
  double wavelength = 0.25;     ///< lambda [m] (sine)
  double corner_radius = 0.03;  ///< rho [m] (triangle)
  double stiffness = 1e4;       ///< K [N/m]
  double damping = 30.0;        ///< D [N s/m]
  double friction = 0.0;        ///< mu
  double sensor_noise_n = 0.0;  ///< std of the sensor's Gaussian noise per component [N]
};

struct ContactForce {
  Eigen::Vector2d f = Eigen::Vector2d::Zero();  ///< on the tip [N]
  double normal = 0.0;                          ///< f_n [N]
  double depth = 0.0;                           ///< d [m] (0 outside)
};

/// Depth and outward normal at the tip position p; false outside the obstacle.
inline bool penetration(const ContactConfig& c, const Eigen::Vector2d& p, double& depth,
                        Eigen::Vector2d& n) {
  constexpr double kPi = std::numbers::pi;
  switch (c.shape) {
    case 1: {
      const Eigen::Vector2d rel = p - c.center;
      const double r = rel.norm();
      if (r >= c.size || r <= 0.0) return false;
      depth = c.size - r;
      n = rel / r;
      return true;
    }
    case 2: {
      // core triangle T0 (circumradius R, vertices v_k at 210 + 120 k degrees, edge k from v_k
      // to v_k+1 with its outward normal at 270 + 120 k degrees) grown by rho
      double best = -1e300;
      Eigen::Vector2d best_n = Eigen::Vector2d::Zero();
      for (int i = 0; i < 3; ++i) {
        const double a = (270.0 + 120.0 * i) * kPi / 180.0;
        const Eigen::Vector2d ni(std::cos(a), std::sin(a));
        const double s = ni.dot(p - c.center) - c.size / 2.0;  // < 0 inside this half plane
        if (s > best) {
          best = s;
          best_n = ni;
        }
      }
      if (best <= 0.0) {  // inside T0
        depth = c.corner_radius - best;
        n = best_n;
        return true;
      }
      double dmin = 1e300;
      Eigen::Vector2d nearest = Eigen::Vector2d::Zero();
      for (int k = 0; k < 3; ++k) {
        const double a0 = (210.0 + 120.0 * k) * kPi / 180.0;
        const double a1 = (210.0 + 120.0 * (k + 1)) * kPi / 180.0;
        const Eigen::Vector2d v0 = c.center + c.size * Eigen::Vector2d(std::cos(a0), std::sin(a0));
        const Eigen::Vector2d v1 = c.center + c.size * Eigen::Vector2d(std::cos(a1), std::sin(a1));
        const Eigen::Vector2d e = v1 - v0;
        const double t = std::clamp((p - v0).dot(e) / e.squaredNorm(), 0.0, 1.0);
        const Eigen::Vector2d x = v0 + t * e;
        const double d = (p - x).norm();
        if (d < dmin) {
          dmin = d;
          nearest = x;
        }
      }
      if (dmin >= c.corner_radius || dmin <= 0.0) return false;
      depth = c.corner_radius - dmin;
      n = (p - nearest) / dmin;
      return true;
    }
    case 3: {
      const double k = 2.0 * kPi / c.wavelength;
      auto ys = [&](double x) { return c.center[1] + c.size * std::sin(k * (x - c.center[0])); };
      if (p[1] >= ys(p[0])) return false;
      // nearest point of the curve: Newton on g(x) = (x - px) + (y(x) - py) y'(x) = 0
      double x = p[0];
      for (int it = 0; it < 12; ++it) {
        const double ph = k * (x - c.center[0]);
        const double y = ys(x), dy = c.size * k * std::cos(ph),
                     ddy = -c.size * k * k * std::sin(ph);
        const double g = (x - p[0]) + (y - p[1]) * dy;
        const double gd = 1.0 + dy * dy + (y - p[1]) * ddy;
        if (!(gd > 1e-9)) break;
        const double step = g / gd;
        x -= step;
        if (std::fabs(step) < 1e-13) break;
      }
      const double dy = c.size * k * std::cos(k * (x - c.center[0]));
      depth = (Eigen::Vector2d(x, ys(x)) - p).norm();
      n = Eigen::Vector2d(-dy, 1.0).normalized();
      return true;
    }
    default: return false;
  }
}

inline ContactForce contact_force(const ContactConfig& c, const Eigen::Vector2d& p,
                                  const Eigen::Vector2d& v) {
  ContactForce out;
  double d = 0.0;
  Eigen::Vector2d n = Eigen::Vector2d::Zero();
  if (!penetration(c, p, d, n)) return out;
  out.depth = d;
  const double fn = std::max(0.0, c.stiffness * d - c.damping * n.dot(v));
  out.normal = fn;
  const Eigen::Vector2d vt = v - n.dot(v) * n;
  constexpr double kVeps = 1e-3;
  out.f = fn * n - c.friction * fn * vt / std::sqrt(vt.squaredNorm() + kVeps * kVeps);
  return out;
}

}  // namespace arm2_plant

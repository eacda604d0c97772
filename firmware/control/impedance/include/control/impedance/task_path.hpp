// The contact tasks of seed 002's Cases 1-3 for the 2-joint arm: the tip runs along a compliant
// surface and presses into it. The surface is the boundary of an obstacle in the arm's plane
// (a thin stylus: only the tip touches):
//   circle    a cylinder of radius R about c (Case 1, circular path);
//   triangle  an equilateral triangular prism with rounded edges: the core triangle of
//             circumradius R about c (vertices at 210, 330 and 90 degrees) grown by the corner
//             radius rho (Case 2, the paper's "triangular circle" path; with sharp corners the
//             path at depth delta would have velocity jumps that no truncated Fourier series of
//             (2) follows);
//   sine      a corrugated floor y = c_y + A sin(2 pi (x - c_x) / lambda), obstacle below it; the
//             tip sweeps x = c_x + X sin(2 pi t / T) (Case 3, sinusoidal path).
// With the surface's stiffness K_e, the desired tip path is the surface moved into the obstacle
// by delta = F_d / K_e along its outward normal, so that tracking it exactly presses with F_d:
//   p_d = p_s - delta n.
// The raw joint trajectory q_i0 of (11)-(13) is the inverse kinematics of p_d over one period.
// The plant (plant_sim/arm2_plant/contact_surface.hpp) models the same surfaces on its own.
#pragma once

#include <cstddef>
#include <span>

#include <Eigen/Core>

#include "control/impedance/arm2_dynamics.hpp"

namespace control::impedance {

enum class TaskShape : int { kCircle = 1, kTriangle = 2, kSine = 3 };

struct TaskGeometry {
  TaskShape shape = TaskShape::kCircle;
  Eigen::Vector2d center{0.6, 0.0};  ///< c [m]
  double size = 0.12;                ///< R (circle, core triangle circumradius) or A (sine) [m]
  double corner_radius = 0.03;       ///< rho of the rounded triangle [m] (> F_d / K_e)
  double wavelength = 0.25;          ///< lambda of the sine floor [m]
  double travel = 0.12;              ///< X of the sine sweep [m]
  double period_s = 2.0;             ///< T: one lap (circle, triangle) or one sweep (sine)
  double stiffness = 1e4;            ///< nominal K_e of the surface [N/m]
  double contact_force = 100.0;      ///< F_d [N]
  int elbow = -1;                    ///< sign of q2 in the inverse kinematics
};

struct PathPoint {
  Eigen::Vector2d p = Eigen::Vector2d::Zero();  ///< desired tip position [m]
  Eigen::Vector2d n = Eigen::Vector2d::Zero();  ///< outward unit normal of the surface there
};

/// Desired tip point at the fraction u in [0, 1) of the period.
[[nodiscard]] PathPoint task_point(const TaskGeometry& g, double u);

/// q_i0: the inverse kinematics of the path at K equally spaced instants of one period,
/// q1[k], q2[k] (unwrapped). Returns false when a point is out of reach.
bool raw_joint_trajectory(const Arm2Model<double>& m, const TaskGeometry& g, std::span<double> q1,
                          std::span<double> q2);

}  // namespace control::impedance

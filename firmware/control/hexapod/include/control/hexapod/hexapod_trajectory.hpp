// Desired motions of the seed 003 hexapod (Fig. 3): a circle of 20 mm diameter and a square of
// 28 mm edge in the xy plane at z_home, constant orientation (R = I), with the desired pose,
// twist and acceleration (x_d, v_d, a_d) for the desired-dynamics compensation (11).
//
// Both start at the home pose at rest (where the plant starts) after a hold of hold_s:
// - circle: centre (-d/2, 0, z_home), counter-clockwise from home; the angular speed ramps from
//   0 to 2 pi f with a quintic smoothstep over ramp_s (angle = its integral, so position, velocity
//   and acceleration are continuous), then stays constant.
// - square: corners home, home + (a, 0, 0), + (a, a, 0), + (0, a, 0), counter-clockwise. The
//   corners are handled by stopping: every edge is a rest-to-rest cycloidal profile
//   s(tau) = tau - sin(2 pi tau) / (2 pi), tau = t / T_edge, whose velocity and acceleration are
//   zero at both corners (peak speed 2 a / T_edge, peak acceleration 2 pi a / T_edge^2).
// - square-offset: the same square, the whole reference shifted by `offset` (the reference starts
//   offset from home; the plant starts at home): a significant initial error.
// After the hold, the motion repeats until the run ends.
#pragma once

#include "models/hexapod/hexapod_model.hpp"

namespace control::hexapod {

enum class TaskKind : int { kCircle = 0, kSquare = 1, kSquareOffset = 2 };

struct TaskSpec {
  TaskKind kind = TaskKind::kCircle;
  double z_home = 0.45;
  double circle_diameter_m = 0.02;
  double circle_frequency_hz = 8.3;  ///< full-speed revolutions per second
  double ramp_s = 0.3;
  double square_edge_m = 0.028;
  double square_edge_time_s = 0.08;  ///< time per edge (rest to rest)
  double hold_s = 0.05;
  models::hexapod::Vec3 offset = models::hexapod::Vec3(0.004, 0.004, 0.003);
};

/// Scalar type S (issue 8): the motion is computed in S from the motion time t - hold_s (time and
/// the task description stay double); HexapodTrajectory is the double instantiation.
template <class S>
class HexapodTrajectoryT {
 public:
  explicit HexapodTrajectoryT(const TaskSpec& spec = TaskSpec{}) : spec_(spec) {}
  [[nodiscard]] const TaskSpec& spec() const { return spec_; }
  /// Desired motion at time t since the start of RUN (t < 0 is treated as 0).
  void at(double t, models::hexapod::MotionT<S>& out) const;

 private:
  TaskSpec spec_;
};

using HexapodTrajectory = HexapodTrajectoryT<double>;
extern template class HexapodTrajectoryT<double>;
extern template class HexapodTrajectoryT<float>;

}  // namespace control::hexapod

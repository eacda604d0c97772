// The simulated human hand on the tool of the LWR4+ and the cutting task's virtual sphere
// (seed 004, Section VI), on the plant side. The plant's own description of the tasks the hand
// wants to do (it shares nothing with the firmware's task code).
//
// Hand model (documented, seeded; keys human.*): a goal-seeking spring-damper between the hand
// and the tool centre point,
//   F = K_p (p_t(t) - p) - D_p v + n_F(t),      M = K_r rotvec(R_t(t) R^T) - D_r omega + n_M(t),
// each then limited in norm to human.max_force / human.max_torque (the largest wrench the hand
// can apply). p_t, R_t is the hand's target: a point moving along the task with a minimum-jerk
// profile (the person's intent) plus the person's imprecision, a smooth off-task "wobble":
//   lateral offset  w_p(t) = A_p e(t) [sin(2 pi f t + phi_1) + 0.5 sin(2 pi 1.7 f t + phi_2)] u_p
//   angular offset  w_r(t) = A_r e(t) [sin(2 pi f t + phi_3) + 0.5 sin(2 pi 1.3 f t + phi_4)]
//                   about a random unit axis u_r,
// with e(t) a 0.5 s smooth ramp from the start of the motion, u_p the direction off the task
// (cutting: the arc's normal k, tangent to the sphere; folding: the plane's normal n in phase 1,
// the contact line in phase 2), phases and u_r drawn from the seed. n_F, n_M: Gaussian noise
// through a first-order low-pass (human.noise_hz), stationary std human.noise_force /
// human.noise_torque per component, drawn from std::mt19937_64 seeded with --seed.
// Push-off (human.push_start_s >= 0): for human.push_s seconds the target jumps 1 m off the task
// along u_p and turns by 90 deg about u_r, so the hand pushes away with the largest force and
// torque the model allows (the limits bind).
//
// Tasks (human.* timing, plant.task selects):
//   cutting: p_t = p_c + (r - depth) (v1 cos 2 pi s + v2 sin 2 pi s), s = 0.125 m(t), R_t the
//            tool pointing into the sphere, Rot(k, 2 pi s) * Q_start (eq. (27)-(28), sign as
//            derived in firmware/trajectory/phri_tasks), depth = human.depth_m (the hand presses
//            the knife into the surface); m(t) the minimum-jerk profile 0 -> 1 over
//            [human.start_s, human.start_s + human.move_s].
//   folding: phase 1 in the plane p0 + s1 v + s2 lambda, rotation s3 about its normal, (s1, s2,
//            s3) = m(t) (human.fold_s1, human.fold_s2, human.fold_s3); at human.phase2_s the hand
//            takes the tool pose it finds (p_0b, R_0b) and turns it about the contact line:
//            p_t = p_lambda + Rot(lambda, b) (p_0b - p_lambda), R_t = Rot(lambda, b) R_0b,
//            b = human.fold_rad m2(t) over [human.phase2_s, human.phase2_s + human.move2_s].
//
// Virtual sphere (cutting, plant.sphere): centre p_c, radius r, stiffness K_s = 2000 N/m along
// its radius: F_s = K_s (r - |p - p_c|) (p - p_c) / |p - p_c| while the tool centre point is
// inside, zero outside; potential 1/2 K_s depth^2.
//
// Heap-free per step.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <random>

namespace lwr_plant {

enum class TaskKind : int { kCutting = 0, kFolding = 1 };

struct HumanParams {
  TaskKind task = TaskKind::kCutting;
  double stiffness = 400.0;    ///< K_p [N/m]
  double damping = 40.0;       ///< D_p [N s/m]
  double rot_stiffness = 4.0;  ///< K_r [N m/rad]
  double rot_damping = 0.3;    ///< D_r [N m s/rad]
  double max_force = 40.0;     ///< [N]
  double max_torque = 4.0;     ///< [N m]
  double noise_force = 1.0;    ///< std per component [N]
  double noise_torque = 0.05;  ///< std per component [N m]
  double noise_hz = 8.0;       ///< low-pass corner of the noise [Hz]
  double wobble_m = 0.012;     ///< A_p [m]
  double wobble_rad = 0.15;    ///< A_r [rad]
  double wobble_hz = 0.4;      ///< f [Hz]
  double start_s = 0.5;        ///< start of the motion along the task [s]
  double move_s = 5.0;         ///< its duration [s]
  double depth_m = 0.01;       ///< cutting: target depth below the sphere surface [m]
  double fold_s1 = 0.03;       ///< folding phase 1 goal: along v [1]
  double fold_s2 = 0.06;       ///< along the contact line [m]
  double fold_s3 = 0.3;        ///< about the plane normal [rad]
  double phase2_s = 4.5;       ///< folding: start of the rotation about the contact line [s]
  double move2_s = 3.0;        ///< its duration [s]
  double fold_rad = -0.8;      ///< rotation about the contact line [rad]
  double push_start_s = -1.0;  ///< push-off start (< 0: none) [s]
  double push_s = 1.0;         ///< push-off duration [s]
};

struct SphereParams {
  bool enabled = true;
  Eigen::Vector3d centre = Eigen::Vector3d(0.0, 0.5585, -0.0869);
  double radius = 0.2;
  double stiffness = 2000.0;  ///< N/m
};

/// The plant's geometry of seed 004's tasks (Section VI).
struct TaskGeometry {
  // cutting
  Eigen::Vector3d p_c = Eigen::Vector3d(0.0, 0.5585, -0.0869);
  double r = 0.2;
  Eigen::Vector3d v1 = Eigen::Vector3d(0.0, 0.0, 1.0);
  Eigen::Vector3d v2 = Eigen::Vector3d(0.5736, -0.8192, 0.0);
  Eigen::Quaterniond q_start = Eigen::Quaterniond(-0.0001, 0.8870, -0.4618, 0.0);
  double s_max = 0.125;
  // folding
  Eigen::Vector3d p0 = Eigen::Vector3d(-0.294, 0.6308, 0.167);
  Eigen::Vector3d v = Eigen::Vector3d(0.0, -0.34, 0.93);
  Eigen::Vector3d lambda = Eigen::Vector3d(1.0, 0.0, 0.0);
  Eigen::Quaterniond q_d0 = Eigen::Quaterniond(0.0607, 0.0073, 0.9846, 0.1631);
  Eigen::Vector3d p_lambda = Eigen::Vector3d(0.0, 0.69, 0.005);
};

/// Minimum-jerk profile 10 u^3 - 15 u^4 + 6 u^5 of u = (t - t0) / T clamped to [0, 1].
[[nodiscard]] double minimum_jerk(double t, double t0, double duration);

class HumanHand {
 public:
  HumanHand(const HumanParams& params, const TaskGeometry& geometry, std::uint64_t seed);

  /// The hand's wrench on the tool at time t for the tool state (p, R, v, omega), base frame.
  /// Advances the noise by dt (call once per integration step).
  void update(double t, double dt, const Eigen::Vector3d& p, const Eigen::Quaterniond& r,
              const Eigen::Vector3d& v, const Eigen::Vector3d& omega);

  [[nodiscard]] const Eigen::Vector3d& force() const { return force_; }
  [[nodiscard]] const Eigen::Vector3d& torque() const { return torque_; }
  [[nodiscard]] const Eigen::Vector3d& target_position() const { return p_t_; }
  [[nodiscard]] const Eigen::Quaterniond& target_orientation() const { return r_t_; }
  [[nodiscard]] bool saturated() const { return saturated_; }
  [[nodiscard]] bool pushing() const { return pushing_; }
  [[nodiscard]] const HumanParams& params() const { return p_; }

 private:
  void target(double t, const Eigen::Vector3d& p, const Eigen::Quaterniond& r);

  HumanParams p_;
  TaskGeometry g_;
  Eigen::Vector3d u1_;  // cutting: orthonormal v1, v2 and the axis k
  Eigen::Vector3d u2_;
  Eigen::Vector3d k_;
  Eigen::Vector3d n_;  // folding plane normal
  Eigen::Vector3d u_r_;
  double phi_[4] = {0.0, 0.0, 0.0, 0.0};
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  Eigen::Matrix<double, 6, 1> noise_ = Eigen::Matrix<double, 6, 1>::Zero();
  bool phase2_started_ = false;
  Eigen::Vector3d p_0b_ = Eigen::Vector3d::Zero();
  Eigen::Quaterniond r_0b_ = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p_t_ = Eigen::Vector3d::Zero();
  Eigen::Quaterniond r_t_ = Eigen::Quaterniond::Identity();
  Eigen::Vector3d force_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d torque_ = Eigen::Vector3d::Zero();
  bool saturated_ = false;
  bool pushing_ = false;
};

/// The sphere's force on the tool centre point at p, and its potential energy.
[[nodiscard]] Eigen::Vector3d sphere_force(const SphereParams& s, const Eigen::Vector3d& p,
                                           double* energy);

}  // namespace lwr_plant

// Identification of the firmware's 10 rigid-body parameters p_hat (seed 003 (10), Section 5.2:
// "the identification of the model parameters has been achieved") by linear least squares of the
// firmware's own regressor A(x, v, a) against actuator forces measured on the machine along an
// exciting trajectory.
//
// The machine here is the simulated one: the forces are the plant's independent inverse dynamics
// (plant_sim/hexapod_plant, hexapod_plant::inverse_dynamics: platform and 12 strut bodies,
// friction (33)-(34) with Table 1's values and the plant's smoothed sign) along the trajectory,
// noise-free. The friction is not identified: the firmware's friction model with Table 1's p_f_hat
// is subtracted from the measured forces, the rest is regressed on A,
//   F_meas - A_f(x, v, a) p_f_hat = A(x, v, a) p  ->  p_id = argmin |A p - (F_meas - A_f p_f_hat)|.
// The lumped-strut model cannot represent the strut bodies exactly, so p_id is the best fit in the
// least-squares sense over the exciting motion (not a physical mass model). Near a velocity
// reversal the plant's friction has a smoothed sign (tanh) where the model (33) has sgn: those
// samples stay in and show in the residual (up to the 16.6 N of the largest dry friction).
//
// Exciting trajectory (the rule: excite the region and the acceleration range of the seed's test
// motions, mid-workspace around home, up to the circle's 27 m/s^2: the lumped model's structural
// error depends on the configuration and on how the struts move, so a fit over a wider, slower
// motion does not carry over to the task; a first try with 7 m/s^2 and +-0.1 rad made the
// circle's residual worse than the lumped parameters'): a finite Fourier series in all six pose
// coordinates, fundamental 2 Hz with harmonics 1..4 (2, 4, 6, 8 Hz), amplitudes kAmp (x and y
// 6 / 4 / 4 / 5 mm, z 2 / 1 / 1 / 1 mm, angles 10 / 5 / 4 / 3 mrad) with fixed phases; one
// fundamental period (0.5 s) sampled every 0.5 ms (1000 poses, 6000 equations). Peak force
// 212 N (the test motions: 213 N). It is periodic and starts and ends at the same state, so it
// can be repeated on a machine as is.
#pragma once

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "hex_reference.hpp"
#include "hexapod_plant/mechanics.hpp"
#include "models/hexapod/hexapod_model.hpp"

namespace hexid {

namespace hm = models::hexapod;
using hexref::V6;

constexpr double kF0 = 2.0;        ///< fundamental [Hz]
constexpr int kHarmonics = 4;      ///< harmonics 1..4: 2, 4, 6, 8 Hz
constexpr double kDuration = 0.5;  ///< one period [s]
constexpr double kDt = 5e-4;       ///< sample interval [s]
/// Amplitudes per pose coordinate (x, y, z [m]; yaw, pitch, roll [rad]) and harmonic.
constexpr double kAmp[6][kHarmonics] = {{0.006, 0.004, 0.004, 0.005}, {0.006, 0.004, 0.004, 0.005},
                                        {0.002, 0.001, 0.001, 0.001}, {0.010, 0.005, 0.004, 0.003},
                                        {0.010, 0.005, 0.004, 0.003}, {0.010, 0.005, 0.004, 0.003}};
constexpr double kPhase[6][kHarmonics] = {{0.0, 1.1, 2.3, 4.0}, {0.7, 2.9, 0.4, 1.9},
                                          {1.5, 0.2, 3.6, 5.1}, {2.2, 4.1, 1.3, 0.5},
                                          {3.0, 0.9, 5.2, 2.7}, {4.4, 2.6, 0.8, 3.3}};

/// Pose, Euler rates and accelerations of the exciting trajectory at t.
inline hexref::Sample exciting(double t) {
  hexref::Sample s;
  s.x.setZero();
  s.xd.setZero();
  s.xdd.setZero();
  for (int i = 0; i < 6; ++i) {
    for (int l = 1; l <= kHarmonics; ++l) {
      const double a = kAmp[i][l - 1];
      const double w = 2.0 * hexref::kPi * kF0 * l;
      const double ph = w * t + kPhase[i][l - 1];
      s.x(i) += a * std::sin(ph);
      s.xd(i) += a * w * std::cos(ph);
      s.xdd(i) -= a * w * w * std::sin(ph);
    }
  }
  s.x(2) += 0.45;
  return s;
}

/// Firmware motion (pose, twist in B, its derivative) of a sample.
inline hm::Motion motion_of(const hexref::Sample& s) {
  hm::Motion m;
  m.x.o = s.x.head<3>();
  m.x.r = hexref::rot(s.x);
  m.v.head<3>() = s.xd.head<3>();
  m.v.tail<3>() = hexref::omega(s.x, s.xd);
  m.a.head<3>() = s.xdd.head<3>();
  m.a.tail<3>() = hexref::omega_dot(s.x, s.xd, s.xdd);
  return m;
}

struct Result {
  hm::RigidParams p = hm::RigidParams::Zero();
  double cond = 0.0;          ///< condition number of the stacked regressor
  double cond_scaled = 0.0;   ///< ... with its columns scaled to unit norm
  double residual_rms = 0.0;  ///< RMS of A p_id - (F - A_f p_f) over the exciting motion [N]
  double residual_max = 0.0;  ///< [N]
  double force_max = 0.0;     ///< largest |F_meas| [N]
  int equations = 0;
};

/// The measured rigid-body part of one sample: the rows A(x, v, a) and F_meas - A_f p_f_hat.
inline void sample_rows(const hexapod_plant::Params& plant, int k, hm::RigidRegressor& rows,
                        V6& rhs, double& force_max) {
  static const hm::Kinematics kin = hm::make_kinematics(hm::Geometry{});
  static const hm::FrictionParams pf = hm::friction_parameters(hm::FrictionModel{});
  const hexref::Sample s = exciting(k * kDt);
  const hm::Motion m = motion_of(s);
  hm::Evaluation ev;
  hm::evaluate(kin, m, ev);
  const V6 f = hexapod_plant::inverse_dynamics(plant, s.x, m.v, m.a, plant.friction.enabled);
  force_max = std::max(force_max, f.cwiseAbs().maxCoeff());
  rows = ev.a;
  rhs = plant.friction.enabled ? V6(f - ev.af * pf) : f;
}

/// The identification (see the top of the file), against the plant with parameters `plant`.
/// Least squares by the normal equations (A^T A is 10 x 10 and cond(A) about 7, so squaring the
/// condition costs nothing here; fixed-size, as the firmware libraries forbid Eigen's heap).
inline Result identify(const hexapod_plant::Params& plant = hexapod_plant::Params{}) {
  using Mat10 = Eigen::Matrix<double, hm::kRigidParams, hm::kRigidParams>;
  const int n = static_cast<int>(std::lround(kDuration / kDt));
  Mat10 ata = Mat10::Zero();
  hm::RigidParams aty = hm::RigidParams::Zero();
  Result r;
  hm::RigidRegressor rows;
  V6 rhs;
  for (int k = 0; k < n; ++k) {
    sample_rows(plant, k, rows, rhs, r.force_max);
    ata += rows.transpose() * rows;
    aty += rows.transpose() * rhs;
  }
  r.equations = 6 * n;
  const Eigen::SelfAdjointEigenSolver<Mat10> eig(ata);
  r.cond = std::sqrt(eig.eigenvalues().maxCoeff() / eig.eigenvalues().minCoeff());
  const hm::RigidParams inv_norm = ata.diagonal().cwiseSqrt().cwiseInverse();
  const Mat10 scaled = inv_norm.asDiagonal() * ata * inv_norm.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Mat10> eigs(scaled);
  r.cond_scaled = std::sqrt(eigs.eigenvalues().maxCoeff() / eigs.eigenvalues().minCoeff());
  r.p = ata.ldlt().solve(aty);
  double se = 0.0;
  for (int k = 0; k < n; ++k) {
    double unused = 0.0;
    sample_rows(plant, k, rows, rhs, unused);
    const V6 res = rows * r.p - rhs;
    se += res.squaredNorm();
    r.residual_max = std::max(r.residual_max, res.cwiseAbs().maxCoeff());
  }
  r.residual_rms = std::sqrt(se / static_cast<double>(r.equations));
  return r;
}

}  // namespace hexid

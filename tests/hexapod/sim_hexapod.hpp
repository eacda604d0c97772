// A simple simulated hexapod for the closed-loop tests of the laws: the firmware's own rigid model
// (platform + lumped strut masses at the platform joints) integrated in the twist (semi-implicit
// Euler, 5 substeps per 0.5 ms), the true friction of Table 1 (33)-(34) with a sharp sign, a
// force limit, and a Hall-like length measurement (Gaussian noise, quantisation).
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <random>

#include "models/hexapod/hexapod_model.hpp"

namespace hexsim {

namespace hm = models::hexapod;

struct SimHexapod {
  hm::Kinematics kin = hm::make_kinematics(hm::Geometry{});
  hm::RigidParams p = hm::rigid_parameters(hm::MassModel{}, kin);
  hm::FrictionParams pf = hm::friction_parameters(hm::FrictionModel{});
  double force_limit = 300.0;
  double noise_m = 5e-6;
  double resolution_m = 1e-6;
  int substeps = 5;
  hm::Motion s;  // pose and twist (a unused)
  std::mt19937 rng{1};
  std::normal_distribution<double> noise{0.0, 1.0};
  hm::Vec6 q_true = hm::Vec6::Zero();
  hm::Vec6 qd_true = hm::Vec6::Zero();
  /// Commands take effect one period late when true (as over the bus: a command computed in
  /// cycle k is latched by the drives at SYNC k+1); false: at once, as on the seed's single
  /// controller board.
  bool one_cycle_delay = false;
  hm::Vec6 pending = hm::Vec6::Zero();

  SimHexapod() {
    s.x.o = hm::Vec3(0, 0, 0.45);
    update_truth();
  }

  void update_truth() {
    hm::Evaluation ev;
    hm::evaluate(kin, s, ev);
    q_true = ev.q;
    qd_true = ev.qd;
  }

  hm::Vec6 measure() {
    hm::Vec6 q;
    for (int j = 0; j < 6; ++j) {
      const double v = q_true(j) + noise_m * noise(rng);
      q(j) = resolution_m > 0 ? std::round(v / resolution_m) * resolution_m : v;
    }
    return q;
  }

  void step(const hm::Vec6& q_cmd, double period) {
    hm::Vec6 q = q_cmd.cwiseMax(-force_limit).cwiseMin(force_limit);
    if (one_cycle_delay) {
      const hm::Vec6 now = pending;
      pending = q;
      q = now;
    }
    const double dt = period / substeps;
    hm::Evaluation ev;
    hm::RigidRegressor w;
    for (int i = 0; i < substeps; ++i) {
      s.a.setZero();
      hm::evaluate(kin, s, ev);
      hm::wrench_regressor(s, w);
      const hm::Vec6 bias = w * p;
      hm::Mat6 m;
      hm::Motion mi = s;
      mi.v.setZero();
      hm::wrench_regressor(mi, w);
      const hm::Vec6 grav = w * p;
      for (int c = 0; c < 6; ++c) {
        mi.a = hm::Vec6::Unit(c);
        hm::wrench_regressor(mi, w);
        m.col(c) = w * p - grav;
      }
      const hm::Vec6 friction = ev.af * pf;  // actuator space (34)
      const hm::Vec6 wrench = ev.k.transpose() * (q - friction) - bias;
      const hm::Vec6 a = m.lu().solve(wrench);
      s.v += dt * a;
      s.x.o += dt * s.v.head<3>();
      const hm::Vec3 om = s.v.tail<3>();
      const double n = om.norm();
      if (n > 0) s.x.r = Eigen::AngleAxisd(n * dt, om / n).toRotationMatrix() * s.x.r;
    }
    update_truth();
  }
};

}  // namespace hexsim

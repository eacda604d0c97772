// Golden cases of seed 002 (firmware/control/impedance) on the 2-joint arm in contact at 1 kHz:
// the proposed impedance law with the disturbance observer (18)-(19), extremum seeking of the
// observer gain and the CPG reference (2)-(13) (controller impedance-es), and the torque-based
// impedance baseline that uses the measured contact force (torque-impedance). Every parameter
// the laws read is set here explicitly (Case 1's circle task and gains in the tree's units, see
// control/impedance/impedance_laws.hpp), so the case does not follow the image's parameter table
// or the config structs' defaults. One deliberate difference from the image: extremum seeking
// starts 0.3 s into the run instead of 1 s, so that the 1 s of recorded vectors exercise it.
//
// Tolerance: the laws run in double on the target as well (see golden_cases.hpp). The observer
// amplifies the libm and FMA differences: its state y = w_hat - qd / l is of order |qd| / l, some
// 700 N m at 1 rad/s and l = 1.5e-3, so its roundings are those of a 700 N m quantity, and
// extremum seeking re-bases y whenever it changes l; the CPG's oscillators carry their own. The
// switching term of (21) is the boundary layer sat(z / phi) (continuous), the force weight (15)
// a tanh. |out - ref| <= abs + 1e-9 |ref| with abs = 1e-8 N m for impedance-es (measured at most
// 7.5e-10 N m on M7, M4F and M3) and 1e-9 N m for the torque baseline, which has no observer
// (measured 3.1e-11 N m).
#pragma once

#include <cstddef>

#include <Eigen/Core>

#include "control/impedance/impedance_laws.hpp"
#include "mcu_golden/replay.hpp"

namespace mcu_golden {

inline constexpr double kImpedancePeriodS = 1e-3;  ///< seed 002's arm: 1 kHz

/// Seed 002 Case 1 (circular path on the compliant cylinder, 100 N) with the law's gains.
inline control::impedance::ImpedanceParams impedance_params() {
  namespace ci = control::impedance;
  ci::ImpedanceParams p;
  p.model.m1 = 3.5;
  p.model.m2 = 3.5;
  p.model.d1 = 0.25;
  p.model.d2 = 0.25;
  p.model.i1 = 1.3;
  p.model.i2 = 1.9;
  p.model.l1 = 0.52;
  p.model.l2 = 0.52;
  p.model.g = 9.8;
  p.task.shape = ci::TaskShape::kCircle;
  p.task.center = Eigen::Vector2d(0.6, 0.0);
  p.task.size = 0.12;
  p.task.corner_radius = 0.03;
  p.task.wavelength = 0.25;
  p.task.travel = 0.12;
  p.task.period_s = 2.0;
  p.task.stiffness = 1e4;
  p.task.contact_force = 100.0;
  p.task.elbow = -1;
  p.harmonics = 12;
  p.cpg_g = 20.0;
  p.cpg_g0 = 20.0;
  p.kz = Eigen::Vector2d(320.0, 320.0);
  p.kg = 1.1;
  p.boundary_layer = 0.02;
  p.pd = Eigen::Vector2d(52.0, 52.0);
  p.dd = Eigen::Vector2d(0.75, 0.75);
  p.force_weight = ci::ForceWeight<double>{1e5, 2e5, 1e4, 1.0};
  p.ell0 = 0.0015;
  p.es.a = 1e-4;
  p.es.omega = 2.0 * 3.14159265358979323846 * 5.0;
  p.es.omega_h = 5.0;
  p.es.omega_l = 10.0;
  p.es.k = -1000.0;
  p.es.ell_min = 1e-3;
  p.es.ell_max = 0.02;
  p.es.phase = 0.0;
  p.es_start_s = 0.3;
  p.cost_window = 100;
  p.cost_lambda = 0.99999;
  p.cost_alpha = 0.0;
  p.effort_limit = 400.0;
  return p;
}

/// seed 002 impedance law (21) with observer (18)-(19), ES and CPG. Inputs per step: q1, q2,
/// qd1, qd2 (measured); outputs tau1, tau2. The observer takes the law's previous command as the
/// torque of the last period (it acted at once in the recorded loop).
struct ImpedanceEsCase {
  static constexpr const char* kName = "impedance-es";
  static constexpr std::size_t kInputs = 4;
  static constexpr std::size_t kOutputs = 2;
  static constexpr Tolerance kTolerance{1e-8, 1e-9};  ///< [N m], see the top of this file
  control::impedance::ImpedanceEsController law{
      impedance_params(), control::impedance::ImpedanceEsController::Mode::kEs};
  void step(std::size_t k, const double* in, double* out) {
    const Eigen::Vector2d q(in[0], in[1]);
    const Eigen::Vector2d qd(in[2], in[3]);
    if (k == 0) law.reset(q, qd);
    const Eigen::Vector2d tau = law.step(q, qd, kImpedancePeriodS);
    out[0] = tau[0];
    out[1] = tau[1];
  }
};

/// The torque-based impedance baseline. Inputs per step: q1, q2, qd1, qd2, and the tip force the
/// sensor reported (fx, fy) [N]; outputs tau1, tau2.
struct TorqueImpedanceCase {
  static constexpr const char* kName = "torque-impedance";
  static constexpr std::size_t kInputs = 6;
  static constexpr std::size_t kOutputs = 2;
  static constexpr Tolerance kTolerance{1e-9, 1e-9};  ///< [N m], see the top of this file
  control::impedance::ForceMeasurement sensor{};
  control::impedance::TorqueImpedanceController law{impedance_params(), &sensor};
  void step(std::size_t k, const double* in, double* out) {
    const Eigen::Vector2d q(in[0], in[1]);
    const Eigen::Vector2d qd(in[2], in[3]);
    sensor.fx = in[4];
    sensor.fy = in[5];
    if (k == 0) law.reset(q);
    const Eigen::Vector2d tau = law.step(q, qd, kImpedancePeriodS);
    out[0] = tau[0];
    out[1] = tau[1];
  }
};

}  // namespace mcu_golden

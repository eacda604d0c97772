// The agreement test: the firmware's A(x, v, a) p (and A_f p_f) against the plant's
// inverse dynamics (plant_sim/hexapod_plant, formulated independently: projected Newton-Euler of
// the platform and the 12 strut bodies). With the strut bodies set so that the firmware's
// simplification is exact (stator and slider masses at their joints, no strut inertia) the two
// agree to rounding; with the contract's real struts the difference is measured and printed.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "control/hexapod/hexapod_trajectory.hpp"
#include "hex_fixtures.hpp"
#include "hex_reference.hpp"
#include "hexapod_plant/mechanics.hpp"
#include "models/hexapod/hexapod_model.hpp"

namespace {

namespace hm = models::hexapod;

using hexfix::exact_lumped;
using hexref::V6;

hm::Motion motion_of(const hexref::Sample& s) {
  hm::Motion m;
  m.x.o = s.x.head<3>();
  m.x.r = hexref::rot(s.x);
  m.v.head<3>() = s.xd.head<3>();
  m.v.tail<3>() = hexref::omega(s.x, s.xd);
  m.a.head<3>() = s.xdd.head<3>();
  m.a.tail<3>() = hexref::omega_dot(s.x, s.xd, s.xdd);
  return m;
}

hexapod_plant::Params lumped_plant() {
  hexapod_plant::Params p;
  p.mass.stator_com = 0.0;
  p.mass.stator_it = 0.0;
  p.mass.stator_ia = 0.0;
  p.mass.slider_com = 0.0;
  p.mass.slider_it = 0.0;
  p.mass.slider_ia = 0.0;
  p.friction.enabled = false;
  return p;
}

V6 pose6(const hm::Motion& m) {
  V6 x;
  x.head<3>() = m.x.o;
  x.tail<3>().setZero();
  return x;
}

TEST(HexPlantAgreement, RigidRegressorEqualsPlantInverseDynamicsForLumpedStruts) {
  const hm::Kinematics kin = hm::make_kinematics(hm::Geometry{});
  const hm::RigidParams p = hm::rigid_parameters(exact_lumped(), kin);
  const hexapod_plant::Params pp = lumped_plant();
  double worst = 0.0, peak = 0.0;
  for (int n = 0; n < 40; ++n) {
    const hexref::Sample s = hexref::wobble(0.025 * n);
    hm::Evaluation ev;
    hm::evaluate(kin, motion_of(s), ev);
    const hm::Motion m = motion_of(s);
    const V6 plant = hexapod_plant::inverse_dynamics(pp, s.x, m.v, m.a, false);
    worst = std::max(worst, (ev.a * p - plant).cwiseAbs().maxCoeff());
    peak = std::max(peak, plant.cwiseAbs().maxCoeff());
  }
  std::printf("lumped struts: max |A p - plant| = %.3g N (peak force %.1f N)\n", worst, peak);
  EXPECT_GT(peak, 20.0);
  EXPECT_LT(worst, 1e-6 * peak);
}

TEST(HexPlantAgreement, FrictionRegressorEqualsPlantFrictionAwayFromZeroVelocity) {
  // The plant smooths sgn by tanh(v / w); here its widths are set to 1e-12 (a sharp sign) and
  // the samples where some rate is below 1e-6 are skipped.
  const hm::Kinematics kin = hm::make_kinematics(hm::Geometry{});
  const hm::FrictionParams pf = hm::friction_parameters(hm::FrictionModel{});
  hexapod_plant::Params pp;
  pp.friction.width_lin = 1e-12;
  pp.friction.width_ang = 1e-12;
  int checked = 0;
  double worst = 0.0, peak = 0.0;
  for (int n = 0; n < 400; ++n) {
    const hexref::Sample s = hexref::wobble(0.0031 * n);
    const hm::Motion m = motion_of(s);
    hm::Evaluation ev;
    hm::evaluate(kin, m, ev);
    if (ev.qd.cwiseAbs().minCoeff() < 1e-6 || ev.alpha_rate.cwiseAbs().minCoeff() < 1e-6 ||
        ev.beta_rate.cwiseAbs().minCoeff() < 1e-6) {
      continue;
    }
    ++checked;
    const V6 f_plant = hexapod_plant::inverse_dynamics(pp, s.x, m.v, m.a, true) -
                       hexapod_plant::inverse_dynamics(pp, s.x, m.v, m.a, false);
    worst = std::max(worst, (ev.af * pf - f_plant).cwiseAbs().maxCoeff());
    peak = std::max(peak, f_plant.cwiseAbs().maxCoeff());
  }
  std::printf("friction: %d samples, max |A_f p_f - plant| = %.3g N (peak %.1f N)\n", checked,
              worst, peak);
  EXPECT_GT(checked, 300);
  EXPECT_GT(peak, 5.0);
  EXPECT_LT(worst, 1e-6 * peak);
}

TEST(HexPlantAgreement, RealStrutsDifferenceOnTheTestMotions) {
  // Reported, not hidden: the contract's struts (stator centre 0.10 m from the base joint,
  // slider centre 0.12 m short of the platform joint, with inertias) against the firmware's
  // lumped model, on the default circle and square.
  const hm::Kinematics kin = hm::make_kinematics(hm::Geometry{});
  const hm::RigidParams p = hm::rigid_parameters(hm::MassModel{}, kin);
  hexapod_plant::Params pp;
  pp.friction.enabled = false;
  for (const auto kind :
       {control::hexapod::TaskKind::kCircle, control::hexapod::TaskKind::kSquare}) {
    control::hexapod::TaskSpec spec;
    spec.kind = kind;
    const control::hexapod::HexapodTrajectory traj(spec);
    double worst = 0.0, peak_fw = 0.0, peak_plant = 0.0, peak_full = 0.0;
    hexapod_plant::Params pf = pp;
    pf.friction.enabled = true;
    hm::Motion m;
    hm::Evaluation ev;
    for (double t = 0.0; t < 1.0; t += 1e-3) {
      traj.at(t, m);
      hm::evaluate(kin, m, ev);
      const V6 fw = ev.a * p;
      const V6 plant = hexapod_plant::inverse_dynamics(pp, pose6(m), m.v, m.a, false);
      const V6 full = hexapod_plant::inverse_dynamics(pf, pose6(m), m.v, m.a, true);
      worst = std::max(worst, (fw - plant).cwiseAbs().maxCoeff());
      peak_fw = std::max(peak_fw, fw.cwiseAbs().maxCoeff());
      peak_plant = std::max(peak_plant, plant.cwiseAbs().maxCoeff());
      peak_full = std::max(peak_full, full.cwiseAbs().maxCoeff());
    }
    std::printf(
        "%s, real struts: peak rigid force firmware %.1f N, plant %.1f N, max |diff| "
        "%.1f N; plant with friction %.1f N\n",
        kind == control::hexapod::TaskKind::kCircle ? "circle" : "square", peak_fw, peak_plant,
        worst, peak_full);
    EXPECT_GT(peak_full, 215.0);  // about the seed's 230 N
    EXPECT_LT(peak_full, 245.0);
    // the lumped strut mass keeps the residual small against the peak force
    EXPECT_LT(worst, 0.1 * peak_plant);
  }
}

}  // namespace

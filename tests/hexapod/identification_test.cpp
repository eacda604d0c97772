// The identification of p_hat (identification.hpp): recomputes it against the plant's
// independent inverse dynamics along the exciting trajectory, prints the vector, the condition
// number and the residuals, and checks that the firmware's committed default
// (models::hexapod::kIdentifiedRigidParams, the image's model.p_hat_identified = 1) is this
// result; that it reduces the residual of the lumped-strut parameters on the exciting motion and
// on the two test motions (which it was not fitted on), and the static force error at home.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "control/hexapod/hexapod_trajectory.hpp"
#include "identification.hpp"

namespace {

namespace hm = models::hexapod;
using hexref::V6;

constexpr const char* kNames[hm::kRigidParams] = {"m",    "m c_x", "m c_y", "m c_z", "I_xx",
                                                  "I_xy", "I_xz",  "I_yy",  "I_yz",  "I_zz"};

hm::RigidParams committed() {
  hm::RigidParams p;
  for (int i = 0; i < hm::kRigidParams; ++i) {
    p(i) = hm::kIdentifiedRigidParams[static_cast<std::size_t>(i)];
  }
  return p;
}

V6 pose6(const hm::Motion& m) {
  V6 x;
  x.head<3>() = m.x.o;
  x.tail<3>().setZero();  // the test motions keep R = I
  return x;
}

/// Largest and RMS |A p - plant rigid-body force| on a test motion (no friction on either side).
void motion_residual(control::hexapod::TaskKind kind, const hm::RigidParams& p, double& worst,
                     double& rms, double& peak) {
  const hm::Kinematics kin = hm::make_kinematics(hm::Geometry{});
  hexapod_plant::Params pp;
  pp.friction.enabled = false;
  control::hexapod::TaskSpec spec;
  spec.kind = kind;
  const control::hexapod::HexapodTrajectory traj(spec);
  hm::Motion m;
  hm::Evaluation ev;
  worst = 0.0;
  peak = 0.0;
  double se = 0.0;
  int n = 0;
  for (double t = 0.0; t < 1.0; t += 1e-3) {
    traj.at(t, m);
    hm::evaluate(kin, m, ev);
    const V6 plant = hexapod_plant::inverse_dynamics(pp, pose6(m), m.v, m.a, false);
    const V6 d = ev.a * p - plant;
    worst = std::max(worst, d.cwiseAbs().maxCoeff());
    peak = std::max(peak, plant.cwiseAbs().maxCoeff());
    se += d.squaredNorm();
    n += 6;
  }
  rms = std::sqrt(se / n);
}

TEST(HexIdentification, RecomputedEqualsTheCommittedDefaultAndReducesTheResidual) {
  const hexid::Result r = hexid::identify();
  const hm::Kinematics kin = hm::make_kinematics(hm::Geometry{});
  const hm::RigidParams lumped = hm::rigid_parameters(hm::MassModel{}, kin);
  const hm::RigidParams c = committed();
  std::printf(
      "identification: %d equations, peak measured force %.1f N, cond(A) %.3g (columns "
      "scaled to unit norm: %.3g)\n",
      r.equations, r.force_max, r.cond, r.cond_scaled);
  {
    hexapod_plant::Params nofric;
    nofric.friction.enabled = false;
    const hexid::Result rn = hexid::identify(nofric);
    std::printf("  without friction in the measurement: max |p - p_id| %.3g, residual rms %.3f N\n",
                (rn.p - r.p).cwiseAbs().maxCoeff(), rn.residual_rms);
  }
  std::printf("  %-6s %14s %14s %14s\n", "param", "identified", "lumped", "committed");
  for (int i = 0; i < hm::kRigidParams; ++i) {
    std::printf("  %-6s %14.9g %14.9g %14.9g\n", kNames[i], r.p(i), lumped(i), c(i));
  }
  std::printf("  as an initialiser: {");
  for (int i = 0; i < hm::kRigidParams; ++i) std::printf("%s%.10g", i ? ", " : "", r.p(i));
  std::printf("}\n");
  for (int i = 0; i < hm::kRigidParams; ++i) {
    EXPECT_NEAR(c(i), r.p(i), 1e-6 * std::max(1.0, std::abs(r.p(i)))) << kNames[i];
  }
  // Residual on the exciting motion itself, identified against lumped.
  {
    const int n = static_cast<int>(std::lround(hexid::kDuration / hexid::kDt));
    const hm::FrictionParams pf = hm::friction_parameters(hm::FrictionModel{});
    const hexapod_plant::Params plant;
    double se_l = 0.0;
    hm::Evaluation ev;
    for (int k = 0; k < n; ++k) {
      const hexref::Sample s = hexid::exciting(k * hexid::kDt);
      const hm::Motion m = hexid::motion_of(s);
      hm::evaluate(kin, m, ev);
      const V6 f = hexapod_plant::inverse_dynamics(plant, s.x, m.v, m.a, true);
      se_l += (ev.a * lumped + ev.af * pf - f).squaredNorm();
    }
    const double rms_l = std::sqrt(se_l / (6.0 * n));
    std::printf("exciting motion: residual rms lumped %.3f N, identified %.3f N (max %.3f N)\n",
                rms_l, r.residual_rms, r.residual_max);
    EXPECT_LT(r.residual_rms, 0.9 * rms_l);
  }
  EXPECT_LT(r.cond_scaled, 1e3);  // every parameter is excited
  // Validation on the seed's two test motions (not fitted on).
  for (const auto kind :
       {control::hexapod::TaskKind::kCircle, control::hexapod::TaskKind::kSquare}) {
    double wl, rl, pl, wi, ri, pi;
    motion_residual(kind, lumped, wl, rl, pl);
    motion_residual(kind, c, wi, ri, pi);
    std::printf(
        "%s: max |A p - plant| lumped %.2f N, identified %.2f N (rms %.2f -> %.2f N) of "
        "%.1f N\n",
        kind == control::hexapod::TaskKind::kCircle ? "circle" : "square", wl, wi, rl, ri, pl);
    EXPECT_LT(ri, rl);
    EXPECT_LT(wi, wl);
  }
  // The static force at home (gravity only): per strut.
  {
    hm::Motion m;
    m.x.o = hm::Vec3(0.0, 0.0, 0.45);
    hm::Evaluation ev;
    hm::evaluate(kin, m, ev);
    hexapod_plant::Params pp;
    pp.friction.enabled = false;
    const V6 plant = hexapod_plant::inverse_dynamics(pp, pose6(m), V6::Zero(), V6::Zero(), false);
    const V6 dl = ev.a * lumped - plant;
    const V6 di = ev.a * c - plant;
    std::printf("home: plant %.3f N per strut; lumped error %.3f N, identified error %.3f N\n",
                plant(0), dl.cwiseAbs().maxCoeff(), di.cwiseAbs().maxCoeff());
    // smaller, not gone: gravity and inertia share the mass parameter m in the 10-parameter
    // model, and the strut bodies' gravity does not act like a point mass at the platform joint
    EXPECT_LT(di.cwiseAbs().maxCoeff(), dl.cwiseAbs().maxCoeff());
  }
}

TEST(HexIdentification, ExactForTheLumpedMachine) {
  // The method itself: against a plant whose struts are exactly the firmware's simplification
  // (stator at the base joint, slider at the platform joint, no strut inertia, no friction) the
  // least squares recover the lumped parameters to rounding.
  hexapod_plant::Params pp;
  pp.mass.stator_com = 0.0;
  pp.mass.stator_it = 0.0;
  pp.mass.stator_ia = 0.0;
  pp.mass.slider_com = 0.0;
  pp.mass.slider_it = 0.0;
  pp.mass.slider_ia = 0.0;
  pp.friction.enabled = false;
  hm::MassModel mm;
  mm.stator_com = 0.0;
  mm.stator_it = 0.0;
  mm.slider_com = 0.0;
  mm.slider_it = 0.0;
  const hm::RigidParams truth = hm::rigid_parameters(mm, hm::make_kinematics(hm::Geometry{}));
  const hexid::Result r = hexid::identify(pp);
  std::printf("lumped machine: residual rms %.3g N, max |p_id - p| %.3g\n", r.residual_rms,
              (r.p - truth).cwiseAbs().maxCoeff());
  EXPECT_LT((r.p - truth).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT(r.residual_rms, 1e-6);
}

}  // namespace

// Seed 003 hexapod model: inverse kinematics against a hand value and an own Newton forward
// kinematics, the strut velocity map (inverse Jacobian) and the actuator accelerations against
// finite differences, the passive joint rates against differentiated joint angles, the rigid
// regressor A(x, v, a) p against an independent numerical Lagrange evaluation (lumped machine:
// platform + point masses at the platform joints), the friction regressor against (33)-(34)
// evaluated by hand, and property (7) along a trajectory.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "hex_fixtures.hpp"
#include "hex_reference.hpp"
#include "models/hexapod/hexapod_model.hpp"

namespace {

namespace hm = models::hexapod;

using hexfix::exact_lumped;
using hexref::M6;
using hexref::V3;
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

class HexModel : public ::testing::Test {
 protected:
  hm::Kinematics kin = hm::make_kinematics(hm::Geometry{});
  hexref::Joints joints = hexref::contract_joints();
};

TEST_F(HexModel, HomeLengthsByHand) {
  // At home every strut has the same length: horizontal distance between base joint (r_b at
  // -12 deg) and platform joint (r_p at -48 deg): law of cosines with 36 deg, height 0.45.
  const double dh2 =
      0.30 * 0.30 + 0.12 * 0.12 - 2 * 0.30 * 0.12 * std::cos(36.0 * hexref::kPi / 180);
  const double expected = std::sqrt(dh2 + 0.45 * 0.45);
  EXPECT_NEAR(expected, 0.49865, 1e-5);
  hm::Evaluation ev;
  hm::Motion m;
  m.x.o = V3(0, 0, 0.45);
  hm::evaluate(kin, m, ev);
  ASSERT_TRUE(ev.valid);
  for (int j = 0; j < 6; ++j) EXPECT_NEAR(ev.q(j), expected, 1e-12) << j;
}

TEST_F(HexModel, ForwardKinematicsByNewtonRecoversThePose) {
  // Own Newton forward kinematics in the test (finite-difference Jacobian of the firmware's
  // inverse kinematics), from home, on poses across the workspace.
  for (int n = 0; n < 20; ++n) {
    const hexref::Sample s = hexref::wobble(0.037 * n, 1.5);
    hm::Pose target;
    target.o = s.x.head<3>();
    target.r = hm::rotation_zyx(s.x(3), s.x(4), s.x(5));
    hm::Evaluation ev;
    std::array<V3, 6> u, r;
    V6 q_target;
    hm::inverse_kinematics(kin, target, q_target, u, r);
    V6 x = V6::Zero();
    x(2) = 0.45;
    auto ik = [&](const V6& xx) {
      hm::Pose p;
      p.o = xx.head<3>();
      p.r = hm::rotation_zyx(xx(3), xx(4), xx(5));
      V6 q;
      hm::inverse_kinematics(kin, p, q, u, r);
      return q;
    };
    int it = 0;
    for (; it < 30; ++it) {
      const V6 res = ik(x) - q_target;
      if (res.norm() < 1e-13) break;
      M6 jac;
      for (int i = 0; i < 6; ++i) {
        const V6 e = 1e-7 * V6::Unit(i);
        jac.col(i) = (ik(x + e) - ik(x - e)) / 2e-7;
      }
      x -= jac.lu().solve(res);
    }
    EXPECT_LT(it, 30);
    EXPECT_LT((x - s.x).norm(), 1e-9) << n;
    // and the firmware's IK against the test's own lengths
    EXPECT_LT((q_target - hexref::lengths(joints, s.x)).norm(), 1e-13);
  }
}

TEST_F(HexModel, StrutVelocitiesAndAccelerationsMatchFiniteDifferences) {
  const double h = 1e-5;
  for (int n = 0; n < 10; ++n) {
    const double t = 0.11 * n;
    hm::Evaluation ev;
    hm::evaluate(kin, motion_of(hexref::wobble(t)), ev);
    ASSERT_TRUE(ev.valid);
    const V6 qp = hexref::lengths(joints, hexref::wobble(t + h).x);
    const V6 q0 = hexref::lengths(joints, hexref::wobble(t).x);
    const V6 qm = hexref::lengths(joints, hexref::wobble(t - h).x);
    const V6 qd_fd = (qp - qm) / (2 * h);
    const V6 qdd_fd = (qp - 2 * q0 + qm) / (h * h);
    EXPECT_LT((ev.qd - qd_fd).norm(), 1e-8 * (1 + qd_fd.norm())) << n;
    EXPECT_LT((ev.qdd - qdd_fd).norm(), 2e-4 * (1 + qdd_fd.norm())) << n;
    // K is the strut velocity map: qd = K v; the paper's J = K^-1 maps back.
    const hm::Motion m = motion_of(hexref::wobble(t));
    EXPECT_LT((ev.k * m.v - qd_fd).norm(), 1e-8 * (1 + qd_fd.norm()));
    const V6 v_back = ev.k.lu().solve(ev.qd);
    EXPECT_LT((v_back - m.v).norm(), 1e-10 * (1 + m.v.norm()));
  }
}

TEST_F(HexModel, PassiveJointRatesMatchDifferentiatedAngles) {
  // Joint angles by the plant's published convention (GEOMETRY.md), computed here by hand:
  // alpha = atan2(u.e_r, u.e_z), beta = -asin(u.a); the firmware's rates agree in magnitude (the
  // sign convention of the firmware's alpha/beta is its own; friction does not depend on it).
  const double bd[6] = {-12, 12, 108, 132, 228, 252};
  auto angles = [&](const V6& x, V6& al, V6& be) {
    const hexref::M3 r = hexref::rot(x);
    for (int i = 0; i < 6; ++i) {
      const V3 u = (x.head<3>() + r * joints.pp[i] - joints.b[i]).normalized();
      const double b = bd[i] * hexref::kPi / 180;
      const V3 er(std::cos(b), std::sin(b), 0), a(-std::sin(b), std::cos(b), 0);
      al(i) = std::atan2(u.dot(er), u.z());
      be(i) = -std::asin(u.dot(a));
    }
  };
  const double h = 1e-6;
  for (int n = 0; n < 8; ++n) {
    const double t = 0.13 * n + 0.05;
    hm::Evaluation ev;
    hm::evaluate(kin, motion_of(hexref::wobble(t)), ev);
    V6 ap, bp, am, bm;
    angles(hexref::wobble(t + h).x, ap, bp);
    angles(hexref::wobble(t - h).x, am, bm);
    const V6 ad = (ap - am) / (2 * h), bdot = (bp - bm) / (2 * h);
    for (int i = 0; i < 6; ++i) {
      EXPECT_NEAR(std::abs(ev.alpha_rate(i)), std::abs(ad(i)), 1e-7 * (1 + std::abs(ad(i))));
      EXPECT_NEAR(std::abs(ev.beta_rate(i)), std::abs(bdot(i)), 1e-7 * (1 + std::abs(bdot(i))));
    }
  }
}

TEST_F(HexModel, RigidRegressorEqualsIndependentLagrange) {
  const hm::MassModel mm = exact_lumped();
  const hm::RigidParams p = hm::rigid_parameters(mm, kin);
  // The mass is platform + six sliders by hand.
  EXPECT_NEAR(p(0), 4.0 + 6 * 0.8, 1e-12);
  EXPECT_NEAR(p(3), 4.0 * -0.02, 1e-12);  // the sliders sit in the plane z_P = 0
  const hexref::Lumped lumped;
  double worst = 0.0, peak = 0.0;
  for (int n = 0; n < 12; ++n) {
    const hexref::Sample s = hexref::wobble(0.09 * n);
    hm::Evaluation ev;
    hm::evaluate(kin, motion_of(s), ev);
    const V6 q_fw = ev.a * p;
    const V6 q_ref = hexref::lagrange_forces(joints, lumped, s.x, s.xd, s.xdd);
    worst = std::max(worst, (q_fw - q_ref).cwiseAbs().maxCoeff());
    peak = std::max(peak, q_ref.cwiseAbs().maxCoeff());
  }
  EXPECT_GT(peak, 20.0);  // a motion with real dynamics
  EXPECT_LT(worst, 1e-4) << "peak " << peak;
}

TEST_F(HexModel, StaticGravityForcesByHandAtHome) {
  // At home, by symmetry of the 6-6 layout the six struts carry equal force; vertical balance:
  // 6 Q u_z = m g with u_z = 0.45 / q. The moment balance is satisfied by symmetry only for a
  // centred first moment: h = (0, 0, -0.08) adds no moment at rest.
  const hm::MassModel mm = exact_lumped();
  const hm::RigidParams p = hm::rigid_parameters(mm, kin);
  hm::Motion m;
  m.x.o = V3(0, 0, 0.45);
  hm::Evaluation ev;
  hm::evaluate(kin, m, ev);
  const double q = ev.q(0);
  const double expected = 8.8 * 9.81 / (6 * 0.45 / q);
  const V6 f = ev.a * p;
  for (int j = 0; j < 6; ++j) EXPECT_NEAR(f(j), expected, 1e-9) << j;
}

TEST_F(HexModel, LumpedStrutMassByHand) {
  // (I_st + m_st s^2 + I_sl + m_sl (q0 - d)^2) / q0^2 with the contract's struts at q0 = 0.49865
  const double q0 = 0.498648951;
  const double expected =
      (0.006 + 1.5 * 0.01 + 0.003 + 0.8 * (q0 - 0.12) * (q0 - 0.12)) / (q0 * q0);
  for (int j = 0; j < 6; ++j) {
    EXPECT_NEAR(hm::lumped_strut_mass(hm::MassModel{}, kin, j), expected, 1e-8);
    EXPECT_NEAR(hm::lumped_strut_mass(exact_lumped(), kin, j), 0.8, 1e-14);
  }
  EXPECT_NEAR(expected, 0.5578, 1e-4);
}

TEST_F(HexModel, FrictionRegressorByHand) {
  // (33)-(34) by hand on the firmware's own rates: actuator columns sgn(qd_j), qd_j; the passive
  // joint columns are J^T sum_j sgn(rate_j) d rate_j / d v, checked through the power balance:
  // qd_a . A_f[:,0] = sum_j |alphadot_j| (the power of unit dry torques on the alpha joints).
  const hexref::Sample s = hexref::wobble(0.21);
  hm::Evaluation ev;
  hm::evaluate(kin, motion_of(s), ev);
  for (int j = 0; j < 6; ++j) {
    for (int k = 2; k < 14; ++k) {
      double expected = 0.0;
      if (k == 2 + j) expected = ev.qd(j) > 0 ? 1.0 : -1.0;
      if (k == 8 + j) expected = ev.qd(j);
      EXPECT_DOUBLE_EQ(ev.af(j, k), expected) << j << " " << k;
    }
  }
  EXPECT_NEAR(ev.qd.dot(ev.af.col(0)), ev.alpha_rate.cwiseAbs().sum(), 1e-10);
  EXPECT_NEAR(ev.qd.dot(ev.af.col(1)), ev.beta_rate.cwiseAbs().sum(), 1e-10);
  // sgn(0) = 0: at rest the friction regressor vanishes.
  hm::Motion rest;
  rest.x.o = V3(0, 0, 0.45);
  hm::evaluate(kin, rest, ev);
  EXPECT_EQ(ev.af.cwiseAbs().sum(), 0.0);
}

// Property (7). M_a and C_a from the firmware's formulation: M_a(x) column i is the regressor's
// response to the actuator acceleration e_i at rest, A(x, 0, J e_i) p - A(x, 0, 0) p (J e_i =
// K^-1 e_i). C_a is built from the Christoffel symbols of M_a as a function of q_a (forward
// kinematics by Newton in the test), and it must reproduce the regressor's velocity terms,
// C_a qd_a = A(x, v, a) p - M_a qdd_a - g_a; then u^T (Mdot_a - 2 C_a) u = 0 for random u
// along a trajectory, Mdot_a by central differences in time.
class Property7 : public HexModel {
 protected:
  hm::RigidParams p = hm::rigid_parameters(hm::MassModel{}, kin);

  M6 mass_a(const V6& x6) {
    hm::Motion m;
    m.x.o = x6.head<3>();
    m.x.r = hm::rotation_zyx(x6(3), x6(4), x6(5));
    hm::Evaluation ev;
    hm::evaluate(kin, m, ev);
    const V6 g = ev.a * p;
    M6 out;
    for (int i = 0; i < 6; ++i) {
      hm::Motion mi = m;
      mi.a = ev.k.lu().solve(V6::Unit(i));
      hm::Evaluation evi;
      hm::evaluate(kin, mi, evi);
      out.col(i) = evi.a * p - g;
    }
    return out;
  }
  V6 fk(const V6& q, V6 x) {
    for (int it = 0; it < 30; ++it) {
      const V6 res = hexref::lengths(joints, x) - q;
      if (res.norm() < 1e-14) break;
      M6 jac;
      for (int i = 0; i < 6; ++i) {
        const V6 e = 1e-7 * V6::Unit(i);
        jac.col(i) = (hexref::lengths(joints, x + e) - hexref::lengths(joints, x - e)) / 2e-7;
      }
      x -= jac.lu().solve(res);
    }
    return x;
  }
};

TEST_F(Property7, SkewSymmetryAlongATrajectory) {
  double worst_rel = 0.0, worst_coriolis = 0.0, scale = 0.0;
  for (int n = 0; n < 6; ++n) {
    const double t = 0.17 * n + 0.02;
    const hexref::Sample s = hexref::wobble(t);
    hm::Evaluation ev;
    const hm::Motion m = motion_of(s);
    hm::evaluate(kin, m, ev);
    const V6 q = ev.q, qd = ev.qd;
    // dM_a/dq_k by central differences through the forward kinematics
    const double h = 1e-6;
    std::array<M6, 6> dm;
    for (int k = 0; k < 6; ++k) {
      const V6 xp = fk(q + h * V6::Unit(k), s.x), xm = fk(q - h * V6::Unit(k), s.x);
      dm[k] = (mass_a(xp) - mass_a(xm)) / (2 * h);
    }
    M6 c = M6::Zero();
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j)
        for (int k = 0; k < 6; ++k)
          c(i, j) += 0.5 * (dm[k](i, j) + dm[j](i, k) - dm[i](j, k)) * qd(k);
    // the regressor's velocity terms
    const M6 ma = mass_a(s.x);
    hm::Motion rest;
    rest.x = m.x;
    hm::Evaluation evr;
    hm::evaluate(kin, rest, evr);
    const V6 coriolis = ev.a * p - ma * ev.qdd - evr.a * p;
    worst_coriolis = std::max(worst_coriolis, (c * qd - coriolis).norm());
    scale = std::max(scale, coriolis.norm());
    // Mdot_a along the motion
    const double dt = 1e-5;
    const M6 mdot =
        (mass_a(hexref::wobble(t + dt).x) - mass_a(hexref::wobble(t - dt).x)) / (2 * dt);
    const M6 n_mat = mdot - 2 * c;
    for (int r = 0; r < 5; ++r) {
      const V6 u = V6::Random();
      const double quad = u.dot(n_mat * u);
      const double ref = std::abs(u.dot(mdot * u)) + 1e-9;
      worst_rel = std::max(worst_rel, std::abs(quad) / ref);
    }
  }
  EXPECT_GT(scale, 0.3);  // the motion has real velocity terms [N]
  EXPECT_LT(worst_coriolis, 1e-4 * scale) << "velocity terms up to " << scale << " N";
  EXPECT_LT(worst_rel, 1e-4);
  std::printf(
      "property (7): velocity terms up to %.3g N, Christoffel mismatch %.3g N, "
      "max |u'(Mdot-2C)u| / |u'Mdot u| = %.3g\n",
      scale, worst_coriolis, worst_rel);
}

}  // namespace

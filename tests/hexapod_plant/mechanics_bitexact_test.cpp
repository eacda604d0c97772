// Hexapod plant mechanics against the test-only reference copy (mechanics_reference.*): every
// double bit for bit (a signed zero counts as different from the other zero), over random poses,
// twists and forces inside the workspace and over consecutive RK4 steps. The HIL runs are
// reproducible and their log hashes include the plant's ground truth, so a faster mechanics
// must not round a single operation differently.
#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <random>
#include <sstream>
#include <string>

#include "hexapod_plant/mechanics.hpp"
#include "mechanics_reference.hpp"

namespace hp = hexapod_plant;
namespace ref = hexapod_plant_reference;

namespace {

/// Bitwise comparison of doubles: counts the mismatches and keeps the first few for the report.
class Bits {
 public:
  void same(double a, double b, const std::string& what) {
    ++checked_;
    if (std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b)) return;
    ++mismatches_;
    if (mismatches_ <= 10) {
      std::ostringstream o;
      o.precision(17);
      o << what << ": " << a << " vs reference " << b << '\n';
      report_ += o.str();
    }
  }
  template <typename A, typename B>
  void same(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b, const std::string& what) {
    ASSERT_EQ(a.rows(), b.rows());
    ASSERT_EQ(a.cols(), b.cols());
    for (Eigen::Index i = 0; i < a.rows(); ++i) {
      for (Eigen::Index j = 0; j < a.cols(); ++j) {
        same(a(i, j), b(i, j), what + "(" + std::to_string(i) + "," + std::to_string(j) + ")");
      }
    }
  }
  template <typename A, typename B, std::size_t N>
  void same(const std::array<A, N>& a, const std::array<B, N>& b, const std::string& what) {
    for (std::size_t i = 0; i < N; ++i) same(a[i], b[i], what + "[" + std::to_string(i) + "]");
  }

  [[nodiscard]] long mismatches() const { return mismatches_; }
  [[nodiscard]] long checked() const { return checked_; }
  [[nodiscard]] const std::string& report() const { return report_; }

 private:
  long checked_ = 0;
  long mismatches_ = 0;
  std::string report_;
};

void same_kinematics(Bits& bits, const hp::PoseKinematics& a, const ref::PoseKinematics& b) {
  bits.same(a.R, b.R, "k.R");
  bits.same(a.r, b.r, "k.r");
  bits.same(a.com_p, b.com_p, "k.com_p");
  bits.same(a.inertia_p, b.inertia_p, "k.inertia_p");
  bits.same(a.b, b.b, "k.b");
  bits.same(a.s, b.s, "k.s");
  bits.same(a.u, b.u, "k.u");
  bits.same(a.a, b.a, "k.a");
  bits.same(a.e_r, b.e_r, "k.e_r");
  bits.same(a.c, b.c, "k.c");
  bits.same(a.length, b.length, "k.length");
  bits.same(a.alpha, b.alpha, "k.alpha");
  bits.same(a.beta, b.beta, "k.beta");
}

void same_velocities(Bits& bits, const hp::BodyVelocities& a, const ref::BodyVelocities& b,
                     const std::string& what) {
  bits.same(a.v, b.v, what + ".v");
  bits.same(a.w, b.w, what + ".w");
  bits.same(a.length_rate, b.length_rate, what + ".length_rate");
  bits.same(a.alpha_rate, b.alpha_rate, what + ".alpha_rate");
  bits.same(a.beta_rate, b.beta_rate, what + ".beta_rate");
}

void same_dynamics(Bits& bits, const hp::Dynamics& a, const ref::Dynamics& b) {
  bits.same(a.M, b.M, "d.M");
  bits.same(a.h, b.h, "d.h");
  bits.same(a.Jq, b.Jq, "d.Jq");
  bits.same(a.Ja, b.Ja, "d.Ja");
  bits.same(a.Jb, b.Jb, "d.Jb");
  same_velocities(bits, a.vel, b.vel, "d.vel");
}

/// Random states inside the workspace: the platform within a few cm and ~0.2 rad of home, twists
/// up to 0.4 m/s and 1.5 rad/s, forces around the static load. Some components are exactly zero
/// (the plant starts at rest, and 0 * x may give a signed zero), some twists are zero altogether.
struct Sampler {
  std::mt19937_64 rng{20240611};

  double uniform(double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng);
  }
  bool chance(double p) { return std::bernoulli_distribution(p)(rng); }

  hp::Vec6 pose() {
    hp::Vec6 x;
    x << uniform(-0.05, 0.05), uniform(-0.05, 0.05), uniform(0.40, 0.52), uniform(-0.2, 0.2),
        uniform(-0.15, 0.15), uniform(-0.15, 0.15);
    return x;
  }
  hp::Vec6 twist() {
    hp::Vec6 v;
    if (chance(0.1)) return hp::Vec6::Zero();
    for (int i = 0; i < 6; ++i) {
      const double lim = i < 3 ? 0.4 : 1.5;
      v[i] = chance(0.15) ? (chance(0.5) ? 0.0 : -0.0) : uniform(-lim, lim);
    }
    return v;
  }
  hp::Vec6 forces() {
    hp::Vec6 q;
    for (int i = 0; i < 6; ++i) q[i] = chance(0.1) ? 0.0 : uniform(-150.0, 250.0);
    return q;
  }
};

constexpr int kSamples = 2500;

void expect_clean(const Bits& bits) {
  EXPECT_EQ(bits.mismatches(), 0) << bits.mismatches() << " of " << bits.checked()
                                  << " doubles differ, first ones:\n"
                                  << bits.report();
  EXPECT_GT(bits.checked(), 0);
}

}  // namespace

TEST(HexapodBitExact, KinematicsAndRotations) {
  const hp::Hexapod model;
  const ref::Hexapod reference;
  Sampler s;
  Bits bits;
  for (int n = 0; n < kSamples; ++n) {
    const hp::Vec6 x = s.pose();
    const hp::Mat3 R = hp::rotation_zyx(x[3], x[4], x[5]);
    bits.same(R, ref::rotation_zyx(x[3], x[4], x[5]), "rotation_zyx");
    bits.same(hp::zyx_from_rotation(R), ref::zyx_from_rotation(R), "zyx_from_rotation");
    same_kinematics(bits, model.kinematics(R, x.head<3>()), reference.kinematics(R, x.head<3>()));
    const hp::PoseKinematics k = model.kinematics(R, x.head<3>());
    const ref::PoseKinematics kr = reference.kinematics(R, x.head<3>());
    const hp::Vec6 v = s.twist();
    same_velocities(bits, model.velocities(k, v), reference.velocities(kr, v), "velocities");
    bits.same(model.potential_energy(R, x.head<3>()), reference.potential_energy(R, x.head<3>()),
              "potential_energy");
  }
  expect_clean(bits);
}

TEST(HexapodBitExact, DynamicsAccelerationInverseDynamics) {
  for (const bool friction : {true, false}) {
    hp::Params p;
    ref::Params pr;
    p.friction.enabled = friction;
    pr.friction.enabled = friction;
    const hp::Hexapod model(p);
    const ref::Hexapod reference(pr);
    Sampler s;
    Bits bits;
    for (int n = 0; n < kSamples; ++n) {
      const hp::Vec6 x = s.pose();
      const hp::Mat3 R = hp::rotation_zyx(x[3], x[4], x[5]);
      const hp::Vec3 r = x.head<3>();
      const hp::Vec6 v = s.twist();
      const hp::Vec6 Q = s.forces();
      const hp::Dynamics d = model.dynamics(R, r, v);
      const ref::Dynamics dr = reference.dynamics(R, r, v);
      same_dynamics(bits, d, dr);
      bits.same(model.actuator_friction(d), reference.actuator_friction(dr), "actuator_friction");
      bits.same(model.friction_generalised(d), reference.friction_generalised(dr),
                "friction_generalised");
      bits.same(model.acceleration(R, r, v, Q), reference.acceleration(R, r, v, Q), "acceleration");
      const hp::Vec6 a = s.twist() * 10.0;
      bits.same(model.inverse_dynamics(R, r, v, a, friction),
                reference.inverse_dynamics(R, r, v, a, friction), "inverse_dynamics");
      bits.same(model.kinetic_energy(R, r, v), reference.kinetic_energy(R, r, v), "kinetic_energy");
      bits.same(hp::inverse_dynamics(p, x, v, a, friction),
                ref::inverse_dynamics(pr, x, v, a, friction), "inverse_dynamics(x)");
    }
    expect_clean(bits);
  }
}

TEST(HexapodBitExact, ForwardKinematics) {
  const hp::Hexapod model;
  const ref::Hexapod reference;
  Sampler s;
  Bits bits;
  for (int n = 0; n < 500; ++n) {
    const hp::Vec6 x = s.pose();
    const hp::PoseKinematics k = model.kinematics(hp::rotation_zyx(x[3], x[4], x[5]), x.head<3>());
    hp::Mat3 R = hp::Mat3::Identity();
    hp::Vec3 r(0.0, 0.0, 0.45);
    hp::Mat3 Rr = R;
    hp::Vec3 rr = r;
    const int it = model.forward_kinematics(k.length, R, r);
    const int itr = reference.forward_kinematics(k.length, Rr, rr);
    EXPECT_EQ(it, itr);
    bits.same(R, Rr, "fk.R");
    bits.same(r, rr, "fk.r");
  }
  expect_clean(bits);
}

TEST(HexapodBitExact, Rk4Trajectories) {
  // The plant's step and a few start states: at rest at home, at rest off home, moving; forces
  // that hold, push and oscillate. 3000 steps each (75 ms of plant time).
  constexpr double kDt = 2.5e-5;
  constexpr int kSteps = 3000;
  const hp::Hexapod model;
  const ref::Hexapod reference;
  Sampler s;
  Bits bits;
  for (int start = 0; start < 4; ++start) {
    hp::State st;
    if (start > 0) st = hp::state_from_pose(s.pose(), start > 1 ? s.twist() : hp::Vec6::Zero());
    ref::State sr;
    sr.r = st.r;
    sr.q = st.q;
    sr.v = st.v;
    const hp::Vec6 Q0 = s.forces();
    for (int n = 0; n < kSteps; ++n) {
      hp::Vec6 Q = Q0;
      if (start == 3) Q *= std::sin(n * 1e-3);
      if (start == 0) Q.setConstant(38.0);
      hp::step_rk4(model, st, Q, kDt);
      ref::step_rk4(reference, sr, Q, kDt);
      bits.same(st.r, sr.r, "rk4.r");
      bits.same(st.q.coeffs(), sr.q.coeffs(), "rk4.q");
      bits.same(st.v, sr.v, "rk4.v");
      if (bits.mismatches() > 0) break;
    }
    bits.same(hp::pose_vector(st), ref::pose_vector(sr), "pose_vector");
  }
  expect_clean(bits);
}

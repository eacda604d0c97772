// The firmware's LWR4+ model (models/lwr4.hpp) against Orocos KDL on the same arm (Google
// Benchmark). KDL's chain is built from the Model's own numbers (lwr4_kdl_chain.hpp: DH rows,
// link masses, centres of mass, inertias, gravity vector), so both compute the same quantities.
//
// Before timing, both are evaluated on every configuration of the set and compared: tool position,
// tool rotation matrix, Jacobian, gravity torques and mass matrix must agree to kTolerance
// (absolute, element-wise); the binary exits with status 1 otherwise, and 2 when a KDL solver
// reports an error.
//
// Timed, one configuration per iteration, cycling through kConfigs seeded pseudo-random
// configurations within the joint limits (the same for both; KDL's joint arrays converted
// beforehand, every KDL object preallocated):
//   fk        ours: forward_kinematics()              KDL: ChainFkSolverPos_recursive::JntToCart
//   jacobian  ours: forward_kinematics() +            KDL: ChainJntToJacSolver::JntToJac (which
//                   tool_jacobian()                        runs its own forward kinematics)
//   gravity   ours: gravity_torque()                  KDL: ChainDynParam::JntToGravity
//   mass      ours: mass_matrix()                     KDL: ChainDynParam::JntToMass
//   step      FK + Jacobian + gravity, what one control step of the firmware needs
//   step_mass the same and the mass matrix
// Ours computes in double, as KDL. After the benchmarks the median CPU time of each (over the
// repetitions; the single run without repetitions) and the ratio KDL / ours are printed.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstddef>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include <unistd.h>

#include "lwr4_kdl_chain.hpp"
#include "models/lwr4.hpp"

namespace {

namespace lwr4 = models::lwr4;
using lwr4::JointVector;

constexpr int kConfigs = 1000;
constexpr unsigned kSeed = 4004U;
constexpr double kTolerance = 1e-9;

struct Setup {
  Setup()
      : model(lwr4::make_lwr4_model()),
        qs(lwr4_kdl::seeded_configurations(model, kConfigs, kSeed)),
        kdl(model) {
    kq.reserve(qs.size());
    for (const JointVector& q : qs) {
      KDL::JntArray a(lwr4::kDof);
      a.data = q;
      kq.push_back(a);
    }
  }
  lwr4::Model model;
  std::vector<JointVector> qs;
  std::vector<KDL::JntArray> kq;
  lwr4_kdl::Lwr4Kdl kdl;
  lwr4::Data data;
  lwr4::Jacobian jac;
  lwr4::JointMatrix mass;
};

Setup& setup() {
  static Setup s;
  return s;
}

/// Runs body(index) once per iteration, the index cycling through the configurations.
template <typename Body>
void cycle(benchmark::State& state, Body body) {
  std::size_t i = 0;
  for (auto _ : state) {
    body(i);
    i = (i + 1 == static_cast<std::size_t>(kConfigs)) ? 0 : i + 1;
  }
  state.SetItemsProcessed(state.iterations());
}

// ---- ours ------------------------------------------------------------------------------------

void ours_fk(benchmark::State& state) {
  Setup& s = setup();
  cycle(state, [&](std::size_t i) {
    lwr4::forward_kinematics(s.model, s.data, s.qs[i]);
    benchmark::DoNotOptimize(s.data.p_tool);
    benchmark::DoNotOptimize(s.data.r_tool);
  });
}

void ours_jacobian(benchmark::State& state) {
  Setup& s = setup();
  cycle(state, [&](std::size_t i) {
    lwr4::forward_kinematics(s.model, s.data, s.qs[i]);
    lwr4::tool_jacobian(s.data, s.jac);
    benchmark::DoNotOptimize(s.jac);
  });
}

void ours_gravity(benchmark::State& state) {
  Setup& s = setup();
  cycle(state, [&](std::size_t i) {
    JointVector g = lwr4::gravity_torque(s.model, s.data, s.qs[i]);
    benchmark::DoNotOptimize(g);
  });
}

void ours_mass(benchmark::State& state) {
  Setup& s = setup();
  cycle(state, [&](std::size_t i) {
    lwr4::mass_matrix(s.model, s.data, s.qs[i], s.mass);
    benchmark::DoNotOptimize(s.mass);
  });
}

void ours_step(benchmark::State& state, bool with_mass) {
  Setup& s = setup();
  cycle(state, [&](std::size_t i) {
    lwr4::forward_kinematics(s.model, s.data, s.qs[i]);
    lwr4::tool_jacobian(s.data, s.jac);
    benchmark::DoNotOptimize(s.data.p_tool);
    benchmark::DoNotOptimize(s.data.r_tool);
    benchmark::DoNotOptimize(s.jac);
    JointVector g = lwr4::gravity_torque(s.model, s.data, s.qs[i]);
    benchmark::DoNotOptimize(g);
    if (with_mass) {
      lwr4::mass_matrix(s.model, s.data, s.qs[i], s.mass);
      benchmark::DoNotOptimize(s.mass);
    }
  });
}

// ---- KDL -------------------------------------------------------------------------------------

void kdl_fk(benchmark::State& state) {
  Setup& s = setup();
  lwr4_kdl::Lwr4Kdl& k = s.kdl;
  cycle(state, [&](std::size_t i) {
    benchmark::DoNotOptimize(k.fk.JntToCart(s.kq[i], k.pose));
    benchmark::DoNotOptimize(k.pose);
  });
}

void kdl_jacobian(benchmark::State& state) {
  Setup& s = setup();
  lwr4_kdl::Lwr4Kdl& k = s.kdl;
  cycle(state, [&](std::size_t i) {
    benchmark::DoNotOptimize(k.jac_solver.JntToJac(s.kq[i], k.jac));
    benchmark::ClobberMemory();
  });
}

void kdl_gravity(benchmark::State& state) {
  Setup& s = setup();
  lwr4_kdl::Lwr4Kdl& k = s.kdl;
  cycle(state, [&](std::size_t i) {
    benchmark::DoNotOptimize(k.dyn.JntToGravity(s.kq[i], k.gravity));
    benchmark::ClobberMemory();
  });
}

void kdl_mass(benchmark::State& state) {
  Setup& s = setup();
  lwr4_kdl::Lwr4Kdl& k = s.kdl;
  cycle(state, [&](std::size_t i) {
    benchmark::DoNotOptimize(k.dyn.JntToMass(s.kq[i], k.mass));
    benchmark::ClobberMemory();
  });
}

void kdl_step(benchmark::State& state, bool with_mass) {
  Setup& s = setup();
  lwr4_kdl::Lwr4Kdl& k = s.kdl;
  cycle(state, [&](std::size_t i) {
    benchmark::DoNotOptimize(k.fk.JntToCart(s.kq[i], k.pose));
    benchmark::DoNotOptimize(k.pose);
    benchmark::DoNotOptimize(k.jac_solver.JntToJac(s.kq[i], k.jac));
    benchmark::DoNotOptimize(k.dyn.JntToGravity(s.kq[i], k.gravity));
    if (with_mass) benchmark::DoNotOptimize(k.dyn.JntToMass(s.kq[i], k.mass));
    benchmark::ClobberMemory();
  });
}

// ---- agreement and ratios --------------------------------------------------------------------

/// 0 when the Model and KDL agree on every configuration (and prints the largest differences).
int check_agreement() {
  Setup& s = setup();
  lwr4_kdl::Difference worst;
  for (const JointVector& q : s.qs) worst.merge(lwr4_kdl::compare(s.model, s.data, s.kdl, q));
  std::printf(
      "agreement with KDL on %d configurations (seed %u), max |difference|: position %.2e m, "
      "rotation %.2e, Jacobian %.2e, gravity %.2e N m, mass matrix %.2e kg m^2 "
      "(tolerance %.0e)\n",
      kConfigs, kSeed, worst.position, worst.rotation, worst.jacobian, worst.gravity, worst.mass,
      kTolerance);
  if (worst.status != 0) {
    std::printf("a KDL solver returned %d\n", worst.status);
    return 2;
  }
  const double m =
      std::max({worst.position, worst.rotation, worst.jacobian, worst.gravity, worst.mass});
  if (!(m <= kTolerance)) {
    std::printf("DISAGREEMENT: the Model and KDL differ by more than %.0e\n", kTolerance);
    return 1;
  }
  return 0;
}

/// The console output, and per benchmark the median CPU time [ns] for the ratios.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  /// Colours only on a terminal (ctest's log and a pipe get plain text).
  RatioReporter() : ConsoleReporter(isatty(fileno(stdout)) != 0 ? OO_ColorTabular : OO_Tabular) {}

  void ReportRuns(const std::vector<Run>& reports) override {
    ConsoleReporter::ReportRuns(reports);
    for (const Run& r : reports) {
      const std::string& name = r.run_name.function_name;
      if (r.run_type == Run::RT_Aggregate) {
        if (r.aggregate_name == "median") median_[name] = r.GetAdjustedCPUTime();
      } else if (!r.error_occurred) {
        times_[name].push_back(r.GetAdjustedCPUTime());
      }
    }
  }

  /// The median of `name` [ns], or a negative value when it did not run.
  [[nodiscard]] double median(const std::string& name) const {
    if (const auto it = median_.find(name); it != median_.end()) return it->second;
    const auto it = times_.find(name);
    if (it == times_.end() || it->second.empty()) return -1.0;
    std::vector<double> t = it->second;
    std::sort(t.begin(), t.end());
    const std::size_t n = t.size();
    return n % 2 == 1 ? t[n / 2] : 0.5 * (t[n / 2 - 1] + t[n / 2]);
  }

 private:
  std::map<std::string, double> median_;
  std::map<std::string, std::vector<double>> times_;
};

struct Pair {
  const char* name;
  void (*ours)(benchmark::State&);
  void (*kdl)(benchmark::State&);
};

void ours_step_fjg(benchmark::State& state) { ours_step(state, false); }
void ours_step_fjgm(benchmark::State& state) { ours_step(state, true); }
void kdl_step_fjg(benchmark::State& state) { kdl_step(state, false); }
void kdl_step_fjgm(benchmark::State& state) { kdl_step(state, true); }

constexpr Pair kPairs[] = {
    {"fk", ours_fk, kdl_fk},
    {"jacobian", ours_jacobian, kdl_jacobian},
    {"gravity", ours_gravity, kdl_gravity},
    {"mass", ours_mass, kdl_mass},
    {"step", ours_step_fjg, kdl_step_fjg},
    {"step_mass", ours_step_fjgm, kdl_step_fjgm},
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  if (const int rc = check_agreement(); rc != 0) return rc;
  for (const Pair& p : kPairs) {
    benchmark::RegisterBenchmark((std::string(p.name) + "/ours").c_str(), p.ours)
        ->Unit(benchmark::kNanosecond);
    benchmark::RegisterBenchmark((std::string(p.name) + "/kdl").c_str(), p.kdl)
        ->Unit(benchmark::kNanosecond);
  }
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  std::printf("\nmedian CPU time per configuration (%d configurations, seed %u):\n", kConfigs,
              kSeed);
  std::printf("  %-10s %12s %12s %10s\n", "", "ours [ns]", "KDL [ns]", "KDL/ours");
  for (const Pair& p : kPairs) {
    const double ours = reporter.median(std::string(p.name) + "/ours");
    const double kdl = reporter.median(std::string(p.name) + "/kdl");
    if (ours <= 0.0 || kdl <= 0.0) continue;
    std::printf("  %-10s %12.1f %12.1f %9.2fx\n", p.name, ours, kdl, kdl / ours);
  }
  return 0;
}

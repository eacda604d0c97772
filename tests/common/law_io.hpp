// The inputs and outputs of one runtime::ControlLaw driven by a test or a benchmark outside the
// executive: the measurement arrays the ControlInput's spans look at, the effort and telemetry
// arrays of the ControlOutput, all fresh, and the cycle clock.
//
//   mc_test::LawIo<2> io(law, 1e-3);       // q, qd, effort feedback zero, period 1 ms
//   io.q[0] = 0.17; law.start(io.in);
//   io.at(k); law.update(io.in, io.out);   // cycle = run_cycle = k, t_s = k * period
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "runtime/control_law.hpp"

namespace mc_test {

template <std::size_t N>
struct LawIo {
  LawIo(const runtime::ControlLaw& law, double period_s)
      : out{std::span<double>(effort, N),
            std::span<double>(telemetry, law.telemetry_names().size())} {
    for (bool& f : fresh) f = true;
    in.q = q;
    in.qd = qd;
    in.effort = effort_fb;
    in.fresh = fresh;
    in.period_s = period_s;
  }
  LawIo(const LawIo&) = delete;  // the spans point into this object
  LawIo& operator=(const LawIo&) = delete;

  /// Cycle k of RUN: cycle = run_cycle = k, t_s = k * period_s.
  void at(std::uint64_t k) {
    in.cycle = k;
    in.run_cycle = k;
    in.t_s = static_cast<double>(k) * in.period_s;
  }

  double q[N] = {};
  double qd[N] = {};
  double effort_fb[N] = {};
  bool fresh[N] = {};
  double effort[N] = {};
  double telemetry[runtime::kMaxTelemetry] = {};
  runtime::ControlInput in;
  runtime::ControlOutput out;
};

}  // namespace mc_test

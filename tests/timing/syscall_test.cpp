// The steady-state control cycle makes no system call. The arm2 law (joint PD + gravity
// compensation, the arm2 image's defaults) runs in the cyclic executive against the runtime
// tests' scripted drives (an in-process bus on a virtual clock: the only I/O a real image adds
// per cycle is the bus backend's own, recv/send on SocketCAN or the user-space bus's futex
// waits) in a forked child. After 100 law updates (boot, enable and the first RUN cycles done)
// the child installs a seccomp filter that lets through only exit/exit_group, rt_sigreturn and
// write() on the result pipe; every other system call traps (SIGSYS, SECCOMP_RET_TRAP), is
// counted with its number and fails with ENOSYS. After 10,000 more whole cycles the child writes
// the count to the parent and exits. A planted getppid() inside the window proves the filter
// sees calls. x86-64 Linux only (the filter checks the audit architecture).
#include <gtest/gtest.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <vector>

#include "../runtime/runtime_test_support.hpp"
#include "control/joint_pd_gravity_controller.hpp"
#include "runtime/cyclic_executive.hpp"
#include "seccomp_window.hpp"

namespace {

using seccomp_window::child_exit;
using seccomp_window::install_filter;

constexpr std::uint64_t kWindowStart = 100;
constexpr std::uint64_t kWindowCycles = 10'000;

struct Report {
  std::uint64_t trapped = 0;
  std::int32_t first_numbers[8] = {};
  std::uint64_t cycles = 0;
};

/// Row sink that keeps nothing (the allocation-free CSV sink writes files: not part of this).
class CountingRecord final : public hal::RecordSink {
 public:
  int begin_table(const char*, std::span<const char* const>) override { return 0; }
  void row(int, std::span<const double>) override { ++rows; }
  void flush() override {}
  std::uint64_t rows = 0;
};

class WindowLaw final : public runtime::ControlLaw {
 public:
  WindowLaw(runtime::ControlLaw& inner, int fd, bool plant_call)
      : inner_(inner), fd_(fd), plant_call_(plant_call) {}
  [[nodiscard]] std::size_t axis_count() const override { return inner_.axis_count(); }
  [[nodiscard]] std::span<const char* const> telemetry_names() const override {
    return inner_.telemetry_names();
  }
  void idle(const runtime::ControlInput& in, std::span<double> t) override { inner_.idle(in, t); }
  void start(const runtime::ControlInput& in) override { inner_.start(in); }
  void update(const runtime::ControlInput& in, runtime::ControlOutput& out) override {
    ++calls_;
    if (calls_ == kWindowStart + kWindowCycles + 1) {
      // The window is over: report and leave (write and exit_group are allowed).
      Report r;
      const seccomp_window::Trapped t = seccomp_window::trapped();
      r.trapped = t.count;
      std::memcpy(r.first_numbers, t.first_numbers, sizeof(t.first_numbers));
      r.cycles = kWindowCycles;
      if (::write(fd_, &r, sizeof(r)) != static_cast<ssize_t>(sizeof(r))) child_exit(3);
      child_exit(0);
    }
    inner_.update(in, out);
    if (plant_call_ && calls_ == kWindowStart + kWindowCycles / 2) (void)::getppid();
    if (calls_ == kWindowStart && !install_filter(fd_)) child_exit(2);
  }

 private:
  runtime::ControlLaw& inner_;
  int fd_;
  bool plant_call_;
  std::uint64_t calls_ = 0;
};

/// Runs the window in a child; returns the child's report (trapped = UINT64_MAX on failure).
Report run_child(runtime::Mode mode, bool plant_call) {
  int fds[2];
  Report r;
  r.trapped = ~std::uint64_t{0};
  if (::pipe(fds) != 0) return r;
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(fds[0]);
    const rt_test::PlantMode pmode = mode == runtime::Mode::kLockstep
                                         ? rt_test::PlantMode::kLockstep
                                         : rt_test::PlantMode::kRealtime;
    auto h = std::make_unique<rt_test::Harness>(2, pmode);
    h->plant.q_start = {-1.5707963267948966, 0.0};
    h->plant.heartbeat_period_cycles = 100;
    CountingRecord rec;
    h->platform.record = &rec;
    trajectory::BlendedSinusoidSpec spec;
    spec.center = {-1.2, 0.6};
    spec.amplitude = {0.3, 0.4};
    spec.frequency_hz = 0.5;
    spec.blend_s = 1.0;
    control::JointPdGravityController pd(models::make_arm2_model(models::Arm2Params{}),
                                         control::JointPdGravityGains{},
                                         trajectory::BlendedSinusoid(spec));
    WindowLaw law(pd, fds[1], plant_call);
    runtime::ExecutiveConfig cfg;
    cfg.axes = 2;
    cfg.mode = mode;
    cfg.run_cycles = kWindowStart + kWindowCycles + 50;
    cfg.heartbeat_timeout_ns = 500'000'000;
    std::vector<double> flight(256 * runtime::CyclicExecutive::kMaxColumns);
    auto ex = std::make_unique<runtime::CyclicExecutive>(h->platform, cfg, law, flight);
    (void)ex->run();
    child_exit(4);  // the window did not complete
  }
  ::close(fds[1]);
  Report got;
  const ssize_t n = ::read(fds[0], &got, sizeof(got));
  ::close(fds[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (n == static_cast<ssize_t>(sizeof(got)) && WIFEXITED(status) && WEXITSTATUS(status) == 0) {
    return got;
  }
  ADD_FAILURE() << "child: read " << n << " bytes, exit status " << status << ", trapped "
                << got.trapped << " (first " << got.first_numbers[0] << ")";
  return r;
}

#if defined(__x86_64__)
TEST(CycleSyscalls, LockstepCycleMakesNoSystemCall) {
  const Report r = run_child(runtime::Mode::kLockstep, false);
  EXPECT_EQ(r.trapped, 0U) << "first system call numbers: " << r.first_numbers[0] << " "
                           << r.first_numbers[1] << " " << r.first_numbers[2];
  EXPECT_EQ(r.cycles, kWindowCycles);
}

TEST(CycleSyscalls, RealtimeCycleMakesNoSystemCall) {
  const Report r = run_child(runtime::Mode::kRealtime, false);
  EXPECT_EQ(r.trapped, 0U) << "first system call numbers: " << r.first_numbers[0] << " "
                           << r.first_numbers[1] << " " << r.first_numbers[2];
}

TEST(CycleSyscalls, APlantedCallIsSeen) {
  const Report r = run_child(runtime::Mode::kLockstep, true);
  EXPECT_EQ(r.trapped, 1U);
  EXPECT_EQ(r.first_numbers[0], __NR_getppid);
}
#endif

}  // namespace

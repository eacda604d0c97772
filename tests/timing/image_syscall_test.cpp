// Every firmware image's steady-state cycle makes no system call: the same seccomp window as
// syscall_test.cpp (there: one law in the executive), here around the whole image as its
// hal::app_main builds it (parameter table with its defaults, model, reference, the selected
// law, the image's own bus taps and record columns) for every law of every image, against the
// runtime tests' scripted drives (in-process bus, virtual clock). The window is counted in
// record rows (one per executive cycle): after kWindowStart rows (boot and enable are over by
// then: the scripted drives enable within a few cycles) the child installs the filter, and after
// kWindowCycles more rows it reports the trapped calls and leaves. The sensor nodes (force
// sensor, F/T) are not on the scripted bus: the images then run with their stale-sensor path,
// which the hil system tests do not reach; the decode path of those frames is plain codec code.
// The scripted drives take one Command frame each: the LWR4+ image runs with
// runtime.packed_commands=0 here (its default packs the seven into one CAN FD frame).
// One test executable per image (each image library defines app_main): MC_IMAGE selects it
// (0 arm2, 1 arm2-impedance, 2 hexapod, 3 lwr). x86-64 Linux only.
#include <gtest/gtest.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "../runtime/runtime_test_support.hpp"
#include "hal_linux/params.hpp"
#include "seccomp_window.hpp"

#if MC_IMAGE == 0
#include "arm2_firmware.hpp"
#define MC_IMAGE_SUITE Arm2
#elif MC_IMAGE == 1
#include "arm2_impedance_firmware.hpp"
#define MC_IMAGE_SUITE Arm2Impedance
#elif MC_IMAGE == 2
#include "hexapod_firmware.hpp"
#define MC_IMAGE_SUITE Hexapod
#else
#include "lwr_firmware.hpp"
#include "trajectory/phri_tasks.hpp"
#define MC_IMAGE_SUITE Lwr
#endif

namespace {

#if defined(__x86_64__)

using seccomp_window::child_exit;
using seccomp_window::install_filter;

constexpr std::uint64_t kWindowStart = 200;
// 10,000 cycles; 1,000 in the sanitizer tree (a Debug build under AddressSanitizer takes some
// 2 ms per hexapod cycle and 7 ms per LWR4+ cycle on the project's 2-core machine).
#if defined(__SANITIZE_ADDRESS__)
constexpr std::uint64_t kWindowCycles = 1'000;
#else
constexpr std::uint64_t kWindowCycles = 10'000;
#endif

struct Report {
  std::uint64_t trapped = 0;
  std::int32_t first_numbers[8] = {};
  std::uint64_t rows = 0;
  double phase_first = -1.0;  ///< record column "phase" in the window's first and last rows
  double phase_last = -1.0;   ///< (1: RUN)
};

/// Record sink that keeps nothing and opens and closes the window by the executive's row count.
class WindowRecord final : public hal::RecordSink {
 public:
  WindowRecord(int fd, bool planted_call) : fd_(fd), planted_(planted_call) {}
  int begin_table(const char* name, std::span<const char* const>) override {
    const int id = next_table_++;
    if (std::strcmp(name, "cycles") == 0) cycles_table_ = id;
    return id;
  }
  /// Counts the executive's per-cycle table only (an image may write more tables per cycle).
  void row(int table, std::span<const double> v) override {
    if (table != cycles_table_) return;
    ++rows_;
    const double phase = v.size() > 2 ? v[2] : -1.0;
    if (rows_ == kWindowStart) {
      phase_first_ = phase;
      if (!install_filter(fd_)) child_exit(2);
    }
    if (planted_ && rows_ == kWindowStart + kWindowCycles / 2) (void)::getppid();
    if (rows_ == kWindowStart + kWindowCycles) {
      Report r;
      const seccomp_window::Trapped t = seccomp_window::trapped();
      r.trapped = t.count;
      std::memcpy(r.first_numbers, t.first_numbers, sizeof(t.first_numbers));
      r.rows = kWindowCycles;
      r.phase_first = phase_first_;
      r.phase_last = phase;
      if (::write(fd_, &r, sizeof(r)) != static_cast<ssize_t>(sizeof(r))) child_exit(3);
      child_exit(0);
    }
  }
  void flush() override {}
  [[nodiscard]] std::uint64_t rows() const { return rows_; }

 private:
  int fd_;
  bool planted_;
  std::uint64_t rows_ = 0;
  double phase_first_ = -1.0;
  int next_table_ = 0;
  int cycles_table_ = -1;
};

/// One image configuration: which image, its drives, period and start pose, and the --set values.
struct ImageCase {
  const char* name;
  int image;  // 0 arm2, 1 arm2-impedance, 2 hexapod, 3 lwr
  std::size_t axes;
  std::int64_t period_ns;
  std::vector<double> q_start;
  std::vector<std::string> sets;
};

std::ostream& operator<<(std::ostream& os, const ImageCase& c) { return os << c.name; }

#if MC_IMAGE == 0
namespace image = arm2;
using Image = arm2::Arm2Image;
constexpr std::size_t kFlightValues = arm2::kFlightRecorderCycles * arm2::kMaxRecordColumns;
#elif MC_IMAGE == 1
namespace image = arm2_impedance;
using Image = arm2_impedance::Arm2ImpedanceImage;
constexpr std::size_t kFlightValues =
    arm2_impedance::kFlightRecorderCycles * arm2_impedance::kRecordColumns;
#elif MC_IMAGE == 2
namespace image = hexapod_app;
using Image = hexapod_app::HexapodImage;
constexpr std::size_t kFlightValues =
    hexapod_app::kFlightRecorderCycles * hexapod_app::kRecordColumns;
#else
namespace image = lwr;
using Image = lwr::LwrImage;
constexpr std::size_t kFlightValues = lwr::kFlightRecorderCycles * lwr::kRecordColumns;
#endif

/// Runs the image in a forked child; the child's report (trapped = UINT64_MAX on failure).
Report run_child(const ImageCase& c, bool planted_call) {
  int fds[2];
  Report r;
  r.trapped = ~std::uint64_t{0};
  if (::pipe(fds) != 0) return r;
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(fds[0]);
    auto h = std::make_unique<rt_test::Harness>(c.axes, rt_test::PlantMode::kLockstep, c.period_ns);
    for (std::size_t i = 0; i < c.q_start.size(); ++i) h->plant.q_start[i] = c.q_start[i];
    h->plant.heartbeat_period_cycles = 100;
    WindowRecord rec(fds[1], planted_call);
    h->platform.record = &rec;
    std::vector<std::string> sets = c.sets;
    sets.push_back("runtime.run_cycles=" + std::to_string(kWindowStart + kWindowCycles + 100));
    hal_linux::ParamValues values;
    std::string err;
    if (!hal_linux::apply_param_overrides(image::param_specs(), sets, &values, &err)) {
      child_exit(5);
    }
    h->platform.param_specs = image::param_specs();
    h->platform.param_values = values.values;
    std::vector<double> flight(kFlightValues);
    auto img = std::make_unique<Image>(h->platform, flight);
    (void)img->run();
    if (rec.rows() < kWindowStart) {  // no filter yet: say why the image ended
      for (const std::string& l : h->log.lines) std::fprintf(stderr, "  log: %s\n", l.c_str());
    }
    child_exit(4);  // the image ended before the window was complete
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
  ADD_FAILURE() << c.name << ": child read " << n << " bytes, exit status "
                << (WIFEXITED(status) ? WEXITSTATUS(status) : -1)
                << " (2 no filter, 4 ended early, "
                << "5 bad parameters)";
  return r;
}

#if MC_IMAGE == 3
std::vector<double> lwr_cutting_q0() {
  std::vector<double> q;
  for (double d : trajectory::phri::kCuttingQ0Deg) q.push_back(d * M_PI / 180.0);
  return q;
}

#endif

std::vector<ImageCase> all_cases() {
  const std::vector<double> hanging = {-M_PI / 2.0, 0.0};
  const std::vector<double> hex_home(6, 0.4986);
  std::vector<ImageCase> v;
  v.push_back({"arm2_pd_gravity", 0, 2, 1'000'000, hanging, {"controller.law=0"}});
  v.push_back(
      {"arm2_contour_index", 0, 2, 1'000'000, hanging, {"controller.law=1", "task.kind=1"}});
  v.push_back(
      {"arm2_computed_torque", 0, 2, 1'000'000, hanging, {"controller.law=2", "task.kind=2"}});
  v.push_back({"arm2_tn_normal", 0, 2, 1'000'000, hanging, {"controller.law=3", "task.kind=1"}});
  for (int law = 0; law < 3; ++law) {
    v.push_back({law == 0 ? "impedance_es" : (law == 1 ? "impedance_fixed" : "torque_impedance"),
                 1,
                 2,
                 1'000'000,
                 hanging,
                 {"controller.law=" + std::to_string(law)}});
  }
  const char* hex_names[] = {"hexapod_cf_ff", "hexapod_p_ff", "hexapod_p_sm", "hexapod_p_sm_prime"};
  for (int law = 0; law < 4; ++law) {
    v.push_back(
        {hex_names[law], 2, 6, 500'000, hex_home, {"controller.law=" + std::to_string(law)}});
  }
#if MC_IMAGE == 3
  const char* lwr_names[] = {"lwr_gac", "lwr_dc", "lwr_gc"};
  for (int law = 0; law < 3; ++law) {
    v.push_back({lwr_names[law],
                 3,
                 7,
                 1'000'000,
                 lwr_cutting_q0(),
                 {"controller.law=" + std::to_string(law), "runtime.packed_commands=0"}});
  }
#endif
  return v;
}

/// The cases of this executable's image.
std::vector<ImageCase> cases() {
  std::vector<ImageCase> v;
  for (const ImageCase& c : all_cases()) {
    if (c.image == MC_IMAGE) v.push_back(c);
  }
  return v;
}

class ImageCycleSyscalls : public ::testing::TestWithParam<ImageCase> {};

TEST_P(ImageCycleSyscalls, SteadyStateCycleMakesNoSystemCall) {
  const Report r = run_child(GetParam(), false);
  EXPECT_EQ(r.trapped, 0U) << "first system call numbers: " << r.first_numbers[0] << " "
                           << r.first_numbers[1] << " " << r.first_numbers[2];
  EXPECT_EQ(r.rows, kWindowCycles);
  // the whole window is in RUN (Phase::kRun = 1): the law ran in every cycle of it
  EXPECT_EQ(r.phase_first, 1.0);
  EXPECT_EQ(r.phase_last, 1.0);
}

INSTANTIATE_TEST_SUITE_P(MC_IMAGE_SUITE, ImageCycleSyscalls, ::testing::ValuesIn(cases()),
                         [](const ::testing::TestParamInfo<ImageCase>& i) {
                           return std::string(i.param.name);
                         });

#if MC_IMAGE == 0
TEST(ImageCycleSyscalls, APlantedCallIsSeenInsideAnImage) {
  const Report r = run_child(cases().front(), true);
  EXPECT_EQ(r.trapped, 1U);
  EXPECT_EQ(r.first_numbers[0], __NR_getppid);
}
#endif

#endif

}  // namespace

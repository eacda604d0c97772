// The hexapod-plant process driven by a small scripted controller in the test (fork/exec, user-
// space bus, the protocol codecs by hand), then its ground-truth CSV and stats JSON are read.
// The helpers follow tests/plant_process/test_arm2_plant.cpp (six nodes, FD feedback).
//
// Covered: boot-up of six nodes, NMT, CiA 402 enable; lockstep rows = cycles; the platform held
// at home by the hand-computed static forces (and falling without them, ending with the stroke
// fault); CST latching and the force limit in the ground truth; Hall-sensor quantisation and
// noise of the fed-back lengths, the velocity field as their difference quotient; the same seed
// gives the same ground truth; bad parameters and unreachable initial poses refused.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <numbers>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "hal_linux/bus_factory.hpp"
#include "hal_linux/posix_clock.hpp"
#include "hal_linux/sim_can_bus.hpp"
#include "protocol/canopen.hpp"
#include "protocol/cia402.hpp"
#include "protocol/codec.hpp"

namespace {

namespace co = protocol::canopen;
using protocol::FrameKind;

constexpr double kPi = std::numbers::pi;
constexpr double kT = 0.0005;  // default period

std::string read_file(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// A temporary directory, removed with its files.
class TempDir {
 public:
  TempDir() {
    char tmpl[] = "/tmp/hexapod-plant-test-XXXXXX";
    const char* d = ::mkdtemp(tmpl);
    path_ = d != nullptr ? d : "/tmp";
  }
  ~TempDir() {
    if (std::getenv("HEXAPOD_TEST_KEEP") != nullptr) return;
    for (const auto& f : files_) ::unlink(f.c_str());
    if (std::getenv("HEXAPOD_TEST_KEEP") != nullptr) return;
    ::rmdir(path_.c_str());
  }
  std::string file(const std::string& name) {
    files_.push_back(path_ + "/" + name);
    return files_.back();
  }

 private:
  std::string path_;
  std::vector<std::string> files_;
};

/// The plant as a child process; stdout and stderr go to files.
class PlantProcess {
 public:
  ~PlantProcess() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      int st = 0;
      ::waitpid(pid_, &st, 0);
    }
  }

  void start(const std::vector<std::string>& args, const std::string& out_path,
             const std::string& err_path) {
    std::vector<std::string> all{HEXAPOD_PLANT_BIN};
    all.insert(all.end(), args.begin(), args.end());
    pid_ = ::fork();
    ASSERT_GE(pid_, 0);
    if (pid_ == 0) {
      const int out = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int err = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (out < 0 || err < 0) ::_exit(126);
      ::dup2(out, 1);
      ::dup2(err, 2);
      std::vector<char*> argv;
      for (auto& s : all) argv.push_back(s.data());
      argv.push_back(nullptr);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
  }

  /// Exit status, or -1 when it did not exit within timeout_s (then it is killed), -2 when it
  /// died of a signal.
  int wait(double timeout_s = 30.0) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    for (;;) {
      int st = 0;
      const pid_t r = ::waitpid(pid_, &st, WNOHANG);
      if (r == pid_) {
        pid_ = -1;
        return WIFEXITED(st) ? WEXITSTATUS(st) : -2;
      }
      if (std::chrono::steady_clock::now() > end) {
        ::kill(pid_, SIGKILL);
        ::waitpid(pid_, &st, 0);
        pid_ = -1;
        return -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  }

  void signal(int sig) const { ::kill(pid_, sig); }

 private:
  pid_t pid_ = -1;
};

/// Runs the plant binary to completion without a bus partner (option checks).
int run_plant(const std::vector<std::string>& args, std::string* out, std::string* err) {
  TempDir dir;
  const std::string o = dir.file("out.txt");
  const std::string e = dir.file("err.txt");
  int rc = -3;
  {
    PlantProcess p;
    p.start(args, o, e);
    rc = p.wait(20.0);
  }
  if (out != nullptr) *out = read_file(o);
  if (err != nullptr) *err = read_file(e);
  return rc;
}

/// What the controller saw in one cycle.
struct Cycle {
  std::uint64_t index = 0;        ///< SYNCs seen before this one
  std::int64_t sync_time_ns = 0;  ///< SYNC time stamp (bus clock)
  bool fb_valid[6] = {false, false, false, false, false, false};
  protocol::DriveFeedback fb[6]{};
  protocol::DriveFeedback2 fb2[6]{};
  protocol::DriveFeedbackFd fbfd[6]{};
  std::vector<co::Emcy> emcy[6];  ///< EMCYs received before this SYNC (since the previous one)
};

/// The scripted controller: the firmware end of the protocol, by hand.
class Controller {
 public:
  explicit Controller(const std::string& uri, bool fd_feedback = true) : fd_(fd_feedback) {
    std::string err;
    ok_ = hal_linux::open_bus(uri, &sel_, &err);
    EXPECT_TRUE(ok_) << err;
    for (std::uint8_t n = 1; n <= 6; ++n) {
      cmd_[n - 1] = protocol::make_protector(FrameKind::kCommand, n);
      fbc_[n - 1] = protocol::make_checker(FrameKind::kFeedback, n);
      fb2c_[n - 1] = protocol::make_checker(FrameKind::kFeedback2, n);
      fbfdc_[n - 1] = protocol::make_checker(FrameKind::kFeedbackFd, n);
    }
  }

  bool ok() const { return ok_; }
  hal::CanBus& bus() { return *sel_.bus; }

  /// Boot-up heartbeats (state 0) from nodes 1..6 within timeout_s.
  bool wait_bootups(double timeout_s) {
    bool seen[6] = {false, false, false, false, false, false};
    auto all = [&] {
      for (const bool s : seen) {
        if (!s) return false;
      }
      return true;
    };
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (!all() && std::chrono::steady_clock::now() < end) {
      hal::CanFrame f;
      if (sel_.bus->receive(f, 10'000'000) != hal::CanStatus::kOk) continue;
      const auto c = protocol::classify(f);
      co::Heartbeat hb;
      if (c.kind == FrameKind::kHeartbeat && c.node >= 1 && c.node <= 6 &&
          protocol::accepted(co::decode_heartbeat(f, c.node, hb, rejects_)) &&
          hb.state == co::NmtState::kBootUp) {
        seen[c.node - 1] = true;
      }
      if (c.kind == FrameKind::kSync) ++early_syncs_;
    }
    return all();
  }

  void nmt(co::NmtCommand cmd) {
    hal::CanFrame f;
    ASSERT_TRUE(co::encode_nmt(co::Nmt{cmd, 0}, f).ok());
    ASSERT_EQ(sel_.bus->send(f), hal::CanStatus::kOk);
  }

  void command(std::uint8_t node, std::uint16_t cw, double effort) {
    hal::CanFrame f;
    ASSERT_TRUE(protocol::encode_command({cw, effort}, node, cmd_[node - 1], f).ok());
    ASSERT_EQ(sel_.bus->send(f), hal::CanStatus::kOk);
  }

  /// One packed CAN FD command frame (0x120) for nodes 1..6.
  void packed(std::uint16_t cw, const double (&effort)[6]) {
    protocol::PackedCommand pc;
    pc.count = 6;
    for (std::size_t i = 0; i < 6; ++i) pc.axes[i] = {cw, effort[i]};
    hal::CanFrame f;
    ASSERT_TRUE(protocol::encode_packed_command(pc, packed_, f).ok());
    ASSERT_EQ(sel_.bus->send(f), hal::CanStatus::kOk);
  }

  /// Time stamps of the frames of the last next_cycle() call, by kind (bus clock).
  std::int64_t last_feedback_ns() const { return last_feedback_ns_; }

  /// The next SYNC and, when `feedback`, the feedback of both drives after it. `own_sync`: the
  /// controller sent the SYNC itself (real time), so it only waits for the feedback.
  bool next_cycle(Cycle& c, bool feedback, double timeout_s = 10.0, bool own_sync = false) {
    c = Cycle{};
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    bool sync = own_sync;
    if (own_sync) c.index = syncs_++;
    int want = feedback ? (fd_ ? 6 : 12) : 0;
    while ((!sync || want > 0) && std::chrono::steady_clock::now() < end) {
      hal::CanFrame f;
      if (sel_.bus->receive(f, 10'000'000) != hal::CanStatus::kOk) continue;
      const auto k = protocol::classify(f);
      if (k.kind == FrameKind::kSync) {
        EXPECT_FALSE(sync) << "a second SYNC before the feedback was complete";
        sync = true;
        c.index = syncs_++;
        c.sync_time_ns = f.timestamp_ns;
        continue;
      }
      if (k.node < 1 || k.node > 6) continue;
      const std::size_t i = k.node - 1U;
      switch (k.kind) {
        case FrameKind::kEmcy: {
          co::Emcy e;
          if (protocol::accepted(co::decode_emcy(f, k.node, e, rejects_))) c.emcy[i].push_back(e);
          break;
        }
        case FrameKind::kFeedback:
          EXPECT_TRUE(sync) << "feedback before SYNC";
          EXPECT_TRUE(
              protocol::accepted(protocol::decode_feedback(f, k.node, fbc_[i], c.fb[i], rejects_)));
          c.fb_valid[i] = true;
          --want;
          break;
        case FrameKind::kFeedback2:
          EXPECT_TRUE(protocol::accepted(
              protocol::decode_feedback2(f, k.node, fb2c_[i], c.fb2[i], rejects_)));
          --want;
          break;
        case FrameKind::kFeedbackFd:
          last_feedback_ns_ = std::max(last_feedback_ns_, f.timestamp_ns);
          EXPECT_TRUE(protocol::accepted(
              protocol::decode_feedback_fd(f, k.node, fbfdc_[i], c.fbfd[i], rejects_)));
          c.fb_valid[i] = true;
          c.fb[i].statusword = c.fbfd[i].statusword;
          c.fb[i].position = c.fbfd[i].position;
          c.fb[i].flags = c.fbfd[i].flags;
          c.fb2[i].velocity = c.fbfd[i].velocity;
          c.fb2[i].effort = c.fbfd[i].effort;
          c.fb2[i].flags = c.fbfd[i].flags;
          --want;
          break;
        default: break;
      }
    }
    return sync && want <= 0;
  }

  /// Frames that arrive within timeout_s (for "nothing on the bus" checks).
  int count_frames(double timeout_s) {
    int n = 0;
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (std::chrono::steady_clock::now() < end) {
      hal::CanFrame f;
      if (sel_.bus->receive(f, 5'000'000) == hal::CanStatus::kOk) ++n;
    }
    return n;
  }

  int early_syncs() const { return early_syncs_; }

 private:
  hal_linux::BusSelection sel_;
  bool ok_ = false;
  bool fd_ = false;
  protocol::E2eProtector cmd_[6];
  protocol::E2eChecker fbc_[6];
  protocol::E2eChecker fb2c_[6];
  protocol::E2eChecker fbfdc_[6];
  protocol::E2eProtector packed_ = protocol::make_protector(FrameKind::kPackedCommand, 0);
  std::int64_t last_feedback_ns_ = 0;
  protocol::RejectCounters rejects_{};
  std::uint64_t syncs_ = 0;
  int early_syncs_ = 0;
};

/// The ground-truth CSV.
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;

  [[nodiscard]] std::size_t col(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i) {
      if (header[i] == name) return i;
    }
    ADD_FAILURE() << "no column " << name;
    return 0;
  }
  [[nodiscard]] double at(std::size_t row, const std::string& name) const {
    return rows.at(row).at(col(name));
  }
};

Csv read_csv(const std::string& path) {
  Csv c;
  std::ifstream f(path);
  std::string line;
  if (!std::getline(f, line)) return c;
  std::stringstream hs(line);
  std::string cell;
  while (std::getline(hs, cell, ',')) c.header.push_back(cell);
  while (std::getline(f, line)) {
    std::stringstream ls(line);
    std::vector<double> r;
    while (std::getline(ls, cell, ',')) r.push_back(std::strtod(cell.c_str(), nullptr));
    c.rows.push_back(r);
  }
  return c;
}

/// A number from the flat stats JSON (key must be present).
double json_number(const std::string& json, const std::string& key) {
  const auto p = json.find("\"" + key + "\":");
  if (p == std::string::npos) {
    ADD_FAILURE() << "no key " << key << " in " << json;
    return -1;
  }
  return std::stod(json.substr(p + key.size() + 3));
}

std::string json_status(const std::string& json) {
  const auto p = json.find("\"status\": \"");
  if (p == std::string::npos) return "?";
  const auto q = json.find('"', p + 11);
  return json.substr(p + 11, q - p - 11);
}

/// One plant run against the scripted controller.
class PlantRun {
 public:
  explicit PlantRun(const std::string& bus_options = "fd=1,clock=virtual",
                    bool fd_feedback = true) {
    static int n = 0;
    uri_ = "sim:hx" + std::to_string(::getpid()) + "x" + std::to_string(n++) +
           (bus_options.empty() ? "" : "," + bus_options);
    log_ = dir_.file("plant.csv");
    stats_ = dir_.file("stats.json");
    out_ = dir_.file("stdout.txt");
    err_ = dir_.file("stderr.txt");
    ctrl_ = std::make_unique<Controller>(uri_, fd_feedback);
  }

  /// Start the plant (after the controller joined the bus) and wait for its boot-up messages.
  void start(const std::vector<std::string>& sets, std::uint64_t seed = 1,
             const std::string& mode = "lockstep") {
    ASSERT_TRUE(ctrl_->ok());
    std::vector<std::string> args{
        "--bus", uri_, "--mode",  mode,   "--duration", "10", "--seed", std::to_string(seed),
        "--log", log_, "--stats", stats_, "--progress"};
    for (const auto& s : sets) {
      args.push_back("--set");
      args.push_back(s);
    }
    proc_.start(args, out_, err_);
    ASSERT_TRUE(ctrl_->wait_bootups(10.0)) << "no boot-up from the plant: " << stderr_text();
  }

  /// NMT start, then the CiA 402 enable sequence (3 cycles); returns the SYNCs consumed.
  void enable(std::vector<Cycle>& seen) {
    ctrl_->nmt(co::NmtCommand::kStart);
    const std::uint16_t seq[] = {protocol::kCwCmdShutdown, protocol::kCwCmdSwitchOn,
                                 protocol::kCwCmdEnableOperation};
    for (const std::uint16_t cw : seq) {
      Cycle c;
      ASSERT_TRUE(ctrl_->next_cycle(c, true)) << stderr_text();
      seen.push_back(c);
      for (std::uint8_t n = 1; n <= 6; ++n) ctrl_->command(n, cw, 0.0);
    }
  }

  /// Ends the run: NMT stop in place of the commands of the current cycle; returns the plant's
  /// exit status.
  int stop() {
    ctrl_->nmt(co::NmtCommand::kStop);
    return proc_.wait(30.0);
  }

  Controller& ctrl() { return *ctrl_; }
  PlantProcess& proc() { return proc_; }
  Csv csv() const { return read_csv(log_); }
  std::string log_text() const { return read_file(log_); }
  std::string stats() const { return read_file(stats_); }
  std::string stderr_text() const { return read_file(err_); }
  std::string stdout_text() const { return read_file(out_); }
  const std::string& uri() const { return uri_; }

 private:
  TempDir dir_;
  std::string uri_, log_, stats_, out_, err_;
  std::unique_ptr<Controller> ctrl_;
  PlantProcess proc_;
};

std::uint8_t state_of(const Cycle& c, int axis) {
  const auto s = protocol::cia402_decode_state(c.fb[axis].statusword);
  return s ? static_cast<std::uint8_t>(*s) : 0xFF;
}

// Static force of every strut at home, by virtual work (see the mechanics test for the
// derivation): F = g [m_p + 6 (m_st 0.10 rho^2 / L^3 + m_sl (1 - 0.12 rho^2 / L^3))] / (6 z / L).
double home_force() {
  constexpr double kDeg = kPi / 180.0;
  const double dx = 0.12 * std::cos(-48 * kDeg) - 0.30 * std::cos(-12 * kDeg);
  const double dy = 0.12 * std::sin(-48 * kDeg) - 0.30 * std::sin(-12 * kDeg);
  const double rho2 = dx * dx + dy * dy, z = 0.45, L = std::sqrt(rho2 + z * z);
  const double L3 = L * L * L;
  return 9.81 * (4.0 + 6.0 * (1.5 * 0.10 * rho2 / L3 + 0.8 * (1.0 - 0.12 * rho2 / L3))) /
         (6.0 * z / L);
}

/// Runs `cycles` enabled cycles with force `f(k, axis)`; returns the cycles seen.
template <class F>
std::vector<Cycle> drive(PlantRun& run, int cycles, F f) {
  std::vector<Cycle> seen;
  for (int k = 0; k < cycles; ++k) {
    Cycle c;
    if (!run.ctrl().next_cycle(c, true)) {
      ADD_FAILURE() << "cycle " << k << ": " << run.stderr_text();
      break;
    }
    seen.push_back(c);
    for (std::uint8_t n = 1; n <= 6; ++n) {
      run.ctrl().command(n, protocol::kCwCmdEnableOperation, f(k, n - 1));
    }
  }
  return seen;
}

}  // namespace

TEST(HexapodPlantProcess, HeldAtHomeByTheStaticForces) {
  PlantRun run;
  run.start({});
  std::vector<Cycle> seen;
  run.enable(seen);
  const double F = home_force();  // 16.162 N
  // Commands are Q12.20 on the bus: F rounded to 2^-20 N.
  const double Fq = std::round(F * 1048576.0) / 1048576.0;
  const int kCycles = 400;  // 0.2 s
  const std::vector<Cycle> fbs = drive(run, kCycles, [&](int, int) { return F; });
  Cycle last;
  ASSERT_TRUE(run.ctrl().next_cycle(last, true));
  ASSERT_EQ(run.stop(), 0) << run.stderr_text();
  const Csv csv = run.csv();
  ASSERT_EQ(csv.rows.size(), 3U + kCycles + 1U);
  EXPECT_EQ(json_status(run.stats()), "ok");
  EXPECT_EQ(json_number(run.stats(), "cycles"), 3.0 + kCycles + 1.0);
  for (std::size_t k = 0; k < csv.rows.size(); ++k) {
    EXPECT_NEAR(csv.at(k, "t_s"), static_cast<double>(k) * kT, 1e-15);
    EXPECT_NEAR(csv.at(k, "x"), 0.0, 5e-6) << k;
    EXPECT_NEAR(csv.at(k, "y"), 0.0, 5e-6) << k;
    // Until the drives are enabled (rows 0..3, 2 ms) the platform sinks a little: the
    // smoothed dry friction does not hold it; then the static forces stop it.
    EXPECT_NEAR(csv.at(k, "z"), 0.45, 3e-5) << k;
  }
  const std::size_t end = csv.rows.size() - 1;
  EXPECT_LT(std::abs(csv.at(end, "vz")), 1e-6);
  EXPECT_LT(std::abs(csv.at(end, "z") - csv.at(end - 100, "z")), 1e-6);
  for (int j = 0; j < 6; ++j) {
    EXPECT_EQ(state_of(fbs.at(0), j),
              static_cast<std::uint8_t>(protocol::Cia402State::kOperationEnabled));
  }
  // Enabled at the latch of SYNC 3 with the enable command's 0 N, then F from row 4 on.
  EXPECT_EQ(csv.at(3, "F1_applied"), 0.0);
  EXPECT_EQ(csv.at(3, "state1"), 4.0);  // operation enabled
  double noise2 = 0.0;
  int n = 0;
  for (std::size_t k = 4; k < csv.rows.size(); ++k) {
    for (int j = 1; j <= 6; ++j) {
      const std::string s = std::to_string(j);
      EXPECT_NEAR(csv.at(k, "F" + s + "_applied"), Fq, 1e-9);  // printed with %.12g
      const double meas = csv.at(k, "q" + s + "_meas");
      // quantised to 1 um
      EXPECT_NEAR(meas * 1e6, std::round(meas * 1e6), 1e-6) << k;
      const double e = meas - csv.at(k, "q" + s);
      noise2 += e * e;
      ++n;
      // velocity field = difference quotient of the readings
      EXPECT_NEAR(csv.at(k, "qd" + s + "_meas"), (meas - csv.at(k - 1, "q" + s + "_meas")) / kT,
                  1e-6);
    }
  }
  // Gaussian noise of 5 um std plus uniform quantisation of 1 um (std 0.29 um): 5.008 um.
  const double std_meas = std::sqrt(noise2 / n);
  EXPECT_GT(std_meas, 4.6e-6);
  EXPECT_LT(std_meas, 5.4e-6);
  // What the controller received is the ground truth's reading (Q8.24: 6e-8 m resolution).
  const Cycle& c = fbs.at(100);
  const std::size_t row = 3 + 100;  // 3 enable cycles, then cycle k of drive() is row 3 + k
  for (int j = 0; j < 6; ++j) {
    EXPECT_NEAR(c.fb[j].position, csv.at(row, "q" + std::to_string(j + 1) + "_meas"), 1e-7);
  }
}

TEST(HexapodPlantProcess, ForceLimitAndFallWithoutForceEndsInStrokeFault) {
  PlantRun run;
  run.start({"drive.effort_limit=230"});
  std::vector<Cycle> seen;
  run.enable(seen);
  // One cycle at 1000 N on strut 1 (limited to 230 N), then no force at all: the platform
  // falls until a strut leaves its stroke (0.35 m), a fault that ends the run.
  (void)drive(run, 2, [](int k, int j) { return k == 0 && j == 0 ? 1000.0 : 0.0; });
  for (int k = 0; k < 4000; ++k) {
    Cycle c;
    if (!run.ctrl().next_cycle(c, true, 0.5)) break;
    for (std::uint8_t n = 1; n <= 6; ++n) {
      run.ctrl().command(n, protocol::kCwCmdEnableOperation, 0.0);
    }
  }
  EXPECT_EQ(run.proc().wait(30.0), 1) << run.stderr_text();
  const std::string st = run.stats();
  EXPECT_NE(json_status(st).find("outside its stroke"), std::string::npos) << st;
  EXPECT_EQ(json_number(st, "peak_force_N"), 230.0);
  const Csv csv = run.csv();
  EXPECT_EQ(csv.at(4, "F1_applied"), 230.0);
  EXPECT_EQ(csv.at(4, "F2_applied"), 0.0);
  // It fell: the last row (the run ends with the fault) has the platform far below home, one
  // strut just below 0.35 m and every drive in fault (7).
  const std::size_t last = csv.rows.size() - 1;
  EXPECT_LT(csv.at(last, "z"), 0.40);
  EXPECT_GT(last, 100U);
  EXPECT_LT(last, 2000U);
  double shortest = 1.0;
  for (int j = 1; j <= 6; ++j) {
    shortest = std::min(shortest, csv.at(last, "q" + std::to_string(j)));
    EXPECT_EQ(csv.at(last, "state" + std::to_string(j)), 7.0);
  }
  EXPECT_LT(shortest, 0.35);
  EXPECT_GT(shortest, 0.34);
}

TEST(HexapodPlantProcess, ScheduleFitsTheCycleOnTheTimedBus) {
  // The seed 003 schedule (README): one CAN FD bus, 1 Mbit/s nominal, 16 Mbit/s data, SYNC +
  // six FeedbackFd + one PackedCommand per 0.5 ms, with the user-space bus's timing model on a
  // virtual clock. Worst-case frame times of tools/bus-schedule at these rates: SYNC 65 us,
  // FeedbackFd 47.938 us, PackedCommand 75.438 us: the command is on the bus by
  // 65 + 6 x 47.938 + 75.438 = 428.1 us after SYNC (plus at most one heartbeat's 65 us of
  // blocking), inside the 0.5 ms cycle: no command may be missed or late.
  PlantRun run("fd=1,timing=1,bitrate=1000000,dbitrate=16000000,clock=virtual");
  run.start({"plant.command_deadline_s=0.00048"});
  run.ctrl().nmt(co::NmtCommand::kStart);
  const std::uint16_t seq[] = {protocol::kCwCmdShutdown, protocol::kCwCmdSwitchOn,
                               protocol::kCwCmdEnableOperation};
  const double zero[6] = {0, 0, 0, 0, 0, 0};
  const double F = home_force();
  const double hold[6] = {F, F, F, F, F, F};
  std::vector<std::int64_t> syncs;
  std::int64_t worst_fb = 0;
  constexpr int kCycles = 600;  // 0.3 s, three heartbeat rounds
  for (int k = 0; k < kCycles; ++k) {
    Cycle c;
    ASSERT_TRUE(run.ctrl().next_cycle(c, true)) << k << run.stderr_text();
    syncs.push_back(c.sync_time_ns);
    worst_fb = std::max(worst_fb, run.ctrl().last_feedback_ns() - c.sync_time_ns);
    run.ctrl().packed(k < 3 ? seq[k] : protocol::kCwCmdEnableOperation, k < 3 ? zero : hold);
  }
  Cycle c;
  ASSERT_TRUE(run.ctrl().next_cycle(c, true));
  ASSERT_EQ(run.stop(), 0) << run.stderr_text();
  const std::string st = run.stats();
  EXPECT_EQ(json_status(st), "ok") << st;
  EXPECT_EQ(json_number(st, "missed_command_cycles"), 0.0);
  EXPECT_EQ(run.stderr_text().find("after the virtual deadline"), std::string::npos)
      << run.stderr_text();
  EXPECT_NE(run.stderr_text().find("0 with a missed command (0 late"), std::string::npos);
  // SYNC every 500 us of bus time, never blocked: the plant paces the drives' heartbeats to one
  // per cycle, sent after the command (428 + 65 = 493 us < 500 us).
  for (std::size_t k = 1; k < syncs.size(); ++k) {
    EXPECT_EQ(syncs[k], syncs[0] + static_cast<std::int64_t>(k) * 500'000) << k;
  }
  // The last feedback frame ends 65 + 6 x 47.938 = 352.6 us after the start of SYNC; time stamps
  // are the ends of the frames, so 6 x 47.938 = 287.6 us after the SYNC's, in every cycle.
  EXPECT_GE(worst_fb, 287'000);
  EXPECT_LE(worst_fb, 287'700);
  // The platform was held (the commands arrived every cycle).
  const Csv csv = run.csv();
  EXPECT_NEAR(csv.at(csv.rows.size() - 1, "z"), 0.45, 3e-5);
}

TEST(HexapodPlantProcess, SameSeedSameGroundTruth) {
  std::string logs[2];
  for (int i = 0; i < 2; ++i) {
    PlantRun run;
    run.start({}, 7);
    std::vector<Cycle> seen;
    run.enable(seen);
    (void)drive(run, 50, [](int k, int j) { return 16.0 + 0.1 * j + 0.01 * k; });
    Cycle c;
    ASSERT_TRUE(run.ctrl().next_cycle(c, true));
    ASSERT_EQ(run.stop(), 0) << run.stderr_text();
    logs[i] = run.log_text();
  }
  EXPECT_GT(logs[0].size(), 1000U);
  EXPECT_EQ(logs[0], logs[1]);
}

TEST(HexapodPlantProcess, BadParametersRefused) {
  std::string out, err;
  EXPECT_EQ(run_plant({"--check-params", "--set", "no.such.key=1"}, &out, &err), 2);
  EXPECT_NE(err.find("no.such.key"), std::string::npos) << err;
  EXPECT_EQ(run_plant({"--check-params", "--set", "plant.dt=0.001"}, &out, &err), 2);
  // A pose the struts cannot reach (all of them shorter than 0.35 m), refused before the bus.
  EXPECT_EQ(run_plant({"--check-params", "--set", "plant.z_home=0.3", "--set", "plant.r_p=0.28"},
                      &out, &err),
            2);
  EXPECT_NE(err.find("outside the stroke"), std::string::npos) << err;
  EXPECT_EQ(run_plant({"--check-params"}, &out, &err), 0) << err;
  EXPECT_EQ(run_plant({"--list-params"}, &out, &err), 0);
  EXPECT_NE(out.find("plant.f2_6"), std::string::npos);
}

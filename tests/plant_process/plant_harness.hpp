// Test harness of the plant processes (arm2-plant, lwr-plant, hexapod-plant): the plant binary
// is started with fork/exec, the test talks to it over a user-space bus with the protocol codecs
// (boot-up and NMT, CiA 402 enable, commands: a scripted controller, the firmware end of the
// protocol by hand) and then reads the plant's ground-truth CSV and stats JSON. Used by
// test_plant_processes.cpp (what every plant does), test_arm2_plant.cpp and
// tests/hexapod_plant/plant_process_test.cpp (what one plant does).
#pragma once

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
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

namespace plant_test {

namespace co = protocol::canopen;
using protocol::FrameKind;

constexpr int kMaxAxes = 8;

inline std::string read_file(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// A temporary directory, removed with its files (kept when PLANT_TEST_KEEP is set).
class TempDir {
 public:
  TempDir() {
    char tmpl[] = "/tmp/plant-process-test-XXXXXX";
    const char* d = ::mkdtemp(tmpl);
    path_ = d != nullptr ? d : "/tmp";
  }
  ~TempDir() {
    if (std::getenv("PLANT_TEST_KEEP") != nullptr) return;
    for (const auto& f : files_) ::unlink(f.c_str());
    ::rmdir(path_.c_str());
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::string file(const std::string& name) {
    files_.push_back(path_ + "/" + name);
    return files_.back();
  }

 private:
  std::string path_;
  std::vector<std::string> files_;
};

/// A plant as a child process; stdout and stderr go to files.
class PlantProcess {
 public:
  PlantProcess() = default;
  PlantProcess(const PlantProcess&) = delete;
  PlantProcess& operator=(const PlantProcess&) = delete;
  ~PlantProcess() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      int st = 0;
      ::waitpid(pid_, &st, 0);
    }
  }

  void start(const std::string& binary, const std::vector<std::string>& args,
             const std::string& out_path, const std::string& err_path) {
    std::vector<std::string> all{binary};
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
inline int run_plant(const std::string& binary, const std::vector<std::string>& args,
                     std::string* out, std::string* err) {
  TempDir dir;
  const std::string o = dir.file("out.txt");
  const std::string e = dir.file("err.txt");
  int rc = -3;
  {
    PlantProcess p;
    p.start(binary, args, o, e);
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
  bool fb_valid[kMaxAxes] = {};
  protocol::DriveFeedback fb[kMaxAxes]{};
  protocol::DriveFeedback2 fb2[kMaxAxes]{};
  protocol::DriveFeedbackFd fbfd[kMaxAxes]{};
  std::vector<co::Emcy> emcy[kMaxAxes];  ///< EMCYs received before this SYNC (since the previous)
  int heartbeats = 0;                    ///< heartbeats (not boot-up) since the previous SYNC
};

/// The scripted controller: the firmware end of the protocol, by hand, for nodes 1..axes.
class Controller {
 public:
  Controller(const std::string& uri, int axes, bool fd_feedback) : axes_(axes), fd_(fd_feedback) {
    std::string err;
    ok_ = hal_linux::open_bus(uri, &sel_, &err);
    EXPECT_TRUE(ok_) << err;
    for (int i = 0; i < kMaxAxes; ++i) {
      const auto n = static_cast<std::uint8_t>(i + 1);
      cmd_[i] = protocol::make_protector(FrameKind::kCommand, n);
      fbc_[i] = protocol::make_checker(FrameKind::kFeedback, n);
      fb2c_[i] = protocol::make_checker(FrameKind::kFeedback2, n);
      fbfdc_[i] = protocol::make_checker(FrameKind::kFeedbackFd, n);
    }
  }

  bool ok() const { return ok_; }
  int axes() const { return axes_; }
  hal::CanBus& bus() { return *sel_.bus; }
  /// Leave the bus (as a firmware process that ends): frames not yet delivered are lost.
  void leave() { sel_.bus.reset(); }

  /// Boot-up heartbeats (state 0) from every node within timeout_s.
  bool wait_bootups(double timeout_s) {
    bool seen[kMaxAxes] = {};
    auto all = [&] {
      for (int i = 0; i < axes_; ++i) {
        if (!seen[i]) return false;
      }
      return true;
    };
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (!all() && std::chrono::steady_clock::now() < end) {
      hal::CanFrame f;
      if (sel_.bus->receive(f, 10'000'000) != hal::CanStatus::kOk) continue;
      const auto c = protocol::classify(f);
      co::Heartbeat hb;
      if (c.kind == FrameKind::kHeartbeat && c.node >= 1 && c.node <= axes_ &&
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

  /// The same command to every node.
  void command_all(std::uint16_t cw, double effort) {
    for (int n = 1; n <= axes_; ++n) command(static_cast<std::uint8_t>(n), cw, effort);
  }

  /// One packed CAN FD command frame (0x120) for nodes 1..axes.
  void packed(std::uint16_t cw, const double* effort) {
    protocol::PackedCommand pc;
    pc.count = static_cast<std::uint8_t>(axes_);
    for (int i = 0; i < axes_; ++i) pc.axes[static_cast<std::size_t>(i)] = {cw, effort[i]};
    hal::CanFrame f;
    ASSERT_TRUE(protocol::encode_packed_command(pc, packed_, f).ok());
    ASSERT_EQ(sel_.bus->send(f), hal::CanStatus::kOk);
  }

  /// Time stamp of the latest FD feedback frame seen (bus clock).
  std::int64_t last_feedback_ns() const { return last_feedback_ns_; }

  /// The next SYNC and, when `feedback`, the feedback of every drive after it. `own_sync`: the
  /// controller sent the SYNC itself (real time), so it only waits for the feedback.
  bool next_cycle(Cycle& c, bool feedback, double timeout_s = 10.0, bool own_sync = false) {
    c = Cycle{};
    c.heartbeats = pending_heartbeats_;
    pending_heartbeats_ = 0;
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    bool sync = own_sync;
    if (own_sync) c.index = syncs_++;
    int want = feedback ? (fd_ ? axes_ : 2 * axes_) : 0;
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
      if (k.node < 1 || k.node > axes_) continue;
      const std::size_t i = k.node - 1U;
      switch (k.kind) {
        case FrameKind::kEmcy: {
          co::Emcy e;
          if (protocol::accepted(co::decode_emcy(f, k.node, e, rejects_))) c.emcy[i].push_back(e);
          break;
        }
        case FrameKind::kHeartbeat: {
          co::Heartbeat hb;
          if (protocol::accepted(co::decode_heartbeat(f, k.node, hb, rejects_)) &&
              hb.state != co::NmtState::kBootUp) {
            ++(sync ? pending_heartbeats_ : c.heartbeats);
          }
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
  int axes_;
  bool fd_ = false;
  protocol::E2eProtector cmd_[kMaxAxes];
  protocol::E2eChecker fbc_[kMaxAxes];
  protocol::E2eChecker fb2c_[kMaxAxes];
  protocol::E2eChecker fbfdc_[kMaxAxes];
  protocol::E2eProtector packed_ = protocol::make_protector(FrameKind::kPackedCommand, 0);
  std::int64_t last_feedback_ns_ = 0;
  protocol::RejectCounters rejects_{};
  std::uint64_t syncs_ = 0;
  int early_syncs_ = 0;
  int pending_heartbeats_ = 0;  ///< seen after the SYNC: counted for the next cycle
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

inline Csv read_csv(const std::string& path) {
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
inline double json_number(const std::string& json, const std::string& key) {
  const auto p = json.find("\"" + key + "\":");
  if (p == std::string::npos) {
    ADD_FAILURE() << "no key " << key << " in " << json;
    return -1;
  }
  return std::stod(json.substr(p + key.size() + 3));
}

inline std::string json_status(const std::string& json) {
  const auto p = json.find("\"status\": \"");
  if (p == std::string::npos) return "?";
  const auto q = json.find('"', p + 11);
  return json.substr(p + 11, q - p - 11);
}

/// One plant process as the tests see it.
struct PlantKind {
  const char* name;         ///< test name suffix
  const char* binary;       ///< path of the plant binary
  int axes;                 ///< drives, nodes 1..axes
  const char* bus_options;  ///< the default lockstep bus (sim:NAME,<options>)
  bool fd_feedback;         ///< FeedbackFd by default
  double period_s;          ///< default period
};

/// One plant run against the scripted controller.
class PlantRun {
 public:
  PlantRun(const PlantKind& kind, const std::string& bus_options, bool fd_feedback) : kind_(kind) {
    static int n = 0;
    uri_ = "sim:pp" + std::to_string(::getpid()) + "x" + std::to_string(n++) +
           (bus_options.empty() ? "" : "," + bus_options);
    log_ = dir_.file("plant.csv");
    stats_ = dir_.file("stats.json");
    out_ = dir_.file("stdout.txt");
    err_ = dir_.file("stderr.txt");
    ctrl_ = std::make_unique<Controller>(uri_, kind.axes, fd_feedback);
  }
  explicit PlantRun(const PlantKind& kind) : PlantRun(kind, kind.bus_options, kind.fd_feedback) {}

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
    proc_.start(kind_.binary, args, out_, err_);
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
      ctrl_->command_all(cw, 0.0);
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
  PlantKind kind_;
  TempDir dir_;
  std::string uri_, log_, stats_, out_, err_;
  std::unique_ptr<Controller> ctrl_;
  PlantProcess proc_;
};

inline std::uint8_t state_of(const Cycle& c, int axis) {
  const auto s = protocol::cia402_decode_state(c.fb[axis].statusword);
  return s ? static_cast<std::uint8_t>(*s) : 0xFF;
}

}  // namespace plant_test

// SocketCAN backend against a real kernel CAN stack (vcan). Interfaces, from the environment:
//   MC_VCAN_FD       (default vcan0): up, mtu 72 (CAN FD)
//   MC_VCAN_CLASSIC  (default vcan1): up, mtu 16 (classical CAN only)
//   MC_VCAN_DOWN     (default vcan2): exists, down
// Without CAN in the kernel or without these interfaces the tests skip with the reason; with
// MC_REQUIRE_VCAN=1 (set inside the test VM, tools/vcan-vm) a missing interface is a failure.
#include <linux/can.h>
#include <linux/can/error.h>
#include <net/if.h>
#include <signal.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "hal_linux/posix_clock.hpp"
#include "hal_linux/socketcan_bus.hpp"

namespace {

using hal::CanFrame;
using hal::CanStatus;
using hal_linux::SocketCanBus;
using hal_linux::SocketCanOptions;
using hal_linux::SocketCanProblem;

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kSec = 1'000'000'000;

std::string env_or(const char* name, const char* fallback) {
  const char* v = std::getenv(name);
  return (v != nullptr && *v != '\0') ? std::string(v) : std::string(fallback);
}
std::string fd_iface() { return env_or("MC_VCAN_FD", "vcan0"); }
std::string classic_iface() { return env_or("MC_VCAN_CLASSIC", "vcan1"); }
std::string down_iface() { return env_or("MC_VCAN_DOWN", "vcan2"); }
bool require_vcan() { return env_or("MC_REQUIRE_VCAN", "0") == "1"; }

// Skips (or fails under MC_REQUIRE_VCAN=1) unless `iface` probes as `want` with MTU `want_mtu`
// (0: any MTU).
#define MC_NEED_IFACE(iface, want, want_mtu)                                              \
  do {                                                                                    \
    const hal_linux::SocketCanProbe probe_ = hal_linux::probe_socketcan((iface).c_str()); \
    std::string why_;                                                                     \
    if (probe_.problem != (want)) {                                                       \
      why_ = probe_.problem == SocketCanProblem::kNone                                    \
                 ? "interface " + (iface) + " is up, this test needs it down"             \
                 : probe_.message;                                                        \
    } else if ((want_mtu) != 0 && probe_.mtu != (want_mtu)) {                             \
      why_ = "interface " + (iface) + " has mtu " + std::to_string(probe_.mtu) +          \
             ", this test needs mtu " + std::to_string(want_mtu);                         \
    }                                                                                     \
    if (!why_.empty()) {                                                                  \
      if (require_vcan()) FAIL() << "MC_REQUIRE_VCAN=1 but: " << why_;                    \
      GTEST_SKIP() << why_;                                                               \
    }                                                                                     \
  } while (0)

#define MC_NEED_FD_IFACE() MC_NEED_IFACE(fd_iface(), SocketCanProblem::kNone, 72)
#define MC_NEED_CLASSIC_IFACE() MC_NEED_IFACE(classic_iface(), SocketCanProblem::kNone, 16)

std::unique_ptr<SocketCanBus> open_bus(const std::string& iface, bool want_fd = true,
                                       bool own = false, int rcvbuf = 1 << 20,
                                       hal::CanBitTiming timing = {1'000'000, 5'000'000}) {
  SocketCanOptions o;
  o.interface = iface;
  o.want_fd = want_fd;
  o.receive_own = own;
  o.rcvbuf_bytes = rcvbuf;
  o.bit_timing = timing;
  std::string err;
  auto bus = SocketCanBus::open(o, &err);
  if (!bus) ADD_FAILURE() << "open " << iface << ": " << err;
  return bus;
}

CanFrame classic(std::uint32_t id, bool ext, std::uint8_t len, std::uint8_t seed) {
  CanFrame f;
  f.id = id;
  f.flags = ext ? hal::kCanExtended : 0;
  f.len = len;
  for (int j = 0; j < len; ++j) f.data[j] = static_cast<std::uint8_t>(seed + 31 * j);
  return f;
}

constexpr std::uint8_t kFdLens[16] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};

// Frame number i of a burst: a deterministic mix of 11/29-bit ids, lengths and flags.
CanFrame burst_frame(bool fd, int i) {
  const bool ext = (i % 2) == 1;
  const std::uint32_t id = ext ? (0x1000000U + static_cast<std::uint32_t>(i) * 977U) & 0x1FFFFFFFU
                               : static_cast<std::uint32_t>(i) % 0x7F0U;  // below the ack id
  CanFrame f;
  f.id = id;
  f.flags = ext ? hal::kCanExtended : 0;
  if (fd) {
    f.flags |= hal::kCanFd;
    if (i % 3 == 0) f.flags |= hal::kCanBrs;
    f.len = kFdLens[i % 16];
  } else {
    f.len = static_cast<std::uint8_t>(i % 9);
    if (i % 10 == 9) f.flags |= hal::kCanRtr;
  }
  if (!f.rtr()) {
    for (int j = 0; j < f.len; ++j) f.data[j] = static_cast<std::uint8_t>(i * 7 + j * 13);
    if (f.len >= 2) {  // sequence number in the first two bytes
      f.data[0] = static_cast<std::uint8_t>(i & 0xFF);
      f.data[1] = static_cast<std::uint8_t>(i >> 8);
    }
  }
  return f;
}

::testing::AssertionResult same_frame(const CanFrame& a, const CanFrame& b) {
  if (a.id != b.id || a.flags != b.flags || a.len != b.len ||
      std::memcmp(a.data, b.data, a.len) != 0) {
    return ::testing::AssertionFailure()
           << std::hex << "frame id 0x" << a.id << " flags 0x" << int(a.flags) << " len "
           << std::dec << int(a.len) << " differs from expected id 0x" << std::hex << b.id
           << " flags 0x" << int(b.flags) << " len " << std::dec << int(b.len);
  }
  return ::testing::AssertionSuccess();
}

// Sends with retries while the queue is full (a sender that must not lose frames).
CanStatus send_retry(SocketCanBus& bus, const CanFrame& f) {
  for (int tries = 0; tries < 100000; ++tries) {
    const CanStatus s = bus.send(f);
    if (s != CanStatus::kWouldBlock) return s;
    timespec ts{0, 50'000};
    nanosleep(&ts, nullptr);
  }
  return CanStatus::kWouldBlock;
}

// A forked child, killed and reaped when the test leaves early.
class Child {
 public:
  template <typename Fn>
  explicit Child(Fn fn) {
    std::fflush(nullptr);
    pid_ = fork();
    if (pid_ == 0) _exit(fn());
  }
  ~Child() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  [[nodiscard]] bool started() const { return pid_ > 0; }
  /// Exit status of the child (waits), -1 if it did not exit normally.
  int wait() {
    int st = 0;
    if (pid_ <= 0 || waitpid(pid_, &st, 0) != pid_) return -1;
    pid_ = -1;
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  }

 private:
  pid_t pid_ = -1;
};

constexpr std::uint32_t kAckId = 0x7FF;
constexpr int kBurst = 1000;
constexpr int kWindow = 100;

// Child side of a burst: send kBurst frames; after every kWindow frames wait for the receiver's
// acknowledgement (so no buffer can overflow whatever the scheduling).
int burst_sender(const std::string& iface, bool fd) {
  SocketCanOptions o;
  o.interface = iface;
  std::string err;
  auto bus = SocketCanBus::open(o, &err);
  if (!bus) return 10;
  hal::CanFilter only_ack{kAckId, 0x7FF, false, true};
  if (bus->set_filters({&only_ack, 1}) != CanStatus::kOk) return 11;
  // tell the receiver we are ready
  CanFrame ready;
  ready.id = kAckId;
  ready.len = 2;
  if (send_retry(*bus, ready) != CanStatus::kOk) return 12;
  for (int i = 0; i < kBurst; ++i) {
    if (send_retry(*bus, burst_frame(fd, i)) != CanStatus::kOk) return 13;
    if ((i + 1) % kWindow == 0) {
      CanFrame ack;
      if (bus->receive(ack, 10 * kSec) != CanStatus::kOk) return 14;
      const int acked = ack.data[0] | (ack.data[1] << 8);
      if (acked != i + 1) return 15;
    }
  }
  return 0;
}

void run_burst(const std::string& iface, bool fd) {
  auto rx = open_bus(iface);
  ASSERT_TRUE(rx);
  Child child([&] { return burst_sender(iface, fd); });
  ASSERT_TRUE(child.started());

  CanFrame f;
  ASSERT_EQ(rx->receive(f, 10 * kSec), CanStatus::kOk) << "no ready frame from the sender";
  ASSERT_EQ(f.id, kAckId);
  std::int64_t last_ts = f.timestamp_ns;
  for (int i = 0; i < kBurst; ++i) {
    ASSERT_EQ(rx->receive(f, 10 * kSec), CanStatus::kOk) << "frame " << i;
    ASSERT_TRUE(same_frame(f, burst_frame(fd, i))) << "frame " << i;
    ASSERT_GE(f.timestamp_ns, last_ts) << "frame " << i;
    last_ts = f.timestamp_ns;
    if ((i + 1) % kWindow == 0) {
      CanFrame ack;
      ack.id = kAckId;
      ack.len = 2;
      ack.data[0] = static_cast<std::uint8_t>((i + 1) & 0xFF);
      ack.data[1] = static_cast<std::uint8_t>((i + 1) >> 8);
      ASSERT_EQ(send_retry(*rx, ack), CanStatus::kOk);
    }
  }
  EXPECT_EQ(child.wait(), 0);
  const hal::CanCounters c = rx->counters();
  EXPECT_EQ(c.rx_frames, static_cast<std::uint64_t>(kBurst + 1));  // + the ready frame
  EXPECT_EQ(c.tx_frames, static_cast<std::uint64_t>(kBurst / kWindow));
  EXPECT_EQ(c.rx_overruns, 0U);
  EXPECT_EQ(c.io_errors, 0U);
  EXPECT_EQ(rx->receive(f, 0), CanStatus::kWouldBlock);  // nothing extra arrived
}

// ---- opening ----------------------------------------------------------------------------------

TEST(SocketCanVcan, OpenFdInterface) {
  MC_NEED_FD_IFACE();
  auto bus = open_bus(fd_iface());
  ASSERT_TRUE(bus);
  EXPECT_TRUE(bus->fd_enabled());
  EXPECT_EQ(bus->mtu(), 72);
  EXPECT_EQ(std::string(bus->name()), "socketcan:" + fd_iface());
  EXPECT_EQ(bus->bit_timing().nominal_bitrate, 1'000'000U);
  EXPECT_EQ(bus->bit_timing().data_bitrate, 5'000'000U);
  EXPECT_TRUE(bus->kernel_timestamps());
  EXPECT_TRUE(bus->link_up());
  EXPECT_GE(bus->fd(), 0);
  std::string why;
  EXPECT_TRUE(hal_linux::socketcan_available(fd_iface().c_str(), &why)) << why;
  if (geteuid() == 0) {
    // SO_RCVBUFFORCE is allowed for root; the kernel books twice the request (sock_setsockopt).
    EXPECT_TRUE(bus->rcvbuf_forced());
    EXPECT_EQ(bus->rcvbuf_bytes(), 2 * 1048576);
  } else {
    EXPECT_GT(bus->rcvbuf_bytes(), 0);
  }
  std::printf("[ info     ] %s: mtu %d, rcvbuf %d bytes (%s)\n", bus->name(), bus->mtu(),
              bus->rcvbuf_bytes(), bus->rcvbuf_forced() ? "SO_RCVBUFFORCE" : "SO_RCVBUF");
}

TEST(SocketCanVcan, ClassicalWhenFdNotWanted) {
  MC_NEED_FD_IFACE();
  auto bus = open_bus(fd_iface(), /*want_fd=*/false);
  ASSERT_TRUE(bus);
  EXPECT_FALSE(bus->fd_enabled());
  EXPECT_EQ(bus->bit_timing().data_bitrate, 0U);  // no FD on this bus
  CanFrame f = classic(0x10, false, 8, 1);
  f.flags |= hal::kCanFd;
  EXPECT_EQ(bus->send(f), CanStatus::kFdNotEnabled);

  // FD frames from another socket do not reach a classical socket; classical ones do.
  auto fd_tx = open_bus(fd_iface());
  ASSERT_TRUE(fd_tx);
  ASSERT_EQ(fd_tx->send(f), CanStatus::kOk);
  const CanFrame c = classic(0x11, false, 3, 9);
  ASSERT_EQ(fd_tx->send(c), CanStatus::kOk);
  CanFrame got;
  ASSERT_EQ(bus->receive(got, kSec), CanStatus::kOk);
  EXPECT_TRUE(same_frame(got, c));
  EXPECT_EQ(bus->receive(got, 0), CanStatus::kWouldBlock);
}

TEST(SocketCanVcan, FdFrameRefusedOnClassicalMtu) {
  MC_NEED_CLASSIC_IFACE();
  auto bus = open_bus(classic_iface(), /*want_fd=*/true);
  ASSERT_TRUE(bus);
  EXPECT_EQ(bus->mtu(), 16);
  EXPECT_FALSE(bus->fd_enabled());
  EXPECT_EQ(bus->bit_timing().data_bitrate, 0U);
  CanFrame f = classic(0x123, false, 8, 0);
  f.flags |= hal::kCanFd | hal::kCanBrs;
  EXPECT_EQ(bus->send(f), CanStatus::kFdNotEnabled);
  EXPECT_EQ(bus->send(classic(0x123, false, 8, 0)), CanStatus::kOk);
  EXPECT_EQ(bus->counters().tx_frames, 1U);
  EXPECT_EQ(bus->counters().tx_dropped, 0U);
}

TEST(SocketCanVcan, InvalidFramesRefused) {
  MC_NEED_FD_IFACE();
  auto bus = open_bus(fd_iface());
  ASSERT_TRUE(bus);
  EXPECT_EQ(bus->send(classic(0x800, false, 1, 0)), CanStatus::kInvalidFrame);      // > 11 bits
  EXPECT_EQ(bus->send(classic(0x20000000, true, 1, 0)), CanStatus::kInvalidFrame);  // > 29 bits
  CanFrame f = classic(0x1, false, 9, 0);  // classical with 9 bytes
  EXPECT_EQ(bus->send(f), CanStatus::kInvalidFrame);
  f.flags = hal::kCanFd;  // FD with 9 bytes (not an FD length)
  EXPECT_EQ(bus->send(f), CanStatus::kInvalidFrame);
  EXPECT_EQ(bus->counters().tx_frames, 0U);
}

TEST(SocketCanVcan, ClosedBus) {
  MC_NEED_FD_IFACE();
  auto bus = open_bus(fd_iface());
  ASSERT_TRUE(bus);
  bus->close();
  CanFrame f;
  EXPECT_EQ(bus->send(classic(1, false, 1, 0)), CanStatus::kClosed);
  EXPECT_EQ(bus->receive(f, 0), CanStatus::kClosed);
  EXPECT_EQ(bus->set_filters({}), CanStatus::kClosed);
  EXPECT_FALSE(bus->link_up());
}

// ---- two processes ----------------------------------------------------------------------------

TEST(SocketCanVcan, BurstClassicalInOrder) {
  MC_NEED_FD_IFACE();
  run_burst(fd_iface(), false);
}

TEST(SocketCanVcan, BurstFdInOrder) {
  MC_NEED_FD_IFACE();
  run_burst(fd_iface(), true);
}

TEST(SocketCanVcan, BurstOnClassicalInterface) {
  MC_NEED_CLASSIC_IFACE();
  run_burst(classic_iface(), false);
}

// Round trips with a child that echoes every frame back with data[0] inverted.
TEST(SocketCanVcan, PingPongBetweenProcesses) {
  MC_NEED_FD_IFACE();
  const std::string iface = fd_iface();
  auto bus = open_bus(iface);
  ASSERT_TRUE(bus);
  constexpr std::uint32_t kReady = 0x7FE;
  constexpr std::uint32_t kStop = 0x7FD;
  Child child([&]() -> int {
    SocketCanOptions o;
    o.interface = iface;
    auto echo = SocketCanBus::open(o, nullptr);
    if (!echo) return 10;
    CanFrame r;
    r.id = kReady;
    if (send_retry(*echo, r) != CanStatus::kOk) return 11;
    for (;;) {
      CanFrame f;
      if (echo->receive(f, 10 * kSec) != CanStatus::kOk) return 12;
      if (f.id == kStop && !f.extended()) return 0;
      f.data[0] = static_cast<std::uint8_t>(~f.data[0]);
      if (send_retry(*echo, f) != CanStatus::kOk) return 13;
    }
  });
  ASSERT_TRUE(child.started());
  CanFrame f;
  ASSERT_EQ(bus->receive(f, 10 * kSec), CanStatus::kOk);
  ASSERT_EQ(f.id, kReady);

  constexpr int kRounds = 1000;
  std::vector<std::int64_t> rtt;
  rtt.reserve(kRounds);
  for (int i = 0; i < kRounds; ++i) {
    // i % 4: 11-bit classical, 29-bit classical, 11-bit FD 64 bytes, 29-bit FD 64 bytes BRS
    CanFrame out = classic((i % 2) == 1 ? 0x1234500U + static_cast<std::uint32_t>(i)
                                        : static_cast<std::uint32_t>(i % 0x700),
                           (i % 2) == 1, 8, static_cast<std::uint8_t>(i));
    if (i % 4 >= 2) {
      out.flags |= hal::kCanFd | ((i % 4) == 3 ? hal::kCanBrs : 0);
      out.len = 64;
      for (int j = 0; j < 64; ++j) out.data[j] = static_cast<std::uint8_t>(i + j);
    }
    CanFrame expect = out;
    expect.data[0] = static_cast<std::uint8_t>(~out.data[0]);
    const std::int64_t t0 = hal_linux::monotonic_ns();
    ASSERT_EQ(send_retry(*bus, out), CanStatus::kOk);
    ASSERT_EQ(bus->receive(f, 10 * kSec), CanStatus::kOk) << "round " << i;
    rtt.push_back(hal_linux::monotonic_ns() - t0);
    ASSERT_TRUE(same_frame(f, expect)) << "round " << i;
  }
  CanFrame stop;
  stop.id = kStop;
  ASSERT_EQ(bus->send(stop), CanStatus::kOk);
  EXPECT_EQ(child.wait(), 0);
  EXPECT_EQ(bus->counters().rx_frames, static_cast<std::uint64_t>(kRounds + 1));
  EXPECT_EQ(bus->counters().tx_frames, static_cast<std::uint64_t>(kRounds + 1));
  std::sort(rtt.begin(), rtt.end());
  std::printf("[ info     ] %d round trips: p50 %lld us, p99 %lld us, max %lld us\n", kRounds,
              static_cast<long long>(rtt[kRounds / 2] / 1000),
              static_cast<long long>(rtt[kRounds * 99 / 100] / 1000),
              static_cast<long long>(rtt.back() / 1000));
}

// ---- own echo, filters, timeouts --------------------------------------------------------------

TEST(SocketCanVcan, OwnEcho) {
  MC_NEED_FD_IFACE();
  auto a = open_bus(fd_iface(), true, /*own=*/true);
  auto b = open_bus(fd_iface(), true, /*own=*/false);
  auto watch = open_bus(fd_iface());
  ASSERT_TRUE(a && b && watch);
  const CanFrame fa = classic(0x201, false, 4, 1);
  const CanFrame fb = classic(0x202, false, 4, 2);
  CanFrame got;
  ASSERT_EQ(a->send(fa), CanStatus::kOk);
  ASSERT_EQ(watch->receive(got, kSec), CanStatus::kOk);
  EXPECT_TRUE(same_frame(got, fa));
  ASSERT_EQ(a->receive(got, kSec), CanStatus::kOk);  // A sees its own frame
  EXPECT_TRUE(same_frame(got, fa));

  ASSERT_EQ(b->send(fb), CanStatus::kOk);
  ASSERT_EQ(watch->receive(got, kSec), CanStatus::kOk);  // fb is on the bus now
  EXPECT_TRUE(same_frame(got, fb));
  ASSERT_EQ(a->receive(got, kSec), CanStatus::kOk);
  EXPECT_TRUE(same_frame(got, fb));
  ASSERT_EQ(b->receive(got, kSec), CanStatus::kOk);  // B sees A's frame ...
  EXPECT_TRUE(same_frame(got, fa));
  EXPECT_EQ(b->receive(got, 0), CanStatus::kWouldBlock);  // ... but not its own
}

TEST(SocketCanVcan, Filters) {
  MC_NEED_FD_IFACE();
  auto tx = open_bus(fd_iface());
  auto rx = open_bus(fd_iface());
  ASSERT_TRUE(tx && rx);
  const hal::CanFilter filters[] = {
      {0x100, 0x7F0, false, true},          // 11-bit 0x100..0x10F
      {0x1234567, 0x1FFFFFFF, true, true},  // exactly this 29-bit id
      {0x105, 0x7FF, false, true},          // overlaps the first: still delivered once
      {0x0AB, 0x0FF, false, false},         // low byte 0xAB, either kind
  };
  ASSERT_EQ(rx->set_filters(filters), CanStatus::kOk);
  struct Case {
    std::uint32_t id;
    bool ext;
    bool pass;
  };
  const Case cases[] = {
      {0x0FF, false, false},   {0x100, false, true},     {0x105, false, true},
      {0x10F, false, true},    {0x110, false, false},    {0x100, true, false},  // wrong kind
      {0x1234567, true, true}, {0x1234566, true, false}, {0x567, false, false},
      {0x1AB, false, true},    {0x1FFFFAB, true, true},  {0x1AC, false, false},
  };
  for (const Case& c : cases) {
    ASSERT_EQ(tx->send(classic(c.id, c.ext, 2, static_cast<std::uint8_t>(c.id))), CanStatus::kOk);
  }
  CanFrame got;
  for (const Case& c : cases) {
    if (!c.pass) continue;
    ASSERT_EQ(rx->receive(got, kSec), CanStatus::kOk) << std::hex << c.id;
    EXPECT_EQ(got.id, c.id);
    EXPECT_EQ(got.extended(), c.ext);
  }
  EXPECT_EQ(rx->receive(got, 50 * kMs), CanStatus::kTimeout);  // nothing else got through

  ASSERT_EQ(rx->set_filters({}), CanStatus::kOk);  // accept all again
  ASSERT_EQ(tx->send(classic(0x0FF, false, 1, 0)), CanStatus::kOk);
  ASSERT_EQ(rx->receive(got, kSec), CanStatus::kOk);
  EXPECT_EQ(got.id, 0x0FFU);

  std::vector<hal::CanFilter> too_many(hal_linux::kSocketCanMaxFilters + 1);
  EXPECT_EQ(rx->set_filters(too_many), CanStatus::kIoError);
  EXPECT_EQ(rx->last_errno(), EINVAL);
  std::vector<hal::CanFilter> max(hal_linux::kSocketCanMaxFilters, hal::CanFilter{0x42, 0x7FF});
  EXPECT_EQ(rx->set_filters(max), CanStatus::kOk);
}

TEST(SocketCanVcan, ReceiveTimeout) {
  MC_NEED_FD_IFACE();
  auto rx = open_bus(fd_iface());
  ASSERT_TRUE(rx);
  const hal::CanFilter none{0x7FF, 0x7FF, false, true};  // nothing in these tests uses 0x7FF now
  ASSERT_EQ(rx->set_filters({&none, 1}), CanStatus::kOk);
  CanFrame got;
  EXPECT_EQ(rx->receive(got, 0), CanStatus::kWouldBlock);
  const std::int64_t t0 = hal_linux::monotonic_ns();
  EXPECT_EQ(rx->receive(got, 30 * kMs), CanStatus::kTimeout);
  // lower bound only: the wait may be longer on a loaded machine, never shorter
  EXPECT_GE(hal_linux::monotonic_ns() - t0, 30 * kMs);
  EXPECT_EQ(rx->counters().rx_frames, 0U);
}

// ---- timestamps, drops, error frames ----------------------------------------------------------

TEST(SocketCanVcan, TimestampsMonotonicAndOnMonotonicClock) {
  MC_NEED_FD_IFACE();
  auto tx = open_bus(fd_iface());
  auto rx = open_bus(fd_iface());
  ASSERT_TRUE(tx && rx);
  ASSERT_TRUE(rx->kernel_timestamps());
  std::int64_t prev = 0;
  for (int i = 0; i < 200; ++i) {
    const std::int64_t before = hal_linux::monotonic_ns();
    ASSERT_EQ(tx->send(classic(0x300, false, 1, static_cast<std::uint8_t>(i))), CanStatus::kOk);
    CanFrame got;
    ASSERT_EQ(rx->receive(got, kSec), CanStatus::kOk);
    const std::int64_t after = hal_linux::monotonic_ns();
    ASSERT_GE(got.timestamp_ns, before) << i;
    ASSERT_LE(got.timestamp_ns, after) << i;
    ASSERT_GE(got.timestamp_ns, prev) << i;
    prev = got.timestamp_ns;
  }
  // A frame that waited in the queue keeps its arrival time, not the time it was read.
  const std::int64_t before = hal_linux::monotonic_ns();
  ASSERT_EQ(tx->send(classic(0x301, false, 1, 0)), CanStatus::kOk);
  timespec pause{0, 50'000'000};
  nanosleep(&pause, nullptr);
  const std::int64_t read_at = hal_linux::monotonic_ns();
  CanFrame got;
  ASSERT_EQ(rx->receive(got, kSec), CanStatus::kOk);
  EXPECT_GE(got.timestamp_ns, before);
  EXPECT_LT(got.timestamp_ns, read_at);
}

TEST(SocketCanVcan, KernelDropsCountedAsOverruns) {
  MC_NEED_FD_IFACE();
  auto tx = open_bus(fd_iface());
  auto rx = open_bus(fd_iface(), true, false, /*rcvbuf=*/1);  // the kernel's minimum buffer
  ASSERT_TRUE(tx && rx);
  constexpr int kSent = 200;
  for (int i = 0; i < kSent; ++i) {
    ASSERT_EQ(tx->send(burst_frame(true, i)), CanStatus::kOk);
  }
  // The buffer holds the first K frames; the rest were dropped. (Drained with a short timeout so
  // that a frame still on its way through the kernel is counted here, not mistaken for the probe.)
  CanFrame got;
  int k = 0;
  while (rx->receive(got, 20 * kMs) == CanStatus::kOk) {
    ASSERT_TRUE(same_frame(got, burst_frame(true, k))) << k;
    ++k;
  }
  ASSERT_GT(k, 0);
  ASSERT_LT(k, kSent);
  // The kernel reports its drop count with the next frame it queues.
  const CanFrame probe = classic(0x7A, false, 1, 0);
  ASSERT_EQ(tx->send(probe), CanStatus::kOk);
  ASSERT_EQ(rx->receive(got, kSec), CanStatus::kOk);
  EXPECT_TRUE(same_frame(got, probe));
  const hal::CanCounters c = rx->counters();
  EXPECT_EQ(c.rx_frames, static_cast<std::uint64_t>(k + 1));
  EXPECT_EQ(c.rx_overruns, static_cast<std::uint64_t>(kSent - k));
  std::printf("[ info     ] minimum receive buffer %d bytes held %d frames of %d\n",
              rx->rcvbuf_bytes(), k, kSent);
}

TEST(SocketCanVcan, ErrorFramesBecomeCounters) {
  MC_NEED_FD_IFACE();
  auto rx = open_bus(fd_iface());
  ASSERT_TRUE(rx);
  // A plain raw socket injects error frames the way a controller driver would report them.
  const int s = socket(PF_CAN, SOCK_RAW, CAN_RAW);
  ASSERT_GE(s, 0);
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(if_nametoindex(fd_iface().c_str()));
  ASSERT_EQ(bind(s, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)), 0);
  can_frame e1{};
  e1.can_id = CAN_ERR_FLAG | CAN_ERR_CRTL | CAN_ERR_CNT;
  e1.len = CAN_ERR_DLC;
  e1.data[1] = CAN_ERR_CRTL_TX_PASSIVE;
  e1.data[6] = 130;
  e1.data[7] = 7;
  can_frame e2{};
  e2.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
  e2.len = CAN_ERR_DLC;
  can_frame e3{};
  e3.can_id = CAN_ERR_FLAG | CAN_ERR_PROT | CAN_ERR_BUSERROR;
  e3.len = CAN_ERR_DLC;
  e3.data[2] = CAN_ERR_PROT_FORM;
  can_frame data{};
  data.can_id = 0x123;
  data.len = 1;
  data.data[0] = 0x5A;
  for (const can_frame* f : {&e1, &e2, &e3, &data}) {
    if (write(s, f, sizeof(*f)) != static_cast<ssize_t>(sizeof(*f))) {
      const int err = errno;
      ::close(s);
      GTEST_SKIP() << "this kernel refuses injected error frames: " << std::strerror(err);
    }
  }
  ::close(s);
  CanFrame got;
  ASSERT_EQ(rx->receive(got, kSec), CanStatus::kOk);  // the error frames were skipped
  EXPECT_EQ(got.id, 0x123U);
  EXPECT_EQ(got.data[0], 0x5A);
  EXPECT_EQ(rx->receive(got, 0), CanStatus::kWouldBlock);
  const hal::CanCounters c = rx->counters();
  EXPECT_EQ(c.error_frames, 3U);
  EXPECT_EQ(c.error_passive, 1U);
  EXPECT_EQ(c.bus_off, 1U);
  EXPECT_EQ(c.rx_frames, 1U);
  const hal_linux::SocketCanErrorCounters d = rx->error_counters();
  EXPECT_EQ(d.tx_error_count, 130);
  EXPECT_EQ(d.rx_error_count, 7);
  EXPECT_EQ(d.protocol_errors, 1U);
  EXPECT_EQ(d.bus_errors, 1U);
}

// Injects error frames through a plain raw socket on `iface`; false (with errno) if the kernel
// refuses one.
bool inject_frames(const std::string& iface, std::initializer_list<can_frame> frames) {
  const int s = socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (s < 0) return false;
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(if_nametoindex(iface.c_str()));
  bool ok = bind(s, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0;
  for (const can_frame& f : frames) {
    if (!ok) break;
    ok = write(s, &f, sizeof(f)) == static_cast<ssize_t>(sizeof(f));
  }
  const int err = errno;
  ::close(s);
  errno = err;
  return ok;
}

can_frame error_frame(canid_t classes, std::initializer_list<std::pair<int, std::uint8_t>> bytes) {
  can_frame e{};
  e.can_id = CAN_ERR_FLAG | classes;
  e.len = CAN_ERR_DLC;
  for (const auto& [i, v] : bytes) e.data[i] = v;
  return e;
}

// Acceptance filters select data frames only: error frames still reach the counters (the
// socket's CAN_RAW_ERR_FILTER is separate), the rest of the error classes is counted, and a
// controller's receive overflow counts as a lost frame.
TEST(SocketCanVcan, ErrorFramesCountedWhileFiltering) {
  MC_NEED_FD_IFACE();
  auto rx = open_bus(fd_iface());
  ASSERT_TRUE(rx);
  const hal::CanFilter only{0x123, 0x7FF, false, true};
  ASSERT_EQ(rx->set_filters({&only, 1}), CanStatus::kOk);
  can_frame other{};
  other.can_id = 0x124;
  other.len = 1;
  can_frame wanted{};
  wanted.can_id = 0x123;
  wanted.len = 2;
  wanted.data[0] = 0xA5;
  wanted.data[1] = 0x5A;
  const bool ok = inject_frames(
      fd_iface(),
      {error_frame(CAN_ERR_CRTL, {{1, CAN_ERR_CRTL_RX_OVERFLOW | CAN_ERR_CRTL_RX_WARNING}}),
       error_frame(CAN_ERR_ACK, {}), error_frame(CAN_ERR_LOSTARB, {{0, 5}}),
       error_frame(CAN_ERR_TX_TIMEOUT, {}),
       error_frame(CAN_ERR_TRX, {{4, CAN_ERR_TRX_CANH_SHORT_TO_GND}}), other,
       error_frame(CAN_ERR_RESTARTED, {}), error_frame(CAN_ERR_CRTL, {{1, CAN_ERR_CRTL_ACTIVE}}),
       wanted});
  if (!ok) GTEST_SKIP() << "this kernel refuses injected error frames: " << std::strerror(errno);
  CanFrame got;
  ASSERT_EQ(rx->receive(got, kSec), CanStatus::kOk);
  EXPECT_EQ(got.id, 0x123U);
  EXPECT_EQ(got.len, 2);
  EXPECT_EQ(got.data[0], 0xA5);
  EXPECT_EQ(rx->receive(got, 20 * kMs), CanStatus::kTimeout);  // 0x124 was filtered out
  const hal::CanCounters c = rx->counters();
  EXPECT_EQ(c.error_frames, 7U);
  EXPECT_EQ(c.rx_overruns, 1U);  // the controller's overflow: at least one frame lost
  EXPECT_EQ(c.error_warning, 1U);
  EXPECT_EQ(c.error_passive, 0U);
  EXPECT_EQ(c.bus_off, 0U);
  EXPECT_EQ(c.rx_frames, 1U);
  const hal_linux::SocketCanErrorCounters d = rx->error_counters();
  EXPECT_EQ(d.controller_rx_overflow, 1U);
  EXPECT_EQ(d.no_ack, 1U);
  EXPECT_EQ(d.lost_arbitration, 1U);
  EXPECT_EQ(d.tx_timeouts, 1U);
  EXPECT_EQ(d.transceiver_errors, 1U);
  EXPECT_EQ(d.restarts, 1U);
  EXPECT_EQ(d.back_to_active, 1U);
  EXPECT_EQ(d.protocol_errors, 0U);
}

// ---- missing and non-CAN interfaces ---------------------------------------------------------

TEST(SocketCanVcan, OpenOnMissingInterfaceSaysHowToCreateIt) {
  MC_NEED_FD_IFACE();  // a kernel with CAN: the interface is what is missing
  const std::string name = "vcan9";
  const hal_linux::SocketCanProbe p = hal_linux::probe_socketcan(name.c_str());
  ASSERT_EQ(p.problem, SocketCanProblem::kNoSuchInterface) << p.message;
  SocketCanOptions o;
  o.interface = name;
  std::string err;
  EXPECT_EQ(SocketCanBus::open(o, &err), nullptr);
  EXPECT_EQ(err, p.message);
  EXPECT_NE(err.find("sudo ip link add dev vcan9 type vcan && sudo ip link set vcan9 mtu 72 up"),
            std::string::npos)
      << err;
}

TEST(SocketCanVcan, OpenOnNonCanInterfaceRefused) {
  MC_NEED_FD_IFACE();
  const hal_linux::SocketCanProbe p = hal_linux::probe_socketcan("lo");  // always there
  ASSERT_EQ(p.problem, SocketCanProblem::kNotCanInterface) << p.message;
  SocketCanOptions o;
  o.interface = "lo";
  std::string err;
  EXPECT_EQ(SocketCanBus::open(o, &err), nullptr);
  EXPECT_NE(err.find("'lo' is not a CAN interface"), std::string::npos) << err;
}

// ---- interface down ---------------------------------------------------------------------------

TEST(SocketCanVcan, OpenOnDownInterfaceSaysHowToBringItUp) {
  const std::string iface = down_iface();
  MC_NEED_IFACE(iface, SocketCanProblem::kInterfaceDown, 0);
  SocketCanOptions o;
  o.interface = iface;
  std::string err;
  EXPECT_EQ(SocketCanBus::open(o, &err), nullptr);
  EXPECT_NE(err.find("ip link set " + iface + " up"), std::string::npos) << err;
  std::string why;
  EXPECT_FALSE(hal_linux::socketcan_available(iface.c_str(), &why));
  EXPECT_EQ(why, err);
}

bool set_link(const std::string& iface, bool up) {
  const int s = socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (s < 0) return false;
  ifreq ifr{};
  std::memcpy(ifr.ifr_name, iface.c_str(), std::min(iface.size(), sizeof(ifr.ifr_name) - 1));
  bool ok = ioctl(s, SIOCGIFFLAGS, &ifr) == 0;
  if (ok) {
    if (up) {
      ifr.ifr_flags = static_cast<short>(ifr.ifr_flags | IFF_UP);
    } else {
      ifr.ifr_flags = static_cast<short>(ifr.ifr_flags & ~IFF_UP);
    }
    ok = ioctl(s, SIOCSIFFLAGS, &ifr) == 0;
  }
  ::close(s);
  return ok;
}

bool set_mtu(const std::string& iface, int mtu) {
  const int s = socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (s < 0) return false;
  ifreq ifr{};
  std::memcpy(ifr.ifr_name, iface.c_str(), std::min(iface.size(), sizeof(ifr.ifr_name) - 1));
  ifr.ifr_mtu = mtu;
  const bool ok = ioctl(s, SIOCSIFMTU, &ifr) == 0;
  ::close(s);
  return ok;
}

// Leaves the down interface as the other tests expect it (down, CAN FD MTU) whatever happened.
struct RestoreDownIface {
  std::string iface;
  ~RestoreDownIface() {
    (void)set_link(iface, false);
    (void)set_mtu(iface, static_cast<int>(CANFD_MTU));
  }
};

#define MC_NEED_ROOT_FOR(iface)                                                                \
  do {                                                                                         \
    if (geteuid() != 0) {                                                                      \
      if (require_vcan()) FAIL() << "MC_REQUIRE_VCAN=1 but not root: cannot toggle " << iface; \
      GTEST_SKIP() << "needs root to bring " << iface << " up and down";                       \
    }                                                                                          \
  } while (0)

TEST(SocketCanVcan, InterfaceGoingDownIsReported) {
  const std::string iface = down_iface();
  MC_NEED_IFACE(iface, SocketCanProblem::kInterfaceDown, 0);
  MC_NEED_ROOT_FOR(iface);
  RestoreDownIface restore{iface};
  ASSERT_TRUE(set_link(iface, true)) << std::strerror(errno);
  auto bus = open_bus(iface);
  ASSERT_TRUE(bus);
  EXPECT_TRUE(bus->link_up());
  ASSERT_EQ(bus->send(classic(0x1, false, 1, 0)), CanStatus::kOk);
  ASSERT_TRUE(set_link(iface, false)) << std::strerror(errno);
  EXPECT_FALSE(bus->link_up());

  CanFrame got;
  EXPECT_EQ(bus->receive(got, kSec), CanStatus::kIoError);  // the socket is told at once
  EXPECT_EQ(bus->last_errno(), ENETDOWN);
  EXPECT_EQ(bus->send(classic(0x1, false, 1, 0)), CanStatus::kIoError);
  EXPECT_EQ(bus->last_errno(), ENETDOWN);
  EXPECT_EQ(bus->counters().io_errors, 2U);
  EXPECT_EQ(bus->counters().tx_frames, 1U);
}

// After the link went down and came back up, the same socket sends and receives again.
TEST(SocketCanVcan, InterfaceBackUpAfterDown) {
  const std::string iface = down_iface();
  MC_NEED_IFACE(iface, SocketCanProblem::kInterfaceDown, 0);
  MC_NEED_ROOT_FOR(iface);
  RestoreDownIface restore{iface};
  ASSERT_TRUE(set_link(iface, true)) << std::strerror(errno);
  auto bus = open_bus(iface);
  auto peer = open_bus(iface);
  ASSERT_TRUE(bus && peer);
  ASSERT_TRUE(set_link(iface, false)) << std::strerror(errno);
  CanFrame got;
  EXPECT_EQ(bus->receive(got, kSec), CanStatus::kIoError);
  EXPECT_EQ(bus->last_errno(), ENETDOWN);
  EXPECT_EQ(bus->send(classic(0x2, false, 1, 0)), CanStatus::kIoError);
  EXPECT_EQ(bus->last_errno(), ENETDOWN);

  ASSERT_TRUE(set_link(iface, true)) << std::strerror(errno);
  EXPECT_TRUE(bus->link_up());
  (void)peer->receive(got, 0);  // the peer's own ENETDOWN notice, if it is still pending
  const CanFrame f = classic(0x3, false, 3, 7);
  ASSERT_EQ(bus->send(f), CanStatus::kOk);
  CanStatus st = peer->receive(got, kSec);
  if (st == CanStatus::kIoError) st = peer->receive(got, kSec);  // the notice came only now
  ASSERT_EQ(st, CanStatus::kOk);
  EXPECT_TRUE(same_frame(got, f));
  const CanFrame back = classic(0x4, false, 2, 9);
  ASSERT_EQ(peer->send(back), CanStatus::kOk);
  ASSERT_EQ(bus->receive(got, kSec), CanStatus::kOk);
  EXPECT_TRUE(same_frame(got, back));
  EXPECT_EQ(bus->counters().io_errors, 2U);
}

// An interface whose MTU went down to classical CAN after the bus was opened for CAN FD: the
// backend still takes FD frames (it decided at open), the kernel refuses them (EINVAL), and that
// surfaces as an I/O error, not as a frame on the wire; classical frames still go through.
TEST(SocketCanVcan, FdFrameAfterTheMtuWentClassicalIsRefusedByTheKernel) {
  const std::string iface = down_iface();
  MC_NEED_IFACE(iface, SocketCanProblem::kInterfaceDown, 0);
  MC_NEED_ROOT_FOR(iface);
  RestoreDownIface restore{iface};
  ASSERT_TRUE(set_mtu(iface, static_cast<int>(CANFD_MTU))) << std::strerror(errno);
  ASSERT_TRUE(set_link(iface, true)) << std::strerror(errno);
  auto bus = open_bus(iface);
  ASSERT_TRUE(bus);
  ASSERT_TRUE(bus->fd_enabled());
  ASSERT_TRUE(set_link(iface, false)) << std::strerror(errno);
  ASSERT_TRUE(set_mtu(iface, static_cast<int>(CAN_MTU))) << std::strerror(errno);
  ASSERT_TRUE(set_link(iface, true)) << std::strerror(errno);
  EXPECT_EQ(hal_linux::probe_socketcan(iface.c_str()).mtu, static_cast<int>(CAN_MTU));
  auto watch = open_bus(iface);  // opened now: a classical bus
  ASSERT_TRUE(watch);
  EXPECT_FALSE(watch->fd_enabled());
  CanFrame got;
  (void)bus->receive(got, 0);  // the ENETDOWN notice of the MTU change

  CanFrame fd = classic(0x55, false, 8, 1);
  fd.flags |= hal::kCanFd | hal::kCanBrs;
  fd.len = 12;
  const std::uint64_t io_before = bus->counters().io_errors;
  EXPECT_EQ(bus->send(fd), CanStatus::kIoError);
  EXPECT_EQ(bus->last_errno(), EINVAL);
  EXPECT_EQ(bus->counters().io_errors, io_before + 1);
  EXPECT_EQ(watch->send(fd), CanStatus::kFdNotEnabled);  // refused before the kernel
  const CanFrame c = classic(0x56, false, 4, 3);
  ASSERT_EQ(bus->send(c), CanStatus::kOk);
  ASSERT_EQ(watch->receive(got, kSec), CanStatus::kOk);
  EXPECT_TRUE(same_frame(got, c));  // the classical frame, and nothing of the FD one
  EXPECT_EQ(watch->receive(got, 20 * kMs), CanStatus::kTimeout);
}

}  // namespace

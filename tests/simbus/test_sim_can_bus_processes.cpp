// User-space CAN bus between processes: exchange in order, global order with three nodes,
// crash recovery, the creation race, wake-ups across processes.
//
// Children are forked, never return into the test framework (_exit) and report through their
// exit code: 0 = fine, anything else names the check that failed.
#include <gtest/gtest.h>

#include <signal.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <ctime>
#include <string>

#include "sim_test_util.hpp"

namespace {

using hal::CanStatus;
using hal_linux::SimCanBus;
using hal_linux::SimCanBusOptions;
using simtest::frame;
using simtest::open_bus;
using simtest::options;

constexpr std::uint32_t kReadyId = 0x7F0;  // control frames of the tests (never in a pattern)
constexpr std::uint32_t kGoId = 0x7F1;

void sleep_ms(int ms) {
  timespec ts{ms / 1000, static_cast<long>(ms % 1000) * 1'000'000L};
  nanosleep(&ts, nullptr);
}

/// Frame i of the exchange pattern: classical and (on an FD bus) FD, 11- and 29-bit, all
/// lengths; the index is in the first bytes (when there are some) and in the id.
hal::CanFrame pattern_frame(std::uint32_t i, bool fd_bus) {
  static constexpr std::uint8_t kFdLens[] = {0, 5, 8, 12, 16, 20, 24, 32, 48, 64};
  const std::uint32_t kind = i % 4U;
  hal::CanFrame f;
  if (kind == 0U) {
    f.id = (i * 7U) % 0x700U;  // below the control ids
    f.len = static_cast<std::uint8_t>(i % 9U);
  } else if (kind == 1U || !fd_bus) {
    f.id = (i * 104'729U) & 0x0FFFFFFFU;
    f.flags = hal::kCanExtended;
    f.len = static_cast<std::uint8_t>(i % 9U);
  } else if (kind == 2U) {
    f.id = (i * 13U) % 0x700U;
    f.flags = hal::kCanFd | hal::kCanBrs;
    f.len = kFdLens[i % 10U];
  } else {
    f.id = (i * 7919U) & 0x0FFFFFFFU;
    f.flags = hal::kCanFd | hal::kCanExtended;
    f.len = kFdLens[(i / 4U) % 10U];
  }
  for (std::size_t k = 0; k < f.len; ++k) f.data[k] = static_cast<std::uint8_t>(i * 31U + k);
  for (std::size_t k = 0; k < f.len && k < 4U; ++k) {
    f.data[k] = static_cast<std::uint8_t>(i >> (8U * k));
  }
  return f;
}

/// Wait for a control frame (others are skipped).
bool wait_for(SimCanBus& bus, std::uint32_t id) {
  hal::CanFrame f;
  while (bus.receive(f, 10'000'000'000LL) == CanStatus::kOk) {
    if (f.id == id && !f.extended()) return true;
  }
  return false;
}

class Exchange : public ::testing::TestWithParam<bool> {};

TEST_P(Exchange, TwoProcessesExchangeFramesInOrder) {
  const bool fd = GetParam();
  constexpr std::uint32_t kFrames = 1500;
  const std::string name = simtest::unique_name(fd ? "xfd" : "xcl");
  SimCanBusOptions o = options(name);
  o.fd = fd;
  auto a = open_bus(o);
  ASSERT_NE(a, nullptr);

  const pid_t child = simtest::spawn([&]() -> int {
    auto b = open_bus(o);
    if (!b) return 10;
    if (b->send(frame(kReadyId, 0)) != CanStatus::kOk) return 11;
    for (std::uint32_t i = 0; i < kFrames; ++i) {
      hal::CanFrame got;
      if (b->receive(got, 10'000'000'000LL) != CanStatus::kOk) return 12;
      if (!simtest::same_frame(got, pattern_frame(i, fd))) return 13;
      if (b->send(got) != CanStatus::kOk) return 14;  // echo it back
    }
    const hal::CanCounters c = b->counters();
    if (c.rx_frames != kFrames || c.tx_frames != kFrames + 1 || c.rx_overruns != 0) return 15;
    return 0;
  });
  ASSERT_GT(child, 0);
  ASSERT_TRUE(wait_for(*a, kReadyId));
  for (std::uint32_t i = 0; i < kFrames; ++i) {
    ASSERT_EQ(a->send(pattern_frame(i, fd)), CanStatus::kOk) << i;
  }
  std::int64_t last_ts = 0;
  for (std::uint32_t i = 0; i < kFrames; ++i) {
    hal::CanFrame got;
    ASSERT_EQ(a->receive(got, 10'000'000'000LL), CanStatus::kOk) << i;
    ASSERT_TRUE(simtest::same_frame(got, pattern_frame(i, fd))) << i;
    EXPECT_GE(got.timestamp_ns, last_ts);
    last_ts = got.timestamp_ns;
  }
  EXPECT_EQ(simtest::wait_child(child), 0);
  const hal::CanCounters c = a->counters();
  EXPECT_EQ(c.tx_frames, kFrames);
  EXPECT_EQ(c.rx_frames, kFrames + 1);  // + the ready frame
  EXPECT_EQ(c.rx_overruns, 0U);
  a.reset();
  EXPECT_FALSE(simtest::segment_exists(name));
}

INSTANTIATE_TEST_SUITE_P(SimCanBusProcesses, Exchange, ::testing::Values(true, false),
                         [](const ::testing::TestParamInfo<bool>& p) {
                           return p.param ? std::string("Fd") : std::string("Classical");
                         });

TEST(SimCanBusProcesses, SpinningReceiverGetsEveryFrame) {
  constexpr std::uint8_t kFrames = 200;
  const std::string name = simtest::unique_name("spin");
  SimCanBusOptions o = options(name);
  o.receive_spin_ns = 200'000;
  auto a = open_bus(o);
  ASSERT_NE(a, nullptr);
  hal::CanFrame got;
  EXPECT_EQ(a->receive(got, 1'000'000), CanStatus::kTimeout);  // spins, then sleeps, then ends
  const pid_t child = simtest::spawn([&]() -> int {
    auto b = open_bus(options(name));
    if (!b) return 10;
    for (std::uint8_t i = 0; i < kFrames; ++i) {
      if (b->send(frame(0x100, 1, 0, i)) != CanStatus::kOk) return 11;
      if (i % 8U == 0U) sleep_ms(1);  // some frames arrive while spinning, some while asleep
    }
    return 0;
  });
  ASSERT_GT(child, 0);
  for (std::uint8_t i = 0; i < kFrames; ++i) {
    ASSERT_EQ(a->receive(got, 10'000'000'000LL), CanStatus::kOk);
    EXPECT_EQ(got.data[0], i);
  }
  EXPECT_EQ(simtest::wait_child(child), 0);
}

TEST(SimCanBusProcesses, ThreeNodesSeeEveryFrameInOneGlobalOrder) {
  constexpr int kNodes = 3;
  constexpr std::uint32_t kPerNode = 400;
  constexpr std::uint32_t kTotal = kNodes * kPerNode;
  struct Results {
    std::array<std::array<std::uint32_t, kTotal>, kNodes> seq;  // sender << 16 | counter
    std::array<std::int32_t, kNodes> status;
  };
  simtest::Shared<Results> res;
  ASSERT_TRUE(res.ok());
  const std::string name = simtest::unique_name("three");
  SimCanBusOptions o = options(name);
  o.receive_own = true;  // so that all three see exactly the same frames

  // node k sends its frames with id 0x100 + k, counter in data[0..1], and records what it sees
  auto run_node = [&](SimCanBus& bus, int k) -> int {
    std::uint32_t sent = 0;
    std::uint32_t seen = 0;
    while (seen < kTotal) {
      if (sent < kPerNode) {
        hal::CanFrame f = frame(0x100U + static_cast<std::uint32_t>(k), 2);
        f.data[0] = static_cast<std::uint8_t>(sent & 0xFFU);
        f.data[1] = static_cast<std::uint8_t>(sent >> 8U);
        if (bus.send(f) != CanStatus::kOk) return 20;
        ++sent;
      }
      hal::CanFrame got;
      const CanStatus st = bus.receive(got, sent < kPerNode ? 0 : 10'000'000'000LL);
      if (st == CanStatus::kWouldBlock) continue;
      if (st != CanStatus::kOk) return 21;
      if (got.id >= 0x700U) continue;  // control frames
      const std::uint32_t sender = got.id - 0x100U;
      const std::uint32_t counter = got.data[0] | (static_cast<std::uint32_t>(got.data[1]) << 8U);
      res->seq[static_cast<std::size_t>(k)][seen++] = (sender << 16U) | counter;
    }
    return bus.counters().rx_overruns == 0 ? 0 : 22;
  };

  auto a = open_bus(o);
  ASSERT_NE(a, nullptr);
  pid_t children[2];
  for (int k = 1; k <= 2; ++k) {
    children[k - 1] = simtest::spawn([&, k]() -> int {
      auto b = open_bus(o);
      if (!b) return 10;
      if (b->send(frame(kReadyId, 1, 0, static_cast<std::uint8_t>(k))) != CanStatus::kOk) {
        return 11;
      }
      if (!wait_for(*b, kGoId)) return 12;
      return run_node(*b, k);
    });
    ASSERT_GT(children[k - 1], 0);
  }
  ASSERT_TRUE(wait_for(*a, kReadyId));
  ASSERT_TRUE(wait_for(*a, kReadyId));
  ASSERT_EQ(a->joined_nodes(), 3U);
  ASSERT_EQ(a->send(frame(kGoId, 0)), CanStatus::kOk);
  EXPECT_EQ(run_node(*a, 0), 0);
  EXPECT_EQ(simtest::wait_child(children[0]), 0);
  EXPECT_EQ(simtest::wait_child(children[1]), 0);

  // Same order everywhere, and each sender's frames in its own order.
  for (int k = 1; k < kNodes; ++k) {
    for (std::uint32_t i = 0; i < kTotal; ++i) {
      ASSERT_EQ(res->seq[static_cast<std::size_t>(k)][i], res->seq[0][i]) << k << " " << i;
    }
  }
  std::array<std::uint32_t, kNodes> next{};
  for (std::uint32_t i = 0; i < kTotal; ++i) {
    const std::uint32_t sender = res->seq[0][i] >> 16U;
    ASSERT_LT(sender, static_cast<std::uint32_t>(kNodes));
    EXPECT_EQ(res->seq[0][i] & 0xFFFFU, next[sender]++) << i;
  }
  for (const std::uint32_t n : next) EXPECT_EQ(n, kPerNode);
}

TEST(SimCanBusProcesses, KilledNodeIsReclaimedByTheNextJoin) {
  struct Info {
    std::atomic<std::int32_t> index{-1};
  };
  simtest::Shared<Info> info;
  ASSERT_TRUE(info.ok());
  const std::string name = simtest::unique_name("crash");
  auto a = open_bus(options(name));
  ASSERT_NE(a, nullptr);
  const pid_t child = simtest::spawn([&]() -> int {
    auto b = open_bus(options(name));
    if (!b) return 10;
    info->index.store(static_cast<std::int32_t>(b->node_index()));
    if (b->send(frame(kReadyId, 0)) != CanStatus::kOk) return 11;
    for (;;) pause();  // until killed
  });
  ASSERT_GT(child, 0);
  ASSERT_TRUE(wait_for(*a, kReadyId));
  ASSERT_EQ(::kill(child, SIGKILL), 0);
  EXPECT_EQ(simtest::wait_child(child), 128 + SIGKILL);
  EXPECT_EQ(a->joined_nodes(), 2U);  // the dead node's slot is still taken

  // Frames to the dead node do not disturb anybody.
  ASSERT_EQ(a->send(frame(0x10, 0)), CanStatus::kOk);

  auto c = open_bus(options(name));
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(static_cast<std::int32_t>(c->node_index()), info->index.load());
  EXPECT_EQ(a->joined_nodes(), 2U);
  ASSERT_EQ(a->send(frame(0x11, 1, 0, 7)), CanStatus::kOk);
  hal::CanFrame got;
  ASSERT_EQ(c->receive(got, 0), CanStatus::kOk);  // only frames sent after it joined
  EXPECT_EQ(got.id, 0x11U);
  EXPECT_EQ(c->receive(got, 0), CanStatus::kWouldBlock);
}

TEST(SimCanBusProcesses, ZombieNodeIsReclaimedToo) {
  const std::string name = simtest::unique_name("zombie");
  auto a = open_bus(options(name));
  ASSERT_NE(a, nullptr);
  const pid_t child = simtest::spawn([&]() -> int {
    auto b = open_bus(options(name));
    if (!b) return 10;
    if (b->send(frame(kReadyId, 0)) != CanStatus::kOk) return 11;
    for (;;) pause();
  });
  ASSERT_GT(child, 0);
  ASSERT_TRUE(wait_for(*a, kReadyId));
  ASSERT_EQ(::kill(child, SIGKILL), 0);
  // not reaped yet: wait until it is a zombie (its /proc state says Z), then join
  for (int i = 0; i < 5000; ++i) {
    siginfo_t si{};
    if (::waitid(P_PID, static_cast<id_t>(child), &si, WEXITED | WNOWAIT | WNOHANG) == 0 &&
        si.si_pid == child) {
      break;
    }
    sleep_ms(1);
  }
  auto c = open_bus(options(name));
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(a->joined_nodes(), 2U);
  EXPECT_EQ(simtest::wait_child(child), 128 + SIGKILL);
}

TEST(SimCanBusProcesses, NodeDyingWhileHoldingTheMutexDoesNotBlockTheBus) {
  const std::string name = simtest::unique_name("owner");
  auto a = open_bus(options(name));
  ASSERT_NE(a, nullptr);
  const pid_t child = simtest::spawn([&]() -> int {
    auto b = open_bus(options(name));
    if (!b) return 10;
    b->lock_and_abandon_for_test();
    ::_exit(0);  // dies holding the mutex
  });
  ASSERT_GT(child, 0);
  EXPECT_EQ(simtest::wait_child(child), 0);
  // Every operation recovers the mutex (EOWNERDEAD) and goes on.
  ASSERT_EQ(a->send(frame(0x20, 0)), CanStatus::kOk);
  auto c = open_bus(options(name));
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(a->joined_nodes(), 2U);  // the dead child was reclaimed by c's join
  ASSERT_EQ(a->send(frame(0x21, 0)), CanStatus::kOk);
  hal::CanFrame got;
  ASSERT_EQ(c->receive(got, 0), CanStatus::kOk);
  EXPECT_EQ(got.id, 0x21U);
}

TEST(SimCanBusProcesses, StaleSegmentOfDeadProcessesIsReplaced) {
  const std::string name = simtest::unique_name("stale");
  const pid_t child = simtest::spawn([&]() -> int {
    SimCanBusOptions o = options(name);
    o.fd = false;
    o.nominal_bitrate = 500'000;
    o.timing_model = true;
    auto b = open_bus(o);
    if (!b) return 10;
    if (b->send(frame(0x30, 8)) != CanStatus::kOk) return 11;
    ::raise(SIGKILL);
    return 12;
  });
  ASSERT_GT(child, 0);
  EXPECT_EQ(simtest::wait_child(child), 128 + SIGKILL);
  EXPECT_TRUE(simtest::segment_exists(name));
  // Different settings: accepted, since nobody is left on the old bus.
  std::string err;
  auto a = open_bus(options(name), &err);
  ASSERT_NE(a, nullptr) << err;
  EXPECT_TRUE(a->fd_enabled());
  EXPECT_EQ(a->bit_timing().nominal_bitrate, 1'000'000U);
  EXPECT_FALSE(a->timing_model());
  EXPECT_EQ(a->joined_nodes(), 1U);
  hal::CanFrame got;
  EXPECT_EQ(a->receive(got, 0), CanStatus::kWouldBlock);
  a.reset();
  EXPECT_FALSE(simtest::segment_exists(name));
}

TEST(SimCanBusProcesses, ConcurrentOpenersEndUpOnOneBus) {
  constexpr int kChildren = 6;
  struct Sync {
    std::atomic<int> joined{0};
    std::atomic<int> checked{0};
  };
  simtest::Shared<Sync> sync;
  ASSERT_TRUE(sync.ok());
  int gate[2];
  ASSERT_EQ(::pipe(gate), 0);
  const std::string name = simtest::unique_name("race");
  pid_t children[kChildren];
  for (int k = 0; k < kChildren; ++k) {
    children[k] = simtest::spawn([&]() -> int {
      ::close(gate[1]);
      char c;
      if (::read(gate[0], &c, 1) != 0) return 9;  // released together by EOF
      auto b = open_bus(options(name));
      if (!b) return 10;
      sync->joined.fetch_add(1);
      for (int i = 0; i < 10'000 && sync->joined.load() < kChildren; ++i) sleep_ms(1);
      const std::size_t n = b->joined_nodes();
      sync->checked.fetch_add(1);
      for (int i = 0; i < 10'000 && sync->checked.load() < kChildren; ++i) sleep_ms(1);
      return n == static_cast<std::size_t>(kChildren) ? 0 : 20 + static_cast<int>(n);
    });
    ASSERT_GT(children[k], 0);
  }
  ::close(gate[0]);
  ::close(gate[1]);
  for (const pid_t c : children) EXPECT_EQ(simtest::wait_child(c), 0);
  EXPECT_FALSE(simtest::segment_exists(name));
}

TEST(SimCanBusProcesses, BlockedReceiverWakesWhenVirtualTimeAdvances) {
  struct Sync {
    std::atomic<int> joined{0};
  };
  simtest::Shared<Sync> sync;
  ASSERT_TRUE(sync.ok());
  const std::string name = simtest::unique_name("vwake");
  SimCanBusOptions o = options(name);
  o.virtual_time = true;
  o.timing_model = true;
  auto a = open_bus(o);
  ASSERT_NE(a, nullptr);
  const pid_t child = simtest::spawn([&]() -> int {
    auto b = open_bus(o);
    if (!b) return 10;
    sync->joined.store(1);
    hal::CanFrame got;
    if (b->receive(got, 20'000'000'000LL) != CanStatus::kOk) return 12;
    // sent at 1000000, 8 bytes with an 11-bit id: 135 us on the bus
    if (got.id != 0x123U || got.timestamp_ns != 1'135'000) return 13;
    if (b->bus_time_ns() < 1'135'000) return 14;
    return 0;
  });
  ASSERT_GT(child, 0);
  for (int i = 0; i < 10'000 && sync->joined.load() == 0; ++i) sleep_ms(1);
  ASSERT_EQ(sync->joined.load(), 1);
  ASSERT_TRUE(a->set_virtual_time_ns(1'000'000));
  ASSERT_EQ(a->send(frame(0x123, 8)), CanStatus::kOk);
  sleep_ms(50);  // give the child time to block (the test does not depend on it)
  EXPECT_EQ(a->next_delivery_ns(), 1'135'000);
  ASSERT_TRUE(a->set_virtual_time_ns(1'100'000));  // not delivered yet: the child sleeps on
  sleep_ms(20);
  ASSERT_TRUE(a->set_virtual_time_ns(1'135'000));
  EXPECT_EQ(simtest::wait_child(child), 0);
}

std::int64_t wall_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000LL + ts.tv_nsec;
}

TEST(SimCanBusProcesses, BatchedReceiverWakesOnlyForAWholeBatchAndReadsEveryFrame) {
  struct Sync {
    std::atomic<int> blocked{0};
    std::atomic<int> returned{0};
  };
  simtest::Shared<Sync> sync;
  ASSERT_TRUE(sync.ok());
  const std::string name = simtest::unique_name("batch");
  SimCanBusOptions o = options(name);
  o.virtual_time = true;
  auto a = open_bus(o);
  ASSERT_NE(a, nullptr);
  const pid_t child = simtest::spawn([&]() -> int {
    SimCanBusOptions ob = o;
    ob.wake_batch = 4;
    auto b = open_bus(ob);
    if (!b) return 10;
    sync->blocked.store(1);
    hal::CanFrame got;
    // One wait long enough that only a wake-up can end it in time.
    if (b->receive(got, 20'000'000'000LL) != CanStatus::kOk) return 11;
    sync->returned.store(1);
    if (got.id != 0x100U) return 12;
    for (std::uint32_t id = 0x101; id <= 0x103; ++id) {
      if (b->receive(got, 0) != CanStatus::kOk || got.id != id) return 13;
    }
    return b->receive(got, 0) == CanStatus::kWouldBlock ? 0 : 14;
  });
  ASSERT_GT(child, 0);
  for (int i = 0; i < 10'000 && sync->blocked.load() == 0; ++i) sleep_ms(1);
  ASSERT_EQ(sync->blocked.load(), 1);
  sleep_ms(50);  // the child is asleep in receive()
  for (std::uint32_t id = 0x100; id <= 0x102; ++id)
    ASSERT_EQ(a->send(frame(id, 2)), CanStatus::kOk);
  sleep_ms(200);
  EXPECT_EQ(sync->returned.load(), 0) << "woken before its batch of 4 frames was complete";
  const std::int64_t t0 = wall_ns();
  ASSERT_EQ(a->send(frame(0x103, 2)), CanStatus::kOk);
  EXPECT_EQ(simtest::wait_child(child), 0);
  EXPECT_LT(wall_ns() - t0, 5'000'000'000LL) << "the fourth frame did not wake the receiver";
}

/// The lockstep time master waits with wait_activity(): a frame another node queues (timing
/// model, virtual clock: it is not deliverable yet, so no receive would wake) ends the wait when
/// the master asked for it, and a node leaving ends it too.
TEST(SimCanBusProcesses, TimeMasterWakesWhenAnotherNodeQueuesAFrameOrLeaves) {
  struct Sync {
    std::atomic<int> go{0};
  };
  simtest::Shared<Sync> sync;
  ASSERT_TRUE(sync.ok());
  const std::string name = simtest::unique_name("master");
  SimCanBusOptions o = options(name);
  o.virtual_time = true;
  o.timing_model = true;
  auto master = open_bus(o);
  ASSERT_NE(master, nullptr);
  master->set_wake_on_submit(true);
  const pid_t child = simtest::spawn([&]() -> int {
    auto b = open_bus(o);
    if (!b) return 10;
    sync->go.store(1);
    for (int i = 0; i < 10'000 && sync->go.load() != 2; ++i) sleep_ms(1);
    sleep_ms(50);
    if (b->send(frame(0x181, 8)) != CanStatus::kOk) return 11;
    for (int i = 0; i < 10'000 && sync->go.load() != 3; ++i) sleep_ms(1);
    sleep_ms(50);
    return 0;  // leaves the bus
  });
  ASSERT_GT(child, 0);
  for (int i = 0; i < 10'000 && sync->go.load() != 1; ++i) sleep_ms(1);
  ASSERT_EQ(sync->go.load(), 1);

  std::uint32_t token = master->activity_token();
  ASSERT_EQ(master->next_delivery_ns(), INT64_MAX);
  sync->go.store(2);
  std::int64_t t0 = wall_ns();
  master->wait_activity(token, 20'000'000'000LL);
  EXPECT_LT(wall_ns() - t0, 10'000'000'000LL) << "the queued frame did not end the wait";
  EXPECT_EQ(master->next_delivery_ns(), 135'000);  // 8 bytes, 11-bit id at 1 Mbit/s

  token = master->activity_token();
  sync->go.store(3);
  t0 = wall_ns();
  master->wait_activity(token, 20'000'000'000LL);
  EXPECT_LT(wall_ns() - t0, 10'000'000'000LL) << "the departure did not end the wait";
  EXPECT_EQ(simtest::wait_child(child), 0);

  // Without the request a queued frame does not wake the master: the wait runs its time.
  master->set_wake_on_submit(false);
  auto other = open_bus(o);
  ASSERT_NE(other, nullptr);
  token = master->activity_token();
  ASSERT_EQ(other->send(frame(0x182, 8)), CanStatus::kOk);
  t0 = wall_ns();
  master->wait_activity(token, 100'000'000);
  EXPECT_GE(wall_ns() - t0, 100'000'000);
}

}  // namespace

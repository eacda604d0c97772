// User-space CAN bus: semantics within one process (several nodes of one process behave exactly
// like nodes of different processes: a node is a SimCanBus object).
#include <gtest/gtest.h>

#include <climits>
#include <cstdint>
#include <string>
#include <vector>

#include "sim_test_util.hpp"

namespace {

using hal::CanStatus;
using hal_linux::SimCanBus;
using hal_linux::SimCanBusOptions;
using simtest::frame;
using simtest::open_bus;
using simtest::options;

constexpr std::uint8_t kExt = hal::kCanExtended;
constexpr std::uint8_t kFd = hal::kCanFd;
constexpr std::uint8_t kBrs = hal::kCanBrs;

TEST(SimCanBusOptions, NamesAreChecked) {
  const char* bad[] = {"",     "a/b", "a b",
                       "bus!", "x\n", "abcdefghijklmnopqrstuvwxyz0123456"};  // 33 characters
  for (const char* name : bad) {
    std::string err;
    SimCanBusOptions o = options(name);
    EXPECT_EQ(SimCanBus::open(o, &err), nullptr) << name;
    EXPECT_NE(err.find("invalid bus name"), std::string::npos) << err;
  }
  // 32 characters from the allowed set are fine.
  const std::string ok =
      "A.b_c-" + std::to_string(::getpid()) + "-0123456789abcdefghijklmnopqrstuvwxyz";
  const std::string name32 = ok.substr(0, 32);
  ASSERT_EQ(name32.size(), 32U);
  std::string err;
  auto bus = SimCanBus::open(options(name32), &err);
  ASSERT_NE(bus, nullptr) << err;
  EXPECT_STREQ(bus->name(), ("sim:" + name32).c_str());
}

TEST(SimCanBusOptions, RangesAreChecked) {
  const std::string name = simtest::unique_name("opt");
  struct Case {
    SimCanBusOptions o;
    const char* word;
  };
  std::vector<Case> cases;
  SimCanBusOptions o = options(name);
  o.nominal_bitrate = 0;
  cases.push_back({o, "nominal_bitrate"});
  o = options(name);
  o.nominal_bitrate = 2'000'000;
  cases.push_back({o, "nominal_bitrate"});
  o = options(name);
  o.data_bitrate = 500'000;  // below the nominal rate
  cases.push_back({o, "data_bitrate"});
  o = options(name);
  o.ring_slots = 1000;  // not a power of two
  cases.push_back({o, "ring_slots"});
  o = options(name);
  o.max_nodes = 65;
  cases.push_back({o, "max_nodes"});
  o = options(name);
  o.tx_queue_depth = 0;
  cases.push_back({o, "tx_queue_depth"});
  o = options(name);
  o.receive_spin_ns = -1;
  cases.push_back({o, "receive_spin_ns"});
  o = options(name);
  o.wake_batch = 0;
  cases.push_back({o, "wake_batch"});
  o = options(name);
  o.wake_batch = o.ring_slots / 2U + 1U;  // a batch the ring could never hold beside the next
  cases.push_back({o, "wake_batch"});
  for (const Case& c : cases) {
    std::string err;
    EXPECT_EQ(SimCanBus::open(c.o, &err), nullptr) << c.word;
    EXPECT_NE(err.find(c.word), std::string::npos) << err;
  }
  EXPECT_FALSE(simtest::segment_exists(name));
  // The data bit rate of a classical bus is not looked at.
  o = options(name);
  o.fd = false;
  o.data_bitrate = 0;
  auto bus = open_bus(o);
  ASSERT_NE(bus, nullptr);
  EXPECT_FALSE(bus->fd_enabled());
  EXPECT_EQ(bus->bit_timing().nominal_bitrate, 1'000'000U);
  EXPECT_EQ(bus->bit_timing().data_bitrate, 0U);
}

TEST(SimCanBus, LastNodeToLeaveRemovesTheSegment) {
  const std::string name = simtest::unique_name("unlink");
  auto a = open_bus(options(name));
  ASSERT_NE(a, nullptr);
  EXPECT_TRUE(simtest::segment_exists(name));
  auto b = open_bus(options(name));
  ASSERT_NE(b, nullptr);
  EXPECT_EQ(a->joined_nodes(), 2U);
  EXPECT_NE(a->node_index(), b->node_index());
  b.reset();
  EXPECT_TRUE(simtest::segment_exists(name));
  EXPECT_EQ(a->joined_nodes(), 1U);
  a.reset();
  EXPECT_FALSE(simtest::segment_exists(name));
  // And a new bus of that name starts afresh.
  auto c = open_bus(options(name));
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->joined_nodes(), 1U);
}

TEST(SimCanBus, FullNodeTableRefusesTheNextJoiner) {
  const std::string name = simtest::unique_name("full");
  SimCanBusOptions o = options(name);
  o.max_nodes = 2;
  auto a = open_bus(o);
  auto b = open_bus(o);
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  std::string err;
  EXPECT_EQ(SimCanBus::open(o, &err), nullptr);
  EXPECT_NE(err.find("bus full (2 nodes)"), std::string::npos) << err;
  b.reset();
  EXPECT_NE(open_bus(o), nullptr);  // a slot is free again
}

TEST(SimCanBus, NonBlockingAndTimedReceiveOnAnEmptyBus) {
  const std::string name = simtest::unique_name("empty");
  auto a = open_bus(options(name));
  ASSERT_NE(a, nullptr);
  hal::CanFrame f;
  EXPECT_EQ(a->receive(f, 0), CanStatus::kWouldBlock);
  EXPECT_EQ(a->receive(f, 2'000'000), CanStatus::kTimeout);
  EXPECT_EQ(a->counters().rx_frames, 0U);
}

TEST(SimCanBus, OwnFramesEchoedOnlyWhenAsked) {
  const std::string name = simtest::unique_name("echo");
  SimCanBusOptions oa = options(name);
  oa.receive_own = true;
  auto a = open_bus(oa);
  auto b = open_bus(options(name));
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);

  const hal::CanFrame fa = frame(0x123, 4, 0, 0x10);
  ASSERT_EQ(a->send(fa), CanStatus::kOk);
  hal::CanFrame got;
  ASSERT_EQ(a->receive(got, 0), CanStatus::kOk);  // own echo
  EXPECT_TRUE(simtest::same_frame(got, fa));
  ASSERT_EQ(b->receive(got, 0), CanStatus::kOk);
  EXPECT_TRUE(simtest::same_frame(got, fa));

  const hal::CanFrame fb = frame(0x1ABCDEF, 8, kExt, 0x20);
  ASSERT_EQ(b->send(fb), CanStatus::kOk);
  EXPECT_EQ(b->receive(got, 0), CanStatus::kWouldBlock);  // no echo for b
  ASSERT_EQ(a->receive(got, 0), CanStatus::kOk);
  EXPECT_TRUE(simtest::same_frame(got, fb));
  EXPECT_EQ(a->receive(got, 0), CanStatus::kWouldBlock);

  EXPECT_EQ(a->counters().tx_frames, 1U);
  EXPECT_EQ(a->counters().rx_frames, 2U);  // own echo + b's frame
  EXPECT_EQ(b->counters().tx_frames, 1U);
  EXPECT_EQ(b->counters().rx_frames, 1U);
}

TEST(SimCanBus, AcceptanceFiltersPerNode) {
  const std::string name = simtest::unique_name("filt");
  auto a = open_bus(options(name));
  auto b = open_bus(options(name));
  auto c = open_bus(options(name));  // no filters: sees everything
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  ASSERT_NE(c, nullptr);

  hal::CanFilter f1;  // standard 0x120..0x12F
  f1.id = 0x120;
  f1.mask = 0x7F0;
  hal::CanFilter f2;  // exactly extended 0x1ABCDE
  f2.id = 0x1ABCDE;
  f2.mask = 0x1FFFFFFF;
  f2.extended = true;
  hal::CanFilter f3;  // low nibble 5, either kind
  f3.id = 0x5;
  f3.mask = 0xF;
  f3.match_kind = false;
  const hal::CanFilter filters[] = {f1, f2, f3};
  ASSERT_EQ(b->set_filters(filters), CanStatus::kOk);

  struct Sent {
    std::uint32_t id;
    std::uint8_t flags;
    bool passes;  // by hand from the three filters
  };
  const Sent sent[] = {
      {0x123, 0, true},         // f1: 0x123 & 0x7F0 = 0x120
      {0x133, 0, false},        // f1: 0x130; f3: nibble 3
      {0x125, kExt, true},      // f1 is for standard ids; f3: nibble 5
      {0x1ABCDE, kExt, true},   // f2
      {0x1ABCDF, kExt, false},  // f2: differs; f3: nibble F
      {0x0A5, 0, true},         // f3
  };
  for (const Sent& s : sent) ASSERT_EQ(a->send(frame(s.id, 2, s.flags)), CanStatus::kOk);

  hal::CanFrame got;
  for (const Sent& s : sent) {
    if (!s.passes) continue;
    ASSERT_EQ(b->receive(got, 0), CanStatus::kOk);
    EXPECT_EQ(got.id, s.id);
    EXPECT_EQ(got.extended(), (s.flags & kExt) != 0);
  }
  EXPECT_EQ(b->receive(got, 0), CanStatus::kWouldBlock);
  EXPECT_EQ(b->counters().rx_filtered, 2U);
  EXPECT_EQ(b->counters().rx_frames, 4U);
  for (const Sent& s : sent) {
    ASSERT_EQ(c->receive(got, 0), CanStatus::kOk);
    EXPECT_EQ(got.id, s.id);
  }
  EXPECT_EQ(c->counters().rx_filtered, 0U);

  // An empty set accepts everything again.
  ASSERT_EQ(b->set_filters({}), CanStatus::kOk);
  ASSERT_EQ(a->send(frame(0x133, 0)), CanStatus::kOk);
  ASSERT_EQ(b->receive(got, 0), CanStatus::kOk);
  EXPECT_EQ(got.id, 0x133U);

  // Too many filters are refused and the old set stays.
  std::vector<hal::CanFilter> many(hal_linux::kSimMaxFilters + 1, f1);
  EXPECT_EQ(b->set_filters(many), CanStatus::kIoError);
  ASSERT_EQ(a->send(frame(0x7FF, 0)), CanStatus::kOk);
  EXPECT_EQ(b->receive(got, 0), CanStatus::kOk);
}

TEST(SimCanBus, ReaderThatFallsBehindCountsOverrunsAndReadsOn) {
  const std::string name = simtest::unique_name("ovr");
  SimCanBusOptions o = options(name);
  o.ring_slots = 16;
  auto a = open_bus(o);
  auto b = open_bus(o);
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  for (std::uint8_t i = 0; i < 40; ++i) ASSERT_EQ(a->send(frame(0x100, 1, 0, i)), CanStatus::kOk);
  // 16 slots: frames 0..15 are kept, 40 - 16 = 24 are lost and counted.
  hal::CanFrame got;
  for (std::uint8_t i = 0; i < 16; ++i) {
    ASSERT_EQ(b->receive(got, 0), CanStatus::kOk);
    EXPECT_EQ(got.data[0], i);
  }
  EXPECT_EQ(b->receive(got, 0), CanStatus::kWouldBlock);
  EXPECT_EQ(b->counters().rx_overruns, 24U);
  EXPECT_EQ(b->counters().rx_frames, 16U);
  // Room again: the next frames arrive.
  for (std::uint8_t i = 40; i < 43; ++i) ASSERT_EQ(a->send(frame(0x100, 1, 0, i)), CanStatus::kOk);
  for (std::uint8_t i = 40; i < 43; ++i) {
    ASSERT_EQ(b->receive(got, 0), CanStatus::kOk);
    EXPECT_EQ(got.data[0], i);
  }
  EXPECT_EQ(b->counters().rx_overruns, 24U);
  EXPECT_EQ(a->counters().tx_frames, 43U);
  EXPECT_EQ(a->counters().tx_dropped, 0U);
}

TEST(SimCanBus, JoinerWithOtherSettingsIsRefusedAndNothingChanges) {
  const std::string name = simtest::unique_name("mis");
  auto a = open_bus(options(name));  // fd, 1 Mbit/s / 5 Mbit/s, no timing model, real clock
  ASSERT_NE(a, nullptr);
  struct Case {
    SimCanBusOptions o;
    const char* text;
  };
  std::vector<Case> cases;
  SimCanBusOptions o = options(name);
  o.fd = false;
  cases.push_back({o, "fd: bus has on, requested off"});
  o = options(name);
  o.nominal_bitrate = 500'000;
  cases.push_back({o, "nominal_bitrate: bus has 1000000, requested 500000"});
  o = options(name);
  o.data_bitrate = 2'000'000;
  cases.push_back({o, "data_bitrate: bus has 5000000, requested 2000000"});
  o = options(name);
  o.timing_model = true;
  cases.push_back({o, "timing_model: bus has off, requested on"});
  o = options(name);
  o.virtual_time = true;
  cases.push_back({o, "clock: bus has real, requested virtual"});
  o = options(name);
  o.ring_slots = 1024;
  cases.push_back({o, "ring_slots: bus has 4096, requested 1024"});
  for (const Case& c : cases) {
    std::string err;
    EXPECT_EQ(SimCanBus::open(c.o, &err), nullptr) << c.text;
    EXPECT_NE(err.find(c.text), std::string::npos) << err;
  }
  EXPECT_EQ(a->joined_nodes(), 1U);
  EXPECT_TRUE(a->fd_enabled());
  EXPECT_EQ(a->bit_timing().nominal_bitrate, 1'000'000U);
  EXPECT_EQ(a->bit_timing().data_bitrate, 5'000'000U);
  EXPECT_FALSE(a->timing_model());
  EXPECT_FALSE(a->virtual_time());
  // A joiner with the same settings still gets in; per-node options may differ.
  o = options(name);
  o.receive_own = true;
  o.tx_queue_depth = 3;
  auto b = open_bus(o);
  ASSERT_NE(b, nullptr);
  ASSERT_EQ(b->send(frame(0x10, 0)), CanStatus::kOk);
  hal::CanFrame got;
  EXPECT_EQ(a->receive(got, 0), CanStatus::kOk);
}

TEST(SimCanBus, InvalidFramesAndFdOnAClassicalBusAreRefused) {
  const std::string name = simtest::unique_name("inv");
  auto a = open_bus(options(name));
  auto b = open_bus(options(name));
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  EXPECT_EQ(a->send(frame(0x800, 0)), CanStatus::kInvalidFrame);             // 12-bit id
  EXPECT_EQ(a->send(frame(0x20000000, 0, kExt)), CanStatus::kInvalidFrame);  // 30-bit id
  EXPECT_EQ(a->send(frame(0x100, 9)), CanStatus::kInvalidFrame);             // classical > 8
  EXPECT_EQ(a->send(frame(0x100, 13, kFd)), CanStatus::kInvalidFrame);       // no FD length
  EXPECT_EQ(a->send(frame(0x100, 8, kBrs)), CanStatus::kInvalidFrame);       // BRS w/o FD
  EXPECT_EQ(a->send(frame(0x100, 0, kFd | hal::kCanRtr)), CanStatus::kInvalidFrame);
  EXPECT_EQ(a->send(frame(0x100, 12, kFd | kBrs)), CanStatus::kOk);  // fine on an FD bus
  EXPECT_EQ(a->counters().tx_frames, 1U);
  hal::CanFrame got;
  ASSERT_EQ(b->receive(got, 0), CanStatus::kOk);
  EXPECT_EQ(got.len, 12U);
  EXPECT_EQ(b->receive(got, 0), CanStatus::kWouldBlock);

  const std::string cname = simtest::unique_name("cls");
  SimCanBusOptions o = options(cname);
  o.fd = false;
  auto c = open_bus(o);
  auto d = open_bus(o);
  ASSERT_NE(c, nullptr);
  ASSERT_NE(d, nullptr);
  EXPECT_FALSE(c->fd_enabled());
  EXPECT_EQ(c->send(frame(0x100, 8, kFd)), CanStatus::kFdNotEnabled);
  EXPECT_EQ(c->send(frame(0x100, 64, kFd | kBrs)), CanStatus::kFdNotEnabled);
  EXPECT_EQ(c->send(frame(0x100, 9)), CanStatus::kInvalidFrame);
  EXPECT_EQ(c->send(frame(0x1FFFFFFF, 8, kExt)), CanStatus::kOk);
  EXPECT_EQ(c->send(frame(0x100, 4, hal::kCanRtr)), CanStatus::kOk);
  EXPECT_EQ(c->counters().tx_frames, 2U);
  ASSERT_EQ(d->receive(got, 0), CanStatus::kOk);
  EXPECT_EQ(got.id, 0x1FFFFFFFU);
  ASSERT_EQ(d->receive(got, 0), CanStatus::kOk);
  EXPECT_TRUE(got.rtr());
  EXPECT_EQ(got.len, 4U);
  EXPECT_EQ(d->receive(got, 0), CanStatus::kWouldBlock);
}

// ------------------------------------------------------------------------------------------
// Clocks and the timing model

SimCanBusOptions virtual_options(const std::string& name, bool timing) {
  SimCanBusOptions o = options(name);
  o.virtual_time = true;
  o.timing_model = timing;
  return o;
}

TEST(SimCanBusTime, ModelOffDeliversAtSendTimeOnTheVirtualClock) {
  const std::string name = simtest::unique_name("off");
  auto a = open_bus(virtual_options(name, false));
  auto b = open_bus(virtual_options(name, false));
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  EXPECT_EQ(b->bus_time_ns(), 0);
  ASSERT_TRUE(a->set_virtual_time_ns(12'345));
  EXPECT_EQ(b->bus_time_ns(), 12'345);
  ASSERT_EQ(a->send(frame(0x100, 8)), CanStatus::kOk);
  EXPECT_EQ(a->next_delivery_ns(), INT64_MAX);  // nothing pending: delivered at once
  hal::CanFrame got;
  ASSERT_EQ(b->receive(got, 0), CanStatus::kOk);
  EXPECT_EQ(got.timestamp_ns, 12'345);
  ASSERT_TRUE(b->set_virtual_time_ns(20'000));  // any node may set the time
  ASSERT_EQ(a->send(frame(0x1FFFFFFF, 64, kExt | kFd | kBrs)), CanStatus::kOk);
  ASSERT_EQ(b->receive(got, 0), CanStatus::kOk);
  EXPECT_EQ(got.timestamp_ns, 20'000);
}

TEST(SimCanBusTime, ModelOffDeliversAtSendTimeOnTheRealClock) {
  const std::string name = simtest::unique_name("offr");
  auto a = open_bus(options(name));
  auto b = open_bus(options(name));
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  const std::int64_t before = hal_linux::monotonic_ns();
  ASSERT_EQ(a->send(frame(0x100, 8)), CanStatus::kOk);
  const std::int64_t after = hal_linux::monotonic_ns();
  hal::CanFrame got;
  ASSERT_EQ(b->receive(got, 0), CanStatus::kOk);
  EXPECT_GE(got.timestamp_ns, before);
  EXPECT_LE(got.timestamp_ns, after);
  EXPECT_FALSE(a->set_virtual_time_ns(after + 1'000'000));  // not a virtual bus
  EXPECT_GE(a->bus_time_ns(), after);
}

TEST(SimCanBusTime, VirtualTimeNeverGoesBackwards) {
  const std::string name = simtest::unique_name("mono");
  auto a = open_bus(virtual_options(name, true));
  auto b = open_bus(virtual_options(name, true));
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  EXPECT_TRUE(a->set_virtual_time_ns(100));
  EXPECT_FALSE(a->set_virtual_time_ns(50));
  EXPECT_EQ(a->bus_time_ns(), 100);
  EXPECT_EQ(b->bus_time_ns(), 100);
  EXPECT_TRUE(a->set_virtual_time_ns(100));
  EXPECT_EQ(a->next_delivery_ns(), INT64_MAX);
}

// Worst-case durations by hand (can_timing.hpp formulas) at 1 Mbit/s nominal, 5 Mbit/s data:
//  classical 11-bit, 8 bytes: 47 + 64 + floor((34 + 64 - 1) / 4) = 47 + 64 + 24 = 135 bits
//  classical 29-bit, 8 bytes: 67 + 64 + floor((54 + 64 - 1) / 4) = 67 + 64 + 29 = 160 bits
//  classical 11-bit, 0 bytes: 47 + floor(33 / 4) = 55 bits; a remote frame with DLC 8 sends no
//    data: also 55 bits
//  FD 11-bit, 64 bytes, BRS: arbitration 17 + trailer 12 nominal bits, data phase
//    5 + 512 + 4 + 21 + ceil(25 / 4) + 1 = 550 bits; dynamic stuff floor((17 + 5 + 512 - 1) / 4)
//    = 133, of those floor(16 / 4) = 4 nominal: 33 nominal bits (33000 ns) + 679 data bits at
//    5 Mbit/s (135800 ns) = 168800 ns
//  FD 11-bit, 64 bytes, no BRS: 17 + 12 + 550 + 133 = 712 bits = 712000 ns
//  FD 29-bit, 8 bytes, BRS: data phase 5 + 64 + 4 + 17 + ceil(21 / 4) + 1 = 97 bits; stuff
//    floor((36 + 5 + 64 - 1) / 4) = 26, of those floor(35 / 4) = 8 nominal: 36 + 12 + 8 = 56
//    nominal bits (56000 ns) + 97 + 18 = 115 data bits (23000 ns) = 79000 ns
struct DurationCase {
  hal::CanFrame f;
  std::int64_t ns;
};

std::vector<DurationCase> duration_cases() {
  return {
      {frame(0x100, 8), 135'000},
      {frame(0x1234567, 8, kExt), 160'000},
      {frame(0x100, 0), 55'000},
      {frame(0x100, 8, hal::kCanRtr), 55'000},
      {frame(0x100, 64, kFd | kBrs), 168'800},
      {frame(0x100, 64, kFd), 712'000},
      {frame(0x1234567, 8, kExt | kFd | kBrs), 79'000},
  };
}

TEST(SimCanBusTime, DurationHelperMatchesHandValues) {
  hal::CanBitTiming t;
  t.nominal_bitrate = 1'000'000;
  t.data_bitrate = 5'000'000;
  for (const DurationCase& c : duration_cases()) {
    EXPECT_EQ(hal_linux::sim_can_frame_duration_ns(c.f, t), c.ns) << c.f.id << " " << +c.f.len;
  }
}

TEST(SimCanBusTime, ModelOnFramesTakeTheirWorstCaseDuration) {
  const std::string name = simtest::unique_name("dur");
  auto a = open_bus(virtual_options(name, true));
  auto b = open_bus(virtual_options(name, true));
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  std::int64_t t = 1'000;
  hal::CanFrame got;
  for (const DurationCase& c : duration_cases()) {
    ASSERT_TRUE(a->set_virtual_time_ns(t));
    ASSERT_EQ(a->send(c.f), CanStatus::kOk);
    EXPECT_EQ(a->next_delivery_ns(), t + c.ns);
    EXPECT_EQ(b->receive(got, 0), CanStatus::kWouldBlock);
    ASSERT_TRUE(a->set_virtual_time_ns(t + c.ns - 1));  // on the bus, not complete yet
    EXPECT_EQ(b->receive(got, 0), CanStatus::kWouldBlock);
    EXPECT_EQ(b->next_delivery_ns(), t + c.ns);
    ASSERT_TRUE(a->set_virtual_time_ns(t + c.ns));
    ASSERT_EQ(b->receive(got, 0), CanStatus::kOk);
    EXPECT_TRUE(simtest::same_frame(got, c.f));
    EXPECT_EQ(got.timestamp_ns, t + c.ns) << c.f.id << " " << +c.f.len;
    EXPECT_EQ(a->next_delivery_ns(), INT64_MAX);
    t += c.ns + 10'000;
  }
}

/// Step virtual time from one delivery to the next (as a lockstep master does) until idle and
/// return the frames b received, with their timestamps.
std::vector<hal::CanFrame> run_bus(SimCanBus& master, SimCanBus& rx,
                                   std::vector<std::int64_t>* steps = nullptr) {
  std::vector<hal::CanFrame> out;
  for (int guard = 0; guard < 100; ++guard) {
    const std::int64_t next = master.next_delivery_ns();
    if (next == INT64_MAX) break;
    if (steps != nullptr) steps->push_back(next);
    if (!master.set_virtual_time_ns(next)) break;
    hal::CanFrame f;
    while (rx.receive(f, 0) == CanStatus::kOk) out.push_back(f);
  }
  return out;
}

TEST(SimCanBusTime, BackToBackFramesQueue) {
  const std::string name = simtest::unique_name("b2b");
  auto a = open_bus(virtual_options(name, true));
  auto b = open_bus(virtual_options(name, true));
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  ASSERT_TRUE(a->set_virtual_time_ns(1'000));
  for (std::uint8_t i = 0; i < 3; ++i) ASSERT_EQ(a->send(frame(0x100, 8, 0, i)), CanStatus::kOk);
  std::vector<std::int64_t> steps;
  const auto got = run_bus(*a, *b, &steps);
  // 135000 ns each, starting at 1000: 136000, 271000, 406000.
  ASSERT_EQ(got.size(), 3U);
  const std::int64_t expect[] = {136'000, 271'000, 406'000};
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(got[i].data[0], i);
    EXPECT_EQ(got[i].timestamp_ns, expect[i]);
  }
  EXPECT_EQ(steps, std::vector<std::int64_t>(std::begin(expect), std::end(expect)));
}

TEST(SimCanBusTime, ArbitrationKeyFollowsTheArbitrationField) {
  using hal_linux::sim_can_arbitration_key;
  // standard 0x100: 0x100 << 21 = 0x20000000; its remote frame sets bit 20
  EXPECT_EQ(sim_can_arbitration_key(frame(0x100, 0)), 0x20000000U);
  EXPECT_EQ(sim_can_arbitration_key(frame(0x100, 0, hal::kCanRtr)), 0x20100000U);
  // extended 0x100 << 18: base 0x100, SRR and IDE set: 0x20000000 | 0x100000 | 0x80000
  EXPECT_EQ(sim_can_arbitration_key(frame(0x100U << 18, 0, kExt)), 0x20180000U);
  // extended 0x0FF << 18 | 0x3FFFF: 0x1FE00000 | 0x180000 | 0x7FFFE = 0x1FFFFFFE
  EXPECT_EQ(sim_can_arbitration_key(frame((0x0FFU << 18) | 0x3FFFFU, 0, kExt)), 0x1FFFFFFEU);
  // an FD frame sends the dominant RRS bit where a remote frame has RTR
  EXPECT_EQ(sim_can_arbitration_key(frame(0x100, 8, kFd)), 0x20000000U);
}

TEST(SimCanBusTime, LowerIdWinsAmongFramesQueuedAtTheSameInstant) {
  const std::string name = simtest::unique_name("arb1");
  auto a = open_bus(virtual_options(name, true));
  auto b = open_bus(virtual_options(name, true));
  auto c = open_bus(virtual_options(name, true));
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  ASSERT_NE(c, nullptr);
  ASSERT_EQ(a->send(frame(0x300, 8)), CanStatus::kOk);  // sent first, higher id
  ASSERT_EQ(b->send(frame(0x100, 8)), CanStatus::kOk);
  const auto got = run_bus(*a, *c);
  ASSERT_EQ(got.size(), 2U);
  EXPECT_EQ(got[0].id, 0x100U);
  EXPECT_EQ(got[0].timestamp_ns, 135'000);
  EXPECT_EQ(got[1].id, 0x300U);
  EXPECT_EQ(got[1].timestamp_ns, 270'000);
}

TEST(SimCanBusTime, LowerIdWinsWhenTheBusFreesUp) {
  const std::string name = simtest::unique_name("arb2");
  auto a = open_bus(virtual_options(name, true));
  auto b = open_bus(virtual_options(name, true));
  auto c = open_bus(virtual_options(name, true));
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  ASSERT_NE(c, nullptr);
  ASSERT_EQ(a->send(frame(0x050, 8)), CanStatus::kOk);  // X at 0: on the bus until 135000
  ASSERT_TRUE(a->set_virtual_time_ns(10'000));
  ASSERT_EQ(a->send(frame(0x400, 8)), CanStatus::kOk);  // H at 10000
  ASSERT_TRUE(a->set_virtual_time_ns(20'000));
  ASSERT_EQ(b->send(frame(0x200, 8)), CanStatus::kOk);  // L at 20000, later than H
  const auto got = run_bus(*a, *c);
  ASSERT_EQ(got.size(), 3U);
  EXPECT_EQ(got[0].id, 0x050U);
  EXPECT_EQ(got[0].timestamp_ns, 135'000);
  EXPECT_EQ(got[1].id, 0x200U);  // both waited for X; L has priority
  EXPECT_EQ(got[1].timestamp_ns, 270'000);
  EXPECT_EQ(got[2].id, 0x400U);
  EXPECT_EQ(got[2].timestamp_ns, 405'000);
}

TEST(SimCanBusTime, StandardBeatsExtendedOnEqualBaseId) {
  const std::string name = simtest::unique_name("arb3");
  auto a = open_bus(virtual_options(name, true));
  auto b = open_bus(virtual_options(name, true));
  auto c = open_bus(virtual_options(name, true));
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  ASSERT_NE(c, nullptr);
  // round 1: extended with base 0x100 (sent first) against standard 0x100
  ASSERT_EQ(a->send(frame((0x100U << 18) | 1U, 8, kExt)), CanStatus::kOk);
  ASSERT_EQ(b->send(frame(0x100, 8)), CanStatus::kOk);
  auto got = run_bus(*a, *c);
  ASSERT_EQ(got.size(), 2U);
  EXPECT_FALSE(got[0].extended());
  EXPECT_EQ(got[0].timestamp_ns, 135'000);
  EXPECT_TRUE(got[1].extended());
  EXPECT_EQ(got[1].timestamp_ns, 135'000 + 160'000);
  // round 2: an extended id with base 0x0FF beats standard 0x100 (base compared first)
  ASSERT_TRUE(a->set_virtual_time_ns(1'000'000));
  ASSERT_EQ(b->send(frame(0x100, 8)), CanStatus::kOk);
  ASSERT_EQ(a->send(frame((0x0FFU << 18) | 0x3FFFFU, 8, kExt)), CanStatus::kOk);
  got = run_bus(*a, *c);
  ASSERT_EQ(got.size(), 2U);
  EXPECT_TRUE(got[0].extended());
  EXPECT_EQ(got[0].timestamp_ns, 1'000'000 + 160'000);
  EXPECT_EQ(got[1].id, 0x100U);
  EXPECT_EQ(got[1].timestamp_ns, 1'000'000 + 160'000 + 135'000);
}

TEST(SimCanBusTime, QueuedFramesOfOneNodeByPriorityOrInFifoOrder) {
  const std::string name = simtest::unique_name("arb4");
  SimCanBusOptions fifo = virtual_options(name, true);
  fifo.tx_fifo = true;
  auto a = open_bus(virtual_options(name, true));  // priority order (default)
  auto f = open_bus(fifo);
  auto c = open_bus(virtual_options(name, true));
  ASSERT_NE(a, nullptr);
  ASSERT_NE(f, nullptr);
  ASSERT_NE(c, nullptr);
  ASSERT_EQ(a->send(frame(0x300, 8)), CanStatus::kOk);
  ASSERT_EQ(a->send(frame(0x100, 8)), CanStatus::kOk);
  auto got = run_bus(*a, *c);
  ASSERT_EQ(got.size(), 2U);
  EXPECT_EQ(got[0].id, 0x100U);
  EXPECT_EQ(got[1].id, 0x300U);

  ASSERT_TRUE(a->set_virtual_time_ns(1'000'000));
  ASSERT_EQ(f->send(frame(0x300, 8)), CanStatus::kOk);
  ASSERT_EQ(f->send(frame(0x100, 8)), CanStatus::kOk);
  ASSERT_EQ(a->send(frame(0x200, 8)), CanStatus::kOk);
  got = run_bus(*a, *c);
  // FIFO node: only its oldest frame (0x300) contends, so 0x200 of a goes first; then 0x300,
  // then 0x100.
  ASSERT_EQ(got.size(), 3U);
  EXPECT_EQ(got[0].id, 0x200U);
  EXPECT_EQ(got[1].id, 0x300U);
  EXPECT_EQ(got[2].id, 0x100U);
  EXPECT_EQ(got[2].timestamp_ns, 1'000'000 + 3 * 135'000);
}

TEST(SimCanBusTime, FullTransmitQueueRefusesAndCounts) {
  const std::string name = simtest::unique_name("txq");
  SimCanBusOptions o = virtual_options(name, true);
  o.tx_queue_depth = 4;
  auto a = open_bus(o);
  auto b = open_bus(virtual_options(name, true));
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  for (int i = 0; i < 4; ++i) ASSERT_EQ(a->send(frame(0x100, 8)), CanStatus::kOk);
  EXPECT_EQ(a->send(frame(0x100, 8)), CanStatus::kWouldBlock);
  EXPECT_EQ(a->counters().tx_frames, 4U);
  EXPECT_EQ(a->counters().tx_dropped, 1U);
  // Once the first frame has won the bus, its slot is free again.
  ASSERT_TRUE(a->set_virtual_time_ns(1));
  EXPECT_EQ(a->send(frame(0x100, 8)), CanStatus::kOk);
  EXPECT_EQ(a->send(frame(0x100, 8)), CanStatus::kWouldBlock);
  EXPECT_EQ(a->counters().tx_dropped, 2U);
  EXPECT_EQ(run_bus(*a, *b).size(), 5U);
}

TEST(SimCanBusTime, LeavingNodesQueuedFramesStillGoOut) {
  // What send() accepted goes on the bus even when its sender leaves before it has won the bus
  // (a CAN controller transmits its buffers; SocketCAN sends what a closed socket queued): the
  // leaving node counts as gone at once and receives nothing more, its slot is freed with its
  // last frame.
  const std::string name = simtest::unique_name("leave");
  SimCanBusOptions o = virtual_options(name, true);
  o.max_nodes = 3;
  o.receive_own = true;  // the leaving sender would get its own frames back if it still counted
  auto a = open_bus(o);
  auto b = open_bus(o);
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  ASSERT_EQ(b->send(frame(0x100, 8)), CanStatus::kOk);
  ASSERT_EQ(b->send(frame(0x101, 8)), CanStatus::kOk);
  ASSERT_TRUE(a->set_virtual_time_ns(1));  // 0x100 wins and is on the bus, 0x101 waits
  b.reset();
  EXPECT_EQ(a->joined_nodes(), 1U);
  // the draining slot is still taken: a third node gets the last free one, a fourth none
  auto c = open_bus(o);
  ASSERT_NE(c, nullptr);
  std::string error;
  EXPECT_EQ(SimCanBus::open(o, &error), nullptr);
  EXPECT_NE(error.find("bus full"), std::string::npos) << error;
  const auto got = run_bus(*a, *a);
  ASSERT_EQ(got.size(), 2U);
  EXPECT_EQ(got[0].id, 0x100U);
  EXPECT_EQ(got[0].timestamp_ns, 135'000);  // sent at t = 0: 135 us each, back to back
  EXPECT_EQ(got[1].id, 0x101U);
  EXPECT_EQ(got[1].timestamp_ns, 270'000);
  hal::CanFrame late;  // c joined after 0x100 had won the bus: it sees 0x101 only
  ASSERT_EQ(c->receive(late, 0), CanStatus::kOk);
  EXPECT_EQ(late.id, 0x101U);
  EXPECT_EQ(c->receive(late, 0), CanStatus::kWouldBlock);
  EXPECT_EQ(a->joined_nodes(), 2U);
  // delivered: the slot is free again
  auto d = open_bus(o);
  EXPECT_NE(d, nullptr);
  EXPECT_EQ(a->joined_nodes(), 3U);
}

TEST(SimCanBusTime, LastNodeLeavingRetiresTheBusWithItsQueuedFrames) {
  const std::string name = simtest::unique_name("leave-last");
  {
    auto a = open_bus(virtual_options(name, true));
    ASSERT_NE(a, nullptr);
    ASSERT_EQ(a->send(frame(0x100, 8)), CanStatus::kOk);
  }  // nobody left to hear it: the bus goes with it
  auto b = open_bus(virtual_options(name, true));
  ASSERT_NE(b, nullptr);
  EXPECT_EQ(b->joined_nodes(), 1U);
  EXPECT_EQ(b->next_delivery_ns(), INT64_MAX);
}

TEST(SimCanBusTime, ModelOnRealClockFramesArriveAfterTheirDuration) {
  const std::string name = simtest::unique_name("real");
  SimCanBusOptions o = options(name);
  o.timing_model = true;
  auto a = open_bus(o);
  auto b = open_bus(o);
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  const std::int64_t before = hal_linux::monotonic_ns();
  for (std::uint8_t i = 0; i < 3; ++i) ASSERT_EQ(a->send(frame(0x100, 8, 0, i)), CanStatus::kOk);
  std::int64_t prev = before;
  for (std::uint8_t i = 0; i < 3; ++i) {
    hal::CanFrame got;
    ASSERT_EQ(b->receive(got, 5'000'000'000LL), CanStatus::kOk);
    const std::int64_t seen = hal_linux::monotonic_ns();
    EXPECT_EQ(got.data[0], i);
    EXPECT_GE(got.timestamp_ns - prev, 135'000);  // each frame occupies the bus 135 us
    EXPECT_LE(got.timestamp_ns, seen);            // never seen before its delivery time
    prev = got.timestamp_ns;
  }
}

}  // namespace

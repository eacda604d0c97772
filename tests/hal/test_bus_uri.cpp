#include <gtest/gtest.h>

#include <string>

#include "hal_linux/bus_factory.hpp"

namespace {

using hal_linux::BusKind;
using hal_linux::BusUri;

TEST(BusUri, Auto) {
  BusUri u;
  std::string err;
  ASSERT_TRUE(hal_linux::parse_bus_uri("auto", &u, &err)) << err;
  EXPECT_EQ(u.kind, BusKind::kAuto);
}

TEST(BusUri, SocketCanWithOptions) {
  BusUri u;
  std::string err;
  ASSERT_TRUE(hal_linux::parse_bus_uri("socketcan:can1,own=1,fd=0", &u, &err)) << err;
  EXPECT_EQ(u.kind, BusKind::kSocketCan);
  EXPECT_EQ(u.socketcan.interface, "can1");
  EXPECT_TRUE(u.socketcan.receive_own);
  EXPECT_FALSE(u.socketcan.want_fd);
}

TEST(BusUri, SimWithEveryOption) {
  BusUri u;
  std::string err;
  ASSERT_TRUE(hal_linux::parse_bus_uri(
      "sim:hexa.1,fd=1,timing=on,bitrate=500000,dbitrate=2000000,clock=virtual,own=1", &u, &err))
      << err;
  EXPECT_EQ(u.kind, BusKind::kSim);
  EXPECT_EQ(u.sim.name, "hexa.1");
  EXPECT_TRUE(u.sim.fd);
  EXPECT_TRUE(u.sim.timing_model);
  EXPECT_EQ(u.sim.nominal_bitrate, 500000U);
  EXPECT_EQ(u.sim.data_bitrate, 2000000U);
  EXPECT_TRUE(u.sim.virtual_time);
  EXPECT_TRUE(u.sim.receive_own);
}

TEST(BusUri, SimPerNodeWakeOptions) {
  BusUri u;
  std::string err;
  ASSERT_TRUE(hal_linux::parse_bus_uri("sim:b,ring=16384,batch=256,spin=50", &u, &err)) << err;
  EXPECT_EQ(u.sim.ring_slots, 16384U);
  EXPECT_EQ(u.sim.wake_batch, 256U);
  EXPECT_EQ(u.sim.receive_spin_ns, 50'000);
}

TEST(BusUri, Errors) {
  const std::pair<const char*, const char*> cases[] = {
      {"vcan0", "unknown bus 'vcan0'"},
      {"can:vcan0", "unknown bus scheme 'can'"},
      {"sim:", "names no bus"},
      {"socketcan:", "names no interface"},
      {"sim:x,timing", "is not KEY=VALUE"},
      {"sim:x,timing=maybe", "takes 0/1"},
      {"sim:x,bitrate=-5", "takes a bit rate"},
      {"sim:x,bitrate=0", "takes a bit rate"},
      {"sim:x,bitrate=1M", "takes a bit rate"},
      {"sim:x,clock=wall", "takes real or virtual"},
      {"sim:x,speed=3", "unknown option 'speed'"},
      {"sim:x,ring=8", "takes a whole number from 16 to 65536"},
      {"sim:x,batch=0", "takes a whole number from 1 to 32768"},
      {"sim:x,spin=20000", "takes a whole number from 0 to 10000"},
      {"sim:x,spin=-1", "takes a whole number"},
      {"socketcan:vcan0,batch=4", "unknown option 'batch' for a socketcan bus"},
      {"socketcan:vcan0,timing=1", "unknown option 'timing' for a socketcan bus"},
  };
  for (const auto& [uri, part] : cases) {
    BusUri u;
    u.sim.name = "untouched";
    std::string err;
    EXPECT_FALSE(hal_linux::parse_bus_uri(uri, &u, &err)) << uri;
    EXPECT_NE(err.find(part), std::string::npos) << uri << " -> " << err;
    EXPECT_EQ(u.sim.name, "untouched") << uri;
  }
}

TEST(BusUri, OpenUnknownSchemeFailsWithoutOpening) {
  hal_linux::BusSelection sel;
  std::string err;
  EXPECT_FALSE(hal_linux::open_bus("tcp:1234", &sel, &err));
  EXPECT_EQ(sel.bus, nullptr);
  EXPECT_NE(err.find("unknown bus scheme"), std::string::npos);
}

}  // namespace

namespace {

TEST(BusUri, AutoChoosesVcan0WhenUsableElseTheUserSpaceBusAndSaysWhy) {
  std::string why;
  const bool vcan = hal_linux::socketcan_available("vcan0", &why);
  hal_linux::BusSelection sel;
  std::string err;
  ASSERT_TRUE(hal_linux::open_bus("auto", &sel, &err)) << err;
  ASSERT_NE(sel.bus, nullptr);
  if (vcan) {
    EXPECT_EQ(sel.kind, hal_linux::BusKind::kSocketCan);
    EXPECT_EQ(sel.uri, "socketcan:vcan0");
  } else {
    EXPECT_EQ(sel.kind, hal_linux::BusKind::kSim);
    EXPECT_EQ(sel.uri, "sim:default");
    EXPECT_NE(sel.reason.find("vcan0 not usable"), std::string::npos) << sel.reason;
    EXPECT_NE(sel.reason.find(why), std::string::npos) << sel.reason;
    EXPECT_NE(sel.sim, nullptr);
  }
}

TEST(BusUri, OpenSimNameIsValidatedByTheBackend) {
  hal_linux::BusSelection sel;
  std::string err;
  EXPECT_FALSE(hal_linux::open_bus("sim:bad/name", &sel, &err));
  EXPECT_EQ(sel.bus, nullptr);
  EXPECT_FALSE(err.empty());
}

}  // namespace

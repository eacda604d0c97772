// One `--bus` option for every program: parse a bus URI and open the backend.
//
//   auto                      socketcan:vcan0 when the kernel has CAN and vcan0 is up,
//                             otherwise the user-space bus sim:default; the choice and the
//                             reason are reported in BusSelection::reason
//   socketcan:IFACE[,opt...]  SocketCAN raw socket on IFACE (vcan0, can0, ...)
//                             options: own=0|1 (receive own frames), fd=0|1 (use FD if the MTU
//                             allows), bitrate=N, dbitrate=N (reporting only: the kernel owns
//                             the interface's bit timing)
//   sim:NAME[,opt...]         user-space bus NAME ([A-Za-z0-9_.-], at most 32 characters)
//                             options: fd=0|1, timing=0|1 (bit-time and arbitration model),
//                             bitrate=N, dbitrate=N, clock=real|virtual, own=0|1,
//                             ring=N (receive ring slots, a power of two 16..65536),
//                             batch=N (this node wakes once N frames wait: a logger),
//                             spin=US (this node polls up to US microseconds before it sleeps)
// Unknown schemes, unknown options and bad values are errors naming what was wrong.
#pragma once

#include <memory>
#include <string>

#include "hal/can.hpp"
#include "hal_linux/sim_can_bus.hpp"
#include "hal_linux/socketcan_bus.hpp"

namespace hal_linux {

enum class BusKind { kAuto, kSocketCan, kSim };

struct BusUri {
  BusKind kind = BusKind::kAuto;
  SocketCanOptions socketcan;
  SimCanBusOptions sim;
};

/// Parse without opening anything.
[[nodiscard]] bool parse_bus_uri(const std::string& uri, BusUri* out, std::string* error);

struct BusSelection {
  std::unique_ptr<hal::CanBus> bus;
  BusKind kind = BusKind::kSim;
  std::string uri;           ///< the concrete URI opened (auto resolved)
  std::string reason;        ///< why this bus (for auto: why not the other)
  SimCanBus* sim = nullptr;  ///< the same object as `bus` when it is a user-space bus
};

[[nodiscard]] bool open_bus(const std::string& uri, BusSelection* out, std::string* error);

/// One-line description of the URI grammar for --help texts.
[[nodiscard]] const char* bus_uri_help();

}  // namespace hal_linux

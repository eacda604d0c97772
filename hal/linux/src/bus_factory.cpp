#include "hal_linux/bus_factory.hpp"

#include <cerrno>
#include <cstdlib>
#include <vector>

namespace hal_linux {
namespace {

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> parts;
  std::string::size_type start = 0;
  for (;;) {
    const auto pos = s.find(sep, start);
    parts.push_back(s.substr(start, pos == std::string::npos ? std::string::npos : pos - start));
    if (pos == std::string::npos) break;
    start = pos + 1;
  }
  return parts;
}

bool parse_bool(const std::string& key, const std::string& v, bool* out, std::string* error) {
  if (v == "1" || v == "on" || v == "true") {
    *out = true;
    return true;
  }
  if (v == "0" || v == "off" || v == "false") {
    *out = false;
    return true;
  }
  *error = "option '" + key + "' takes 0/1 (or on/off), not '" + v + "'";
  return false;
}

bool parse_rate(const std::string& key, const std::string& v, std::uint32_t* out,
                std::string* error) {
  char* end = nullptr;
  errno = 0;
  const unsigned long long r = std::strtoull(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0' || errno != 0 || r == 0 || r > 16'000'000ULL || v[0] == '-') {
    *error = "option '" + key + "' takes a bit rate in bit/s (1..16000000), not '" + v + "'";
    return false;
  }
  *out = static_cast<std::uint32_t>(r);
  return true;
}

bool parse_count(const std::string& key, const std::string& v, std::uint32_t lo, std::uint32_t hi,
                 std::uint32_t* out, std::string* error) {
  char* end = nullptr;
  errno = 0;
  const unsigned long long r = std::strtoull(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0' || errno != 0 || r < lo || r > hi || v[0] == '-') {
    *error = "option '" + key + "' takes a whole number from " + std::to_string(lo) + " to " +
             std::to_string(hi) + ", not '" + v + "'";
    return false;
  }
  *out = static_cast<std::uint32_t>(r);
  return true;
}

}  // namespace

const char* bus_uri_help() {
  return "auto (default: vcan0 if usable, else the user-space bus), socketcan:IFACE[,own=0|1], "
         "sim:NAME[,fd=0|1,timing=0|1,bitrate=N,dbitrate=N,clock=real|virtual,own=0|1,ring=N,"
         "batch=N,spin=US]";
}

bool parse_bus_uri(const std::string& uri, BusUri* out, std::string* error) {
  BusUri r;
  if (uri == "auto") {
    *out = r;
    return true;
  }
  const auto colon = uri.find(':');
  if (colon == std::string::npos) {
    *error = "unknown bus '" + uri + "': expected " + bus_uri_help();
    return false;
  }
  const std::string scheme = uri.substr(0, colon);
  const auto parts = split(uri.substr(colon + 1), ',');
  const std::string& target = parts[0];
  if (target.empty()) {
    *error = "bus '" + uri + "' names no " + (scheme == "sim" ? "bus" : "interface");
    return false;
  }
  if (scheme == "socketcan") {
    r.kind = BusKind::kSocketCan;
    r.socketcan.interface = target;
  } else if (scheme == "sim") {
    r.kind = BusKind::kSim;
    r.sim.name = target;
  } else {
    *error = "unknown bus scheme '" + scheme + "' in '" + uri + "': expected " + bus_uri_help();
    return false;
  }
  for (std::size_t i = 1; i < parts.size(); ++i) {
    const auto eq = parts[i].find('=');
    if (eq == std::string::npos) {
      *error = "bus option '" + parts[i] + "' in '" + uri + "' is not KEY=VALUE";
      return false;
    }
    const std::string key = parts[i].substr(0, eq);
    const std::string val = parts[i].substr(eq + 1);
    bool ok = true;
    if (key == "own") {
      bool b = false;
      ok = parse_bool(key, val, &b, error);
      r.socketcan.receive_own = b;
      r.sim.receive_own = b;
    } else if (key == "fd") {
      bool b = false;
      ok = parse_bool(key, val, &b, error);
      r.socketcan.want_fd = b;
      r.sim.fd = b;
    } else if (key == "bitrate") {
      ok = parse_rate(key, val, &r.sim.nominal_bitrate, error);
      r.socketcan.bit_timing.nominal_bitrate = r.sim.nominal_bitrate;
    } else if (key == "dbitrate") {
      ok = parse_rate(key, val, &r.sim.data_bitrate, error);
      r.socketcan.bit_timing.data_bitrate = r.sim.data_bitrate;
    } else if (key == "timing" && r.kind == BusKind::kSim) {
      ok = parse_bool(key, val, &r.sim.timing_model, error);
    } else if (key == "ring" && r.kind == BusKind::kSim) {
      ok = parse_count(key, val, 16, 65536, &r.sim.ring_slots, error);
    } else if (key == "batch" && r.kind == BusKind::kSim) {
      ok = parse_count(key, val, 1, 32768, &r.sim.wake_batch, error);
    } else if (key == "spin" && r.kind == BusKind::kSim) {
      std::uint32_t us = 0;
      ok = parse_count(key, val, 0, 10'000, &us, error);
      r.sim.receive_spin_ns = static_cast<std::int64_t>(us) * 1000;
    } else if (key == "clock" && r.kind == BusKind::kSim) {
      if (val == "real") {
        r.sim.virtual_time = false;
      } else if (val == "virtual") {
        r.sim.virtual_time = true;
      } else {
        *error = "option 'clock' takes real or virtual, not '" + val + "'";
        ok = false;
      }
    } else {
      *error = "unknown option '" + key + "' for a " + scheme + " bus in '" + uri + "'";
      ok = false;
    }
    if (!ok) return false;
  }
  *out = r;
  return true;
}

bool open_bus(const std::string& uri, BusSelection* out, std::string* error) {
  BusUri parsed;
  if (!parse_bus_uri(uri, &parsed, error)) return false;
  BusSelection sel;
  if (parsed.kind == BusKind::kAuto) {
    std::string why;
    if (socketcan_available("vcan0", &why)) {
      parsed.kind = BusKind::kSocketCan;
      parsed.socketcan.interface = "vcan0";
      sel.reason = "auto: vcan0 is up on this kernel";
    } else {
      parsed.kind = BusKind::kSim;
      parsed.sim.name = "default";
      sel.reason = "auto: vcan0 not usable (" + why + "); using the user-space bus sim:default";
    }
  } else {
    sel.reason = "as requested";
  }
  if (parsed.kind == BusKind::kSocketCan) {
    auto bus = SocketCanBus::open(parsed.socketcan, error);
    if (!bus) return false;
    sel.uri = "socketcan:" + parsed.socketcan.interface;
    sel.kind = BusKind::kSocketCan;
    sel.bus = std::move(bus);
  } else {
    auto bus = SimCanBus::open(parsed.sim, error);
    if (!bus) return false;
    sel.uri = "sim:" + parsed.sim.name;
    sel.kind = BusKind::kSim;
    sel.sim = bus.get();
    sel.bus = std::move(bus);
  }
  *out = std::move(sel);
  return true;
}

}  // namespace hal_linux

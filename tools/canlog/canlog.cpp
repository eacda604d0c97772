// canlog: join a bus (any --bus URI) as a silent listener and write the traffic in the
// `candump -L` format, e.g. for the user-space bus, which candump itself cannot open.
//
//   canlog [--bus URI] [--out FILE] [--ready-file FILE] [--max-frames N] [--duration S]
//
// Stops on SIGINT/SIGTERM (after logging what was delivered until then), after N frames or after
// S seconds; prints the counters on stderr.
// With --ready-file it creates FILE once it has joined the bus, so a script can start the
// other nodes only when nothing will be missed.
#include <signal.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "hal_linux/bus_factory.hpp"
#include "hal_linux/candump.hpp"
#include "hal_linux/params.hpp"
#include "hal_linux/posix_clock.hpp"

namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }

int usage_error(const char* msg) {
  std::fprintf(stderr,
               "canlog: %s\nusage: canlog [--bus URI] [--out FILE] [--ready-file FILE] "
               "[--max-frames N] [--duration S]\n",
               msg);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string bus_uri = "auto";
  std::string out_path;
  std::string ready_path;
  double max_frames = 0;
  double duration_s = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::printf(
          "usage: canlog [--bus URI] [--out FILE] [--ready-file FILE] [--max-frames N] "
          "[--duration S]\n  --bus URI  %s\n",
          hal_linux::bus_uri_help());
      return 0;
    }
    if (i + 1 >= argc) return usage_error(("option " + a + " needs a value").c_str());
    const std::string v = argv[++i];
    if (a == "--bus") {
      bus_uri = v;
    } else if (a == "--out") {
      out_path = v;
    } else if (a == "--ready-file") {
      ready_path = v;
    } else if (a == "--max-frames") {
      if (!hal_linux::parse_number(v, &max_frames) || max_frames < 0) {
        return usage_error("--max-frames takes a count");
      }
    } else if (a == "--duration") {
      if (!hal_linux::parse_number(v, &duration_s) || duration_s < 0) {
        return usage_error("--duration takes seconds");
      }
    } else {
      return usage_error(("unknown option " + a).c_str());
    }
  }

  hal_linux::BusSelection sel;
  std::string error;
  if (!hal_linux::open_bus(bus_uri, &sel, &error)) {
    std::fprintf(stderr, "canlog: cannot open bus '%s': %s\n", bus_uri.c_str(), error.c_str());
    return 3;
  }
  FILE* out = stdout;
  if (!out_path.empty()) {
    out = std::fopen(out_path.c_str(), "w");
    if (out == nullptr) {
      std::fprintf(stderr, "canlog: cannot write %s: %s\n", out_path.c_str(), std::strerror(errno));
      return 3;
    }
  }
  // candump's interface column: the SocketCAN interface, or the user-space bus name
  const std::string iface = sel.uri.substr(sel.uri.find(':') + 1);

  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  if (!ready_path.empty()) {
    FILE* r = std::fopen(ready_path.c_str(), "w");
    if (r == nullptr) {
      std::fprintf(stderr, "canlog: cannot write %s\n", ready_path.c_str());
      return 3;
    }
    std::fclose(r);
  }
  std::fprintf(stderr, "canlog: listening on %s (%s)\n", sel.uri.c_str(), sel.reason.c_str());

  const std::int64_t t_end =
      duration_s > 0 ? hal_linux::monotonic_ns() + static_cast<std::int64_t>(duration_s * 1e9)
                     : INT64_MAX;
  std::uint64_t n = 0;
  hal::CanFrame f;
  auto write = [&] {
    const std::string line = hal_linux::format_candump_line(f, iface, f.timestamp_ns);
    std::fputs(line.c_str(), out);
    std::fputc('\n', out);
    ++n;
  };
  auto room = [&] { return max_frames <= 0 || static_cast<double>(n) < max_frames; };
  bool failed = false;
  while (!g_stop.load() && hal_linux::monotonic_ns() < t_end && room()) {
    const hal::CanStatus st = sel.bus->receive(f, 50'000'000);
    if (st == hal::CanStatus::kTimeout || st == hal::CanStatus::kWouldBlock) continue;
    if (st != hal::CanStatus::kOk) {
      std::fprintf(stderr, "canlog: receive failed: %s\n", hal::to_string(st));
      failed = true;
      break;
    }
    write();
  }
  // Stopped by a signal: what has been delivered is still logged (a batched listener, bus
  // option batch=N, may hold up to N - 1 frames it was not woken for).
  while (!failed && g_stop.load() && room() && sel.bus->receive(f, 0) == hal::CanStatus::kOk) {
    write();
  }
  std::fflush(out);
  const hal::CanCounters c = sel.bus->counters();
  std::fprintf(stderr, "canlog: %llu frames logged, %llu overruns, %llu error frames\n",
               static_cast<unsigned long long>(n), static_cast<unsigned long long>(c.rx_overruns),
               static_cast<unsigned long long>(c.error_frames));
  if (out != stdout) std::fclose(out);
  return c.rx_overruns == 0 ? 0 : 4;
}

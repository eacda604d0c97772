// Process entry of a firmware image on Linux: parses the command line, validates parameters
// against the image's table, opens the record and stats files and the bus, optionally asks for
// real-time scheduling, installs SIGINT/SIGTERM handlers and runs app_main(). Every error in the
// input is reported before anything starts.
//
// Options beyond the bus and the parameters:
//   --record FILE         per-cycle record of the image (CSV, see hal_linux/record_sink.hpp)
//   --stats FILE          run statistics of the image as JSON, written when app_main() returns;
//                         this entry adds "realtime_priority" to them
//   --realtime-priority   mlockall(MCL_CURRENT | MCL_FUTURE) and SCHED_FIFO priority 80; when
//                         the system refuses, the run goes on with normal scheduling and the log
//                         and the stats say why ("not permitted: <why>")
//   --check-params        validate the --set values and exit: nothing printed and status 0 when
//                         they are valid, the error and status 2 otherwise
// Exit status: app_main()'s status; 2 for a bad command line or parameter; 3 when the bus or an
// output file cannot be opened.
#include <sched.h>
#include <signal.h>
#include <sys/mman.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "hal/platform.hpp"
#include "hal_linux/bus_factory.hpp"
#include "hal_linux/params.hpp"
#include "hal_linux/posix_clock.hpp"
#include "hal_linux/record_sink.hpp"
#include "hal_linux/stderr_log.hpp"

namespace {

std::atomic<bool> g_stop{false};

void on_signal(int) { g_stop.store(true, std::memory_order_relaxed); }

const char* base_name(const char* path) {
  const char* slash = std::strrchr(path, '/');
  return slash != nullptr ? slash + 1 : path;
}

void usage(const char* prog, FILE* out) {
  std::fprintf(out,
               "usage: %s [--bus URI] [--set KEY=VALUE]... [--list-params] [--check-params]\n"
               "          [--record FILE] [--stats FILE] [--realtime-priority] [--log-level L]\n"
               "  --bus URI            %s\n"
               "  --set KEY=VALUE      override a parameter (see --list-params)\n"
               "  --list-params        print the parameter table and exit\n"
               "  --check-params       validate the --set values and exit (0: valid, 2: not)\n"
               "  --record FILE        write the per-cycle record (CSV)\n"
               "  --stats FILE         write the run statistics (JSON) at exit\n"
               "  --realtime-priority  mlockall + SCHED_FIFO 80 when permitted\n"
               "  --log-level L        debug, info (default), warning or error\n",
               prog, hal_linux::bus_uri_help());
}

/// mlockall + SCHED_FIFO 80. Returns "" on success, otherwise why not.
std::string try_realtime_priority() {
  if (::mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    return std::string("mlockall: ") + std::strerror(errno);
  }
  sched_param sp{};
  sp.sched_priority = 80;
  if (::sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
    const int e = errno;
    ::munlockall();
    return std::string("sched_setscheduler(SCHED_FIFO, 80): ") + std::strerror(e);
  }
  return {};
}

}  // namespace

// Default of the optional parameter check (hal/platform.hpp): an image that defines its own
// replaces it at link time.
__attribute__((weak)) const char* app_check_params(std::span<const hal::ParamSpec> /*specs*/,
                                                   std::span<const double> /*values*/) {
  return nullptr;
}

int main(int argc, char** argv) {
  const char* prog = base_name(argv[0]);
  std::string bus_uri = "auto";
  std::vector<std::string> sets;
  hal::LogLevel level = hal::LogLevel::kInfo;
  bool list = false;
  bool check = false;
  bool realtime = false;
  std::string record_path;
  std::string stats_path;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto need_value = [&](const char* opt) -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s: %s needs a value\n", prog, opt);
        return nullptr;
      }
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      usage(prog, stdout);
      return 0;
    } else if (a == "--bus") {
      const char* v = need_value("--bus");
      if (v == nullptr) return 2;
      bus_uri = v;
    } else if (a == "--set") {
      const char* v = need_value("--set");
      if (v == nullptr) return 2;
      sets.emplace_back(v);
    } else if (a == "--log-level") {
      const char* v = need_value("--log-level");
      if (v == nullptr) return 2;
      if (!hal_linux::parse_log_level(v, &level)) {
        std::fprintf(stderr, "%s: unknown log level '%s' (debug, info, warning, error)\n", prog, v);
        return 2;
      }
    } else if (a == "--list-params") {
      list = true;
    } else if (a == "--check-params") {
      check = true;
    } else if (a == "--realtime-priority") {
      realtime = true;
    } else if (a == "--record" || a == "--stats") {
      const char* v = need_value(a.c_str());
      if (v == nullptr) return 2;
      if (*v == '\0') {
        std::fprintf(stderr, "%s: %s needs a file name\n", prog, a.c_str());
        return 2;
      }
      (a == "--record" ? record_path : stats_path) = v;
    } else {
      std::fprintf(stderr, "%s: unknown argument '%s'\n", prog, a.c_str());
      usage(prog, stderr);
      return 2;
    }
  }

  const auto specs = app_param_specs();
  if (list) {
    std::fputs(hal_linux::format_param_table(specs).c_str(), stdout);
    return 0;
  }
  hal_linux::ParamValues values;
  std::string error;
  if (!hal_linux::apply_param_overrides(specs, sets, &values, &error)) {
    std::fprintf(stderr, "%s: %s\n", prog, error.c_str());
    return 2;
  }
  if (const char* why = app_check_params(specs, values.values); why != nullptr) {
    std::fprintf(stderr, "%s: parameters refused: %s\n", prog, why);
    return 2;
  }
  if (check) return 0;

  hal_linux::StderrLogSink log(prog, level);
  std::unique_ptr<hal_linux::CsvRecordSink> record;
  if (!record_path.empty()) {
    record = std::make_unique<hal_linux::CsvRecordSink>(record_path);
    if (!record->open(&error)) {
      std::fprintf(stderr, "%s: --record: %s\n", prog, error.c_str());
      return 3;
    }
  }
  std::unique_ptr<hal_linux::JsonStatsSink> stats;
  if (!stats_path.empty()) {
    stats = std::make_unique<hal_linux::JsonStatsSink>();
    // Fail now rather than after the run when the file cannot be written.
    if (!stats->write_file(stats_path, &error)) {
      std::fprintf(stderr, "%s: --stats: %s\n", prog, error.c_str());
      return 3;
    }
  }
  hal_linux::BusSelection sel;
  if (!hal_linux::open_bus(bus_uri, &sel, &error)) {
    std::fprintf(stderr, "%s: cannot open bus '%s': %s\n", prog, bus_uri.c_str(), error.c_str());
    return 3;
  }
  {
    hal::LogLine<256> l;
    l.str("bus ").str(sel.bus->name()).str(": ").str(sel.reason.c_str());
    l.emit(log, hal::LogLevel::kInfo);
  }

  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  std::string rt_note = "not requested";
  if (realtime) {
    const std::string why = try_realtime_priority();
    rt_note = why.empty() ? "SCHED_FIFO 80 + mlockall" : "not permitted: " + why;
    hal::LogLine<256> l;
    l.str("realtime priority: ").str(rt_note.c_str());
    if (!why.empty()) l.str(" (running with normal scheduling)");
    l.emit(log, why.empty() ? hal::LogLevel::kInfo : hal::LogLevel::kWarning);
  }

  hal_linux::PosixClock clock;
  hal::Platform platform{*sel.bus, clock, log, specs, values.values, &g_stop};
  platform.record = record.get();
  platform.stats = stats.get();
  const int status = app_main(platform);
  if (record) {
    record->flush();
    if (record->write_errors() != 0) {
      hal::LogLine<256> l;
      l.str("record: ").u64(record->write_errors()).str(" writes to ").str(record_path.c_str());
      l.str(" failed");
      l.emit(log, hal::LogLevel::kError);
    }
  }
  if (stats) {
    stats->text("realtime_priority", rt_note.c_str());
    if (!stats->write_file(stats_path, &error)) {
      hal::LogLine<256> l;
      l.str("--stats: ").str(error.c_str());
      l.emit(log, hal::LogLevel::kError);
    }
  }
  return status;
}

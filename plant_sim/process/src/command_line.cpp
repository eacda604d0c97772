// The plant processes' command line, parameter checks, files, bus and signals (see
// command_line.hpp).
#include "plant_process/command_line.hpp"

#include <signal.h>

#include <cerrno>
#include <cstdarg>
#include <cstdlib>
#include <cstring>

#include "hal_linux/stderr_log.hpp"

namespace plant_process {

namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }

bool parse_u64(const char* text, std::uint64_t* out) {
  if (text == nullptr || *text < '0' || *text > '9') return false;
  errno = 0;
  char* end = nullptr;
  const unsigned long long v = std::strtoull(text, &end, 10);
  if (errno != 0 || *end != '\0') return false;
  *out = v;
  return true;
}

}  // namespace

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", static_cast<unsigned>(c));
      out += b;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

void CommandLine::usage(std::FILE* out) const {
  std::fprintf(out,
               "usage: %s [--bus URI] [--mode lockstep|realtime] [--duration S] "
               "[--seed N]\n"
               "                  [--log FILE] [--stats FILE] [--progress] [--set KEY=VALUE]...\n"
               "                  [--list-params] [--check-params] [--log-level LEVEL]\n"
               "  --bus URI        %s\n"
               "  --mode M         lockstep (default: the plant is the time master) or realtime\n"
               "  --duration S     run length in seconds (default 5); the plant stops at S + 2 s\n"
               "  --seed N         %s\n"
               "  --log FILE       ground-truth CSV, one row per control cycle\n"
               "  --stats FILE     JSON statistics written at exit\n"
               "  --progress       'progress <t_s> <duration_s>' lines on stdout\n"
               "  --set KEY=VALUE  override a parameter (see --list-params)\n"
               "  --check-params   validate the --set values and exit (status 0: all valid)\n",
               spec_.name, hal_linux::bus_uri_help(), spec_.seed_help);
}

int CommandLine::error(const char* fmt, ...) const {
  char text[512];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(text, sizeof text, fmt, ap);
  va_end(ap);
  std::fprintf(stderr, "%s: %s\n", spec_.name, text);
  return 2;
}

int CommandLine::parse(int argc, char** argv) {
  bool list = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      usage(stdout);
      return 0;
    }
    if (a == "--progress") {
      progress_ = true;
      continue;
    }
    if (a == "--list-params") {
      list = true;
      continue;
    }
    if (a == "--check-params") {
      check_ = true;
      continue;
    }
    const bool takes_value = a == "--bus" || a == "--mode" || a == "--duration" || a == "--seed" ||
                             a == "--log" || a == "--stats" || a == "--set" || a == "--log-level";
    if (!takes_value) return error("unknown argument '%s' (see --help)", a.c_str());
    if (i + 1 >= argc) return error("%s needs a value", a.c_str());
    const char* v = argv[++i];
    if (a == "--bus") {
      bus_uri_ = v;
    } else if (a == "--mode") {
      mode_ = v;
      if (mode_ != "lockstep" && mode_ != "realtime") {
        return error("--mode takes lockstep or realtime, not '%s'", v);
      }
    } else if (a == "--duration") {
      if (!hal_linux::parse_number(v, &duration_) || !(duration_ > 0.0) || duration_ > 1e6) {
        return error("--duration takes seconds in (0, 1e6], not '%s'", v);
      }
    } else if (a == "--seed") {
      if (!parse_u64(v, &seed_)) {
        return error("--seed takes an unsigned 64-bit integer, not '%s'", v);
      }
    } else if (a == "--log") {
      log_path_ = v;
    } else if (a == "--stats") {
      stats_path_ = v;
    } else if (a == "--set") {
      sets_.emplace_back(v);
    } else if (a == "--log-level") {
      if (!hal_linux::parse_log_level(v, &level_)) {
        return error("unknown log level '%s' (debug, info, warning, error)", v);
      }
    }
  }

  if (list) {
    std::fputs(hal_linux::format_param_table(spec_.params).c_str(), stdout);
    return 0;
  }
  std::string err;
  if (!hal_linux::apply_param_overrides(spec_.params, sets_, &pv_, &err)) {
    return error("%s", err.c_str());
  }
  if (value("plant.dt") > value("plant.period_s")) {
    return error("parameter 'plant.dt' = %g is larger than plant.period_s = %g", value("plant.dt"),
                 value("plant.period_s"));
  }
  // Not given: 0.8 of the period (the default value is 0.8 of the default period).
  const bool deadline_given = pv_.overridden[static_cast<std::size_t>(
      hal::find_param(spec_.params, "plant.command_deadline_s"))];
  deadline_ = deadline_given ? value("plant.command_deadline_s") : 0.8 * value("plant.period_s");
  if (deadline_ > value("plant.period_s")) {
    return error("parameter 'plant.command_deadline_s' = %g is larger than plant.period_s = %g",
                 value("plant.command_deadline_s"), value("plant.period_s"));
  }
  return -1;
}

double CommandLine::value(const char* key) const {
  return pv_.values[static_cast<std::size_t>(hal::find_param(spec_.params, key))];
}

void CommandLine::fill(LoopConfig& c) const {
  c.lockstep = lockstep();
  c.duration_s = duration_;
  c.seed = seed_;
  c.progress = progress_;
  c.dt = value("plant.dt");
  c.period_s = value("plant.period_s");
  c.command_deadline_s = deadline_;
  c.lockstep_guard_s = value("plant.lockstep_guard_s");
  c.boot_guard_s = value("plant.boot_guard_s");
  c.watchdog_cycles = static_cast<std::uint32_t>(value("drive.watchdog_cycles"));
  c.quick_stop_cycles = static_cast<std::uint32_t>(value("drive.quick_stop_cycles"));
  c.fd_feedback = value("drive.fd_feedback") != 0.0;
  if (hal::find_param(spec_.params, "drive.heartbeat_pacing") >= 0) {
    c.heartbeat_pacing = value("drive.heartbeat_pacing") != 0.0;
  }
}

int CommandLine::run(const std::function<int(Session&)>& body, const Stats& stats,
                     const std::function<std::string()>& extra_json) const {
  const bool lock = lockstep();
  // The bus URI's clock against the mode, before anything is opened.
  std::string err;
  hal_linux::BusUri uri;
  if (!hal_linux::parse_bus_uri(bus_uri_, &uri, &err)) return error("%s", err.c_str());
  if (uri.kind == hal_linux::BusKind::kSim && lock && !uri.sim.virtual_time) {
    return error(
        "lockstep needs a bus with a virtual clock the plant can drive: '%s' has the real clock "
        "(use sim:NAME,clock=virtual, or --mode realtime)",
        bus_uri_.c_str());
  }
  if (uri.kind == hal_linux::BusKind::kSim && !lock && uri.sim.virtual_time) {
    return error(
        "realtime needs a bus on the real clock: '%s' has clock=virtual, which only a lockstep "
        "time master advances",
        bus_uri_.c_str());
  }

  std::FILE* gt = nullptr;
  std::vector<char> gt_buffer;
  if (!log_path_.empty()) {
    gt = std::fopen(log_path_.c_str(), "w");
    if (gt == nullptr) {
      return error("cannot write --log '%s': %s", log_path_.c_str(), std::strerror(errno));
    }
    gt_buffer.resize(1U << 20);  // once: the rows never make stdio allocate
    std::setvbuf(gt, gt_buffer.data(), _IOFBF, gt_buffer.size());
  }
  std::FILE* stats_file = nullptr;
  if (!stats_path_.empty()) {
    stats_file = std::fopen(stats_path_.c_str(), "w");
    if (stats_file == nullptr) {
      (void)error("cannot write --stats '%s': %s", stats_path_.c_str(), std::strerror(errno));
      if (gt != nullptr) std::fclose(gt);
      return 2;
    }
  }
  auto close_files = [&] {
    if (gt != nullptr) std::fclose(gt);
    if (stats_file != nullptr) std::fclose(stats_file);
  };

  hal_linux::StderrLogSink log(spec_.name, level_);
  hal_linux::BusSelection sel;
  if (!hal_linux::open_bus(bus_uri_, &sel, &err)) {
    (void)error("cannot open bus '%s': %s", bus_uri_.c_str(), err.c_str());
    close_files();
    return 3;
  }
  // --bus auto resolves only now; the same checks on what was opened.
  const bool virt = sel.sim != nullptr && sel.sim->virtual_time();
  const char* refuse = nullptr;
  if (lock && sel.sim != nullptr && !virt) {
    refuse = "lockstep needs a virtual-clock sim bus (sim:NAME,clock=virtual) or SocketCAN";
  } else if (!lock && virt) {
    refuse = "realtime needs a bus on the real clock";
  }
  if (refuse != nullptr) {
    (void)error("%s; '%s' opened %s", refuse, bus_uri_.c_str(), sel.uri.c_str());
    close_files();
    return 2;
  }

  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  Session session{sel, log, gt, g_stop};
  const int rc = body(session);
  if (gt != nullptr && std::fclose(gt) != 0) {
    std::fprintf(stderr, "%s: writing --log '%s' failed\n", spec_.name, log_path_.c_str());
  }
  if (stats_file != nullptr) {
    const Stats::LockstepWall& w = stats.lockstep_wall;
    std::fprintf(stats_file,
                 "{\"status\": %s, \"cycles\": %llu, \"watchdog_faults\": %llu, \"emcy_sent\": "
                 "%llu, \"commands_rejected\": %llu, \"missed_command_cycles\": %llu, "
                 "\"simulated_s\": %.9g, \"cpu_s\": %.6f, \"lockstep_wall_s\": {\"cycling\": "
                 "%.6f, \"integrate\": %.6f, \"sample\": %.6f, \"publish\": %.6f, "
                 "\"wait_bus\": %.6f, \"wait_idle\": %.6f}%s}\n",
                 json_string(stats.status).c_str(), static_cast<unsigned long long>(stats.cycles),
                 static_cast<unsigned long long>(stats.watchdog_faults),
                 static_cast<unsigned long long>(stats.emcy_sent),
                 static_cast<unsigned long long>(stats.commands_rejected),
                 static_cast<unsigned long long>(stats.missed_command_cycles), stats.simulated_s,
                 stats.cpu_s, w.cycling, w.integrate, w.sample, w.publish, w.wait_bus, w.wait_idle,
                 extra_json().c_str());
    if (std::fclose(stats_file) != 0) {
      std::fprintf(stderr, "%s: writing --stats '%s' failed\n", spec_.name, stats_path_.c_str());
    }
  }
  return rc;
}

}  // namespace plant_process

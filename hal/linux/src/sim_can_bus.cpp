// User-space CAN bus in POSIX shared memory (design: hal_linux/sim_can_bus.hpp).
#include "hal_linux/sim_can_bus.hpp"

#include <fcntl.h>
#include <linux/futex.h>
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <new>

#include "hal_linux/posix_clock.hpp"

namespace hal_linux {

namespace {

constexpr std::uint32_t kMagic = 0x4243434DU;  // "MCCB"
constexpr std::uint32_t kLayoutVersion = 3;
constexpr std::int64_t kOpenWaitNs = 2'000'000'000;
constexpr int kOpenAttempts = 64;
constexpr std::int64_t kNoTime = INT64_MAX;

static_assert(std::atomic<std::uint32_t>::is_always_lock_free);
static_assert(std::atomic<std::uint64_t>::is_always_lock_free);
static_assert(std::atomic<std::int64_t>::is_always_lock_free);
static_assert(sizeof(std::atomic<std::uint32_t>) == sizeof(std::uint32_t));

struct ShmFilter {
  std::uint32_t id;
  std::uint32_t mask;
  std::uint8_t extended;
  std::uint8_t match_kind;
  std::uint8_t reserved[2];
};

/// A frame waiting for the bus (timing model).
struct PendingFrame {
  hal::CanFrame frame;
  std::int64_t submit_ns;
  std::int64_t duration_ns;
  std::uint64_t order;  ///< global send order, tie-break for equal keys
  std::uint32_t key;
  std::uint32_t used;
};

/// A frame in a node's receive ring; frame.timestamp_ns is its delivery time.
struct RingSlot {
  hal::CanFrame frame;
  std::uint64_t seq;
  std::uint32_t sender;
  std::uint32_t reserved;
};

/// Counters of a node. Each one has a single writer at a time (the mutex holder, or the node's
/// receiving thread for rx_frames), so they are bumped with a relaxed load and store; anyone may
/// read them.
struct NodeCounters {
  std::atomic<std::uint64_t> tx_frames{0};
  std::atomic<std::uint64_t> rx_frames{0};
  std::atomic<std::uint64_t> tx_dropped{0};
  std::atomic<std::uint64_t> rx_overruns{0};
  std::atomic<std::uint64_t> rx_filtered{0};
  std::atomic<std::uint64_t> io_errors{0};
};

struct alignas(64) NodeEntry {
  // Membership and options: written under the mutex.
  std::atomic<std::uint32_t> active{0};
  std::int32_t pid = 0;
  std::uint64_t start_time = 0;  ///< /proc/<pid>/stat field 22, 0 when unknown
  std::uint8_t receive_own = 0;
  std::uint8_t tx_fifo = 0;
  std::uint16_t tx_depth = 0;
  /// A producer wakes the node's blocked receive() only once this many frames are deliverable
  /// in its ring (1: at every frame); the node's own wait bounds the latency otherwise.
  std::uint32_t wake_batch = 1;
  /// Woken whenever another node queues a frame (timing model) or leaves: the lockstep time
  /// master waiting for the firmware (wait_activity()).
  std::atomic<std::uint32_t> wake_on_submit{0};
  std::uint32_t filter_count = 0;
  ShmFilter filters[kSimMaxFilters] = {};
  // Transmit queue of the timing model: under the mutex.
  std::uint32_t pending_count = 0;
  PendingFrame pending[kSimMaxTxQueue] = {};
  NodeCounters counters;
  // Receive ring indices (free-running): head by the producers (under the mutex), tail by the
  // node's receive().
  alignas(64) std::atomic<std::uint64_t> rx_head{0};
  alignas(64) std::atomic<std::uint64_t> rx_tail{0};
  // Futex word bumped on every delivery to this node and on virtual time steps; waiters counts
  // the node's threads about to sleep on it.
  alignas(64) std::atomic<std::uint32_t> wake_word{0};
  std::atomic<std::uint32_t> waiters{0};
};

void bump(std::atomic<std::uint64_t>& c) {
  c.store(c.load(std::memory_order_relaxed) + 1U, std::memory_order_relaxed);
}

}  // namespace

struct alignas(64) SimBusShared {
  std::atomic<std::uint32_t> magic{0};  ///< published last by the creator (release)
  std::uint32_t layout_version = 0;
  std::uint64_t total_size = 0;
  std::uint32_t header_size = 0;
  std::uint32_t node_size = 0;
  std::uint32_t slot_size = 0;
  // Bus-wide settings, immutable once the magic is published.
  std::uint32_t nominal_bitrate = 0;
  std::uint32_t data_bitrate = 0;  ///< 0 on a classical bus
  std::uint32_t ring_slots = 0;
  std::uint32_t max_nodes = 0;
  std::uint8_t fd = 0;
  std::uint8_t timing_model = 0;
  std::uint8_t virtual_time = 0;
  std::uint8_t reserved = 0;
  std::int32_t creator_pid = 0;
  std::uint64_t node_offset = 0;
  std::uint64_t ring_offset = 0;

  pthread_mutex_t mutex;
  // Under the mutex:
  std::uint32_t retired = 0;      ///< unlinked (or about to be): openers must start over
  std::uint64_t active_mask = 0;  ///< bit i: node slot i in use (joined or draining)
  /// bit i: slot i's process has left but frames it queued still contend for the bus (their
  /// sender receives nothing); the slot is freed when the last of them has won the bus
  std::uint64_t draining_mask = 0;
  std::uint64_t next_seq = 0;    ///< global frame sequence number
  std::uint64_t next_order = 0;  ///< global send order of queued frames
  // Written under the mutex, read without it:
  std::atomic<std::uint32_t> pending_total{0};  ///< queued frames of all nodes (timing model)
  std::atomic<std::int64_t> bus_free_at{0};     ///< end of the last frame on the bus
  std::atomic<std::int64_t> virtual_now{0};     ///< virtual clock
};

namespace {

// ------------------------------------------------------------------------------------------
// Layout access

/// Slots of the nodes that are joined (their process has not left): the receivers, the ones to
/// wake, the ones that count as on the bus.
std::uint64_t live_mask(const SimBusShared* s) { return s->active_mask & ~s->draining_mask; }

std::size_t round_up(std::size_t v, std::size_t a) { return (v + a - 1U) / a * a; }

std::size_t header_bytes() { return round_up(sizeof(SimBusShared), 64U); }

std::size_t layout_bytes(std::uint32_t ring_slots, std::uint32_t max_nodes) {
  const std::size_t nodes = static_cast<std::size_t>(max_nodes) * sizeof(NodeEntry);
  const std::size_t rings =
      static_cast<std::size_t>(max_nodes) * static_cast<std::size_t>(ring_slots) * sizeof(RingSlot);
  return round_up(header_bytes() + nodes + rings, 4096U);
}

NodeEntry& node_at(SimBusShared* s, std::uint32_t i) {
  void* base = reinterpret_cast<unsigned char*>(s) + s->node_offset;
  return static_cast<NodeEntry*>(base)[i];
}

RingSlot* ring_of(SimBusShared* s, std::uint32_t i) {
  void* base = reinterpret_cast<unsigned char*>(s) + s->ring_offset;
  return static_cast<RingSlot*>(base) + static_cast<std::size_t>(i) * s->ring_slots;
}

std::int64_t bus_now(const SimBusShared* s) {
  if (s->virtual_time != 0U) return s->virtual_now.load(std::memory_order_acquire);
  return monotonic_ns();
}

template <typename F>
void for_each_node(std::uint64_t mask, F&& f) {
  while (mask != 0U) {
    const auto i = static_cast<std::uint32_t>(std::countr_zero(mask));
    mask &= mask - 1U;
    f(i);
  }
}

// ------------------------------------------------------------------------------------------
// Futex

long futex(std::atomic<std::uint32_t>* word, int op, std::uint32_t val, const timespec* ts) {
  return syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(word), op, val, ts, nullptr, 0);
}

/// Whether a blocked receive() of node i has something to return at bus time `now`: at least
/// wake_batch frames in its ring, the oldest of them delivered (its delivery time has come; on
/// the real clock with the timing model the receiver times its own wait, so any frame counts).
bool receive_due(SimBusShared* s, std::uint32_t i, std::int64_t now) {
  NodeEntry& n = node_at(s, i);
  const std::uint64_t tail = n.rx_tail.load(std::memory_order_acquire);
  const std::uint64_t head = n.rx_head.load(std::memory_order_acquire);
  if (head == tail || head - tail < n.wake_batch) return false;
  if (s->timing_model == 0U || s->virtual_time == 0U) return true;
  return ring_of(s, i)[tail & (s->ring_slots - 1U)].frame.timestamp_ns <= now;
}

/// Wake the nodes of `mask` that have something to receive now (receive_due) and every node of
/// `force` (without a condition). Every node of either mask gets its futex word bumped, so a
/// receiver between its last look and its sleep looks again; the system call is made only for
/// a sleeper that has something to do, which keeps a lockstep cycle from waking every process
/// at every virtual-time step.
void wake_nodes(SimBusShared* s, std::uint64_t mask, std::uint64_t force = 0) {
  const std::int64_t now = bus_now(s);
  for_each_node(mask | force, [&](std::uint32_t i) {
    NodeEntry& n = node_at(s, i);
    n.wake_word.fetch_add(1U, std::memory_order_seq_cst);
    if (n.waiters.load(std::memory_order_seq_cst) == 0U) return;
    if ((force & (std::uint64_t{1} << i)) != 0U || receive_due(s, i, now)) {
      futex(&n.wake_word, FUTEX_WAKE, static_cast<std::uint32_t>(INT_MAX), nullptr);
    }
  });
}

/// The nodes other than `self` that asked to be woken when a frame is queued or a node leaves.
std::uint64_t submit_watchers(SimBusShared* s, std::uint32_t self) {
  std::uint64_t m = 0;
  for_each_node(live_mask(s), [&](std::uint32_t i) {
    if (i != self && node_at(s, i).wake_on_submit.load(std::memory_order_relaxed) != 0U) {
      m |= std::uint64_t{1} << i;
    }
  });
  return m;
}

void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#elif defined(__aarch64__)
  asm volatile("yield");
#endif
}

/// Polls `done` until it holds or the monotonic clock reaches `until_ns`: the first 2 us on the
/// CPU alone, then with a sched_yield() every 64 polls, so that a process that shares this CPU
/// (on a loaded machine, often the very one that is waited for) still gets to run.
template <typename F>
bool poll_until(std::int64_t until_ns, F&& done) {
  const std::int64_t yield_from = monotonic_ns() + 2'000;
  for (;;) {
    for (int k = 0; k < 64; ++k) {
      cpu_relax();
      if (done()) return true;
    }
    const std::int64_t now = monotonic_ns();
    if (now >= until_ns) return false;
    if (now >= yield_from) sched_yield();
  }
}

// ------------------------------------------------------------------------------------------
// Process liveness

/// State letter and start time (clock ticks since boot) from /proc/<pid>/stat.
bool read_proc_stat(int pid, char* state, std::uint64_t* start_time) {
  char path[40];
  std::snprintf(path, sizeof path, "/proc/%d/stat", pid);
  const int fd = ::open(path, O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  char buf[1024];
  const ssize_t n = ::read(fd, buf, sizeof buf - 1U);
  ::close(fd);
  if (n <= 0) return false;
  buf[n] = '\0';
  const char* p = std::strrchr(buf, ')');  // the command name may contain anything but ends here
  if (p == nullptr) return false;
  ++p;
  // fields after the name: 3 = state, ..., 22 = starttime
  int field = 2;
  while (*p != '\0') {
    while (*p == ' ') ++p;
    if (*p == '\0') break;
    ++field;
    if (field == 3) *state = *p;
    if (field == 22) {
      char* end = nullptr;
      *start_time = std::strtoull(p, &end, 10);
      return end != p;
    }
    while (*p != ' ' && *p != '\0') ++p;
  }
  return false;
}

bool process_alive(int pid, std::uint64_t start_time) {
  if (pid <= 0) return false;
  if (::kill(pid, 0) != 0 && errno == ESRCH) return false;
  char state = '?';
  std::uint64_t start = 0;
  if (read_proc_stat(pid, &state, &start)) {
    if (state == 'Z' || state == 'X') return false;             // dead, not yet reaped
    if (start_time != 0U && start != start_time) return false;  // pid recycled
  }
  return true;
}

std::uint64_t own_start_time() {
  char state = '?';
  std::uint64_t start = 0;
  return read_proc_stat(static_cast<int>(::getpid()), &state, &start) ? start : 0U;
}

// ------------------------------------------------------------------------------------------
// Locking

/// After the previous owner died holding the mutex: make the derived state consistent again.
void repair_after_owner_death(SimBusShared* s) {
  std::uint32_t total = 0;
  for_each_node(s->active_mask, [&](std::uint32_t i) {
    NodeEntry& n = node_at(s, i);
    std::uint32_t count = 0;
    for (const PendingFrame& p : n.pending) count += p.used != 0U ? 1U : 0U;
    n.pending_count = count;
    total += count;
    if (count == 0U && (s->draining_mask & (std::uint64_t{1} << i)) != 0U) {
      s->draining_mask &= ~(std::uint64_t{1} << i);
      s->active_mask &= ~(std::uint64_t{1} << i);
    }
  });
  s->pending_total.store(total, std::memory_order_relaxed);
}

bool lock_bus(SimBusShared* s) {
  const int rc = pthread_mutex_lock(&s->mutex);
  if (rc == 0) return true;
  if (rc == EOWNERDEAD) {
    repair_after_owner_death(s);
    pthread_mutex_consistent(&s->mutex);
    return true;
  }
  return false;
}

void unlock_bus(SimBusShared* s) { pthread_mutex_unlock(&s->mutex); }

// ------------------------------------------------------------------------------------------
// Delivery and arbitration (all under the mutex)

bool passes_filters(const NodeEntry& n, const hal::CanFrame& f) {
  if (n.filter_count == 0U) return true;
  for (std::uint32_t k = 0; k < n.filter_count; ++k) {
    const ShmFilter& sf = n.filters[k];
    hal::CanFilter flt;
    flt.id = sf.id;
    flt.mask = sf.mask;
    flt.extended = sf.extended != 0U;
    flt.match_kind = sf.match_kind != 0U;
    if (hal::can_filter_match(flt, f)) return true;
  }
  return false;
}

/// Put a frame on the bus: next sequence number, copy into the ring of every node that sees it.
void commit_frame(SimBusShared* s, const hal::CanFrame& f, std::uint32_t sender,
                  std::int64_t delivery_ns, std::uint64_t* wake_mask) {
  const std::uint64_t seq = s->next_seq++;
  const std::uint64_t ring_mask = s->ring_slots - 1U;
  for_each_node(live_mask(s), [&](std::uint32_t i) {
    NodeEntry& n = node_at(s, i);
    if (i == sender && n.receive_own == 0U) return;
    if (!passes_filters(n, f)) {
      bump(n.counters.rx_filtered);
      return;
    }
    const std::uint64_t head = n.rx_head.load(std::memory_order_relaxed);
    const std::uint64_t tail = n.rx_tail.load(std::memory_order_acquire);
    if (head - tail >= s->ring_slots) {
      bump(n.counters.rx_overruns);
      return;
    }
    RingSlot& slot = ring_of(s, i)[head & ring_mask];
    slot.frame = f;
    slot.frame.timestamp_ns = delivery_ns;
    slot.seq = seq;
    slot.sender = sender;
    n.rx_head.store(head + 1U, std::memory_order_release);
    *wake_mask |= std::uint64_t{1} << i;
  });
}

struct Candidate {
  std::uint32_t node = 0;
  std::uint32_t slot = 0;
  bool found = false;
};

std::int64_t earliest_submit(SimBusShared* s) {
  std::int64_t t = kNoTime;
  for_each_node(s->active_mask, [&](std::uint32_t i) {
    const NodeEntry& n = node_at(s, i);
    if (n.pending_count == 0U) return;
    for (const PendingFrame& p : n.pending) {
      if (p.used != 0U) t = std::min(t, p.submit_ns);
    }
  });
  return t;
}

/// The arbitration winner among the frames queued at or before t0.
Candidate pick_winner(SimBusShared* s, std::int64_t t0) {
  Candidate best;
  std::uint32_t best_key = 0;
  std::uint64_t best_order = 0;
  auto consider = [&](std::uint32_t node, std::uint32_t slot, const PendingFrame& p) {
    if (p.submit_ns > t0) return;
    if (!best.found || p.key < best_key || (p.key == best_key && p.order < best_order)) {
      best = Candidate{node, slot, true};
      best_key = p.key;
      best_order = p.order;
    }
  };
  for_each_node(s->active_mask, [&](std::uint32_t i) {
    const NodeEntry& n = node_at(s, i);
    if (n.pending_count == 0U) return;
    if (n.tx_fifo != 0U) {
      // only the oldest queued frame of the node contends
      std::uint32_t oldest = kSimMaxTxQueue;
      for (std::uint32_t k = 0; k < kSimMaxTxQueue; ++k) {
        if (n.pending[k].used != 0U &&
            (oldest == kSimMaxTxQueue || n.pending[k].order < n.pending[oldest].order)) {
          oldest = k;
        }
      }
      if (oldest != kSimMaxTxQueue) consider(i, oldest, n.pending[oldest]);
      return;
    }
    for (std::uint32_t k = 0; k < kSimMaxTxQueue; ++k) {
      if (n.pending[k].used != 0U) consider(i, k, n.pending[k]);
    }
  });
  return best;
}

bool decision_due(const SimBusShared* s, std::int64_t t0, std::int64_t now) {
  // Virtual time: frames queued at the same instant all contend, so decide only once time has
  // moved past t0. Real time: as soon as t0 is reached.
  return s->virtual_time != 0U ? t0 < now : t0 <= now;
}

/// Remove a queued frame of node i; a draining node's slot is freed with its last frame.
void remove_pending(SimBusShared* s, std::uint32_t i, std::uint32_t slot) {
  NodeEntry& n = node_at(s, i);
  n.pending[slot].used = 0;
  --n.pending_count;
  s->pending_total.store(s->pending_total.load(std::memory_order_relaxed) - 1U,
                         std::memory_order_relaxed);
  const std::uint64_t bit = std::uint64_t{1} << i;
  if (n.pending_count == 0U && (s->draining_mask & bit) != 0U) {
    s->draining_mask &= ~bit;
    s->active_mask &= ~bit;
  }
}

/// Decide every arbitration that is due at bus time `now`.
void arbitrate(SimBusShared* s, std::int64_t now, std::uint64_t* wake_mask) {
  while (s->pending_total.load(std::memory_order_relaxed) > 0U) {
    const std::int64_t t0 =
        std::max(s->bus_free_at.load(std::memory_order_relaxed), earliest_submit(s));
    if (!decision_due(s, t0, now)) break;
    const Candidate c = pick_winner(s, t0);
    if (!c.found) break;  // cannot happen: the earliest frame is queued at or before t0
    const PendingFrame& p = node_at(s, c.node).pending[c.slot];
    const std::int64_t done = t0 + p.duration_ns;
    commit_frame(s, p.frame, c.node, done, wake_mask);
    remove_pending(s, c.node, c.slot);
    s->bus_free_at.store(done, std::memory_order_relaxed);
  }
}

/// Earliest time at which something not yet delivered becomes deliverable (after arbitrate()).
std::int64_t next_delivery_locked(SimBusShared* s, std::int64_t now) {
  const std::int64_t free_at = s->bus_free_at.load(std::memory_order_relaxed);
  if (free_at > now) return free_at;  // a frame is still on the bus
  if (s->pending_total.load(std::memory_order_relaxed) == 0U) return kNoTime;
  const std::int64_t t0 = std::max(free_at, earliest_submit(s));
  const Candidate c = pick_winner(s, t0);
  if (!c.found) return kNoTime;
  return t0 + node_at(s, c.node).pending[c.slot].duration_ns;
}

/// Node i's process leaves (or has died). Frames it queued that have not won the bus yet stay
/// queued and contend as before (the slot drains: its sender receives nothing more, counts as
/// gone, and the slot is freed with its last frame), as a CAN controller transmits what was
/// accepted for transmission and SocketCAN sends what a closed socket had queued.
void leave_node(SimBusShared* s, std::uint32_t i) {
  NodeEntry& n = node_at(s, i);
  n.active.store(0, std::memory_order_release);
  n.pid = 0;
  const std::uint64_t bit = std::uint64_t{1} << i;
  if (n.pending_count > 0U) {
    s->draining_mask |= bit;
    return;
  }
  s->active_mask &= ~bit;
  s->draining_mask &= ~bit;
}

/// Free the slots of nodes whose process is gone (frames due by now are delivered first).
void reclaim_dead_nodes(SimBusShared* s, std::uint32_t self, std::uint64_t* wake_mask) {
  arbitrate(s, bus_now(s), wake_mask);
  for_each_node(live_mask(s), [&](std::uint32_t i) {
    if (i == self) return;
    const NodeEntry& n = node_at(s, i);
    if (!process_alive(n.pid, n.start_time)) leave_node(s, i);
  });
  *wake_mask &= live_mask(s);
}

void register_node(SimBusShared* s, std::uint32_t i, const SimCanBusOptions& o, int pid,
                   std::uint64_t start_time) {
  NodeEntry& n = node_at(s, i);
  n.pid = pid;
  n.start_time = start_time;
  n.receive_own = o.receive_own ? 1U : 0U;
  n.tx_fifo = o.tx_fifo ? 1U : 0U;
  n.tx_depth = static_cast<std::uint16_t>(o.tx_queue_depth);
  n.wake_batch = o.wake_batch;
  n.wake_on_submit.store(0, std::memory_order_relaxed);
  n.filter_count = 0;
  n.pending_count = 0;
  for (PendingFrame& p : n.pending) p.used = 0;
  n.counters.tx_frames.store(0, std::memory_order_relaxed);
  n.counters.rx_frames.store(0, std::memory_order_relaxed);
  n.counters.tx_dropped.store(0, std::memory_order_relaxed);
  n.counters.rx_overruns.store(0, std::memory_order_relaxed);
  n.counters.rx_filtered.store(0, std::memory_order_relaxed);
  n.counters.io_errors.store(0, std::memory_order_relaxed);
  n.rx_head.store(0, std::memory_order_relaxed);
  n.rx_tail.store(0, std::memory_order_relaxed);
  n.waiters.store(0, std::memory_order_relaxed);
  n.active.store(1, std::memory_order_release);
  s->active_mask |= std::uint64_t{1} << i;
}

// ------------------------------------------------------------------------------------------
// Options

bool name_valid(const std::string& name) {
  if (name.empty() || name.size() > kSimMaxNameLen) return false;
  for (const char c : name) {
    const bool ok = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '.' || c == '-';
    if (!ok) return false;
  }
  return true;
}

std::string validate(const SimCanBusOptions& o) {
  if (!name_valid(o.name)) {
    return "invalid bus name '" + o.name +
           "': use 1 to 32 characters from A-Z a-z 0-9 _ . - (no slashes or spaces)";
  }
  if (o.nominal_bitrate == 0U || o.nominal_bitrate > 1'000'000U) {
    return "nominal_bitrate " + std::to_string(o.nominal_bitrate) +
           " out of range (1..1000000 bit/s)";
  }
  if (o.fd && (o.data_bitrate < o.nominal_bitrate || o.data_bitrate > 16'000'000U)) {
    return "data_bitrate " + std::to_string(o.data_bitrate) + " out of range (nominal_bitrate " +
           std::to_string(o.nominal_bitrate) + "..16000000 bit/s)";
  }
  if (!std::has_single_bit(o.ring_slots) || o.ring_slots < 16U || o.ring_slots > 65536U) {
    return "ring_slots " + std::to_string(o.ring_slots) + " invalid (a power of two, 16..65536)";
  }
  if (o.max_nodes < 2U || o.max_nodes > kSimMaxNodes) {
    return "max_nodes " + std::to_string(o.max_nodes) + " out of range (2.." +
           std::to_string(kSimMaxNodes) + ")";
  }
  if (o.receive_spin_ns < 0 || o.receive_spin_ns > 10'000'000) {
    return "receive_spin_ns " + std::to_string(o.receive_spin_ns) + " out of range (0..10000000)";
  }
  if (o.wake_batch < 1U || o.wake_batch > o.ring_slots / 2U) {
    return "wake_batch " + std::to_string(o.wake_batch) + " out of range (1.." +
           std::to_string(o.ring_slots / 2U) + ", half the ring)";
  }
  if (o.tx_queue_depth < 1U || o.tx_queue_depth > kSimMaxTxQueue) {
    return "tx_queue_depth " + std::to_string(o.tx_queue_depth) + " out of range (1.." +
           std::to_string(kSimMaxTxQueue) + ")";
  }
  return {};
}

const char* on_off(bool b) { return b ? "on" : "off"; }

/// Differences between the bus's settings and the requested ones ("" when none).
std::string settings_mismatch(const SimBusShared* s, const SimCanBusOptions& o) {
  std::string m;
  auto add = [&](const char* what, const std::string& bus, const std::string& req) {
    if (!m.empty()) m += "; ";
    m += std::string(what) + ": bus has " + bus + ", requested " + req;
  };
  if ((s->fd != 0U) != o.fd) add("fd", on_off(s->fd != 0U), on_off(o.fd));
  if (s->nominal_bitrate != o.nominal_bitrate) {
    add("nominal_bitrate", std::to_string(s->nominal_bitrate), std::to_string(o.nominal_bitrate));
  }
  if (s->fd != 0U && o.fd && s->data_bitrate != o.data_bitrate) {
    add("data_bitrate", std::to_string(s->data_bitrate), std::to_string(o.data_bitrate));
  }
  if ((s->timing_model != 0U) != o.timing_model) {
    add("timing_model", on_off(s->timing_model != 0U), on_off(o.timing_model));
  }
  if ((s->virtual_time != 0U) != o.virtual_time) {
    add("clock", s->virtual_time != 0U ? "virtual" : "real", o.virtual_time ? "virtual" : "real");
  }
  if (s->ring_slots != o.ring_slots) {
    add("ring_slots", std::to_string(s->ring_slots), std::to_string(o.ring_slots));
  }
  if (s->max_nodes != o.max_nodes) {
    add("max_nodes", std::to_string(s->max_nodes), std::to_string(o.max_nodes));
  }
  return m;
}

void set_error(std::string* error, const std::string& bus, const std::string& text) {
  if (error != nullptr) *error = "sim bus '" + bus + "': " + text;
}

std::string errno_text(const char* call) {
  return std::string(call) + " failed: " + std::strerror(errno);
}

void sleep_briefly() {
  timespec ts{0, 200'000};
  nanosleep(&ts, nullptr);
}

/// Initialise a freshly created (zero-filled) segment and register the creator as node 0.
bool init_segment(void* mem, std::size_t size, const SimCanBusOptions& o, int pid,
                  std::uint64_t start_time) {
  auto* s = new (mem) SimBusShared{};
  s->layout_version = kLayoutVersion;
  s->total_size = size;
  s->header_size = static_cast<std::uint32_t>(sizeof(SimBusShared));
  s->node_size = static_cast<std::uint32_t>(sizeof(NodeEntry));
  s->slot_size = static_cast<std::uint32_t>(sizeof(RingSlot));
  s->nominal_bitrate = o.nominal_bitrate;
  s->data_bitrate = o.fd ? o.data_bitrate : 0U;
  s->ring_slots = o.ring_slots;
  s->max_nodes = o.max_nodes;
  s->fd = o.fd ? 1U : 0U;
  s->timing_model = o.timing_model ? 1U : 0U;
  s->virtual_time = o.virtual_time ? 1U : 0U;
  s->creator_pid = pid;
  s->node_offset = header_bytes();
  s->ring_offset = header_bytes() + static_cast<std::size_t>(o.max_nodes) * sizeof(NodeEntry);
  for (std::uint32_t i = 0; i < o.max_nodes; ++i) {
    void* p = reinterpret_cast<unsigned char*>(mem) + s->node_offset + i * sizeof(NodeEntry);
    new (p) NodeEntry{};
  }
  pthread_mutexattr_t attr;
  if (pthread_mutexattr_init(&attr) != 0) return false;
  bool ok = pthread_mutexattr_setpshared(&attr, PTHREAD_PROCESS_SHARED) == 0 &&
            pthread_mutexattr_setrobust(&attr, PTHREAD_MUTEX_ROBUST) == 0 &&
            pthread_mutex_init(&s->mutex, &attr) == 0;
  pthread_mutexattr_destroy(&attr);
  if (!ok) return false;
  s->bus_free_at.store(0, std::memory_order_relaxed);
  s->virtual_now.store(0, std::memory_order_relaxed);
  register_node(s, 0, o, pid, start_time);
  s->magic.store(kMagic, std::memory_order_release);
  return true;
}

}  // namespace

// ------------------------------------------------------------------------------------------
// SimCanBus

std::unique_ptr<SimCanBus> SimCanBus::open(const SimCanBusOptions& options, std::string* error) {
  const std::string& bus = options.name;
  if (const std::string problem = validate(options); !problem.empty()) {
    set_error(error, bus, problem);
    return nullptr;
  }
  const std::string path = "/mc-canbus-" + bus;
  const std::string file = "/dev/shm" + path;
  const int pid = static_cast<int>(::getpid());
  const std::uint64_t start_time = own_start_time();
  const std::int64_t deadline = monotonic_ns() + kOpenWaitNs;

  auto make = [&](SimBusShared* s, std::size_t size, std::uint32_t node) {
    std::unique_ptr<SimCanBus> b(new SimCanBus());
    b->shm_ = s;
    b->map_size_ = size;
    b->owner_pid_ = pid;
    b->node_ = node;
    b->spin_ns_ = options.receive_spin_ns;
    std::snprintf(b->shm_path_, sizeof b->shm_path_, "%s", path.c_str());
    std::snprintf(b->display_name_, sizeof b->display_name_, "sim:%s", bus.c_str());
    return b;
  };

  for (int attempt = 0; attempt < kOpenAttempts; ++attempt) {
    int fd = shm_open(path.c_str(), O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, 0660);
    if (fd >= 0) {  // we create the bus
      const std::size_t size = layout_bytes(options.ring_slots, options.max_nodes);
      if (ftruncate(fd, static_cast<off_t>(size)) != 0) {
        set_error(error, bus, errno_text("ftruncate") + " (" + file + ")");
        shm_unlink(path.c_str());
        ::close(fd);
        return nullptr;
      }
      void* mem = mmap(nullptr, size, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
      ::close(fd);
      if (mem == MAP_FAILED) {
        set_error(error, bus, errno_text("mmap"));
        shm_unlink(path.c_str());
        return nullptr;
      }
      if (!init_segment(mem, size, options, pid, start_time)) {
        set_error(error, bus, "cannot initialise the process-shared robust mutex");
        munmap(mem, size);
        shm_unlink(path.c_str());
        return nullptr;
      }
      return make(static_cast<SimBusShared*>(mem), size, 0);
    }
    if (errno != EEXIST) {
      set_error(error, bus, errno_text("shm_open") + " (" + file + ")");
      return nullptr;
    }

    // The bus exists: open it and wait until its creator has published it.
    fd = shm_open(path.c_str(), O_RDWR | O_CLOEXEC, 0);
    if (fd < 0) {
      if (errno == ENOENT) continue;  // unlinked meanwhile: try to create it
      set_error(error, bus, errno_text("shm_open") + " (" + file + ")");
      return nullptr;
    }
    struct stat st {};
    for (;;) {
      if (fstat(fd, &st) != 0) {
        set_error(error, bus, errno_text("fstat"));
        ::close(fd);
        return nullptr;
      }
      if (static_cast<std::size_t>(st.st_size) >= header_bytes()) break;
      if (monotonic_ns() > deadline) {
        set_error(
            error, bus,
            file + " exists but was never initialised (its creator may have died); remove it");
        ::close(fd);
        return nullptr;
      }
      sleep_briefly();
    }
    const auto size = static_cast<std::size_t>(st.st_size);
    void* mem = mmap(nullptr, size, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    ::close(fd);
    if (mem == MAP_FAILED) {
      set_error(error, bus, errno_text("mmap"));
      return nullptr;
    }
    auto* s = static_cast<SimBusShared*>(mem);
    auto fail = [&](const std::string& text) {
      munmap(mem, size);
      set_error(error, bus, text);
      return nullptr;
    };
    for (;;) {
      const std::uint32_t magic = s->magic.load(std::memory_order_acquire);
      if (magic == kMagic) break;
      if (magic != 0U) return fail(file + " is not a sim bus segment");
      if (monotonic_ns() > deadline) {
        return fail(file + " exists but was never initialised (its creator may have died); " +
                    "remove it");
      }
      sleep_briefly();
    }
    if (s->layout_version != kLayoutVersion || s->total_size != size ||
        s->header_size != sizeof(SimBusShared) || s->node_size != sizeof(NodeEntry) ||
        s->slot_size != sizeof(RingSlot)) {
      return fail(file + " has layout version " + std::to_string(s->layout_version) +
                  " (this build uses " + std::to_string(kLayoutVersion) +
                  ") or a different layout; stop its users or remove it");
    }
    if (!lock_bus(s)) return fail("cannot lock the bus mutex (not recoverable)");
    if (s->retired != 0U) {  // its last node left: start over
      unlock_bus(s);
      munmap(mem, size);
      continue;
    }
    std::uint64_t wake = 0;
    reclaim_dead_nodes(s, kSimMaxNodes, &wake);
    if (live_mask(s) == 0U) {
      // Stale: every user died. Replace it by a fresh bus with our settings.
      s->retired = 1;
      shm_unlink(path.c_str());
      unlock_bus(s);
      munmap(mem, size);
      continue;
    }
    if (const std::string m = settings_mismatch(s, options); !m.empty()) {
      unlock_bus(s);
      wake_nodes(s, wake);
      return fail("settings differ from the running bus (" + m + "); not joined");
    }
    std::uint32_t slot = s->max_nodes;
    for (std::uint32_t i = 0; i < s->max_nodes; ++i) {
      if ((s->active_mask & (std::uint64_t{1} << i)) == 0U) {
        slot = i;
        break;
      }
    }
    if (slot == s->max_nodes) {
      unlock_bus(s);
      wake_nodes(s, wake);
      return fail("bus full (" + std::to_string(s->max_nodes) + " nodes)");
    }
    register_node(s, slot, options, pid, start_time);
    unlock_bus(s);
    wake_nodes(s, wake);
    return make(s, size, slot);
  }
  set_error(error, bus, "could not join: the bus was being created and removed concurrently");
  return nullptr;
}

SimCanBus::~SimCanBus() { release(); }

void SimCanBus::release() {
  if (shm_ == nullptr) return;
  if (static_cast<int>(::getpid()) == owner_pid_) {
    std::uint64_t wake = 0;
    std::uint64_t force = 0;
    if (lock_bus(shm_)) {
      arbitrate(shm_, bus_now(shm_), &wake);
      leave_node(shm_, node_);
      reclaim_dead_nodes(shm_, kSimMaxNodes, &wake);
      // A departure is news to every node: the time master ends on it, a batched receiver
      // (the bus logger) drains what it has.
      force = live_mask(shm_);
      if (live_mask(shm_) == 0U) {
        shm_->retired = 1;
        shm_unlink(shm_path_);
        wake = 0;
      }
      unlock_bus(shm_);
    }
    wake_nodes(shm_, wake, force);
  }
  // In a forked child the node belongs to the parent: only drop the mapping.
  munmap(shm_, map_size_);
  shm_ = nullptr;
}

hal::CanStatus SimCanBus::send(const hal::CanFrame& frame) {
  if (shm_ == nullptr) return hal::CanStatus::kClosed;
  if (!hal::can_frame_valid(frame)) return hal::CanStatus::kInvalidFrame;
  if (frame.fd() && shm_->fd == 0U) return hal::CanStatus::kFdNotEnabled;
  NodeEntry& me = node_at(shm_, node_);
  if (!lock_bus(shm_)) {
    me.counters.io_errors.fetch_add(1U, std::memory_order_relaxed);
    return hal::CanStatus::kIoError;
  }
  hal::CanStatus status = hal::CanStatus::kOk;
  std::uint64_t wake = 0;
  std::uint64_t force = 0;
  const std::int64_t now = bus_now(shm_);
  if (shm_->timing_model == 0U) {
    commit_frame(shm_, frame, node_, now, &wake);
    bump(me.counters.tx_frames);
  } else {
    arbitrate(shm_, now, &wake);
    if (me.pending_count >= me.tx_depth) {
      bump(me.counters.tx_dropped);
      status = hal::CanStatus::kWouldBlock;
    } else {
      std::uint32_t k = 0;
      while (me.pending[k].used != 0U) ++k;  // pending_count < tx_depth <= kSimMaxTxQueue
      PendingFrame& p = me.pending[k];
      p.frame = frame;
      p.frame.timestamp_ns = 0;
      p.submit_ns = now;
      p.duration_ns = sim_can_frame_duration_ns(frame, bit_timing());
      p.order = shm_->next_order++;
      p.key = sim_can_arbitration_key(frame);
      p.used = 1;
      ++me.pending_count;
      shm_->pending_total.store(shm_->pending_total.load(std::memory_order_relaxed) + 1U,
                                std::memory_order_relaxed);
      bump(me.counters.tx_frames);
      arbitrate(shm_, now, &wake);
      // On the real clock, sleeping receivers must learn when the bus frees up next.
      if (shm_->virtual_time == 0U && shm_->pending_total.load(std::memory_order_relaxed) > 0U) {
        force = live_mask(shm_);
      }
      force |= submit_watchers(shm_, node_);
    }
  }
  unlock_bus(shm_);
  wake_nodes(shm_, wake, force);
  return status;
}

hal::CanStatus SimCanBus::receive(hal::CanFrame& out, std::int64_t timeout_ns) {
  if (shm_ == nullptr) return hal::CanStatus::kClosed;
  NodeEntry& me = node_at(shm_, node_);
  const bool timing = shm_->timing_model != 0U;
  const bool virt = shm_->virtual_time != 0U;
  const std::uint64_t ring_mask = shm_->ring_slots - 1U;
  const RingSlot* ring = ring_of(shm_, node_);
  const std::int64_t wall_deadline = timeout_ns > 0 ? monotonic_ns() + timeout_ns : 0;
  bool spun = !spin_worthwhile();
  std::int64_t blocked_since = 0;  // when this call first found nothing to receive

  for (;;) {
    // Timing model on the real clock: decide arbitrations that have become due (cheap check
    // first). On the virtual clock a decision falls due only when time moves, and the time
    // master's set_virtual_time_ns() makes it then: a receiver never needs the mutex.
    if (timing && !virt && shm_->pending_total.load(std::memory_order_acquire) > 0U &&
        shm_->bus_free_at.load(std::memory_order_relaxed) <= bus_now(shm_)) {
      std::uint64_t wake = 0;
      if (lock_bus(shm_)) {
        arbitrate(shm_, bus_now(shm_), &wake);
        unlock_bus(shm_);
        wake_nodes(shm_, wake & ~(std::uint64_t{1} << node_));
      }
    }

    const std::uint64_t tail = me.rx_tail.load(std::memory_order_relaxed);
    const std::uint64_t head = me.rx_head.load(std::memory_order_acquire);
    std::int64_t next_event = kNoTime;
    if (tail != head) {
      const RingSlot& slot = ring[tail & ring_mask];
      const std::int64_t delivery = slot.frame.timestamp_ns;
      if (!timing || delivery <= bus_now(shm_)) {
        out = slot.frame;
        me.rx_tail.store(tail + 1U, std::memory_order_release);
        bump(me.counters.rx_frames);
        if (blocked_since != 0) note_wait(monotonic_ns() - blocked_since);
        return hal::CanStatus::kOk;
      }
      next_event = delivery;  // on the bus, not delivered yet
    }
    if (timeout_ns == 0) return hal::CanStatus::kWouldBlock;
    if (blocked_since == 0) blocked_since = monotonic_ns();
    // Something to look at again: a new frame, or (virtual clock) the time reaching the oldest.
    auto news = [&] {
      if (me.rx_head.load(std::memory_order_acquire) != head) return true;
      return virt && next_event != kNoTime && bus_now(shm_) >= next_event;
    };

    // How long to sleep: the caller's wall-time limit, and on the real clock with the timing
    // model until the next thing on the bus can happen.
    std::int64_t wait_ns = -1;
    if (timeout_ns > 0) {
      wait_ns = wall_deadline - monotonic_ns();
      if (wait_ns <= 0) {
        note_wait(monotonic_ns() - blocked_since);
        return hal::CanStatus::kTimeout;
      }
    }
    if (timing && !virt) {
      if (shm_->pending_total.load(std::memory_order_acquire) > 0U) {
        next_event = std::min(next_event, shm_->bus_free_at.load(std::memory_order_relaxed));
      }
      if (next_event != kNoTime) {
        const std::int64_t until = next_event - monotonic_ns();
        if (until <= 0) continue;
        wait_ns = wait_ns < 0 ? until : std::min(wait_ns, until);
      }
    }

    if (!spun) {  // poll a little before sleeping (once per call)
      spun = true;
      std::int64_t spin = spin_ns_;
      if (wait_ns >= 0) spin = std::min(spin, wait_ns);
      (void)poll_until(monotonic_ns() + spin, news);
      continue;  // look again, then sleep with the remaining time
    }

    me.waiters.fetch_add(1U, std::memory_order_seq_cst);
    const std::uint32_t word = me.wake_word.load(std::memory_order_seq_cst);
    if (!news()) {
      timespec ts{};
      const timespec* tsp = nullptr;
      if (wait_ns >= 0) {
        ts.tv_sec = static_cast<time_t>(wait_ns / 1'000'000'000);
        ts.tv_nsec = static_cast<long>(wait_ns % 1'000'000'000);
        tsp = &ts;
      }
      futex(&me.wake_word, FUTEX_WAIT, word, tsp);
    }
    me.waiters.fetch_sub(1U, std::memory_order_seq_cst);
  }
}

hal::CanStatus SimCanBus::set_filters(std::span<const hal::CanFilter> filters) {
  if (shm_ == nullptr) return hal::CanStatus::kClosed;
  if (filters.size() > kSimMaxFilters) return hal::CanStatus::kIoError;
  NodeEntry& me = node_at(shm_, node_);
  if (!lock_bus(shm_)) {
    me.counters.io_errors.fetch_add(1U, std::memory_order_relaxed);
    return hal::CanStatus::kIoError;
  }
  for (std::size_t k = 0; k < filters.size(); ++k) {
    ShmFilter& sf = me.filters[k];
    sf.id = filters[k].id;
    sf.mask = filters[k].mask;
    sf.extended = filters[k].extended ? 1U : 0U;
    sf.match_kind = filters[k].match_kind ? 1U : 0U;
  }
  me.filter_count = static_cast<std::uint32_t>(filters.size());
  unlock_bus(shm_);
  return hal::CanStatus::kOk;
}

bool SimCanBus::fd_enabled() const { return shm_ != nullptr && shm_->fd != 0U; }

hal::CanCounters SimCanBus::counters() const {
  hal::CanCounters c;
  if (shm_ == nullptr) return c;
  const NodeCounters& n = node_at(shm_, node_).counters;
  c.tx_frames = n.tx_frames.load(std::memory_order_relaxed);
  c.rx_frames = n.rx_frames.load(std::memory_order_relaxed);
  c.tx_dropped = n.tx_dropped.load(std::memory_order_relaxed);
  c.rx_overruns = n.rx_overruns.load(std::memory_order_relaxed);
  c.rx_filtered = n.rx_filtered.load(std::memory_order_relaxed);
  c.io_errors = n.io_errors.load(std::memory_order_relaxed);
  return c;
}

hal::CanBitTiming SimCanBus::bit_timing() const {
  hal::CanBitTiming t;
  if (shm_ == nullptr) return t;
  t.nominal_bitrate = shm_->nominal_bitrate;
  t.data_bitrate = shm_->data_bitrate;
  return t;
}

bool SimCanBus::timing_model() const { return shm_ != nullptr && shm_->timing_model != 0U; }

bool SimCanBus::virtual_time() const { return shm_ != nullptr && shm_->virtual_time != 0U; }

std::int64_t SimCanBus::bus_time_ns() const {
  if (shm_ == nullptr) return monotonic_ns();
  return bus_now(shm_);
}

bool SimCanBus::set_virtual_time_ns(std::int64_t t_ns) {
  if (shm_ == nullptr || shm_->virtual_time == 0U) return false;
  if (!lock_bus(shm_)) return false;
  if (t_ns < shm_->virtual_now.load(std::memory_order_relaxed)) {
    unlock_bus(shm_);
    return false;
  }
  shm_->virtual_now.store(t_ns, std::memory_order_release);
  std::uint64_t wake = 0;
  arbitrate(shm_, t_ns, &wake);
  wake = live_mask(shm_);  // frames may have become deliverable in any ring
  unlock_bus(shm_);
  wake_nodes(shm_, wake);
  return true;
}

std::int64_t SimCanBus::next_delivery_ns() {
  if (shm_ == nullptr || shm_->timing_model == 0U) return kNoTime;
  if (!lock_bus(shm_)) return kNoTime;
  const std::int64_t now = bus_now(shm_);
  std::uint64_t wake = 0;
  arbitrate(shm_, now, &wake);
  const std::int64_t next = next_delivery_locked(shm_, now);
  unlock_bus(shm_);
  wake_nodes(shm_, wake);
  return next;
}

void SimCanBus::set_wake_on_submit(bool on) {
  if (shm_ != nullptr) node_at(shm_, node_).wake_on_submit.store(on ? 1U : 0U);
}

std::uint32_t SimCanBus::activity_token() const {
  if (shm_ == nullptr) return 0;
  return node_at(shm_, node_).wake_word.load(std::memory_order_seq_cst);
}

void SimCanBus::wait_activity(std::uint32_t token, std::int64_t timeout_ns) {
  if (shm_ == nullptr || timeout_ns <= 0) return;
  NodeEntry& me = node_at(shm_, node_);
  auto changed = [&] { return me.wake_word.load(std::memory_order_seq_cst) != token; };
  if (changed()) return;
  const std::int64_t start = monotonic_ns();
  if (spin_worthwhile()) {
    if (poll_until(start + std::min(spin_ns_, timeout_ns), changed)) {
      note_wait(monotonic_ns() - start);
      return;
    }
  }
  const std::int64_t left = start + timeout_ns - monotonic_ns();
  if (left > 0) {
    me.waiters.fetch_add(1U, std::memory_order_seq_cst);
    if (!changed()) {
      timespec ts{};
      ts.tv_sec = static_cast<time_t>(left / 1'000'000'000);
      ts.tv_nsec = static_cast<long>(left % 1'000'000'000);
      futex(&me.wake_word, FUTEX_WAIT, token, &ts);
    }
    me.waiters.fetch_sub(1U, std::memory_order_seq_cst);
  }
  note_wait(monotonic_ns() - start);
}

bool SimCanBus::spin_worthwhile() const { return spin_ns_ > 0 && spin_hits_ >= 0.5; }

void SimCanBus::note_wait(std::int64_t waited_ns) {
  // exponential average over about 8 waits of "the wait was short enough to spin through"
  spin_hits_ += ((waited_ns <= spin_ns_ ? 1.0 : 0.0) - spin_hits_) / 8.0;
}

std::int64_t SimCanBus::advance_to_next_delivery(std::int64_t limit_ns) {
  if (shm_ == nullptr || shm_->timing_model == 0U || shm_->virtual_time == 0U) return kNoTime;
  if (!lock_bus(shm_)) return kNoTime;
  std::uint64_t wake = 0;
  const std::int64_t now = shm_->virtual_now.load(std::memory_order_relaxed);
  arbitrate(shm_, now, &wake);
  const std::int64_t next = next_delivery_locked(shm_, now);
  if (next != kNoTime && next <= limit_ns && next >= now) {
    shm_->virtual_now.store(next, std::memory_order_seq_cst);
    arbitrate(shm_, next, &wake);
    wake = live_mask(shm_);  // frames may have become deliverable in any ring
  }
  unlock_bus(shm_);
  wake_nodes(shm_, wake);
  return next;
}

std::size_t SimCanBus::joined_nodes() {
  if (shm_ == nullptr || !lock_bus(shm_)) return 0;
  const auto n = static_cast<std::size_t>(std::popcount(live_mask(shm_)));
  unlock_bus(shm_);
  return n;
}

void SimCanBus::lock_and_abandon_for_test() {
  if (shm_ != nullptr) (void)lock_bus(shm_);
}

}  // namespace hal_linux

// User-space CAN bus shared by processes of one machine (for kernels without CAN / vcan).
//
// Design
// ------
// One POSIX shared-memory segment per bus name ("/mc-canbus-<name>", i.e.
// /dev/shm/mc-canbus-<name>) holds
//   - a header: magic, layout version, segment size, the bus-wide settings (FD on/off, bit rates,
//     timing model, clock source, ring size, node table size), a process-shared ROBUST pthread
//     mutex, the virtual clock, the arbitration state (bus_free_at, pending frame count) and the
//     global 64-bit frame sequence number;
//   - a node table: per joined node its pid and process start time (so a recycled pid is not taken
//     for a live node), its receive options and acceptance filters, its counters, its transmit
//     queue (pending frames of the timing model) and the control words of its receive ring;
//   - one receive ring of `ring_slots` frames per node slot.
//
// Delivery is done by the sender side, under the mutex: a frame that goes on the bus gets the
// next global sequence number and is copied into the ring of every node that should see it (all
// other nodes, the sender too when it asked for receive_own), after that node's acceptance
// filters. So every node sees the frames in the one global order, filters cost the receiver
// nothing, and a ring that is full drops the new frame for that node only and counts it in that
// node's rx_overruns - exactly the frames the node would have received, never silently (like a
// socket receive queue). The node resynchronises by itself: it simply reads on and receives the
// frames that arrive once it has made room. Each ring has a single consumer (the node's
// receive()) and its producers are serialised by the mutex, so rings are read without the mutex
// (acquire/release on the head and tail indices).
//
// Receivers block on a 32-bit futex word of their own node (SYS_futex, shared, not PRIVATE),
// bumped by every producer that writes into their ring and by every advance of virtual time; a
// producer calls FUTEX_WAKE only when the node has announced a waiter and has something to
// receive now (wake_batch frames in its ring, the oldest delivered: on the virtual clock a frame
// still on the bus wakes nobody until time reaches its end), so send() makes no system call when
// nobody sleeps and a lockstep cycle wakes a process only for what it can take. A node may poll
// its ring for a while before it sleeps (receive_spin_ns): a faster wake-up for a busy CPU. The
// time master waits for the firmware with wait_activity(), woken when another node queues a
// frame (set_wake_on_submit) instead of polling the bus.
//
// Creation and teardown: the creator opens with O_CREAT|O_EXCL, sizes the segment, initialises
// the header and its own node entry and then publishes the magic with release semantics; openers
// wait for it (bounded, 2 s). Every join and leave first reclaims the node slots of dead
// processes (kill(pid, 0), zombies and recycled pids detected through /proc/<pid>/stat). A
// segment in which no live node remains (all its users crashed) is not patched up but replaced: it
// is marked retired under its mutex and unlinked, and the opener creates a fresh one with its own
// settings (so no stale frames, virtual time or settings of a dead bus survive). The last live
// node to leave retires and unlinks the segment the same way; an opener that finds a retired
// segment simply starts over. A process that dies holding the mutex is recovered from with
// pthread_mutex_consistent (EOWNERDEAD); the shared state is written so that a half-done update
// is either invisible (ring heads are published last) or repaired (pending counts are recounted).
//
// Timing model (options.timing_model):
//   OFF: zero latency like vcan: a frame is committed at once, delivery time = send time.
//   ON:  frames occupy the bus for their worst-case duration (protocol/can_timing.hpp) and
//        contend by identifier. send() only queues the frame in the node's transmit queue
//        (tx_queue_depth slots; full: kWouldBlock and tx_dropped). Arbitration is decided lazily
//        under the mutex by whoever holds it next (send, receive, the time master, ...): for the
//        current bus time `now`, repeat: t0 = max(bus_free_at, earliest pending submit time);
//        stop if the decision at t0 is still open (see below); among the frames submitted at or
//        before t0 the lowest arbitration key wins (sim_can_arbitration_key: the bit sequence of
//        the arbitration field, so an 11-bit id weighs as id<<18 against 29-bit ids and a standard
//        frame beats an extended one with the same base id; equal keys go in send order); it is
//        committed to the rings at once with delivery time t0 + duration, and bus_free_at becomes
//        that time. A receiver sees a frame only once its delivery time has come; blocked
//        receivers wake up at the next delivery time by themselves (bounded futex waits).
//        Within a node, queued frames contend by identifier like the transmit buffers of a CAN
//        controller in priority mode; tx_fifo = true sends them strictly in order instead (like a
//        SocketCAN queue).
//        When the decision at t0 is taken: on the real clock as soon as now >= t0; on the virtual
//        clock only once time has moved past t0 (now > t0), so that every frame queued at the
//        same virtual instant takes part in the arbitration - which makes lockstep runs
//        deterministic, whatever the order in which the processes happened to call send().
//   A node that leaves still sends the frames it had queued: they contend as before, its slot
//   drains (it counts as gone at once and receives nothing) and is freed with its last frame
//   (as a CAN controller transmits what it accepted and SocketCAN what a closed socket queued);
//   they are lost only with the bus, when no joined node remains.
//
// Clock source (options.virtual_time):
//   REAL:    CLOCK_MONOTONIC.
//   VIRTUAL: a 64-bit time in the segment (starts at 0), advanced only by set_virtual_time_ns()
//            (never backwards) of the time master; read by all through bus_time_ns().
//            next_delivery_ns() tells the master the next time at which something becomes
//            deliverable, so a lockstep master can step to it. receive(timeout) still waits at
//            most `timeout` of wall time (a guard against a dead master); advancing virtual time
//            wakes the waiting receivers whose oldest frame it delivers.
//
// Bus-wide settings (fd, bit rates, timing model, clock source, ring_slots, max_nodes) are fixed
// by the creator; a joiner asking for different ones is refused with an error that names both
// values, and nothing on the bus changes. receive_own, tx_fifo, tx_queue_depth, receive_spin_ns
// and the filters are per node.
//
// Threads: send() may be called from any thread; receive() from one thread at a time per node.
// After fork() a child must not use its parent's SimCanBus (it is the parent's node): it opens
// its own. Destroying the inherited object in the child only unmaps it.
//
// Nothing per call allocates; send() holds the mutex only to copy the frame into the rings of
// its receivers (or into its transmit queue) and never blocks otherwise. open() allocates (error
// texts) and may wait up to 2 s for a creator.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "hal/can.hpp"
#include "protocol/can_timing.hpp"

namespace hal_linux {

/// Largest node table and per-node limits of the layout.
inline constexpr std::uint32_t kSimMaxNodes = 64;
inline constexpr std::uint32_t kSimMaxTxQueue = 64;
inline constexpr std::size_t kSimMaxFilters = 64;
inline constexpr std::size_t kSimMaxNameLen = 32;

struct SimCanBusOptions {
  /// Bus name, [A-Za-z0-9_.-]{1,32}; the segment is /dev/shm/mc-canbus-<name>.
  std::string name = "demo";

  // --- bus-wide settings (fixed by the creator, checked for every joiner) ---
  bool fd = true;                             ///< the bus carries CAN FD frames
  std::uint32_t nominal_bitrate = 1'000'000;  ///< bit/s, 1..1'000'000
  std::uint32_t data_bitrate = 5'000'000;     ///< FD data phase bit/s, nominal..16'000'000
  bool timing_model = false;                  ///< frames take bus time and arbitrate
  bool virtual_time = false;                  ///< bus clock = virtual time (else CLOCK_MONOTONIC)
  std::uint32_t ring_slots = 4096;            ///< receive ring per node, power of two 16..65536
  std::uint32_t max_nodes = 16;               ///< node table size, 2..kSimMaxNodes

  // --- per node ---
  bool receive_own = false;           ///< echo own frames back (CAN_RAW_RECV_OWN_MSGS)
  bool tx_fifo = false;               ///< timing model: send queued frames strictly in order
  std::uint32_t tx_queue_depth = 32;  ///< timing model: pending frames, 1..kSimMaxTxQueue
  /// Before it sleeps, a blocking receive() (and wait_activity()) polls for up to this long
  /// (0..10 ms): wakes up faster than the futex at the price of a busy CPU. 0 = sleep at once.
  /// Adaptive: no polling while most recent waits were longer than this.
  std::int64_t receive_spin_ns = 0;
  /// A sender wakes this node's blocked receive() only once this many frames are deliverable
  /// in its ring (1..ring_slots/2; 1: at every frame). For a listener that only records, such as
  /// the bus logger: it then wakes once per batch instead of once per frame, and its own receive
  /// timeout bounds how long a frame waits.
  std::uint32_t wake_batch = 1;
};

/// Arbitration key of a frame: the arbitration-field bits as sent, base id first (lower wins).
/// Layout (32 bits, MSB first): base id (11) | RTR or SRR | IDE | id extension (18) | RTR.
/// Standard: base = id, then RTR, IDE = 0, zeros. Extended: base = id >> 18, SRR = 1, IDE = 1,
/// id & 0x3FFFF, RTR. FD frames send a dominant RRS bit in the RTR position (rtr() is false).
[[nodiscard]] constexpr std::uint32_t sim_can_arbitration_key(const hal::CanFrame& f) {
  const std::uint32_t rtr = f.rtr() ? 1U : 0U;
  if (!f.extended()) return ((f.id & hal::kCanStdIdMask) << 21) | (rtr << 20);
  const std::uint32_t id = f.id & hal::kCanExtIdMask;
  return ((id >> 18) << 21) | (1U << 20) | (1U << 19) | ((id & 0x3FFFFU) << 1) | rtr;
}

/// Worst-case duration of a frame on a bus with the given bit timing (a remote frame carries no
/// data bytes whatever its length code says).
[[nodiscard]] constexpr std::int64_t sim_can_frame_duration_ns(const hal::CanFrame& f,
                                                               const hal::CanBitTiming& t) {
  protocol::FrameShape s;
  s.data_len = f.rtr() ? std::uint8_t{0} : f.len;
  s.extended = f.extended();
  s.fd = f.fd();
  s.brs = f.fd() && f.brs();
  const protocol::FrameBits bits = protocol::frame_bits_worst_case(s);
  return protocol::frame_duration_ns(bits, t.nominal_bitrate,
                                     t.data_bitrate == 0U ? t.nominal_bitrate : t.data_bitrate);
}

struct SimBusShared;  // the segment layout (sim_can_bus.cpp)

class SimCanBus final : public hal::CanBus {
 public:
  /// Join (or create) the bus options.name. Returns nullptr and sets *error (when error is not
  /// null) on invalid options, a settings mismatch with the existing bus, a full node table or a
  /// system failure.
  [[nodiscard]] static std::unique_ptr<SimCanBus> open(const SimCanBusOptions& options,
                                                       std::string* error);

  ~SimCanBus() override;
  SimCanBus(const SimCanBus&) = delete;
  SimCanBus& operator=(const SimCanBus&) = delete;

  // hal::CanBus
  hal::CanStatus send(const hal::CanFrame& frame) override;
  hal::CanStatus receive(hal::CanFrame& out, std::int64_t timeout_ns) override;
  /// Up to kSimMaxFilters filters (more: kIoError, filters unchanged). Frames already queued for
  /// this node stay queued.
  hal::CanStatus set_filters(std::span<const hal::CanFilter> filters) override;
  [[nodiscard]] bool fd_enabled() const override;
  [[nodiscard]] hal::CanCounters counters() const override;
  /// data_bitrate is 0 on a classical bus.
  [[nodiscard]] hal::CanBitTiming bit_timing() const override;
  /// "sim:<name>"
  [[nodiscard]] const char* name() const override { return display_name_; }

  // Bus clock and timing model.
  [[nodiscard]] bool timing_model() const;
  [[nodiscard]] bool virtual_time() const;
  /// Current bus time: CLOCK_MONOTONIC or the virtual time.
  [[nodiscard]] std::int64_t bus_time_ns() const;
  /// Advance the virtual time to t_ns and deliver what has become due; wakes the waiting
  /// receivers that can take a frame now. False (nothing changed) on a real-clock bus or when t_ns
  /// is before the current virtual time; setting the current time again is allowed.
  bool set_virtual_time_ns(std::int64_t t_ns);
  /// Earliest bus time at which a frame not yet delivered becomes deliverable (the end of the
  /// frame on the bus, or of the next arbitration winner); INT64_MAX when nothing is pending
  /// (always with the timing model off, where frames are delivered at once).
  [[nodiscard]] std::int64_t next_delivery_ns();

  /// For the lockstep time master: wake this node whenever another node queues a frame (timing
  /// model) or leaves, so that wait_activity() returns as soon as the firmware has answered.
  void set_wake_on_submit(bool on);
  /// A token for wait_activity(), read before looking at what one waits for.
  [[nodiscard]] std::uint32_t activity_token() const;
  /// Sleep until something was delivered to this node, virtual time advanced, a node left or
  /// (with set_wake_on_submit) queued a frame since `token` was read, or for at most
  /// `timeout_ns` of wall time; polls for receive_spin_ns first. No system call when it spins.
  void wait_activity(std::uint32_t token, std::int64_t timeout_ns);

  /// The lockstep master's step, under one lock: next_delivery_ns() and, when that is at or
  /// before limit_ns, set_virtual_time_ns() to it. Returns the next delivery time (INT64_MAX:
  /// nothing pending, or not a virtual-clock bus with the timing model).
  std::int64_t advance_to_next_delivery(std::int64_t limit_ns);

  /// This node's slot in the node table (0..max_nodes-1).
  [[nodiscard]] std::size_t node_index() const { return node_; }
  /// Joined nodes, including slots of processes that died and were not reclaimed yet
  /// (reclaiming happens when a node joins or leaves); not the slots of nodes that have left and
  /// whose queued frames are still waiting for the bus (those slots are taken until then).
  [[nodiscard]] std::size_t joined_nodes();

  /// For crash-recovery tests only: lock the bus mutex and return without unlocking it, so that
  /// a process that dies right after leaves the mutex owner-dead.
  void lock_and_abandon_for_test();

 private:
  SimCanBus() = default;

  void release();
  /// Spinning pays only when the waits are short: it is skipped while fewer than half of the
  /// recent waits (an average over about 8) ended within receive_spin_ns, e.g. while the other
  /// side of a lockstep cycle does nothing but integrate a heavy plant, or the machine is loaded.
  /// A firmware that waits once a cycle for a slow plant and then for several quick feedback
  /// frames keeps spinning for the quick ones.
  [[nodiscard]] bool spin_worthwhile() const;
  void note_wait(std::int64_t waited_ns);

  SimBusShared* shm_ = nullptr;
  std::size_t map_size_ = 0;
  int owner_pid_ = 0;
  std::uint32_t node_ = 0;
  std::int64_t spin_ns_ = 0;
  double spin_hits_ = 1.0;
  char shm_path_[48] = {};
  char display_name_[48] = {};
};

}  // namespace hal_linux

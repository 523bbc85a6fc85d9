// Spin-then-park waiting for the lock-free rings (spsc_ring.h, mpmc_ring.h), and
// the cache-line constant they lay their indices out with. docs/runtime-rings.md has the proofs.
//
// Wake-up protocol (no lost wake-ups). A ParkingSpot belongs to one condition of one ring
// ("not empty" or "not full"). The comments at each operation say which step it is.
//
//   notifier (after making the condition true)       waiter (after seeing the condition false)
//   (a) publish the index / cell sequence            (1) waiters_.fetch_add(1), seq_cst
//   (b) w = waiters_.load()                          (1') asymmetric protocol: heavy_barrier()
//   (c) if w != 0: epoch_.fetch_add(1), seq_cst;     (2) e = epoch_.load(), seq_cst
//       epoch_.notify_one()/notify_all()             (3) if ready() (loads of what (a) publishes):
//                                                        stop waiting
//                                                    (4) epoch_.wait(e); go to (2)
//
// The store-buffering race: (a) then (b) on one side, (1) then (3) on the other; at least one of
// (b) and (3) must see the other side's write, which needs a StoreLoad barrier on both sides.
// Two ways to get it (detail::Protocol, chosen per ring at construction from its WaitMode):
//
// kSeqCst (WaitMode::kParkPortable, and kPark where the OS has no membarrier): (a) is a seq_cst
//   exchange and (b) a seq_cst load, so all steps lie in one total order S. If (b) precedes (1)
//   in S, then (a) precedes (3) and the seq_cst load in (3) sees (a): the waiter does not block.
//   Otherwise (b) reads the waiter's increment and (c) runs. Price: one locked instruction (xchg)
//   per publication, on every push and pop.
// kAsymmetric (WaitMode::kPark on Linux): (a) is a plain release store and (b) a relaxed load kept
//   after it by a compiler-only signal fence; the waiter, after (1), calls heavy_barrier()
//   (membarrier(MEMBARRIER_CMD_PRIVATE_EXPEDITED)): the kernel makes every thread of the process
//   execute a full memory barrier at some point P between the call's entry (itself a full barrier
//   after (1)) and its return, and threads that are not running have one from the context switch.
//   If the notifier's P falls before its (b), then (b) reads the waiter's increment and (c) runs;
//   otherwise its (a) was globally visible at P, before heavy_barrier() returned, so the probe (3)
//   sees it. The notifier pays nothing but the release store and one load of a line that stays in
//   its cache while nobody waits; the waiter pays one system call (a few microseconds), once per
//   park, after it has spun and yielded. This is the asymmetric Dekker pattern of userspace RCU
//   and folly's asymmetric barriers; ThreadSanitizer sees only atomics on these words (no data on
//   them), so it neither needs nor misses the barrier.
//
// Both: either (2) read the epoch before (c), and then (4) returns because the epoch changed
// before or is notified after, or (2) read (c), which synchronizes with it (seq_cst RMW, seq_cst
// load), so (a) happens before (3). Either way the waiter never sleeps through a publication. One
// heavy barrier per park suffices: after it every notifier's (b) sees the waiter until it leaves.
// close() bumps the epoch of every spot unconditionally after setting its closed flag (seq_cst),
// which the ready() probes also read.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <thread>
#include <type_traits>

namespace xacktr::rings {

// Distance that keeps two atomics written by different threads from sharing a cache line
// (64-byte lines; 128 also defeats the adjacent-line prefetcher of x86 cores).
// std::hardware_destructive_interference_size is not used: GCC warns that it varies with -mtune.
inline constexpr std::size_t kCacheLineBytes = 128;

// One pause hint for spin loops (no memory effect).
inline void cpu_relax() noexcept {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#elif defined(__aarch64__)
  asm volatile("yield" ::: "memory");
#else
  std::this_thread::yield();
#endif
}

// What a ring's blocking push()/pop() does once spinning has not helped. Chosen per ring at
// construction; the try_* operations behave the same in both modes, only their cost differs.
enum class WaitMode : std::uint8_t {
  // Sleep on a futex (std::atomic::wait) until woken. On Linux (membarrier available) every
  // publication (push, pop, batch) is a release store plus one load of the parking spot's waiter
  // count; a thread about to sleep pays one membarrier system call (detail::Protocol::kAsymmetric).
  // Elsewhere it falls back to kParkPortable's protocol.
  kPark,
  // Never sleep: keep retrying with std::this_thread::yield(). Publications are plain release
  // stores and nothing else; a waiting thread burns its core.
  kSpin,
  // As kPark, with the portable protocol only (detail::Protocol::kSeqCst): every publication is a
  // seq_cst exchange plus one load, no system call ever except the futex. For comparison and for
  // platforms without membarrier.
  kParkPortable,
};

namespace detail {

// How a ring publishes and what a waiter does before sleeping (see the header comment).
enum class Protocol : std::uint8_t {
  kSpin,        // release publications; nobody parks
  kAsymmetric,  // release publications + relaxed waiter check; the waiter issues heavy_barrier()
  kSeqCst,      // seq_cst exchange publications + seq_cst waiter check
};

// True when heavy_barrier() is usable: membarrier(MEMBARRIER_CMD_PRIVATE_EXPEDITED) is supported
// and this process is registered for it (registration happens on the first call; thread-safe).
// Setting the environment variable XACKTR_RING_PORTABLE=1 before the first call makes it false.
[[nodiscard]] bool heavy_barrier_available() noexcept;
// A full memory barrier executed by every thread of this process (see the header comment).
// Precondition: heavy_barrier_available(). src/rings.cpp.
void heavy_barrier() noexcept;

[[nodiscard]] inline Protocol protocol_for(WaitMode mode) noexcept {
  if (mode == WaitMode::kSpin) return Protocol::kSpin;
  if (mode == WaitMode::kPark && heavy_barrier_available()) return Protocol::kAsymmetric;
  return Protocol::kSeqCst;
}

}  // namespace detail

// How long a blocking ring operation retries before it parks.
struct SpinPolicy {
  int pause_rounds = 256;  // attempts separated by cpu_relax()
  int yield_rounds = 8;    // further attempts separated by std::this_thread::yield()
};
inline constexpr SpinPolicy kDefaultSpinPolicy{};

// Parking place for the threads waiting on one condition. Threading: notify_one(), notify_all(),
// wake_all() and park_until() from any thread; park_until() may be called by several threads at
// once (MPMC rings), each parks independently.
class ParkingSpot {
 public:
  ParkingSpot() = default;
  ParkingSpot(const ParkingSpot&) = delete;
  ParkingSpot& operator=(const ParkingSpot&) = delete;

  // Step (b)/(c) for one waiter's worth of news. Call right after the publication (a): a seq_cst
  // one for Protocol::kSeqCst, a release store (or stronger) for kAsymmetric; never for kSpin.
  void notify_one(detail::Protocol protocol) noexcept {
    if (has_waiters(protocol)) wake(false);
  }
  // Step (b)/(c) when several waiters may now proceed (batches).
  void notify_all(detail::Protocol protocol) noexcept {
    if (has_waiters(protocol)) wake(true);
  }
  // Unconditional (c) for every waiter: close() uses it after its seq_cst store of the flag.
  void wake_all() noexcept { wake(true); }

  // Steps (1)-(4): blocks until ready() returns true. ready() must read the state the notifiers
  // publish with seq_cst loads, and may return true spuriously (the caller retries its operation).
  // `protocol` is the one the notifiers of this spot use (not kSpin).
  template <typename Ready>
  void park_until(Ready&& ready, detail::Protocol protocol) {
    using Fn = std::remove_reference_t<Ready>;
    park_impl([](void* ctx) { return static_cast<bool>((*static_cast<Fn*>(ctx))()); },
              const_cast<void*>(static_cast<const void*>(&ready)), protocol == detail::Protocol::kAsymmetric);
  }

  // Threads currently inside park_until() (for tests and diagnostics; exact only when quiescent).
  [[nodiscard]] std::uint32_t waiters_approx() const noexcept { return waiters_.load(std::memory_order_relaxed); }

 private:
  // Step (b).
  [[nodiscard]] bool has_waiters(detail::Protocol protocol) noexcept {
    if (protocol == detail::Protocol::kAsymmetric) {
      // Compiler-only: keeps this load after the release store (a) in the emitted code (C++ lets
      // a relaxed load move before a release store); the CPU-level StoreLoad ordering comes from
      // the waiter's heavy_barrier(). Not a thread fence: no instruction, nothing for TSan to model.
      std::atomic_signal_fence(std::memory_order_seq_cst);
      // relaxed: see the header comment (asymmetric protocol).
      return waiters_.load(std::memory_order_relaxed) != 0;
    }
    // seq_cst: pairs with the waiter's fetch_add (1) through the total order S.
    return waiters_.load(std::memory_order_seq_cst) != 0;
  }
  void wake(bool all) noexcept;                                      // step (c); src/rings.cpp
  void park_impl(bool (*ready)(void*), void* ctx, bool asymmetric);  // steps (1)-(4); src/rings.cpp

  std::atomic<std::uint32_t> waiters_{0};  // threads inside park_impl
  std::atomic<std::uint32_t> epoch_{0};    // bumped by every wake; the futex word of std::atomic::wait
};

// Blocking-operation skeleton shared by the rings: calls attempt() until it returns true, with
// spinning, then yielding, then (kAsymmetric, kSeqCst) parking on `spot` until ready() between
// failed attempts, or (kSpin) yielding for ever. attempt() returns true when the operation is
// finished (done, or refused because of close()).
template <typename Attempt, typename Ready>
void spin_then_park(detail::Protocol protocol, ParkingSpot& spot, Attempt&& attempt, Ready&& ready,
                    SpinPolicy policy = kDefaultSpinPolicy) {
  for (int i = 0; i < policy.pause_rounds; ++i) {
    if (attempt()) return;
    cpu_relax();
  }
  if (protocol == detail::Protocol::kSpin) {
    while (!attempt()) std::this_thread::yield();
    return;
  }
  for (int i = 0; i < policy.yield_rounds; ++i) {
    if (attempt()) return;
    std::this_thread::yield();
  }
  while (!attempt()) spot.park_until(ready, protocol);
}

namespace detail {

// Capacity check shared by the rings: returns `requested` rounded up to a power of two, or throws
// Error(kInvalidArgument) naming `ring` when it is 0 or above kMaxRingCapacity. src/rings.cpp.
inline constexpr std::size_t kMaxRingCapacity = std::size_t{1} << 30;
[[nodiscard]] std::size_t checked_ring_capacity(std::size_t requested, const char* ring);

}  // namespace detail

}  // namespace xacktr::rings

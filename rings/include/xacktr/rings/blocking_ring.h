// The shell every ring shares: closing, blocking (spin-then-park) push/pop, wake-ups and the
// debug check of single-thread roles, layered over a bare lock-free core (spsc_ring.h,
// mpmc_ring.h), as moodycamel's BlockingReaderWriterQueue wraps its inner queue. The core only
// moves items and publishes its indices with the ordering its Protocol asks for; the shell adds
// the closed flag, the parking spots and the wake-up steps (b)/(c) after every publication (a)
// (wait.h). Protocol, orderings and measured numbers: docs/runtime-rings.md.
//
// A core provides (Core = detail::SpscCore<T> or detail::MpmcCore<T>):
//   using value_type;  static constexpr const char* kName ("SpscRing");
//   static constexpr bool kSingleProducer, kSingleConsumer;
//   Core(std::size_t capacity /* a checked power of two */, detail::Protocol protocol);
//   bool try_push(T& value);                  // moves from `value` only when it returns true
//   std::size_t try_push_batch(std::span<T>); std::size_t try_pop_batch(std::span<T>);
//   bool try_pop(T& out);
//   bool poppable_seq_cst() const; bool pushable_seq_cst() const;   // the ready() probes (3)
//   std::size_t size_approx() const; std::size_t capacity() const;
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <span>
#include <type_traits>

#include "xacktr/rings/wait.h"

namespace xacktr::rings {

// Whether a ring checks its single-producer / single-consumer contract at run time. On in debug
// builds (NDEBUG undefined) and in sanitizer builds (CMake defines XACKTR_RING_ROLE_CHECKS), off
// in release builds, where the check would cost an atomic read-modify-write per operation; a
// ring type may ask for it explicitly.
enum class RoleChecks : bool { kOff, kOn };
#if defined(NDEBUG) && !defined(XACKTR_RING_ROLE_CHECKS)
inline constexpr RoleChecks kDefaultRoleChecks = RoleChecks::kOff;
#else
inline constexpr RoleChecks kDefaultRoleChecks = RoleChecks::kOn;
#endif

namespace detail {

// A single-thread role (the producer, the consumer) of one ring. Enabled, it counts the threads
// inside the role's operations and aborts with a message naming the ring and the role when a
// second one enters: the contract allows a role to move between threads only with a
// happens-before hand-over, never to be held by two at once. Disabled, it is empty and free.
template <bool kEnabled>
class RoleGate {
 public:
  struct Scope {};
  Scope enter(const char* /*ring*/, const char* /*role*/) noexcept { return {}; }
};

template <>
class RoleGate<true> {
 public:
  class Scope {
   public:
    explicit Scope(std::atomic<int>& inside) noexcept : inside_(&inside) {}
    Scope(const Scope&) = delete;
    Scope& operator=(const Scope&) = delete;
    ~Scope() { inside_->fetch_sub(1, std::memory_order_relaxed); }

   private:
    std::atomic<int>* inside_;
  };
  Scope enter(const char* ring, const char* role) noexcept {
    // relaxed: read-modify-writes of one atomic see each other in its modification order, which
    // is all the detection needs; the ring's own atomics order the data.
    if (inside_.fetch_add(1, std::memory_order_relaxed) != 0) {
      std::fprintf(stderr, "%s: two threads are the %s at once (the ring allows one)\n", ring, role);
      std::abort();
    }
    return Scope(inside_);
  }

 private:
  std::atomic<int> inside_{0};
};

}  // namespace detail

// Threading: as the core says. SpscRing: try_push(), try_push_batch() and push() only from the
// single producer thread; try_pop(), try_pop_batch() and pop() only from the single consumer
// thread (each role may move between threads only with a happens-before hand-over, e.g. a thread
// join; checked with RoleChecks::kOn). MpmcRing: every member from any number of threads. Both:
// close(), is_closed(), size_approx(), capacity(), wait_mode() and parked_approx() from any
// thread; construction and destruction while no other thread uses the ring (the core's
// destructor destroys the items still inside).
template <typename Core, RoleChecks kChecks = kDefaultRoleChecks>
class BlockingRing {
 public:
  using value_type = typename Core::value_type;
  using T = value_type;

  // `capacity` items, rounded up to a power of two. Throws Error(kInvalidArgument) when it is 0
  // or above detail::kMaxRingCapacity (2^30). `mode`: what blocking push()/pop() do after
  // spinning, and what every publication costs (wait.h).
  explicit BlockingRing(std::size_t capacity, WaitMode mode = WaitMode::kPark)
      : mode_(mode),
        protocol_(detail::protocol_for(mode)),
        core_(detail::checked_ring_capacity(capacity, Core::kName), protocol_) {}
  BlockingRing(const BlockingRing&) = delete;
  BlockingRing& operator=(const BlockingRing&) = delete;
  ~BlockingRing() = default;

  // Producer. Moves (or copies) `value` in and returns true; returns false, leaving `value`
  // untouched, when the ring is full or closed.
  bool try_push(T&& value) {
    [[maybe_unused]] const auto role = producer_.enter(Core::kName, "producer");
    return push_once(value);
  }
  bool try_push(const T& value) requires std::is_copy_constructible_v<T> {
    [[maybe_unused]] const auto role = producer_.enter(Core::kName, "producer");
    T copy(value);
    return push_once(copy);
  }

  // Producer. Moves values[0, n) in for the largest n that fits (MPMC: in consecutive free
  // cells) and returns n (0 when full or closed); values[n, size) are untouched. The n items are
  // consecutive in the ring.
  std::size_t try_push_batch(std::span<T> values) {
    [[maybe_unused]] const auto role = producer_.enter(Core::kName, "producer");
    if (values.empty() || closed_.load(std::memory_order_acquire)) return 0;  // acquire: pairs with close()
    const std::size_t n = core_.try_push_batch(values);
    if (n != 0) notify_batch<Core::kSingleConsumer>(not_empty_);  // consumers may proceed
    return n;
  }

  // Consumer. Moves the oldest item into `out` and returns true; false when empty (MPMC: or the
  // oldest claimed position is not published yet).
  bool try_pop(T& out) {
    [[maybe_unused]] const auto role = consumer_.enter(Core::kName, "consumer");
    return pop_once(out);
  }

  // Consumer. Moves up to out.size() of the oldest items into out[0, n) and returns n.
  std::size_t try_pop_batch(std::span<T> out) {
    [[maybe_unused]] const auto role = consumer_.enter(Core::kName, "consumer");
    if (out.empty()) return 0;
    const std::size_t n = core_.try_pop_batch(out);
    if (n != 0) notify_batch<Core::kSingleProducer>(not_full_);
    return n;
  }

  // Producer. Waits (spin, then park) while full; returns false, leaving `value` untouched, once
  // the ring is closed (also when it was closed while waiting).
  bool push(T&& value) {
    [[maybe_unused]] const auto role = producer_.enter(Core::kName, "producer");
    return blocking_push(value);
  }
  bool push(const T& value) requires std::is_copy_constructible_v<T> {
    [[maybe_unused]] const auto role = producer_.enter(Core::kName, "producer");
    T copy(value);
    return blocking_push(copy);
  }

  // Consumer. Waits (spin, then park) while empty; returns false only when the ring is closed and
  // empty: every item whose push happened before close() is still delivered (to some consumer).
  bool pop(T& out) {
    [[maybe_unused]] const auto role = consumer_.enter(Core::kName, "consumer");
    bool got = false;
    spin_then_park(
        protocol_, not_empty_,
        [&] {
          if (pop_once(out)) return got = true;
          // acquire: pairs with close(); pushes that happened before close() are then visible
          // to the final attempt.
          if (!closed_.load(std::memory_order_acquire)) return false;
          got = pop_once(out);
          return true;
        },
        [&] {
          // seq_cst loads: step (3) of the wake-up protocol (wait.h), against the core's publication.
          return core_.poppable_seq_cst() || closed_.load(std::memory_order_seq_cst);
        });
    return got;
  }

  // Any thread. Later pushes fail; blocked push() and pop() calls wake up. Idempotent. A push
  // racing with close() may or may not be delivered (it returns true only if it went in).
  void close() noexcept {
    closed_.store(true, std::memory_order_seq_cst);  // seq_cst: read by the ready() probes
    not_empty_.wake_all();
    not_full_.wake_all();
  }
  [[nodiscard]] bool is_closed() const noexcept { return closed_.load(std::memory_order_acquire); }

  // Any thread. Items (MPMC: claimed positions) inside at some recent moment, in [0, capacity()].
  [[nodiscard]] std::size_t size_approx() const noexcept { return core_.size_approx(); }
  [[nodiscard]] std::size_t capacity() const noexcept { return core_.capacity(); }
  [[nodiscard]] WaitMode wait_mode() const noexcept { return mode_; }
  // Any thread. Threads parked (asleep) in push() or pop() right now; for tests and diagnostics.
  [[nodiscard]] std::size_t parked_approx() const noexcept {
    return std::size_t{not_empty_.waiters_approx()} + std::size_t{not_full_.waiters_approx()};
  }

 private:
  bool push_once(T& value) {
    if (closed_.load(std::memory_order_acquire)) return false;  // acquire: pairs with close()
    if (!core_.try_push(value)) return false;
    if (protocol_ != detail::Protocol::kSpin) not_empty_.notify_one(protocol_);  // step (b)/(c)
    return true;
  }
  bool pop_once(T& out) {
    if (!core_.try_pop(out)) return false;
    if (protocol_ != detail::Protocol::kSpin) not_full_.notify_one(protocol_);  // step (b)/(c)
    return true;
  }
  // Step (b)/(c) after a batch: one waiter when only one thread can wait there, else all.
  template <bool kOneWaiter>
  void notify_batch(ParkingSpot& spot) noexcept {
    if (protocol_ == detail::Protocol::kSpin) return;  // nobody ever parks on this ring
    if constexpr (kOneWaiter) {
      spot.notify_one(protocol_);
    } else {
      spot.notify_all(protocol_);
    }
  }

  bool blocking_push(T& value) {
    bool pushed = false;
    spin_then_park(
        protocol_, not_full_,
        [&] {
          if (push_once(value)) return pushed = true;
          return closed_.load(std::memory_order_acquire);  // acquire: pairs with close()
        },
        [&] {
          // seq_cst loads: step (3) of the wake-up protocol, against the core's publication.
          return core_.pushable_seq_cst() || closed_.load(std::memory_order_seq_cst);
        });
    return pushed;
  }

  static constexpr bool kCheckProducer = kChecks == RoleChecks::kOn && Core::kSingleProducer;
  static constexpr bool kCheckConsumer = kChecks == RoleChecks::kOn && Core::kSingleConsumer;

  // Read-only after construction.
  const WaitMode mode_;
  const detail::Protocol protocol_;  // from mode_ (wait.h)
  Core core_;                        // lays its indices out on cache lines of their own
  // Written once by close(); read on every push.
  alignas(kCacheLineBytes) std::atomic<bool> closed_{false};
  alignas(kCacheLineBytes) ParkingSpot not_empty_;  // consumers park here
  alignas(kCacheLineBytes) ParkingSpot not_full_;   // producers park here
  [[no_unique_address]] detail::RoleGate<kCheckProducer> producer_;
  [[no_unique_address]] detail::RoleGate<kCheckConsumer> consumer_;
};

}  // namespace xacktr::rings

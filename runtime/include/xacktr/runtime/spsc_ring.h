// Bounded lock-free single-producer / single-consumer ring with batch operations and blocking
// (spin-then-park) push/pop. Protocol, orderings and measured numbers: docs/runtime-rings.md.
//
// Layout: head_ (consumer-written) and tail_ (producer-written) are monotonically increasing
// 64-bit positions (slot = position & mask), each on its own cache line next to the owner's
// private copy of the opposite index (cached_head_ / cached_tail_), which is refreshed only when
// the cached value says full / empty. Items live in raw slot storage: constructed on push,
// destroyed on pop, so T needs only a nothrow move constructor (and move assignment for pop).
// WaitMode (wait.h) chooses between parking waiters (default; release publications on Linux) and
// spin-only waiting.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstring>
#include <memory>
#include <new>
#include <span>
#include <type_traits>
#include <utility>

#include "xacktr/runtime/wait.h"

namespace xacktr::runtime {

// Threading: try_push(), try_push_batch() and push() only from the single producer thread;
// try_pop(), try_pop_batch() and pop() only from the single consumer thread (each role may move
// between threads only with a happens-before hand-over, e.g. a thread join); close(),
// is_closed(), size_approx(), capacity(), wait_mode() and parked_approx() from any thread. Construction and destruction
// while no other thread uses the ring; the destructor destroys the items still inside.
template <typename T>
class SpscRing {
  static_assert(std::is_nothrow_move_constructible_v<T>, "SpscRing<T>: T must be nothrow move-constructible");
  static_assert(std::is_nothrow_move_assignable_v<T>, "SpscRing<T>: T must be nothrow move-assignable");
  static_assert(std::is_nothrow_destructible_v<T>, "SpscRing<T>: T must be nothrow destructible");

 public:
  using value_type = T;

  // `capacity` items, rounded up to a power of two. Throws Error(kInvalidArgument) when it is 0
  // or above detail::kMaxRingCapacity (2^30). `mode`: what blocking push()/pop() do after
  // spinning, and what every publication costs (wait.h).
  explicit SpscRing(std::size_t capacity, WaitMode mode = WaitMode::kPark)
      : capacity_(detail::checked_ring_capacity(capacity, "SpscRing")),
        mask_(capacity_ - 1),
        mode_(mode),
        protocol_(detail::protocol_for(mode)),
        slots_(std::make_unique<Slot[]>(capacity_)) {}
  ~SpscRing() {
    const std::size_t head = head_.load(std::memory_order_relaxed);  // no concurrent user any more
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    for (std::size_t pos = head; pos != tail; ++pos) item(pos)->~T();
  }
  SpscRing(const SpscRing&) = delete;
  SpscRing& operator=(const SpscRing&) = delete;

  // Producer. Moves (or copies) `value` in and returns true; returns false, leaving `value`
  // untouched, when the ring is full or closed.
  bool try_push(T&& value) { return try_emplace_from(value); }
  bool try_push(const T& value) requires std::is_copy_constructible_v<T> {
    T copy(value);
    return try_emplace_from(copy);
  }

  // Producer. Moves values[0, n) in for the largest n that fits and returns n (0 when full or
  // closed); values[n, size) are untouched. One publication for the whole batch.
  std::size_t try_push_batch(std::span<T> values) {
    if (values.empty() || closed_.load(std::memory_order_acquire)) return 0;  // acquire: pairs with close()
    const std::size_t tail = tail_.load(std::memory_order_relaxed);           // own index
    std::size_t free = capacity_ - (tail - cached_head_);
    if (free < values.size()) {
      // acquire: pairs with the consumer's publication of head_, so its moves out of the slots
      // we are about to reuse happened before our writes.
      cached_head_ = head_.load(std::memory_order_acquire);
      free = capacity_ - (tail - cached_head_);
    }
    const std::size_t n = std::min(free, values.size());
    if (n == 0) return 0;
    if constexpr (std::is_trivially_copyable_v<T>) {
      const std::size_t first = std::min(n, capacity_ - (tail & mask_));  // up to the wrap point
      std::memcpy(static_cast<void*>(&slots_[tail & mask_]), values.data(), first * sizeof(T));
      std::memcpy(static_cast<void*>(&slots_[0]), values.data() + first, (n - first) * sizeof(T));
    } else {
      for (std::size_t i = 0; i < n; ++i)
        ::new (static_cast<void*>(&slots_[(tail + i) & mask_])) T(std::move(values[i]));
    }
    publish_tail(tail + n);
    return n;
  }

  // Consumer. Moves the oldest item into `out` and returns true; false when empty.
  bool try_pop(T& out) {
    const std::size_t head = head_.load(std::memory_order_relaxed);  // own index
    if (head == cached_tail_) {
      // acquire: pairs with the producer's publication of tail_, so the item's construction
      // happened before our read of it.
      cached_tail_ = tail_.load(std::memory_order_acquire);
      if (head == cached_tail_) return false;
    }
    T* slot = item(head);
    out = std::move(*slot);
    slot->~T();
    publish_head(head + 1);
    return true;
  }

  // Consumer. Moves up to out.size() of the oldest items into out[0, n) and returns n.
  std::size_t try_pop_batch(std::span<T> out) {
    if (out.empty()) return 0;
    const std::size_t head = head_.load(std::memory_order_relaxed);  // own index
    std::size_t avail = cached_tail_ - head;
    if (avail < out.size()) {
      cached_tail_ = tail_.load(std::memory_order_acquire);  // acquire: as in try_pop()
      avail = cached_tail_ - head;
    }
    const std::size_t n = std::min(avail, out.size());
    if (n == 0) return 0;
    if constexpr (std::is_trivially_copyable_v<T>) {
      const std::size_t first = std::min(n, capacity_ - (head & mask_));
      std::memcpy(static_cast<void*>(out.data()), &slots_[head & mask_], first * sizeof(T));
      std::memcpy(static_cast<void*>(out.data() + first), &slots_[0], (n - first) * sizeof(T));
    } else {
      for (std::size_t i = 0; i < n; ++i) {
        T* slot = item(head + i);
        out[i] = std::move(*slot);
        slot->~T();
      }
    }
    publish_head(head + n);
    return n;
  }

  // Producer. Waits (spin, then park) while full; returns false, leaving `value` untouched, once
  // the ring is closed (also when it was closed while waiting).
  bool push(T&& value) { return blocking_push(value); }
  bool push(const T& value) requires std::is_copy_constructible_v<T> {
    T copy(value);
    return blocking_push(copy);
  }

  // Consumer. Waits (spin, then park) while empty; returns false only when the ring is closed and
  // empty: every item whose push happened before close() is still delivered.
  bool pop(T& out) {
    bool got = false;
    spin_then_park(
        protocol_, not_empty_,
        [&] {
          if (try_pop(out)) return got = true;
          // acquire: pairs with close(); pushes that happened before close() are then visible
          // to the final try_pop.
          if (!closed_.load(std::memory_order_acquire)) return false;
          got = try_pop(out);
          return true;
        },
        [&] {
          // seq_cst loads: step (3) of the wake-up protocol (wait.h), against publish_tail().
          return tail_.load(std::memory_order_seq_cst) != head_.load(std::memory_order_relaxed) ||
                 closed_.load(std::memory_order_seq_cst);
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

  // Any thread. Items inside at some recent moment, in [0, capacity()].
  [[nodiscard]] std::size_t size_approx() const noexcept {
    const std::size_t head = head_.load(std::memory_order_acquire);  // head first: tail >= it
    const std::size_t tail = tail_.load(std::memory_order_acquire);
    return tail >= head ? std::min(tail - head, capacity_) : 0;
  }
  [[nodiscard]] std::size_t capacity() const noexcept { return capacity_; }
  [[nodiscard]] WaitMode wait_mode() const noexcept { return mode_; }
  // Any thread. Threads parked (asleep) in push() or pop() right now; for tests and diagnostics.
  [[nodiscard]] std::size_t parked_approx() const noexcept {
    return std::size_t{not_empty_.waiters_approx()} + std::size_t{not_full_.waiters_approx()};
  }

 private:
  struct Slot {
    alignas(T) std::byte bytes[sizeof(T)];
  };

  T* item(std::size_t pos) noexcept { return std::launder(reinterpret_cast<T*>(slots_[pos & mask_].bytes)); }

  bool try_emplace_from(T& value) {
    if (closed_.load(std::memory_order_acquire)) return false;       // acquire: pairs with close()
    const std::size_t tail = tail_.load(std::memory_order_relaxed);  // own index
    if (tail - cached_head_ == capacity_) {
      cached_head_ = head_.load(std::memory_order_acquire);  // acquire: as in try_push_batch()
      if (tail - cached_head_ == capacity_) return false;
    }
    ::new (static_cast<void*>(&slots_[tail & mask_])) T(std::move(value));
    publish_tail(tail + 1);
    return true;
  }

  bool blocking_push(T& value) {
    bool pushed = false;
    spin_then_park(
        protocol_, not_full_,
        [&] {
          if (try_emplace_from(value)) return pushed = true;
          return closed_.load(std::memory_order_acquire);  // acquire: pairs with close()
        },
        [&] {
          // seq_cst loads: step (3) of the wake-up protocol, against publish_head().
          return tail_.load(std::memory_order_relaxed) - head_.load(std::memory_order_seq_cst) < capacity_ ||
                 closed_.load(std::memory_order_seq_cst);
        });
    return pushed;
  }

  void publish_tail(std::size_t tail) noexcept {
    if (protocol_ == detail::Protocol::kSeqCst) {
      // Step (a), seq_cst (an xchg on x86): the release half pairs with the consumer's acquire
      // loads of tail_; the total order S is what the portable wake-up protocol needs against a
      // consumer parking in pop().
      tail_.exchange(tail, std::memory_order_seq_cst);
    } else {
      // release: pairs with the consumer's acquire loads of tail_ (the items are constructed
      // before). kAsymmetric: step (a); a parking consumer's heavy barrier orders it before (b).
      tail_.store(tail, std::memory_order_release);
      if (protocol_ == detail::Protocol::kSpin) return;  // nobody ever parks on this ring
    }
    not_empty_.notify_one(protocol_);  // step (b)/(c)
  }
  void publish_head(std::size_t head) noexcept {
    if (protocol_ == detail::Protocol::kSeqCst) {
      // Step (a), seq_cst: as above, for a producer parked in push().
      head_.exchange(head, std::memory_order_seq_cst);
    } else {
      // release: pairs with the producer's acquire loads of head_ (the items were moved out and
      // destroyed before). kAsymmetric: step (a), as in publish_tail().
      head_.store(head, std::memory_order_release);
      if (protocol_ == detail::Protocol::kSpin) return;
    }
    not_full_.notify_one(protocol_);  // step (b)/(c)
  }

  // Read-only after construction (shared by both sides).
  const std::size_t capacity_;
  const std::size_t mask_;
  const WaitMode mode_;
  const detail::Protocol protocol_;  // from mode_ (wait.h)
  const std::unique_ptr<Slot[]> slots_;
  // Producer's line: its published position and its private copy of head_.
  alignas(kCacheLineBytes) std::atomic<std::size_t> tail_{0};
  std::size_t cached_head_ = 0;
  // Consumer's line.
  alignas(kCacheLineBytes) std::atomic<std::size_t> head_{0};
  std::size_t cached_tail_ = 0;
  // Written once by close(); read on every push.
  alignas(kCacheLineBytes) std::atomic<bool> closed_{false};
  alignas(kCacheLineBytes) ParkingSpot not_empty_;  // the consumer parks here
  alignas(kCacheLineBytes) ParkingSpot not_full_;   // the producer parks here
};

}  // namespace xacktr::runtime

// Bounded lock-free multi-producer / multi-consumer ring (Dmitry Vyukov's design: one sequence
// number per cell), with batch operations and blocking (spin-then-park) push/pop. Same member
// names and semantics as SpscRing. Protocol, orderings and numbers: docs/runtime-rings.md.
//
// Cell protocol, for position p (cell p & mask, lap size = capacity). Sequence values are
// doubled so that "full for p" (odd) never equals "free for p + 1" (even), which Vyukov's
// original p / p + 1 encoding cannot tell apart at capacity 1:
//   seq == 2p             the cell is free for the producer that claims position p
//   seq == 2p + 1         the item of position p is in the cell, for the consumer that claims p
//   seq == 2(p + cap)     freed again, for the producer of position p + cap (the next lap)
// Producers claim positions with a CAS on enqueue_pos_, consumers on dequeue_pos_; only the
// claimant touches the cell's storage until it publishes the next seq value. Cells are not padded
// to cache lines (neighbouring cells may share a line): padding would multiply the footprint of
// small items by 8-16.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <new>
#include <span>
#include <type_traits>
#include <utility>

#include "xacktr/runtime/wait.h"

namespace xacktr::runtime {

// Threading: every member may be called from any number of threads at once (try_push,
// try_push_batch and push by producers; try_pop, try_pop_batch and pop by consumers; close,
// is_closed, size_approx, capacity, wait_mode and parked_approx by anyone). Construction and destruction while no other
// thread uses the ring; the destructor destroys the items still inside. Items of one producer
// come out in the order it pushed them (to every consumer: each sees an increasing subsequence).
template <typename T>
class MpmcRing {
  static_assert(std::is_nothrow_move_constructible_v<T>, "MpmcRing<T>: T must be nothrow move-constructible");
  static_assert(std::is_nothrow_move_assignable_v<T>, "MpmcRing<T>: T must be nothrow move-assignable");
  static_assert(std::is_nothrow_destructible_v<T>, "MpmcRing<T>: T must be nothrow destructible");

 public:
  using value_type = T;

  // `capacity` items, rounded up to a power of two. Throws Error(kInvalidArgument) when it is 0
  // or above detail::kMaxRingCapacity (2^30). `mode`: what blocking push()/pop() do after
  // spinning, and what every publication costs (wait.h).
  explicit MpmcRing(std::size_t capacity, WaitMode mode = WaitMode::kPark)
      : capacity_(detail::checked_ring_capacity(capacity, "MpmcRing")),
        mask_(capacity_ - 1),
        mode_(mode),
        protocol_(detail::protocol_for(mode)),
        cells_(std::make_unique<Cell[]>(capacity_)) {
    for (std::size_t i = 0; i < capacity_; ++i)
      cells_[i].seq.store(2 * i, std::memory_order_relaxed);  // not shared yet
  }
  ~MpmcRing() {
    const std::size_t head = dequeue_pos_.load(std::memory_order_relaxed);  // no concurrent user any more
    const std::size_t tail = enqueue_pos_.load(std::memory_order_relaxed);
    for (std::size_t pos = head; pos != tail; ++pos) item(pos)->~T();
  }
  MpmcRing(const MpmcRing&) = delete;
  MpmcRing& operator=(const MpmcRing&) = delete;

  // Any producer. Moves (or copies) `value` in and returns true; returns false, leaving `value`
  // untouched, when the ring is full or closed.
  bool try_push(T&& value) { return try_emplace_from(value); }
  bool try_push(const T& value) requires std::is_copy_constructible_v<T> {
    T copy(value);
    return try_emplace_from(copy);
  }

  // Any producer. Moves values[0, n) in for the largest n that fits in consecutive free cells and
  // returns n; values[n, size) are untouched. The n items are consecutive in the ring.
  std::size_t try_push_batch(std::span<T> values) {
    if (values.empty() || closed_.load(std::memory_order_acquire)) return 0;  // acquire: pairs with close()
    std::size_t pos = enqueue_pos_.load(std::memory_order_relaxed);
    std::size_t n = 0;
    for (;;) {
      n = 0;
      // acquire: pairs with the release half of the consumer's exchange in release_cell(), so
      // its move out of the cell happened before our construction into it.
      while (n < values.size() && cells_[(pos + n) & mask_].seq.load(std::memory_order_acquire) == free_seq(pos + n)) {
        ++n;
      }
      if (n == 0) {
        const std::size_t seq = cells_[pos & mask_].seq.load(std::memory_order_acquire);
        if (distance(seq, free_seq(pos)) < 0) return 0;      // the cell still holds last lap's item: full
        pos = enqueue_pos_.load(std::memory_order_relaxed);  // another producer took pos
        continue;
      }
      // relaxed: the claim only orders producers among themselves; the data hand-over is the
      // cell sequence. On failure pos is reloaded and the free cells are counted again.
      if (enqueue_pos_.compare_exchange_weak(pos, pos + n, std::memory_order_relaxed, std::memory_order_relaxed)) break;
    }
    for (std::size_t i = 0; i < n; ++i) {
      ::new (static_cast<void*>(cells_[(pos + i) & mask_].storage)) T(std::move(values[i]));
      publish_cell(pos + i);
    }
    if (protocol_ != detail::Protocol::kSpin)
      not_empty_.notify_all(protocol_);  // step (b)/(c): several consumers may proceed
    return n;
  }

  // Any consumer. Moves the oldest available item into `out` and returns true; false when the
  // ring is empty (or the oldest claimed position is not published yet).
  bool try_pop(T& out) {
    std::size_t pos = dequeue_pos_.load(std::memory_order_relaxed);
    Cell* cell = nullptr;
    for (;;) {
      cell = &cells_[pos & mask_];
      // acquire: pairs with the release half of the producer's exchange in publish_cell(), so
      // the item's construction happened before our read.
      const std::ptrdiff_t dif = distance(cell->seq.load(std::memory_order_acquire), full_seq(pos));
      if (dif == 0) {
        // relaxed: claim only (see try_push_batch()).
        if (dequeue_pos_.compare_exchange_weak(pos, pos + 1, std::memory_order_relaxed, std::memory_order_relaxed)) {
          break;
        }
      } else if (dif < 0) {
        return false;  // not published yet: empty
      } else {
        pos = dequeue_pos_.load(std::memory_order_relaxed);  // another consumer took pos
      }
    }
    T* slot = std::launder(reinterpret_cast<T*>(cell->storage));
    out = std::move(*slot);
    slot->~T();
    release_cell(pos);
    if (protocol_ != detail::Protocol::kSpin) not_full_.notify_one(protocol_);  // step (b)/(c)
    return true;
  }

  // Any consumer. Moves up to out.size() consecutive available items into out[0, n), returns n.
  std::size_t try_pop_batch(std::span<T> out) {
    if (out.empty()) return 0;
    std::size_t pos = dequeue_pos_.load(std::memory_order_relaxed);
    std::size_t n = 0;
    for (;;) {
      n = 0;
      // acquire: as in try_pop().
      while (n < out.size() && cells_[(pos + n) & mask_].seq.load(std::memory_order_acquire) == full_seq(pos + n)) ++n;
      if (n == 0) {
        const std::size_t seq = cells_[pos & mask_].seq.load(std::memory_order_acquire);
        if (distance(seq, full_seq(pos)) < 0) return 0;  // empty
        pos = dequeue_pos_.load(std::memory_order_relaxed);
        continue;
      }
      // relaxed: claim only.
      if (dequeue_pos_.compare_exchange_weak(pos, pos + n, std::memory_order_relaxed, std::memory_order_relaxed)) break;
    }
    for (std::size_t i = 0; i < n; ++i) {
      T* slot = item(pos + i);
      out[i] = std::move(*slot);
      slot->~T();
      release_cell(pos + i);
    }
    if (protocol_ != detail::Protocol::kSpin) not_full_.notify_all(protocol_);  // step (b)/(c)
    return n;
  }

  // Any producer. Waits (spin, then park) while full; returns false, leaving `value` untouched,
  // once the ring is closed (also when it was closed while waiting).
  bool push(T&& value) { return blocking_push(value); }
  bool push(const T& value) requires std::is_copy_constructible_v<T> {
    T copy(value);
    return blocking_push(copy);
  }

  // Any consumer. Waits (spin, then park) while empty; returns false only when the ring is closed
  // and empty: every item whose push happened before close() is still delivered to someone.
  bool pop(T& out) {
    bool got = false;
    spin_then_park(
        protocol_, not_empty_,
        [&] {
          if (try_pop(out)) return got = true;
          // acquire: pairs with close(); pushes that happened before close() are then visible.
          if (!closed_.load(std::memory_order_acquire)) return false;
          got = try_pop(out);
          return true;
        },
        [&] {
          // seq_cst loads: step (3) of the wake-up protocol (wait.h), against publish_cell().
          const std::size_t pos = dequeue_pos_.load(std::memory_order_seq_cst);
          const std::size_t seq = cells_[pos & mask_].seq.load(std::memory_order_seq_cst);
          return distance(seq, full_seq(pos)) >= 0 || closed_.load(std::memory_order_seq_cst);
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

  // Any thread. Claimed positions at some recent moment, in [0, capacity()].
  [[nodiscard]] std::size_t size_approx() const noexcept {
    const std::size_t head = dequeue_pos_.load(std::memory_order_acquire);  // head first: tail >= it
    const std::size_t tail = enqueue_pos_.load(std::memory_order_acquire);
    return tail >= head ? std::min(tail - head, capacity_) : 0;
  }
  [[nodiscard]] std::size_t capacity() const noexcept { return capacity_; }
  [[nodiscard]] WaitMode wait_mode() const noexcept { return mode_; }
  // Any thread. Threads parked (asleep) in push() or pop() right now; for tests and diagnostics.
  [[nodiscard]] std::size_t parked_approx() const noexcept {
    return std::size_t{not_empty_.waiters_approx()} + std::size_t{not_full_.waiters_approx()};
  }

 private:
  // storage is raw: an item is constructed in it by push and destroyed by pop (seq says which).
  struct Cell {  // NOLINT(cppcoreguidelines-pro-type-member-init)
    std::atomic<std::size_t> seq{0};
    alignas(T) std::byte storage[sizeof(T)];
  };

  static std::size_t free_seq(std::size_t pos) noexcept { return 2 * pos; }
  static std::size_t full_seq(std::size_t pos) noexcept { return 2 * pos + 1; }
  // Signed distance a - b of two sequence values (they never differ by 2^63).
  static std::ptrdiff_t distance(std::size_t a, std::size_t b) noexcept { return static_cast<std::ptrdiff_t>(a - b); }

  T* item(std::size_t pos) noexcept { return std::launder(reinterpret_cast<T*>(cells_[pos & mask_].storage)); }

  bool try_emplace_from(T& value) {
    if (closed_.load(std::memory_order_acquire)) return false;  // acquire: pairs with close()
    std::size_t pos = enqueue_pos_.load(std::memory_order_relaxed);
    Cell* cell = nullptr;
    for (;;) {
      cell = &cells_[pos & mask_];
      // acquire: pairs with release_cell() of the previous lap (see try_push_batch()).
      const std::ptrdiff_t dif = distance(cell->seq.load(std::memory_order_acquire), free_seq(pos));
      if (dif == 0) {
        // relaxed: claim only.
        if (enqueue_pos_.compare_exchange_weak(pos, pos + 1, std::memory_order_relaxed, std::memory_order_relaxed)) {
          break;
        }
      } else if (dif < 0) {
        return false;  // full
      } else {
        pos = enqueue_pos_.load(std::memory_order_relaxed);
      }
    }
    ::new (static_cast<void*>(cell->storage)) T(std::move(value));
    publish_cell(pos);
    if (protocol_ != detail::Protocol::kSpin) not_empty_.notify_one(protocol_);  // step (b)/(c)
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
          // seq_cst loads: step (3) of the wake-up protocol, against release_cell().
          const std::size_t pos = enqueue_pos_.load(std::memory_order_seq_cst);
          const std::size_t seq = cells_[pos & mask_].seq.load(std::memory_order_seq_cst);
          return distance(seq, free_seq(pos)) >= 0 || closed_.load(std::memory_order_seq_cst);
        });
    return pushed;
  }

  void publish_cell(std::size_t pos) noexcept {
    if (protocol_ != detail::Protocol::kSeqCst) {
      // release: pairs with the consumers' acquire loads of seq. kSpin: nobody parks;
      // kAsymmetric: step (a), ordered before (b) by a parking consumer's heavy barrier (wait.h).
      cells_[pos & mask_].seq.store(full_seq(pos), std::memory_order_release);
      return;
    }
    // Step (a), seq_cst (xchg on x86): the release half pairs with the consumers' acquire loads
    // of seq; S orders it before the notifier's load of the waiter count (wait.h).
    cells_[pos & mask_].seq.exchange(full_seq(pos), std::memory_order_seq_cst);
  }
  void release_cell(std::size_t pos) noexcept {
    if (protocol_ != detail::Protocol::kSeqCst) {
      // release: pairs with the producers' acquire loads of seq, ordering our move out before
      // their construction (kAsymmetric: step (a), as in publish_cell()).
      cells_[pos & mask_].seq.store(free_seq(pos + capacity_), std::memory_order_release);
      return;
    }
    // Step (a) for producers parked in push(), seq_cst: the release half as above.
    cells_[pos & mask_].seq.exchange(free_seq(pos + capacity_), std::memory_order_seq_cst);
  }

  const std::size_t capacity_;
  const std::size_t mask_;
  const WaitMode mode_;
  const detail::Protocol protocol_;  // from mode_ (wait.h)
  const std::unique_ptr<Cell[]> cells_;
  alignas(kCacheLineBytes) std::atomic<std::size_t> enqueue_pos_{0};  // producers' claims
  alignas(kCacheLineBytes) std::atomic<std::size_t> dequeue_pos_{0};  // consumers' claims
  alignas(kCacheLineBytes) std::atomic<bool> closed_{false};
  alignas(kCacheLineBytes) ParkingSpot not_empty_;  // consumers park here
  alignas(kCacheLineBytes) ParkingSpot not_full_;   // producers park here
};

}  // namespace xacktr::runtime

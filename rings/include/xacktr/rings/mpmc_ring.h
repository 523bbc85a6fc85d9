// Bounded lock-free multi-producer / multi-consumer ring (Dmitry Vyukov's design: one sequence
// number per cell), with batch operations and blocking (spin-then-park) push/pop: MpmcRing<T>,
// the shell of blocking_ring.h over MpmcCore<T>, with the same members as SpscRing. Protocol,
// orderings and numbers: docs/runtime-rings.md.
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

#include "xacktr/rings/blocking_ring.h"
#include "xacktr/rings/wait.h"

namespace xacktr::rings {

namespace detail {

// The bare MPMC queue: cells, their sequence numbers and the two claim counters, publications
// with the protocol's ordering (step (a) of wait.h); no closing, no waiting (BlockingRing's).
// Every member from any number of threads.
template <typename T>
class MpmcCore {
  static_assert(std::is_nothrow_move_constructible_v<T>, "MpmcRing<T>: T must be nothrow move-constructible");
  static_assert(std::is_nothrow_move_assignable_v<T>, "MpmcRing<T>: T must be nothrow move-assignable");
  static_assert(std::is_nothrow_destructible_v<T>, "MpmcRing<T>: T must be nothrow destructible");

 public:
  using value_type = T;
  static constexpr const char* kName = "MpmcRing";
  static constexpr bool kSingleProducer = false;
  static constexpr bool kSingleConsumer = false;

  MpmcCore(std::size_t capacity, Protocol protocol)
      : capacity_(capacity), mask_(capacity - 1), protocol_(protocol), cells_(std::make_unique<Cell[]>(capacity)) {
    for (std::size_t i = 0; i < capacity_; ++i)
      cells_[i].seq.store(2 * i, std::memory_order_relaxed);  // not shared yet
  }
  ~MpmcCore() {
    const std::size_t head = dequeue_pos_.load(std::memory_order_relaxed);  // no concurrent user any more
    const std::size_t tail = enqueue_pos_.load(std::memory_order_relaxed);
    for (std::size_t pos = head; pos != tail; ++pos) item(pos)->~T();
  }
  MpmcCore(const MpmcCore&) = delete;
  MpmcCore& operator=(const MpmcCore&) = delete;

  bool try_push(T& value) {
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
    return true;
  }

  std::size_t try_push_batch(std::span<T> values) {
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
    return n;
  }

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
    return true;
  }

  std::size_t try_pop_batch(std::span<T> out) {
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
    return n;
  }

  // The ready() probes, step (3) of the wake-up protocol: seq_cst loads, against publish_cell()
  // (consumers) and release_cell() (producers).
  [[nodiscard]] bool poppable_seq_cst() const noexcept {
    const std::size_t pos = dequeue_pos_.load(std::memory_order_seq_cst);
    return distance(cells_[pos & mask_].seq.load(std::memory_order_seq_cst), full_seq(pos)) >= 0;
  }
  [[nodiscard]] bool pushable_seq_cst() const noexcept {
    const std::size_t pos = enqueue_pos_.load(std::memory_order_seq_cst);
    return distance(cells_[pos & mask_].seq.load(std::memory_order_seq_cst), free_seq(pos)) >= 0;
  }

  // Any thread. Claimed positions at some recent moment, in [0, capacity()].
  [[nodiscard]] std::size_t size_approx() const noexcept {
    const std::size_t head = dequeue_pos_.load(std::memory_order_acquire);  // head first: tail >= it
    const std::size_t tail = enqueue_pos_.load(std::memory_order_acquire);
    return tail >= head ? std::min(tail - head, capacity_) : 0;
  }
  [[nodiscard]] std::size_t capacity() const noexcept { return capacity_; }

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

  // Step (a); the shell then notifies (steps (b)/(c)).
  void publish_cell(std::size_t pos) noexcept {
    if (protocol_ != Protocol::kSeqCst) {
      // release: pairs with the consumers' acquire loads of seq. kSpin: nobody parks;
      // kAsymmetric: ordered before (b) by a parking consumer's heavy barrier (wait.h).
      cells_[pos & mask_].seq.store(full_seq(pos), std::memory_order_release);
      return;
    }
    // seq_cst (xchg on x86): the release half pairs with the consumers' acquire loads of seq; S
    // orders it before the notifier's load of the waiter count (wait.h).
    cells_[pos & mask_].seq.exchange(full_seq(pos), std::memory_order_seq_cst);
  }
  void release_cell(std::size_t pos) noexcept {
    if (protocol_ != Protocol::kSeqCst) {
      // release: pairs with the producers' acquire loads of seq, ordering our move out before
      // their construction (kAsymmetric: as in publish_cell()).
      cells_[pos & mask_].seq.store(free_seq(pos + capacity_), std::memory_order_release);
      return;
    }
    // For producers parked in push(), seq_cst: the release half as above.
    cells_[pos & mask_].seq.exchange(free_seq(pos + capacity_), std::memory_order_seq_cst);
  }

  const std::size_t capacity_;
  const std::size_t mask_;
  const Protocol protocol_;
  const std::unique_ptr<Cell[]> cells_;
  alignas(kCacheLineBytes) std::atomic<std::size_t> enqueue_pos_{0};  // producers' claims
  alignas(kCacheLineBytes) std::atomic<std::size_t> dequeue_pos_{0};  // consumers' claims
};

}  // namespace detail

// The ring (members and threading: BlockingRing, blocking_ring.h): every member from any number
// of threads at once. Items of one producer come out in the order it pushed them (to every
// consumer: each sees an increasing subsequence).
template <typename T, RoleChecks kChecks = kDefaultRoleChecks>
using MpmcRing = BlockingRing<detail::MpmcCore<T>, kChecks>;

}  // namespace xacktr::rings

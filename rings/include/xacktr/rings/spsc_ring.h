// Bounded lock-free single-producer / single-consumer ring with batch operations and blocking
// (spin-then-park) push/pop: SpscRing<T>, the shell of blocking_ring.h over SpscCore<T>.
// Protocol, orderings and measured numbers: docs/runtime-rings.md.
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

#include "xacktr/rings/blocking_ring.h"
#include "xacktr/rings/wait.h"

namespace xacktr::rings {

namespace detail {

// The bare SPSC queue: slots and the two indices, publications with the protocol's ordering
// (step (a) of wait.h); no closing, no waiting (BlockingRing's). Producer members: try_push,
// try_push_batch, pushable_seq_cst; consumer members: try_pop, try_pop_batch, poppable_seq_cst.
template <typename T>
class SpscCore {
  static_assert(std::is_nothrow_move_constructible_v<T>, "SpscRing<T>: T must be nothrow move-constructible");
  static_assert(std::is_nothrow_move_assignable_v<T>, "SpscRing<T>: T must be nothrow move-assignable");
  static_assert(std::is_nothrow_destructible_v<T>, "SpscRing<T>: T must be nothrow destructible");

 public:
  using value_type = T;
  static constexpr const char* kName = "SpscRing";
  static constexpr bool kSingleProducer = true;
  static constexpr bool kSingleConsumer = true;

  SpscCore(std::size_t capacity, Protocol protocol)
      : capacity_(capacity), mask_(capacity - 1), protocol_(protocol), slots_(std::make_unique<Slot[]>(capacity)) {}
  ~SpscCore() {
    const std::size_t head = head_.load(std::memory_order_relaxed);  // no concurrent user any more
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    for (std::size_t pos = head; pos != tail; ++pos) item(pos)->~T();
  }
  SpscCore(const SpscCore&) = delete;
  SpscCore& operator=(const SpscCore&) = delete;

  bool try_push(T& value) {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);  // own index
    if (tail - cached_head_ == capacity_) {
      cached_head_ = head_.load(std::memory_order_acquire);  // acquire: as in try_push_batch()
      if (tail - cached_head_ == capacity_) return false;
    }
    ::new (static_cast<void*>(&slots_[tail & mask_])) T(std::move(value));
    publish_tail(tail + 1);
    return true;
  }

  std::size_t try_push_batch(std::span<T> values) {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);  // own index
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

  std::size_t try_pop_batch(std::span<T> out) {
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

  // The ready() probes, step (3) of the wake-up protocol: seq_cst loads, against the other
  // side's publication.
  [[nodiscard]] bool poppable_seq_cst() const noexcept {
    return tail_.load(std::memory_order_seq_cst) != head_.load(std::memory_order_relaxed);
  }
  [[nodiscard]] bool pushable_seq_cst() const noexcept {
    return tail_.load(std::memory_order_relaxed) - head_.load(std::memory_order_seq_cst) < capacity_;
  }

  // Any thread. Items inside at some recent moment, in [0, capacity()].
  [[nodiscard]] std::size_t size_approx() const noexcept {
    const std::size_t head = head_.load(std::memory_order_acquire);  // head first: tail >= it
    const std::size_t tail = tail_.load(std::memory_order_acquire);
    return tail >= head ? std::min(tail - head, capacity_) : 0;
  }
  [[nodiscard]] std::size_t capacity() const noexcept { return capacity_; }

 private:
  struct Slot {
    alignas(T) std::byte bytes[sizeof(T)];
  };

  T* item(std::size_t pos) noexcept { return std::launder(reinterpret_cast<T*>(slots_[pos & mask_].bytes)); }

  // Step (a); the shell then notifies (steps (b)/(c)).
  void publish_tail(std::size_t tail) noexcept {
    if (protocol_ == Protocol::kSeqCst) {
      // seq_cst (an xchg on x86): the release half pairs with the consumer's acquire loads of
      // tail_; the total order S is what the portable wake-up protocol needs against a consumer
      // parking in pop().
      tail_.exchange(tail, std::memory_order_seq_cst);
    } else {
      // release: pairs with the consumer's acquire loads of tail_ (the items are constructed
      // before). kAsymmetric: a parking consumer's heavy barrier orders it before (b).
      tail_.store(tail, std::memory_order_release);
    }
  }
  void publish_head(std::size_t head) noexcept {
    if (protocol_ == Protocol::kSeqCst) {
      head_.exchange(head, std::memory_order_seq_cst);  // as above, for a producer parked in push()
    } else {
      // release: pairs with the producer's acquire loads of head_ (the items were moved out and
      // destroyed before). kAsymmetric: as in publish_tail().
      head_.store(head, std::memory_order_release);
    }
  }

  // Read-only after construction (shared by both sides).
  const std::size_t capacity_;
  const std::size_t mask_;
  const Protocol protocol_;
  const std::unique_ptr<Slot[]> slots_;
  // Producer's line: its published position and its private copy of head_.
  alignas(kCacheLineBytes) std::atomic<std::size_t> tail_{0};
  std::size_t cached_head_ = 0;
  // Consumer's line.
  alignas(kCacheLineBytes) std::atomic<std::size_t> head_{0};
  std::size_t cached_tail_ = 0;
};

}  // namespace detail

// The ring (members and threading: BlockingRing, blocking_ring.h). Threading: try_push(),
// try_push_batch() and push() only from the single producer thread; try_pop(), try_pop_batch()
// and pop() only from the single consumer thread (each role may move between threads only with
// a happens-before hand-over, e.g. a thread join; RoleChecks::kOn aborts when two threads hold
// one at once).
template <typename T, RoleChecks kChecks = kDefaultRoleChecks>
using SpscRing = BlockingRing<detail::SpscCore<T>, kChecks>;

}  // namespace xacktr::rings

// Zero-copy frame transfer: a pool of preallocated fixed-size byte buffers (e.g. 84x84x4
// observations) named by index. The index, not the bytes, travels through the rings:
//
//   producer: pool.acquire(i); write pool.frame(i); data_ring.push(i);
//   consumer: data_ring.pop(i); read pool.frame(i) in place; pool.release(i);
//
// Ownership: at any moment each frame index has exactly one owner: the pool's free list, the
// thread that acquired it, a ring it was pushed into, or the thread that popped it. Only the
// owner may touch the frame's bytes. Each hand-over is a release/acquire pair (push/pop of a ring,
// release()/acquire() of the pool's free list, an MpmcRing), so the bytes the previous owner wrote
// are visible to the next one and its reads are finished before the next writer starts.
// release() gives the frame back; the free list is the "return ring" of the design.
#pragma once

#include <atomic>
#include <cassert>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>

#include "xacktr/rings/mpmc_ring.h"

namespace xacktr::runtime {

// Threading: acquire(), try_acquire(), release(), close(), frame() and the accessors from any
// thread; the bytes of frame(i) only by the current owner of index i (see above). Construction and
// destruction while no other thread uses the pool.
class FramePool {
 public:
  using Index = std::uint32_t;
  // Every frame starts on a boundary of this many bytes (cache line, and wide enough for AVX-512).
  static constexpr std::size_t kFrameAlignment = 64;

  // frame_count frames of frame_bytes bytes each, zero-filled, all free. Throws
  // Error(kInvalidArgument) when either is 0, frame_count exceeds 2^30, or the total overflows.
  FramePool(std::size_t frame_count, std::size_t frame_bytes);
  ~FramePool();
  FramePool(const FramePool&) = delete;
  FramePool& operator=(const FramePool&) = delete;

  // Takes a free frame: true and its index in `out`, or false when none is free (try_acquire) or
  // the pool is closed (both). acquire() waits (spin, then park) for a release().
  bool try_acquire(Index& out);
  bool acquire(Index& out);
  // Gives frame `index` back; the caller must own it and not touch its bytes afterwards. Throws
  // Error(kInvalidArgument) for an index out of range or a frame that is already free (double
  // release). After close() the frame is marked free but no longer handed out.
  void release(Index index);
  // Later acquires fail and blocked ones wake up; release() keeps working. Idempotent.
  void close() noexcept;

  // The bytes of frame `index` (precondition: index < frame_count(), checked only in debug builds).
  [[nodiscard]] std::span<std::byte> frame(Index index) noexcept {
    assert(index < frame_count_);
    return {base_ + static_cast<std::size_t>(index) * stride_bytes_, frame_bytes_};
  }
  [[nodiscard]] std::span<const std::byte> frame(Index index) const noexcept {
    assert(index < frame_count_);
    return {base_ + static_cast<std::size_t>(index) * stride_bytes_, frame_bytes_};
  }

  [[nodiscard]] std::size_t frame_count() const noexcept { return frame_count_; }
  [[nodiscard]] std::size_t frame_bytes() const noexcept { return frame_bytes_; }
  // Distance between the starts of consecutive frames: frame_bytes rounded up to kFrameAlignment.
  [[nodiscard]] std::size_t stride_bytes() const noexcept { return stride_bytes_; }
  // Free frames at some recent moment.
  [[nodiscard]] std::size_t free_approx() const noexcept { return free_.size_approx(); }
  // Threads asleep in acquire() right now (for tests and diagnostics).
  [[nodiscard]] std::size_t parked_approx() const noexcept { return free_.parked_approx(); }

 private:
  struct AlignedFree {
    void operator()(std::byte* p) const noexcept;
  };

  void mark_owned(Index index);

  std::size_t frame_count_;
  std::size_t frame_bytes_;
  std::size_t stride_bytes_;
  std::unique_ptr<std::byte[], AlignedFree> storage_;
  std::byte* base_;
  // in_pool_[i] is 1 while frame i is on the free list (double-release detection).
  std::unique_ptr<std::atomic<std::uint8_t>[]> in_pool_;
  rings::MpmcRing<Index> free_;  // the return ring
};

}  // namespace xacktr::runtime

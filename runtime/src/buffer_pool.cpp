// FramePool (buffer_pool.h): one aligned block of frames and an MpmcRing of free indices.
#include "xacktr/runtime/buffer_pool.h"

#include <algorithm>
#include <limits>
#include <new>
#include <string>

#include "xacktr/core/error.h"

namespace xacktr::runtime {

void FramePool::AlignedFree::operator()(std::byte* p) const noexcept {
  ::operator delete[](p, std::align_val_t{kFrameAlignment});
}

namespace {

std::size_t checked_stride(std::size_t frame_count, std::size_t frame_bytes) {
  if (frame_count == 0) throw_invalid_argument("FramePool: frame_count must be at least 1");
  if (frame_bytes == 0) throw_invalid_argument("FramePool: frame_bytes must be at least 1");
  if (frame_count > rings::detail::kMaxRingCapacity) {
    throw_invalid_argument("FramePool: frame_count " + std::to_string(frame_count) + " exceeds the maximum " +
                           std::to_string(rings::detail::kMaxRingCapacity));
  }
  const std::size_t max = std::numeric_limits<std::size_t>::max();
  if (frame_bytes > max - FramePool::kFrameAlignment ||
      (frame_bytes + FramePool::kFrameAlignment - 1) / FramePool::kFrameAlignment * FramePool::kFrameAlignment >
          max / frame_count) {
    throw_invalid_argument("FramePool: " + std::to_string(frame_count) + " frames of " + std::to_string(frame_bytes) +
                           " bytes overflow the address space");
  }
  return (frame_bytes + FramePool::kFrameAlignment - 1) / FramePool::kFrameAlignment * FramePool::kFrameAlignment;
}

}  // namespace

FramePool::FramePool(std::size_t frame_count, std::size_t frame_bytes)
    : frame_count_(frame_count),
      frame_bytes_(frame_bytes),
      stride_bytes_(checked_stride(frame_count, frame_bytes)),
      storage_(
          static_cast<std::byte*>(::operator new[](frame_count* stride_bytes_, std::align_val_t{kFrameAlignment}))),
      base_(storage_.get()),
      in_pool_(std::make_unique<std::atomic<std::uint8_t>[]>(frame_count)),
      free_(frame_count) {
  std::fill_n(base_, frame_count_ * stride_bytes_, std::byte{0});
  for (std::size_t i = 0; i < frame_count_; ++i) {
    in_pool_[i].store(1, std::memory_order_relaxed);  // not shared yet
    free_.try_push(static_cast<Index>(i));            // cannot fail: capacity >= frame_count
  }
}

FramePool::~FramePool() = default;

void FramePool::mark_owned(Index index) {
  // relaxed: the frame was handed to us by the free list's acquire; the next release() of it
  // happens after this store through the rings that carry the index.
  in_pool_[index].store(0, std::memory_order_relaxed);
}

bool FramePool::try_acquire(Index& out) {
  Index index = 0;
  if (free_.is_closed() || !free_.try_pop(index)) return false;
  mark_owned(index);
  out = index;
  return true;
}

bool FramePool::acquire(Index& out) {
  Index index = 0;
  if (free_.is_closed() || !free_.pop(index)) return false;
  // pop() still drains after close(), but a closed pool hands out nothing: the frame stays
  // marked free (its flag is still 1) and off the list, which nobody takes from any more.
  if (free_.is_closed()) return false;
  mark_owned(index);
  out = index;
  return true;
}

void FramePool::release(Index index) {
  if (index >= frame_count_) {
    throw_invalid_argument("FramePool: release of frame " + std::to_string(index) + " out of range (" +
                           std::to_string(frame_count_) + " frames)");
  }
  // acq_rel: exactly one of two racing releases of the same index sees 0.
  if (in_pool_[index].exchange(1, std::memory_order_acq_rel) != 0) {
    throw_invalid_argument("FramePool: frame " + std::to_string(index) + " released twice (it is already free)");
  }
  // The free list has room for every frame, so this fails only after close(): then the frame
  // stays marked free and is never handed out again.
  free_.try_push(index);
}

void FramePool::close() noexcept { free_.close(); }

}  // namespace xacktr::runtime

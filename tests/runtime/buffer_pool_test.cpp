// FramePool (buffer_pool.h): validation, acquire/release bookkeeping, double-release detection,
// and zero-copy pipelines in which frame indices travel through rings and the consumer reads the
// bytes in place and hands the index back (ThreadSanitizer checks the ownership hand-overs).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <functional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "xacktr/core/error.h"
#include "xacktr/rings/mpmc_ring.h"
#include "xacktr/rings/spsc_ring.h"
#include "xacktr/runtime/buffer_pool.h"

namespace xacktr::runtime {
namespace {

#if defined(__SANITIZE_THREAD__)
constexpr std::uint64_t kFrames = 300;
#else
constexpr std::uint64_t kFrames = 5'000;
#endif
constexpr std::size_t kObservationBytes = 84 * 84 * 4;

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kInvalidArgument);
    return e.what();
  }
  return "";
}

// The byte the producer writes at `offset` of frame number `serial`.
std::byte pattern(std::uint64_t serial, std::size_t offset) {
  return static_cast<std::byte>((serial * 131 + offset * 7 + (offset >> 8)) & 0xFF);
}

TEST(FramePool, RejectsBadShapes) {
  EXPECT_NE(error_of([] { FramePool p(0, 16); }).find("frame_count"), std::string::npos);
  EXPECT_NE(error_of([] { FramePool p(4, 0); }).find("frame_bytes"), std::string::npos);
  EXPECT_NE(error_of([] { FramePool p(rings::detail::kMaxRingCapacity + 1, 1); }).find("exceeds"), std::string::npos);
  EXPECT_NE(error_of([] { FramePool p(1 << 20, std::size_t{1} << 60); }).find("overflow"), std::string::npos);
}

TEST(FramePool, FramesAreAlignedDisjointAndZeroed) {
  FramePool pool(5, 100);
  EXPECT_EQ(pool.frame_count(), 5U);
  EXPECT_EQ(pool.frame_bytes(), 100U);
  EXPECT_EQ(pool.stride_bytes(), 128U);
  for (FramePool::Index i = 0; i < 5; ++i) {
    const auto f = pool.frame(i);
    EXPECT_EQ(f.size(), 100U);
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(f.data()) % FramePool::kFrameAlignment, 0U);
    EXPECT_TRUE(std::all_of(f.begin(), f.end(), [](std::byte b) { return b == std::byte{0}; }));
    if (i > 0) {
      EXPECT_GE(f.data(), pool.frame(i - 1).data() + 100);
    }
  }
}

TEST(FramePool, AcquireUntilExhaustedThenReleaseHandsFramesBack) {
  FramePool pool(3, 16);
  std::set<FramePool::Index> taken;
  FramePool::Index index = 99;
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(pool.try_acquire(index));
    taken.insert(index);
  }
  EXPECT_EQ(taken, (std::set<FramePool::Index>{0, 1, 2}));
  EXPECT_EQ(pool.free_approx(), 0U);
  index = 99;
  EXPECT_FALSE(pool.try_acquire(index));
  EXPECT_EQ(index, 99U) << "a failed acquire leaves out alone";
  pool.release(1);
  EXPECT_EQ(pool.free_approx(), 1U);
  ASSERT_TRUE(pool.acquire(index));
  EXPECT_EQ(index, 1U);
}

TEST(FramePool, DoubleReleaseAndOutOfRangeAreRefusedWithoutChangingThePool) {
  FramePool pool(2, 8);
  FramePool::Index a = 0;
  ASSERT_TRUE(pool.try_acquire(a));
  EXPECT_NE(error_of([&] { pool.release(1 - a); }).find("released twice"), std::string::npos);
  EXPECT_NE(error_of([&] { pool.release(2); }).find("out of range"), std::string::npos);
  EXPECT_EQ(pool.free_approx(), 1U);
  pool.release(a);
  EXPECT_NE(error_of([&] { pool.release(a); }).find("released twice"), std::string::npos);
  EXPECT_EQ(pool.free_approx(), 2U);
}

TEST(FramePool, CloseWakesABlockedAcquireAndReleaseStillWorks) {
  FramePool pool(1, 8);
  FramePool::Index held = 0;
  ASSERT_TRUE(pool.acquire(held));
  bool result = true;
  std::thread waiter([&] {
    FramePool::Index i = 0;
    result = pool.acquire(i);
  });
  while (pool.parked_approx() == 0) std::this_thread::yield();  // the waiter sleeps in acquire()
  pool.close();
  waiter.join();
  EXPECT_FALSE(result);
  pool.release(held);  // no throw after close
  FramePool::Index i = 0;
  EXPECT_FALSE(pool.try_acquire(i));
  EXPECT_FALSE(pool.acquire(i));
}

// Producer fills frames with a serial-dependent pattern and sends the index; the consumer checks
// the bytes in place and releases the frame back to the pool (the return ring).
TEST(FramePool, SpscPipelineReadsObservationsInPlace) {
  FramePool pool(4, kObservationBytes);
  rings::SpscRing<FramePool::Index> ring(4);
  rings::SpscRing<std::uint64_t> serials(4);  // the serial travels next to the index, for the check
  std::thread producer([&] {
    for (std::uint64_t serial = 0; serial < kFrames; ++serial) {
      FramePool::Index index = 0;
      ASSERT_TRUE(pool.acquire(index));
      auto bytes = pool.frame(index);
      for (std::size_t k = 0; k < bytes.size(); k += 61) bytes[k] = pattern(serial, k);
      bytes[bytes.size() - 1] = pattern(serial, bytes.size() - 1);
      ASSERT_TRUE(serials.push(serial));
      ASSERT_TRUE(ring.push(index));
    }
    ring.close();
  });
  std::uint64_t received = 0;
  FramePool::Index index = 0;
  while (ring.pop(index)) {
    std::uint64_t serial = 0;
    ASSERT_TRUE(serials.pop(serial));
    ASSERT_EQ(serial, received);
    const auto bytes = pool.frame(index);
    for (std::size_t k = 0; k < bytes.size(); k += 61) ASSERT_EQ(bytes[k], pattern(serial, k)) << "offset " << k;
    ASSERT_EQ(bytes[bytes.size() - 1], pattern(serial, bytes.size() - 1));
    pool.release(index);
    ++received;
  }
  producer.join();
  EXPECT_EQ(received, kFrames);
  EXPECT_EQ(pool.free_approx(), 4U);
}

// Two producers, two consumers, frames carry their own header (producer, serial) in place.
TEST(FramePool, MpmcPipelineNeverSharesAFrame) {
  FramePool pool(6, kObservationBytes);
  rings::MpmcRing<FramePool::Index> ring(8);
  constexpr int kProducers = 2;
  std::vector<std::thread> threads;
  for (int p = 0; p < kProducers; ++p) {
    threads.emplace_back([&, p] {
      for (std::uint64_t serial = 0; serial < kFrames / 2; ++serial) {
        FramePool::Index index = 0;
        ASSERT_TRUE(pool.acquire(index));
        auto bytes = pool.frame(index);
        const std::uint64_t tag = (static_cast<std::uint64_t>(p) << 32) | serial;
        std::memcpy(bytes.data(), &tag, sizeof tag);
        std::fill(bytes.begin() + 8, bytes.end(), static_cast<std::byte>(tag & 0xFF));
        ASSERT_TRUE(ring.push(index));
      }
    });
  }
  std::atomic<std::uint64_t> checked{0};
  std::atomic<int> bad{0};
  for (int c = 0; c < 2; ++c) {
    threads.emplace_back([&] {
      FramePool::Index index = 0;
      while (ring.pop(index)) {
        const auto bytes = pool.frame(index);
        std::uint64_t tag = 0;
        std::memcpy(&tag, bytes.data(), sizeof tag);
        const auto fill = static_cast<std::byte>(tag & 0xFF);
        if (!std::all_of(bytes.begin() + 8, bytes.end(), [&](std::byte b) { return b == fill; })) bad.fetch_add(1);
        pool.release(index);
        checked.fetch_add(1);
      }
    });
  }
  for (int p = 0; p < kProducers; ++p) threads[static_cast<std::size_t>(p)].join();
  ring.close();
  for (std::size_t t = kProducers; t < threads.size(); ++t) threads[t].join();
  EXPECT_EQ(bad.load(), 0);
  EXPECT_EQ(checked.load(), kFrames / 2 * kProducers);
  EXPECT_EQ(pool.free_approx(), 6U);
}

}  // namespace
}  // namespace xacktr::runtime

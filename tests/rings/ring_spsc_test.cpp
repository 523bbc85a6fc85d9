// SpscRing across two threads: sequence checks (no loss, no duplication, order) for single and
// batch operations at many capacities, blocking push/pop with parking, and close() waking
// parked threads. Runs under the tsan preset (item counts scaled down there).
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <thread>
#include <vector>

#include "xacktr/core/rng.h"
#include "xacktr/rings/spsc_ring.h"

namespace xacktr::rings {
namespace {

#if defined(__SANITIZE_THREAD__)
constexpr std::uint64_t kItems = 20'000;
#else
constexpr std::uint64_t kItems = 200'000;
#endif

// Tiny rings hand over (almost) every item with a context switch when the machine is busy:
// scale their item count with the capacity, still hundreds of laps.
std::uint64_t items_for(std::size_t capacity) {
  return std::min<std::uint64_t>(kItems, 2'000 * std::bit_ceil(capacity));
}

// Spins politely: both test threads share two cores with everything else.
void backoff(int& failures) {
  if (++failures > 64) std::this_thread::yield();
}

constexpr WaitMode kModes[] = {WaitMode::kPark, WaitMode::kSpin, WaitMode::kParkPortable};

TEST(SpscRingThreads, SingleItemsArriveInOrderAtManyCapacities) {
  for (const WaitMode mode : kModes) {
    for (const std::size_t capacity : {1, 2, 3, 1024}) {
      SpscRing<std::uint64_t> ring(capacity, mode);
      const std::uint64_t items = items_for(capacity);
      std::thread producer([&] {
        for (std::uint64_t i = 0; i < items; ++i) {
          int failures = 0;
          while (!ring.try_push(i)) backoff(failures);
        }
      });
      std::uint64_t expected = 0;
      while (expected < items) {
        std::uint64_t v = 0;
        int failures = 0;
        while (!ring.try_pop(v)) backoff(failures);
        if (v != expected) {
          ADD_FAILURE() << "capacity " << capacity << ": got " << v << ", expected " << expected;
          break;
        }
        ++expected;
      }
      producer.join();
      std::uint64_t v = 0;
      EXPECT_FALSE(ring.try_pop(v)) << "nothing may be left over, capacity " << capacity;
    }
  }
}

TEST(SpscRingThreads, MixedBatchesArriveInOrder) {
  for (const WaitMode mode : kModes) {
    for (const std::size_t capacity : {1, 4, 64, 1024}) {
      SpscRing<std::uint64_t> ring(capacity, mode);
      const std::uint64_t items = items_for(capacity);
      std::thread producer([&] {
        Rng rng(capacity);
        std::vector<std::uint64_t> batch;
        std::uint64_t next = 0;
        while (next < items) {
          if (rng.uniform_below(2) == 0) {
            int failures = 0;
            while (!ring.try_push(next)) backoff(failures);
            ++next;
            continue;
          }
          batch.clear();
          const std::uint64_t n = 1 + rng.uniform_below(100);
          for (std::uint64_t i = 0; i < n && next + i < items; ++i) batch.push_back(next + i);
          std::span<std::uint64_t> rest(batch);
          int failures = 0;
          while (!rest.empty()) {
            const std::size_t pushed = ring.try_push_batch(rest);
            if (pushed == 0) backoff(failures);
            rest = rest.subspan(pushed);
          }
          next += batch.size();
        }
      });
      Rng rng(capacity + 1000);
      std::vector<std::uint64_t> out(128);
      std::uint64_t expected = 0;
      bool ok = true;
      while (ok && expected < items) {
        const std::size_t want = 1 + rng.uniform_below(out.size());
        int failures = 0;
        std::size_t got = 0;
        while ((got = ring.try_pop_batch(std::span<std::uint64_t>(out).first(want))) == 0) backoff(failures);
        ASSERT_LE(got, want);
        for (std::size_t i = 0; i < got; ++i) {
          if (out[i] != expected) {
            ADD_FAILURE() << "capacity " << capacity << ": got " << out[i] << ", expected " << expected;
            ok = false;
            break;
          }
          ++expected;
        }
      }
      producer.join();
      EXPECT_EQ(expected, items);
    }
  }
}

TEST(SpscRingThreads, BlockingPushPopDeliverEverythingThenClose) {
  for (const WaitMode mode : kModes) {
    for (const std::size_t capacity : {1, 2, 1024}) {
      SpscRing<std::unique_ptr<std::uint64_t>> ring(capacity, mode);
      const std::uint64_t items = items_for(capacity) / 2;
      std::thread producer([&] {
        for (std::uint64_t i = 0; i < items; ++i) ASSERT_TRUE(ring.push(std::make_unique<std::uint64_t>(i)));
        ring.close();
      });
      std::uint64_t expected = 0;
      std::unique_ptr<std::uint64_t> out;
      while (ring.pop(out)) {
        ASSERT_NE(out, nullptr);
        ASSERT_EQ(*out, expected) << "capacity " << capacity;
        ++expected;
      }
      producer.join();
      EXPECT_EQ(expected, items) << "capacity " << capacity;
    }
  }
}

TEST(SpscRingThreads, ParkedConsumerIsWokenByEveryPush) {
  // Ping-pong through two capacity-1 rings: each side parks on every message unless the other is
  // quick, so a lost wake-up would hang this test.
  SpscRing<std::uint64_t> ping(1);
  SpscRing<std::uint64_t> pong(1);
  const std::uint64_t rounds = kItems / 100;
  std::thread echo([&] {
    std::uint64_t v = 0;
    while (ping.pop(v)) ASSERT_TRUE(pong.push(v + 1));
    pong.close();
  });
  for (std::uint64_t i = 0; i < rounds; ++i) {
    ASSERT_TRUE(ping.push(2 * i));
    std::uint64_t v = 0;
    ASSERT_TRUE(pong.pop(v));
    ASSERT_EQ(v, 2 * i + 1);
  }
  ping.close();
  echo.join();
  std::uint64_t v = 0;
  EXPECT_FALSE(pong.pop(v));
}

TEST(SpscRingThreads, PushIntoAParkedConsumerWakesIt) {
  SpscRing<std::uint64_t> ring(4);
  for (std::uint64_t round = 0; round < 20; ++round) {
    std::uint64_t got = 0;
    std::thread consumer([&] { ASSERT_TRUE(ring.pop(got)); });
    while (ring.parked_approx() == 0) std::this_thread::yield();  // the consumer is in park_until
    ASSERT_TRUE(ring.try_push(round + 100));
    consumer.join();
    EXPECT_EQ(got, round + 100);
  }
}

TEST(SpscRingThreads, CloseWakesAParkedConsumer) {
  SpscRing<std::uint64_t> ring(8);
  bool result = true;
  std::thread consumer([&] {
    std::uint64_t v = 0;
    result = ring.pop(v);
  });
  while (ring.parked_approx() == 0) std::this_thread::yield();
  ring.close();
  consumer.join();
  EXPECT_FALSE(result);
}

TEST(SpscRingThreads, CloseWakesAParkedProducerAndKeepsItsValue) {
  SpscRing<std::unique_ptr<int>> ring(2);
  ASSERT_TRUE(ring.try_push(std::make_unique<int>(1)));
  ASSERT_TRUE(ring.try_push(std::make_unique<int>(2)));
  bool result = true;
  auto value = std::make_unique<int>(3);
  std::thread producer([&] { result = ring.push(std::move(value)); });
  while (ring.parked_approx() == 0) std::this_thread::yield();
  ring.close();
  producer.join();
  EXPECT_FALSE(result);
  ASSERT_NE(value, nullptr);
  EXPECT_EQ(*value, 3);
  std::unique_ptr<int> out;
  ASSERT_TRUE(ring.pop(out));  // closed, but what was inside still comes out
  EXPECT_EQ(*out, 1);
}

TEST(SpscRingThreads, ParkedProducerIsWokenByAPop) {
  SpscRing<std::uint64_t> ring(2);
  ASSERT_TRUE(ring.try_push(std::uint64_t{1}));
  ASSERT_TRUE(ring.try_push(std::uint64_t{2}));
  std::thread producer([&] { ASSERT_TRUE(ring.push(std::uint64_t{3})); });
  while (ring.parked_approx() == 0) std::this_thread::yield();
  std::uint64_t v = 0;
  ASSERT_TRUE(ring.try_pop(v));
  EXPECT_EQ(v, 1U);
  producer.join();
  std::vector<std::uint64_t> out(4);
  ASSERT_EQ(ring.try_pop_batch(std::span<std::uint64_t>(out)), 2U);
  EXPECT_EQ(out[0], 2U);
  EXPECT_EQ(out[1], 3U);
}

}  // namespace
}  // namespace xacktr::rings

// The rings' role checks (blocking_ring.h, RoleChecks::kOn): an SPSC ring aborts, naming itself
// and the role, when a second thread produces (or consumes) while one is inside a producer
// (consumer) operation; handing a role over with a join is allowed; an MPMC ring checks nothing.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>
#include <vector>

#include "xacktr/rings/mpmc_ring.h"
#include "xacktr/rings/spsc_ring.h"

namespace xacktr::rings {
namespace {

using CheckedSpsc = SpscRing<int, RoleChecks::kOn>;

// Blocks a thread inside push() (the ring is full) until the ring closes: it holds the
// producer role meanwhile.
void park_a_producer(CheckedSpsc& ring, std::thread& producer) {
  ASSERT_TRUE(ring.try_push(0));  // capacity 1: now full
  producer = std::thread([&ring] { (void)ring.push(1); });
  while (ring.parked_approx() == 0) std::this_thread::yield();
}

TEST(RingRoles, ASecondProducerAtOnceAborts) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_DEATH(
      {
        CheckedSpsc ring(1);
        std::thread producer;
        park_a_producer(ring, producer);
        (void)ring.try_push(2);  // a second producer while the first waits in push()
      },
      "SpscRing: two threads are the producer at once");
}

TEST(RingRoles, ASecondConsumerAtOnceAborts) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_DEATH(
      {
        CheckedSpsc ring(4);
        std::thread consumer([&ring] {
          int v = 0;
          (void)ring.pop(v);  // empty: waits, holding the consumer role
        });
        while (ring.parked_approx() == 0) std::this_thread::yield();
        int v = 0;
        (void)ring.try_pop(v);
      },
      "SpscRing: two threads are the consumer at once");
}

TEST(RingRoles, ARoleHandedOverByAJoinIsAllowed) {
  CheckedSpsc ring(8);
  std::thread first([&ring] { EXPECT_TRUE(ring.try_push(1)); });
  first.join();
  std::thread second([&ring] { EXPECT_TRUE(ring.push(2)); });
  second.join();
  EXPECT_TRUE(ring.try_push(3));  // and back to this thread
  std::vector<int> out(3);
  EXPECT_EQ(ring.try_pop_batch(out), 3U);
  EXPECT_EQ(out, (std::vector<int>{1, 2, 3}));
}

TEST(RingRoles, MpmcRingsTakeManyProducersAndConsumersAtOnce) {
  MpmcRing<int, RoleChecks::kOn> ring(64);
  std::atomic<int> popped{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 2; ++t) {
    threads.emplace_back([&ring] {
      for (int i = 0; i < 1000; ++i) EXPECT_TRUE(ring.push(i));
    });
    threads.emplace_back([&ring, &popped] {
      int v = 0;
      for (int i = 0; i < 1000; ++i) {
        EXPECT_TRUE(ring.pop(v));
        popped.fetch_add(1, std::memory_order_relaxed);
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(popped.load(), 2000);
}

}  // namespace
}  // namespace xacktr::rings

// The wake-up protocols of the rings (wait.h) under contention: pushes and pops timed at random
// so that they land before, during and after the other side's transition from spinning to
// sleeping, for both parking protocols (kPark: release publications + membarrier on Linux;
// kParkPortable: seq_cst publications). A lost wake-up leaves a thread asleep although its
// condition holds: a watchdog notices the stall, records the failure and close()s the rings so
// that the test fails instead of hanging. Runs under the tsan preset (fewer items there).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

#include "xacktr/core/rng.h"
#include "xacktr/rings/mpmc_ring.h"
#include "xacktr/rings/spsc_ring.h"
#include "xacktr/rings/wait.h"

namespace xacktr::rings {
namespace {

#if defined(__SANITIZE_THREAD__)
constexpr std::uint64_t kMessages = 400;
#else
constexpr std::uint64_t kMessages = 3'000;
#endif
// No progress for this long while a message is waiting to be taken = a lost wake-up. Generous:
// two cores shared with other jobs can deschedule a thread for a while.
constexpr auto kStallLimit = std::chrono::seconds(5);

constexpr WaitMode kParkModes[] = {WaitMode::kPark, WaitMode::kParkPortable};

std::string mode_name(WaitMode mode) { return mode == WaitMode::kPark ? "kPark" : "kParkPortable"; }

// Busy-waits a random 0..~40 µs, or until `parked()` says the peer sleeps (half of the time), so
// that the next operation hits the peer spinning, yielding, entering park, or asleep.
template <typename Parked>
void random_pause(Rng& rng, Parked&& parked) {
  const std::uint64_t kind = rng.uniform_below(4);
  if (kind == 0) return;  // immediately: the peer is usually still spinning
  if (kind == 1) {        // until the peer is asleep (bounded: it may have been fast)
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(2);
    while (!parked() && std::chrono::steady_clock::now() < until) std::this_thread::yield();
    return;
  }
  const auto until = std::chrono::steady_clock::now() + std::chrono::microseconds(rng.uniform_below(40));
  while (std::chrono::steady_clock::now() < until) cpu_relax();
}

// Watches `progress` (messages delivered so far) until it reaches `total`; when it stops moving
// for kStallLimit, reports a lost wake-up and calls `unblock` (closing the rings) so that the
// test's threads finish. Returns true when everything was delivered without a stall.
template <typename Unblock>
bool watch(const std::atomic<std::uint64_t>& progress, std::uint64_t total, const std::string& what,
           Unblock&& unblock) {
  std::uint64_t last = progress.load(std::memory_order_acquire);
  auto last_change = std::chrono::steady_clock::now();
  for (;;) {
    const std::uint64_t now = progress.load(std::memory_order_acquire);  // acquire: pairs with the release add
    if (now >= total) return true;
    if (now != last) {
      last = now;
      last_change = std::chrono::steady_clock::now();
    } else if (std::chrono::steady_clock::now() - last_change > kStallLimit) {
      ADD_FAILURE() << what << ": no progress for " << kStallLimit.count() << " s at message " << now << " of " << total
                    << " (lost wake-up)";
      unblock();
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

TEST(RingWakeup, ProtocolFollowsTheMode) {
  EXPECT_EQ(detail::protocol_for(WaitMode::kSpin), detail::Protocol::kSpin);
  EXPECT_EQ(detail::protocol_for(WaitMode::kParkPortable), detail::Protocol::kSeqCst);
  EXPECT_EQ(detail::protocol_for(WaitMode::kPark),
            detail::heavy_barrier_available() ? detail::Protocol::kAsymmetric : detail::Protocol::kSeqCst);
#if defined(__linux__)
  // Linux has had membarrier(MEMBARRIER_CMD_PRIVATE_EXPEDITED) since 4.14; without it (or with
  // XACKTR_RING_PORTABLE=1) kPark silently runs the portable protocol, which the tests below
  // would then cover twice: say so.
  if (!detail::heavy_barrier_available()) GTEST_SKIP() << "membarrier unavailable: kPark uses the portable protocol";
#endif
  detail::heavy_barrier();  // callable, returns
}

TEST(RingWakeup, SpscConsumerAndProducerParkedAtRandomMomentsAreAlwaysWoken) {
  // Ping-pong through two capacity-1 rings: the consumer parks on an empty data ring, the producer
  // on an empty ack ring, and each message and each ack is published with the peer at a random
  // stage of its wait.
  for (const WaitMode mode : kParkModes) {
    SpscRing<std::uint64_t> data(1, mode);
    SpscRing<std::uint64_t> acks(1, mode);
    std::atomic<std::uint64_t> delivered{0};
    std::atomic<bool> order_ok{true};
    std::thread consumer([&] {
      Rng rng(2);
      std::uint64_t expected = 0;
      std::uint64_t v = 0;
      while (data.pop(v)) {
        if (v != expected++) order_ok.store(false, std::memory_order_relaxed);
        delivered.fetch_add(1, std::memory_order_release);  // release: pairs with watch()
        random_pause(rng, [&] { return acks.parked_approx() != 0; });
        if (!acks.push(v)) break;
      }
    });
    std::thread producer([&] {
      Rng rng(1);
      for (std::uint64_t i = 0; i < kMessages; ++i) {
        random_pause(rng, [&] { return data.parked_approx() != 0; });
        if (!data.push(i)) return;
        std::uint64_t ack = 0;  // the producer parks here until the consumer's ack

        if (!acks.pop(ack)) return;
      }
    });
    const bool ok = watch(delivered, kMessages, "SpscRing " + mode_name(mode), [&] {
      data.close();
      acks.close();
    });
    producer.join();
    data.close();
    consumer.join();
    EXPECT_TRUE(ok);
    EXPECT_TRUE(order_ok.load());
  }
}

TEST(RingWakeup, SpscProducerParkedOnAFullRingIsAlwaysWoken) {
  // The producer pushes as fast as it can into capacity 2, so it parks on "full" again and again;
  // the consumer pops at random moments of the producer's wait.
  for (const WaitMode mode : kParkModes) {
    SpscRing<std::uint64_t> ring(2, mode);
    std::atomic<std::uint64_t> delivered{0};
    std::thread producer([&] {
      for (std::uint64_t i = 0; i < kMessages; ++i) {
        if (!ring.push(i)) return;
      }
    });
    std::thread consumer([&] {
      Rng rng(3);
      std::uint64_t v = 0;
      std::uint64_t expected = 0;
      while (expected < kMessages) {
        random_pause(rng, [&] { return ring.parked_approx() != 0; });
        if (!ring.pop(v)) return;
        EXPECT_EQ(v, expected);
        ++expected;
        delivered.fetch_add(1, std::memory_order_release);  // release: pairs with watch()
      }
    });
    const bool ok = watch(delivered, kMessages, "SpscRing full " + mode_name(mode), [&] { ring.close(); });
    producer.join();
    consumer.join();
    EXPECT_TRUE(ok);
  }
}

TEST(RingWakeup, MpmcParkedConsumersAndProducersAreAlwaysWoken) {
  // Two producers and two consumers on capacity 2: consumers park on empty, producers on full,
  // single pushes and pops at random moments. Every message must arrive.
  for (const WaitMode mode : kParkModes) {
    MpmcRing<std::uint64_t> ring(2, mode);
    constexpr int kSide = 2;
    const std::uint64_t per_producer = kMessages / 2;
    const std::uint64_t total = per_producer * kSide;
    std::atomic<std::uint64_t> delivered{0};
    std::atomic<std::uint64_t> sum{0};
    std::vector<std::thread> threads;
    for (int p = 0; p < kSide; ++p) {
      threads.emplace_back([&, p] {
        Rng rng(10 + static_cast<std::uint64_t>(p));
        for (std::uint64_t i = 0; i < per_producer; ++i) {
          random_pause(rng, [&] { return ring.parked_approx() != 0; });
          if (!ring.push(static_cast<std::uint64_t>(p) * per_producer + i)) return;
        }
      });
      threads.emplace_back([&, p] {
        Rng rng(20 + static_cast<std::uint64_t>(p));
        std::uint64_t v = 0;
        for (;;) {
          random_pause(rng, [&] { return ring.parked_approx() != 0; });
          if (!ring.pop(v)) return;  // closed and empty: the end
          sum.fetch_add(v, std::memory_order_relaxed);
          delivered.fetch_add(1, std::memory_order_release);  // release: pairs with watch()
        }
      });
    }
    const bool ok = watch(delivered, total, "MpmcRing " + mode_name(mode), [&] { ring.close(); });
    ring.close();  // ends the consumers, which are parked on the (now) empty ring
    for (auto& t : threads) t.join();
    EXPECT_TRUE(ok);
    EXPECT_EQ(delivered.load(), total);
    EXPECT_EQ(sum.load(), total * (total - 1) / 2);
  }
}

}  // namespace
}  // namespace xacktr::rings

// MpmcRing across threads: 4 producers / 4 consumers and 1/1 with sequence checks (every item
// exactly once, each producer's items in order at every consumer), batches, blocking push/pop
// with parking and close(). Runs under the tsan preset (item counts scaled down there).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "xacktr/core/rng.h"
#include "xacktr/rings/mpmc_ring.h"

namespace xacktr::rings {
namespace {

#if defined(__SANITIZE_THREAD__)
constexpr std::uint64_t kItemsPerProducer = 4'000;
#else
constexpr std::uint64_t kItemsPerProducer = 40'000;
#endif

constexpr int kProducerShift = 40;
std::uint64_t encode(std::uint64_t producer, std::uint64_t seq) { return (producer << kProducerShift) | seq; }

void backoff(int& failures) {
  if (++failures > 16) std::this_thread::yield();  // more threads than the two cores
}

enum class Mode { kSingle, kBatch, kBlocking };

// Runs `producers` x `consumers` threads over a ring of `capacity` and checks the sequence rules.
// Consumers stop after the expected total (kSingle/kBatch) or when pop() reports closed+empty.
void run_and_check(std::size_t capacity, int producers, int consumers, Mode mode,
                   WaitMode wait_mode = WaitMode::kPark) {
  MpmcRing<std::uint64_t> ring(capacity, wait_mode);
  // Tiny rings hand over (almost) every item with a context switch on a busy machine.
  // Blocking mode parks and wakes through futexes: a quarter of the items is plenty.
  const std::uint64_t per_producer = std::min<std::uint64_t>(
      mode == Mode::kBlocking ? kItemsPerProducer / 4 : kItemsPerProducer, 1'000 * ring.capacity());
  const std::uint64_t total = per_producer * static_cast<std::uint64_t>(producers);
  std::atomic<std::uint64_t> consumed{0};
  std::vector<std::vector<std::uint64_t>> received(static_cast<std::size_t>(consumers));
  std::vector<std::string> errors(static_cast<std::size_t>(consumers));

  std::vector<std::thread> threads;
  for (int p = 0; p < producers; ++p) {
    threads.emplace_back([&, p] {
      Rng rng(static_cast<std::uint64_t>(p));
      std::vector<std::uint64_t> batch;
      std::uint64_t seq = 0;
      while (seq < per_producer) {
        if (mode == Mode::kBlocking) {
          if (!ring.push(encode(static_cast<std::uint64_t>(p), seq))) return;
          ++seq;
        } else if (mode == Mode::kSingle) {
          int failures = 0;
          while (!ring.try_push(encode(static_cast<std::uint64_t>(p), seq))) backoff(failures);
          ++seq;
        } else {
          batch.clear();
          const std::uint64_t n = 1 + rng.uniform_below(32);
          for (std::uint64_t i = 0; i < n && seq + i < per_producer; ++i) {
            batch.push_back(encode(static_cast<std::uint64_t>(p), seq + i));
          }
          std::span<std::uint64_t> rest(batch);
          int failures = 0;
          while (!rest.empty()) {
            const std::size_t pushed = ring.try_push_batch(rest);
            if (pushed == 0) backoff(failures);
            rest = rest.subspan(pushed);
          }
          seq += batch.size();
        }
      }
    });
  }
  for (int c = 0; c < consumers; ++c) {
    threads.emplace_back([&, c] {
      auto& mine = received[static_cast<std::size_t>(c)];
      std::vector<std::uint64_t> last(static_cast<std::size_t>(producers), ~std::uint64_t{0});
      std::vector<std::uint64_t> out(16);
      Rng rng(static_cast<std::uint64_t>(100 + c));
      auto take = [&](std::uint64_t v) {
        const std::uint64_t p = v >> kProducerShift;
        const std::uint64_t seq = v & ((std::uint64_t{1} << kProducerShift) - 1);
        if (p >= static_cast<std::uint64_t>(producers) || seq >= per_producer) {
          errors[static_cast<std::size_t>(c)] = "foreign item " + std::to_string(v);
          return;
        }
        if (last[p] != ~std::uint64_t{0} && seq <= last[p] && errors[static_cast<std::size_t>(c)].empty()) {
          errors[static_cast<std::size_t>(c)] =
              "producer " + std::to_string(p) + ": " + std::to_string(seq) + " after " + std::to_string(last[p]);
        }
        last[p] = seq;
        mine.push_back(v);
      };
      if (mode == Mode::kBlocking) {
        std::uint64_t v = 0;
        while (ring.pop(v)) take(v);
        return;
      }
      int failures = 0;
      while (consumed.load(std::memory_order_relaxed) < total) {
        std::size_t got = 0;
        if (mode == Mode::kBatch && rng.uniform_below(2) == 0) {
          got = ring.try_pop_batch(std::span<std::uint64_t>(out).first(1 + rng.uniform_below(out.size())));
          for (std::size_t i = 0; i < got; ++i) take(out[i]);
        } else if (std::uint64_t v = 0; ring.try_pop(v)) {
          take(v);
          got = 1;
        }
        if (got == 0) {
          backoff(failures);
        } else {
          failures = 0;
          consumed.fetch_add(got, std::memory_order_relaxed);
        }
      }
    });
  }
  for (int p = 0; p < producers; ++p) threads[static_cast<std::size_t>(p)].join();
  if (mode == Mode::kBlocking) ring.close();  // every push happened before: all are delivered
  for (std::size_t t = static_cast<std::size_t>(producers); t < threads.size(); ++t) threads[t].join();

  for (const auto& e : errors) EXPECT_TRUE(e.empty()) << e;
  std::vector<std::uint8_t> seen(total, 0);
  std::uint64_t count = 0;
  for (const auto& mine : received) {
    for (const std::uint64_t v : mine) {
      const std::uint64_t index = (v >> kProducerShift) * per_producer + (v & ((1ULL << kProducerShift) - 1));
      if (index < total && seen[index]++ != 0) ADD_FAILURE() << "duplicate item " << v;
      ++count;
    }
  }
  EXPECT_EQ(count, total) << "capacity " << capacity << ", " << producers << "x" << consumers;
  for (std::uint64_t i = 0; i < total; ++i) {
    if (seen[i] != 1) {
      ADD_FAILURE() << "item " << i << " seen " << int{seen[i]} << " times";
      break;
    }
  }
  std::uint64_t v = 0;
  EXPECT_FALSE(ring.try_pop(v));
}

TEST(MpmcRingThreads, FourByFourSingleItems) {
  for (const std::size_t capacity : {2, 3, 1024}) run_and_check(capacity, 4, 4, Mode::kSingle);
  run_and_check(64, 4, 4, Mode::kSingle, WaitMode::kSpin);
}

TEST(MpmcRingThreads, OneByOneSingleItems) {
  for (const std::size_t capacity : {1, 2, 1024}) run_and_check(capacity, 1, 1, Mode::kSingle);
  run_and_check(2, 1, 1, Mode::kSingle, WaitMode::kSpin);
}

TEST(MpmcRingThreads, FourByFourBatches) {
  for (const std::size_t capacity : {4, 64}) run_and_check(capacity, 4, 4, Mode::kBatch);
  run_and_check(16, 4, 4, Mode::kBatch, WaitMode::kSpin);
}

TEST(MpmcRingThreads, FourByFourBlockingThenClose) {
  for (const std::size_t capacity : {1, 4, 1024}) run_and_check(capacity, 4, 4, Mode::kBlocking);
  run_and_check(4, 4, 4, Mode::kBlocking, WaitMode::kSpin);          // spin-only waiting, close() still ends it
  run_and_check(4, 4, 4, Mode::kBlocking, WaitMode::kParkPortable);  // the portable (seq_cst) protocol
}

TEST(MpmcRingThreads, OneByOneBlockingThenClose) {
  run_and_check(2, 1, 1, Mode::kBlocking);
  run_and_check(2, 1, 1, Mode::kBlocking, WaitMode::kParkPortable);
}

TEST(MpmcRingThreads, CloseWakesEveryParkedThread) {
  MpmcRing<std::string> empty(4);
  MpmcRing<std::string> full(1);
  ASSERT_TRUE(full.try_push(std::string("x")));
  std::vector<std::thread> threads;
  std::atomic<int> refused{0};
  for (int i = 0; i < 3; ++i) {
    threads.emplace_back([&] {
      std::string v;
      if (!empty.pop(v)) refused.fetch_add(1);
    });
    threads.emplace_back([&] {
      std::string v = "kept";
      if (!full.push(std::move(v)) && v == "kept") refused.fetch_add(1);
    });
  }
  while (empty.parked_approx() < 3 || full.parked_approx() < 3) std::this_thread::yield();
  empty.close();
  full.close();
  for (auto& t : threads) t.join();
  EXPECT_EQ(refused.load(), 6);
}

TEST(MpmcRingThreads, EachPushWakesAParkedConsumer) {
  // Several consumers park on an empty ring; single pushes must wake enough of them to deliver
  // every item (a lost wake-up would leave an item inside and the test hanging).
  MpmcRing<std::uint64_t> ring(8);
  constexpr int kConsumers = 3;
  std::atomic<std::uint64_t> sum{0};
  std::vector<std::thread> consumers;
  for (int c = 0; c < kConsumers; ++c) {
    consumers.emplace_back([&] {
      std::uint64_t v = 0;
      while (ring.pop(v)) sum.fetch_add(v);
    });
  }
  const std::uint64_t rounds = kItemsPerProducer / 100;
  std::uint64_t expected = 0;
  for (std::uint64_t i = 1; i <= rounds; ++i) {
    if (i % 8 == 0) {
      while (ring.parked_approx() < kConsumers) std::this_thread::yield();  // everyone asleep
    }
    ASSERT_TRUE(ring.push(i));
    expected += i;
  }
  while (ring.size_approx() != 0) std::this_thread::yield();
  ring.close();
  for (auto& t : consumers) t.join();
  EXPECT_EQ(sum.load(), expected);
}

}  // namespace
}  // namespace xacktr::rings

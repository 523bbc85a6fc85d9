// ring_bench part 1: throughput of 8-byte messages, 1 producer + 1 consumer thread, in peer groups
// that compare like with like: spinning waits (try_* + the common backoff), blocking waits (the
// waiting thread sleeps in the kernel), batches, and multi-producer/multi-consumer queues.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <span>
#include <vector>

#include "ring_bench_harness.h"
#include "xacktr/rings/mpmc_ring.h"
#include "xacktr/rings/spsc_ring.h"

#if defined(XACKTR_HAVE_READERWRITERQUEUE)
#include <readerwriterqueue/readerwritercircularbuffer.h>
#include <readerwriterqueue/readerwriterqueue.h>
#endif
#if defined(XACKTR_HAVE_CONCURRENTQUEUE)
#include <concurrentqueue/concurrentqueue.h>
#endif
#if defined(XACKTR_HAVE_BOOST_LOCKFREE)
#include <boost/lockfree/spsc_queue.hpp>
#endif

namespace ring_bench {
namespace {

using xacktr::rings::MpmcRing;
using xacktr::rings::SpscRing;
using xacktr::rings::WaitMode;

const char* const kSpinGroup = "SPSC, spinning waits: try_* + the common backoff (the waiting thread keeps its core)";
const char* const kBlockGroup = "SPSC, blocking waits: the waiting thread sleeps in the kernel";
const char* const kBatchGroup = "SPSC batches of 32, try_* + backoff (ratio to the best spinning single-item peer)";
const char* const kMpmcGroup = "MPMC queues, 1 producer + 1 consumer";
const char* const kOneThreadGroup =
    "one thread: push then pop, M pairs/s (the instruction cost of an operation pair, no cross-core traffic; "
    "best of 1000-pair batches, robust to load)";

// A queue adapter: push(q, uint64_t) / pop(q) -> uint64_t on the right threads.
template <typename MakeQueue, typename Push, typename Pop>
double throughput(const Options& o, MakeQueue make, Push push, Pop pop) {
  double best = 0.0;
  for (int run = 0; run < o.runs; ++run) {
    auto q = make();
    std::uint64_t sum = 0;
    const double s = run_pair(
        [&] {
          for (std::uint64_t i = 0; i < o.items; ++i) push(*q, i);
        },
        [&] {
          for (std::uint64_t i = 0; i < o.items; ++i) sum += pop(*q);
        });
    if (sum != o.items * (o.items - 1) / 2) {
      std::fprintf(stderr, "ring_bench: checksum mismatch\n");
      std::exit(1);
    }
    best = std::max(best, static_cast<double>(o.items) / s / 1e6);
  }
  return best;
}

// One thread alternating push and pop on an empty queue: what the operations cost when nothing
// crosses cores (publication instructions, bookkeeping). Best 1000-pair batch, million pairs/s.
template <typename MakeQueue, typename Push, typename Pop>
double one_thread_pairs(const Options& o, MakeQueue make, Push push, Pop pop) {
  constexpr std::uint64_t kBatch = 1000;
  auto q = make();
  double best = 0.0;
  std::uint64_t sum = 0;
  const std::uint64_t batches = std::max<std::uint64_t>(2, o.items / kBatch / 4);
  for (std::uint64_t b = 0; b < batches; ++b) {
    const auto t0 = std::chrono::steady_clock::now();
    for (std::uint64_t i = 0; i < kBatch; ++i) {
      push(*q, i);
      sum += pop(*q);
    }
    best = std::max(best, static_cast<double>(kBatch) / seconds_since(t0));
  }
  if (sum != batches * (kBatch * (kBatch - 1) / 2)) std::exit(1);
  g_last_cpu_percent = 100.0;
  return best / 1e6;
}

template <typename Q>
void spin_push(Q& q, std::uint64_t v) {
  Backoff b;
  while (!q.try_push(v)) b();
}
template <typename Q>
std::uint64_t spin_pop(Q& q) {
  Backoff b;
  std::uint64_t v = 0;
  while (!q.try_pop(v)) b();
  return v;
}

// Batches of up to 32 through try_push_batch / try_pop_batch.
double spsc_batch_throughput(const Options& o, WaitMode mode) {
  constexpr std::size_t kBatch = 32;
  double best = 0.0;
  for (int run = 0; run < o.runs; ++run) {
    SpscRing<std::uint64_t> ring(o.capacity, mode);
    std::uint64_t sum = 0;
    const double s = run_pair(
        [&] {
          std::uint64_t buf[kBatch];
          for (std::uint64_t next = 0; next < o.items;) {
            const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(kBatch, o.items - next));
            for (std::size_t i = 0; i < n; ++i) buf[i] = next + i;
            std::span<std::uint64_t> rest(buf, n);
            Backoff b;
            while (!rest.empty()) {
              const std::size_t k = ring.try_push_batch(rest);
              if (k == 0) b();
              rest = rest.subspan(k);
            }
            next += n;
          }
        },
        [&] {
          std::uint64_t buf[kBatch];
          for (std::uint64_t got = 0; got < o.items;) {
            Backoff b;
            std::size_t k = 0;
            while ((k = ring.try_pop_batch(std::span<std::uint64_t>(buf, kBatch))) == 0) b();
            for (std::size_t i = 0; i < k; ++i) sum += buf[i];
            got += k;
          }
        });
    if (sum != o.items * (o.items - 1) / 2) std::exit(1);
    best = std::max(best, static_cast<double>(o.items) / s / 1e6);
  }
  return best;
}

#if defined(XACKTR_HAVE_READERWRITERQUEUE)
// ReaderWriterQueue(n) holds about 2n items (its blocks round n + 1 up to a power of two), and a
// bigger queue wins on a busy machine: ask for the largest size that holds at most `capacity`.
template <typename Q>
std::size_t rwq_request_for(std::size_t capacity) {
  auto holds = [](std::size_t request) {
    Q q(request);
    std::size_t n = 0;
    while (q.try_enqueue(n)) ++n;
    return n;
  };
  std::size_t request = capacity;
  while (request > 1 && holds(request) > capacity) request -= std::max<std::size_t>(1, request / 64);
  return request;
}
#endif

}  // namespace

std::vector<Row> throughput_rows(const Options& o) {
  std::vector<Row> rows;
  const std::size_t cap = o.capacity;
  auto blocking_push = [](auto& q, std::uint64_t v) { q.push(v); };
  auto blocking_pop = [](auto& q) {
    std::uint64_t v = 0;
    q.pop(v);
    return v;
  };
  auto try_push = [](auto& q, std::uint64_t v) { spin_push(q, v); };
  auto try_pop = [](auto& q) { return spin_pop(q); };
  auto spsc = [cap](WaitMode mode) {
    return [cap, mode] { return std::make_unique<SpscRing<std::uint64_t>>(cap, mode); };
  };
  auto mpmc = [cap](WaitMode mode) {
    return [cap, mode] { return std::make_unique<MpmcRing<std::uint64_t>>(cap, mode); };
  };

  // Spinning waits.
  add(rows, {kSpinGroup, "xacktr SpscRing kSpin try_push/try_pop",
             throughput(o, spsc(WaitMode::kSpin), try_push, try_pop), true});
  add(rows, {kSpinGroup, "xacktr SpscRing kPark try_push/try_pop (parking-capable ring)",
             throughput(o, spsc(WaitMode::kPark), try_push, try_pop), true});
#if defined(XACKTR_HAVE_READERWRITERQUEUE)
  static const std::size_t rwq_request = rwq_request_for<moodycamel::ReaderWriterQueue<std::uint64_t>>(cap);
  add(rows, {kSpinGroup, "moodycamel::ReaderWriterQueue try_enqueue/try_dequeue",
             throughput(
                 o, [&] { return std::make_unique<moodycamel::ReaderWriterQueue<std::uint64_t>>(rwq_request); },
                 [](auto& q, std::uint64_t v) {
                   Backoff b;
                   while (!q.try_enqueue(v)) b();
                 },
                 [](auto& q) {
                   Backoff b;
                   std::uint64_t v = 0;
                   while (!q.try_dequeue(v)) b();
                   return v;
                 })});
#else
  add(rows, {kSpinGroup, "moodycamel::ReaderWriterQueue", 0.0, false, "skipped: libreaderwriterqueue-dev not found"});
#endif
#if defined(XACKTR_HAVE_BOOST_LOCKFREE)
  add(rows, {kSpinGroup, "boost::lockfree::spsc_queue push/pop",
             throughput(
                 o, [&] { return std::make_unique<boost::lockfree::spsc_queue<std::uint64_t>>(cap); },
                 [](auto& q, std::uint64_t v) {
                   Backoff b;
                   while (!q.push(v)) b();
                 },
                 [](auto& q) {
                   Backoff b;
                   std::uint64_t v = 0;
                   while (!q.pop(v)) b();
                   return v;
                 })});
#else
  add(rows, {kSpinGroup, "boost::lockfree::spsc_queue", 0.0, false, "skipped: libboost-dev not found"});
#endif

  // Blocking waits.
  add(rows, {kBlockGroup, "xacktr SpscRing kPark push/pop (spin, then membarrier + futex)",
             throughput(o, spsc(WaitMode::kPark), blocking_push, blocking_pop), true});
  add(rows, {kBlockGroup, "xacktr SpscRing kParkPortable push/pop (seq_cst publications)",
             throughput(o, spsc(WaitMode::kParkPortable), blocking_push, blocking_pop), true});
#if defined(XACKTR_HAVE_READERWRITERQUEUE)
  add(rows,
      {kBlockGroup, "moodycamel::BlockingReaderWriterCircularBuffer wait_*",
       throughput(
           o, [&] { return std::make_unique<moodycamel::BlockingReaderWriterCircularBuffer<std::uint64_t>>(cap); },
           [](auto& q, std::uint64_t v) { q.wait_enqueue(v); },
           [](auto& q) {
             std::uint64_t v = 0;
             q.wait_dequeue(v);
             return v;
           })});
  // BlockingReaderWriterQueue blocks only the consumer: a full queue makes the producer spin.
  static const std::size_t brwq_request = rwq_request_for<moodycamel::BlockingReaderWriterQueue<std::uint64_t>>(cap);
  add(rows,
      {kBlockGroup, "moodycamel::BlockingReaderWriterQueue try_enqueue/wait_dequeue",
       throughput(
           o, [&] { return std::make_unique<moodycamel::BlockingReaderWriterQueue<std::uint64_t>>(brwq_request); },
           [](auto& q, std::uint64_t v) {
             Backoff b;
             while (!q.try_enqueue(v)) b();
           },
           [](auto& q) {
             std::uint64_t v = 0;
             q.wait_dequeue(v);
             return v;
           })});
#else
  add(rows, {kBlockGroup, "moodycamel blocking queues", 0.0, false, "skipped: libreaderwriterqueue-dev not found"});
#endif
  add(rows, {kBlockGroup, "std::mutex + condition_variable queue",
             throughput(
                 o, [&] { return std::make_unique<MutexQueue<std::uint64_t>>(cap); },
                 [](auto& q, std::uint64_t v) { q.push(v); }, [](auto& q) { return q.pop(); })});

  // Batches.
  add(rows, {kBatchGroup, "xacktr SpscRing kSpin batches of 32", spsc_batch_throughput(o, WaitMode::kSpin), true});
  add(rows, {kBatchGroup, "xacktr SpscRing kPark batches of 32", spsc_batch_throughput(o, WaitMode::kPark), true});
  add(rows, {kBatchGroup, "xacktr SpscRing kParkPortable batches of 32",
             spsc_batch_throughput(o, WaitMode::kParkPortable), true});
  {
    double best_spin_peer = 0.0;
    for (const Row& r : rows) {
      if (r.group == kSpinGroup && !r.ours) best_spin_peer = std::max(best_spin_peer, r.value);
    }
    rows.push_back({kBatchGroup, "(best spinning single-item peer, from above)", best_spin_peer, false, "", 0.0, true});
  }

  // MPMC.
  add(rows, {kMpmcGroup, "xacktr MpmcRing kSpin try_push/try_pop",
             throughput(o, mpmc(WaitMode::kSpin), try_push, try_pop), true});
  add(rows, {kMpmcGroup, "xacktr MpmcRing kPark push/pop (spin, then park)",
             throughput(o, mpmc(WaitMode::kPark), blocking_push, blocking_pop), true});
  add(rows, {kMpmcGroup, "xacktr MpmcRing kParkPortable push/pop",
             throughput(o, mpmc(WaitMode::kParkPortable), blocking_push, blocking_pop), true});
#if defined(XACKTR_HAVE_CONCURRENTQUEUE)
  {
    struct Cq {
      moodycamel::ConcurrentQueue<std::uint64_t> q;
      moodycamel::ProducerToken ptok;
      moodycamel::ConsumerToken ctok;
      explicit Cq(std::size_t capacity) : q(capacity), ptok(q), ctok(q) {}
    };
    add(rows, {kMpmcGroup, "moodycamel::ConcurrentQueue (tokens) try_*",
               throughput(
                   o, [&] { return std::make_unique<Cq>(cap); },
                   [](Cq& c, std::uint64_t v) {
                     Backoff b;
                     while (!c.q.try_enqueue(c.ptok, v)) b();
                   },
                   [](Cq& c) {
                     Backoff b;
                     std::uint64_t v = 0;
                     while (!c.q.try_dequeue(c.ctok, v)) b();
                     return v;
                   })});
  }
#else
  add(rows, {kMpmcGroup, "moodycamel::ConcurrentQueue", 0.0, false, "skipped: libconcurrentqueue-dev not found"});
#endif

  // One thread: the operation cost without cross-core traffic.
  add(rows, {kOneThreadGroup, "xacktr SpscRing kSpin try_push + try_pop",
             one_thread_pairs(o, spsc(WaitMode::kSpin), try_push, try_pop), true});
  add(rows, {kOneThreadGroup, "xacktr SpscRing kPark push + pop (release + waiter check)",
             one_thread_pairs(o, spsc(WaitMode::kPark), blocking_push, blocking_pop), true});
  add(rows, {kOneThreadGroup, "xacktr SpscRing kParkPortable push + pop (2 x xchg + check)",
             one_thread_pairs(o, spsc(WaitMode::kParkPortable), blocking_push, blocking_pop), true});
  add(rows, {kOneThreadGroup, "xacktr MpmcRing kPark push + pop",
             one_thread_pairs(o, mpmc(WaitMode::kPark), blocking_push, blocking_pop), true});
#if defined(XACKTR_HAVE_READERWRITERQUEUE)
  add(rows, {kOneThreadGroup, "moodycamel::ReaderWriterQueue try_enqueue + try_dequeue",
             one_thread_pairs(
                 o, [&] { return std::make_unique<moodycamel::ReaderWriterQueue<std::uint64_t>>(rwq_request); },
                 [](auto& q, std::uint64_t v) { (void)q.try_enqueue(v); },
                 [](auto& q) {
                   std::uint64_t v = 0;
                   (void)q.try_dequeue(v);
                   return v;
                 })});
  add(rows,
      {kOneThreadGroup, "moodycamel::BlockingReaderWriterCircularBuffer wait_*",
       one_thread_pairs(
           o, [&] { return std::make_unique<moodycamel::BlockingReaderWriterCircularBuffer<std::uint64_t>>(cap); },
           [](auto& q, std::uint64_t v) { q.wait_enqueue(v); },
           [](auto& q) {
             std::uint64_t v = 0;
             q.wait_dequeue(v);
             return v;
           })});
#endif
#if defined(XACKTR_HAVE_BOOST_LOCKFREE)
  add(rows, {kOneThreadGroup, "boost::lockfree::spsc_queue push + pop",
             one_thread_pairs(
                 o, [&] { return std::make_unique<boost::lockfree::spsc_queue<std::uint64_t>>(cap); },
                 [](auto& q, std::uint64_t v) { (void)q.push(v); },
                 [](auto& q) {
                   std::uint64_t v = 0;
                   (void)q.pop(v);
                   return v;
                 })});
#endif
  add(rows, {kOneThreadGroup, "std::mutex + condition_variable queue",
             one_thread_pairs(
                 o, [&] { return std::make_unique<MutexQueue<std::uint64_t>>(cap); },
                 [](auto& q, std::uint64_t v) { q.push(v); }, [](auto& q) { return q.pop(); })});
  return rows;
}

}  // namespace ring_bench

// ring_bench part 2: frame transfer of 84x84x4-byte observations, GB/s. Every candidate does the
// same work per frame on the same pool size: the producer (CPU 0) copies the frame into a pool
// slot (standing in for rendering), the consumer (CPU 1) reads every byte of it in place, and the
// slot goes back to the producer. What differs is only the hand-over:
//
//   limits   - memcpy alone into the pool on one thread (cache-resident, nothing crosses cores:
//              the old "limit", shown for reference only);
//            - one thread writing and then reading each frame (same bytes, no second core);
//            - the two threads with no per-frame hand-over at all: the pool is split in two
//              halves that alternate, one flag store per half (the cost of moving the bytes
//              between the cores: the limit the transfer rows are measured against);
//   transfer - pool indices through our rings (single items, batch pops) and the comparators.
#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <span>
#include <vector>

#include "ring_bench_harness.h"
#include "xacktr/rings/mpmc_ring.h"
#include "xacktr/rings/spsc_ring.h"

#if defined(XACKTR_HAVE_READERWRITERQUEUE)
#include <readerwriterqueue/readerwriterqueue.h>
#endif
#if defined(XACKTR_HAVE_BOOST_LOCKFREE)
#include <boost/lockfree/spsc_queue.hpp>
#endif

namespace ring_bench {
namespace {

using xacktr::rings::MpmcRing;
using xacktr::rings::SpscRing;
using xacktr::rings::WaitMode;

constexpr std::size_t kFrameBytes = 84 * 84 * 4;

// The frames a transfer hands over by index: 64-byte aligned slots, zero-filled, and a free list
// of their indices (an MpmcRing, the "return ring"). Threading: acquire / try_acquire / release
// from any thread; slot i's bytes only by the thread that owns index i.
class SlotPool {
 public:
  using Index = std::uint32_t;
  SlotPool(std::size_t count, std::size_t bytes)
      : stride_((bytes + 63) / 64 * 64), storage_(count * stride_ + 64), free_(count, WaitMode::kPark) {
    const auto at = reinterpret_cast<std::uintptr_t>(storage_.data());
    base_ = storage_.data() + ((64 - at % 64) % 64);
    for (std::size_t i = 0; i < count; ++i) (void)free_.try_push(static_cast<Index>(i));
  }
  bool try_acquire(Index& out) { return free_.try_pop(out); }
  bool acquire(Index& out) { return free_.pop(out); }
  void release(Index i) { free_.push(i); }
  [[nodiscard]] std::span<std::byte> frame(Index i) { return {base_ + i * stride_, kFrameBytes}; }

 private:
  std::size_t stride_;
  std::vector<std::byte> storage_;
  std::byte* base_ = nullptr;
  MpmcRing<Index> free_;
};
const char* const kLimitGroup = "limits: the same bytes per frame, the same pool (ratio to the two-thread limit)";
const char* const kTransferGroup =
    "frame transfer: copy into a slot on CPU 0, read it in place on CPU 1, hand the slot back "
    "(ratio to the two-thread limit)";
const char* const kTwoThreadLimit = "limit: 2 threads, no per-frame hand-over (half-pool flags)";

// What the consumer does with an observation: reads every byte once (64-bit words, four
// independent sums so that the loop runs at load bandwidth rather than add latency).
std::uint64_t read_frame(const std::byte* p) {
  static_assert(kFrameBytes % 32 == 0);
  std::uint64_t acc[4] = {0, 0, 0, 0};
  for (std::size_t i = 0; i < kFrameBytes; i += 32) {
    for (int k = 0; k < 4; ++k) {
      std::uint64_t w = 0;
      std::memcpy(&w, p + i + 8 * k, 8);
      acc[k] += w;
    }
  }
  return acc[0] + acc[1] + acc[2] + acc[3];
}

std::vector<std::byte> make_source() {
  std::vector<std::byte> src(kFrameBytes);
  for (std::size_t i = 0; i < src.size(); ++i) src[i] = static_cast<std::byte>((i * 29 + 7) & 0xFF);
  return src;
}

double gbps(std::uint64_t frames, double seconds) {
  return static_cast<double>(frames) * static_cast<double>(kFrameBytes) / seconds / 1e9;
}

// memcpy of each frame into the next slot of a same-sized pool, one thread.
double memcpy_only(const Options& o) {
  const auto src = make_source();
  SlotPool pool(o.pool_frames, kFrameBytes);
  double best = 0.0;
  for (int run = 0; run < o.runs; ++run) {
    const auto start = std::chrono::steady_clock::now();
    for (std::uint64_t f = 0; f < o.frames; ++f) {
      std::memcpy(pool.frame(static_cast<SlotPool::Index>(f % o.pool_frames)).data(), src.data(), kFrameBytes);
    }
    const double s = seconds_since(start);
    g_last_cpu_percent = 100.0;
    if (read_frame(pool.frame(0).data()) != read_frame(src.data())) std::exit(1);  // keep the copies observable
    best = std::max(best, gbps(o.frames, s));
  }
  return best;
}

// Both halves on one thread: memcpy into the next slot, then read it (no hand-over, no second core).
double one_thread_copy_and_read(const Options& o) {
  const auto src = make_source();
  const std::uint64_t expect = read_frame(src.data());
  SlotPool pool(o.pool_frames, kFrameBytes);
  std::uint64_t bad = 0;
  const auto start = std::chrono::steady_clock::now();
  for (std::uint64_t f = 0; f < o.frames; ++f) {
    std::byte* slot = pool.frame(static_cast<SlotPool::Index>(f % o.pool_frames)).data();
    std::memcpy(slot, src.data(), kFrameBytes);
    bad += read_frame(slot) != expect;
  }
  const double s = seconds_since(start);
  g_last_cpu_percent = 100.0;
  if (bad != 0) std::exit(1);
  return gbps(o.frames, s);
}

// The two-thread limit: the producer fills one half of the pool while the consumer reads the
// other; one release store per half and no per-frame synchronisation at all.
double two_thread_limit(const Options& o) {
  const auto src = make_source();
  const std::uint64_t expect = read_frame(src.data());
  const std::size_t half = std::max<std::size_t>(1, o.pool_frames / 2);
  const std::uint64_t halves = std::max<std::uint64_t>(1, o.frames / half);
  SlotPool pool(2 * half, kFrameBytes);  // storage only
  double best = 0.0;
  for (int run = 0; run < o.runs; ++run) {
    std::atomic<std::uint64_t> produced{0};  // halves written
    std::atomic<std::uint64_t> consumed{0};  // halves read
    std::uint64_t bad = 0;
    const double s = run_pair(
        [&] {
          for (std::uint64_t h = 0; h < halves; ++h) {
            Backoff b;
            // acquire: pairs with the consumer's release store; its reads of this half are done.
            while (h - consumed.load(std::memory_order_acquire) >= 2) b();
            for (std::size_t i = 0; i < half; ++i) {
              std::memcpy(pool.frame(static_cast<SlotPool::Index>((h % 2) * half + i)).data(), src.data(), kFrameBytes);
            }
            produced.store(h + 1, std::memory_order_release);  // release: the frames are written
          }
        },
        [&] {
          for (std::uint64_t h = 0; h < halves; ++h) {
            Backoff b;
            while (produced.load(std::memory_order_acquire) <= h) b();  // acquire: pairs with the producer
            for (std::size_t i = 0; i < half; ++i) {
              bad += read_frame(pool.frame(static_cast<SlotPool::Index>((h % 2) * half + i)).data()) != expect;
            }
            consumed.store(h + 1, std::memory_order_release);  // release: our reads are done
          }
        });
    if (bad != 0) std::exit(1);
    best = std::max(best, gbps(halves * half, s));
  }
  return best;
}

enum class Pop { kSingle, kBatch };

// Pool indices through our SPSC ring: acquire, copy in, push the index; pop (one, or every index
// available at once), read in place, release. blocking: acquire()/push()/pop() of kPark rings
// (spin, then park); else try_* with the backoff on kSpin rings.
double xacktr_frames(const Options& o, bool blocking, Pop pop_kind) {
  const auto src = make_source();
  const std::uint64_t expect = read_frame(src.data());
  double best = 0.0;
  for (int run = 0; run < o.runs; ++run) {
    SlotPool pool(o.pool_frames, kFrameBytes);
    SpscRing<SlotPool::Index> ring(o.pool_frames, blocking ? WaitMode::kPark : WaitMode::kSpin);
    std::uint64_t bad = 0;
    const double s = run_pair(
        [&] {
          for (std::uint64_t f = 0; f < o.frames; ++f) {
            SlotPool::Index i = 0;
            if (blocking) {
              pool.acquire(i);
            } else {
              Backoff b;
              while (!pool.try_acquire(i)) b();
            }
            std::memcpy(pool.frame(i).data(), src.data(), kFrameBytes);
            if (blocking) {
              ring.push(i);
            } else {
              Backoff b;
              while (!ring.try_push(i)) b();
            }
          }
        },
        [&] {
          std::vector<SlotPool::Index> batch(o.pool_frames);
          for (std::uint64_t f = 0; f < o.frames;) {
            std::size_t n = 0;
            if (pop_kind == Pop::kBatch) n = ring.try_pop_batch(std::span<SlotPool::Index>(batch));
            if (n == 0) {  // nothing ready (or single mode): wait for one
              if (blocking) {
                ring.pop(batch[0]);
              } else {
                Backoff b;
                while (!ring.try_pop(batch[0])) b();
              }
              n = 1;
            }
            for (std::size_t k = 0; k < n; ++k) {
              bad += read_frame(pool.frame(batch[k]).data()) != expect;
              pool.release(batch[k]);
            }
            f += n;
          }
        });
    if (bad != 0) std::exit(1);
    best = std::max(best, gbps(o.frames, s));
  }
  return best;
}

// Pool indices through a comparator: a data queue and a return queue of indices.
template <typename MakeQueue, typename Push, typename PopFn>
double indexed_frames(const Options& o, MakeQueue make, Push push, PopFn pop) {
  const auto src = make_source();
  const std::uint64_t expect = read_frame(src.data());
  double best = 0.0;
  for (int run = 0; run < o.runs; ++run) {
    SlotPool pool(o.pool_frames, kFrameBytes);  // storage only; the free list is `back`
    auto data = make();
    auto back = make();
    for (std::size_t i = 0; i < o.pool_frames; ++i) push(*back, static_cast<std::uint32_t>(i));
    std::uint64_t bad = 0;
    const double s = run_pair(
        [&] {
          for (std::uint64_t f = 0; f < o.frames; ++f) {
            const std::uint32_t i = pop(*back);
            std::memcpy(pool.frame(i).data(), src.data(), kFrameBytes);
            push(*data, i);
          }
        },
        [&] {
          for (std::uint64_t f = 0; f < o.frames; ++f) {
            const std::uint32_t i = pop(*data);
            bad += read_frame(pool.frame(i).data()) != expect;
            push(*back, i);
          }
        });
    if (bad != 0) std::exit(1);
    best = std::max(best, gbps(o.frames, s));
  }
  return best;
}

// Frames by value: a fresh std::vector per frame through a queue (allocation + copy in, free out).
template <typename MakeQueue, typename Push, typename PopFn>
double by_value_frames(const Options& o, MakeQueue make, Push push, PopFn pop) {
  const auto src = make_source();
  const std::uint64_t expect = read_frame(src.data());
  double best = 0.0;
  for (int run = 0; run < o.runs; ++run) {
    auto q = make();
    std::uint64_t bad = 0;
    const double s = run_pair(
        [&] {
          for (std::uint64_t f = 0; f < o.frames; ++f) push(*q, std::vector<std::byte>(src.begin(), src.end()));
        },
        [&] {
          for (std::uint64_t f = 0; f < o.frames; ++f) {
            std::vector<std::byte> v = pop(*q);
            bad += read_frame(v.data()) != expect;
          }
        });
    if (bad != 0) std::exit(1);
    best = std::max(best, gbps(o.frames, s));
  }
  return best;
}

}  // namespace

std::vector<Row> frame_rows(const Options& o) {
  std::vector<Row> rows;
  add(rows, {kLimitGroup, "memcpy into the pool only, 1 thread (cache-resident, old limit)", memcpy_only(o)});
  add(rows, {kLimitGroup, "1 thread: memcpy into the slot, then read it", one_thread_copy_and_read(o)});
  const double limit = two_thread_limit(o);
  Row limit_row{kLimitGroup, kTwoThreadLimit, limit};
  limit_row.reference = true;
  add(rows, limit_row);

  add(rows, {kTransferGroup, "xacktr SpscRing kSpin, try_* ops", xacktr_frames(o, false, Pop::kSingle), true});
  add(rows, {kTransferGroup, "xacktr SpscRing kPark, acquire/push/pop", xacktr_frames(o, true, Pop::kSingle), true});
  add(rows,
      {kTransferGroup, "xacktr SpscRing kSpin, batch pop (try_pop_batch)", xacktr_frames(o, false, Pop::kBatch), true});
  add(rows, {kTransferGroup, "xacktr SpscRing kPark, batch pop, pop() when empty", xacktr_frames(o, true, Pop::kBatch),
             true});
  const std::size_t cap = o.pool_frames;
  auto spin_push32 = [](auto& q, std::uint32_t v) {
    Backoff b;
    while (!q.try_push(v)) b();
  };
  auto spin_pop32 = [](auto& q) {
    Backoff b;
    std::uint32_t v = 0;
    while (!q.try_pop(v)) b();
    return v;
  };
  add(rows,
      {kTransferGroup, "xacktr MpmcRing kSpin of indices (data + return ring)",
       indexed_frames(
           o, [&] { return std::make_unique<MpmcRing<std::uint32_t>>(cap, WaitMode::kSpin); }, spin_push32, spin_pop32),
       true});
#if defined(XACKTR_HAVE_READERWRITERQUEUE)
  add(rows, {kTransferGroup, "moodycamel::ReaderWriterQueue of indices",
             indexed_frames(
                 o, [&] { return std::make_unique<moodycamel::ReaderWriterQueue<std::uint32_t>>(cap); },
                 [](auto& q, std::uint32_t v) {
                   Backoff b;
                   while (!q.try_enqueue(v)) b();
                 },
                 [](auto& q) {
                   Backoff b;
                   std::uint32_t v = 0;
                   while (!q.try_dequeue(v)) b();
                   return v;
                 })});
  add(rows, {kTransferGroup, "moodycamel::ReaderWriterQueue of std::vector (by value)",
             by_value_frames(
                 o, [&] { return std::make_unique<moodycamel::ReaderWriterQueue<std::vector<std::byte>>>(cap); },
                 [](auto& q, std::vector<std::byte>&& v) {
                   Backoff b;
                   while (!q.try_enqueue(std::move(v))) b();
                 },
                 [](auto& q) {
                   Backoff b;
                   std::vector<std::byte> v;
                   while (!q.try_dequeue(v)) b();
                   return v;
                 })});
#endif
#if defined(XACKTR_HAVE_BOOST_LOCKFREE)
  add(rows, {kTransferGroup, "boost::lockfree::spsc_queue of indices",
             indexed_frames(
                 o, [&] { return std::make_unique<boost::lockfree::spsc_queue<std::uint32_t>>(cap); },
                 [](auto& q, std::uint32_t v) {
                   Backoff b;
                   while (!q.push(v)) b();
                 },
                 [](auto& q) {
                   Backoff b;
                   std::uint32_t v = 0;
                   while (!q.pop(v)) b();
                   return v;
                 })});
#endif
  add(rows, {kTransferGroup, "std::mutex + condition_variable queue of indices",
             indexed_frames(
                 o, [&] { return std::make_unique<MutexQueue<std::uint32_t>>(cap); },
                 [](auto& q, std::uint32_t v) { q.push(v); }, [](auto& q) { return q.pop(); })});
  add(rows, {kTransferGroup, "std::mutex + condition_variable queue of std::vector (by value)",
             by_value_frames(
                 o, [&] { return std::make_unique<MutexQueue<std::vector<std::byte>>>(cap); },
                 [](auto& q, std::vector<std::byte>&& v) { q.push(std::move(v)); }, [](auto& q) { return q.pop(); })});
  // The transfer group's ratios are to the two-thread limit as well.
  Row ref{kTransferGroup, "(two-thread limit, from above)", limit};
  ref.reference = true;
  rows.push_back(ref);
  return rows;
}

}  // namespace ring_bench

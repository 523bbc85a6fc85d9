// Shared harness of ring_bench (ring_bench.cpp, ring_bench_throughput.cpp, ring_bench_frames.cpp):
// options, the common backoff, the pinned producer/consumer pair with its CPU-share measurement,
// the mutex + condition-variable baseline queue, and result rows printed in peer groups.
#pragma once

#include <pthread.h>
#include <sched.h>
#include <time.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "bench_timing.h"
#include "xacktr/rings/wait.h"

namespace ring_bench {

struct Options {
  std::uint64_t items = 10'000'000;
  std::uint64_t frames = 200'000;
  std::size_t pool_frames = 8;
  std::size_t capacity = 1024;
  int runs = 5;
  std::string only;  // "", "throughput" or "frames"
};

// Same retry policy for every queue: spin briefly, then give the core away.
struct Backoff {
  int failures = 0;
  void operator()() {
    if (++failures < 64) {
      xacktr::rings::cpu_relax();
    } else {
      std::this_thread::yield();
    }
  }
};

inline void pin_to_cpu(std::thread& t, int cpu) {
  const unsigned n = std::thread::hardware_concurrency();
  if (n < 2) return;
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(static_cast<unsigned>(cpu) % n, &set);
  pthread_setaffinity_np(t.native_handle(), sizeof set, &set);  // best effort: ignore failure
}

// CPU time both threads of the last run_pair() got, over its wall time (200% = both on a core
// the whole time). Far below 200% for spinning candidates means the machine was busy.
inline double g_last_cpu_percent = 0.0;

using xacktr::bench::thread_cpu_seconds;

using xacktr::bench::seconds_since;

// Runs produce() and consume() on two pinned threads started together; returns the wall time from
// the start signal to both finishing.
inline double run_pair(const std::function<void()>& produce, const std::function<void()>& consume) {
  std::atomic<int> ready{0};
  std::atomic<bool> go{false};
  double cpu[2] = {0.0, 0.0};
  auto wrap = [&](const std::function<void()>& body, double& cpu_seconds) {
    return [&ready, &go, &body, &cpu_seconds] {
      ready.fetch_add(1);
      while (!go.load(std::memory_order_acquire)) xacktr::rings::cpu_relax();  // acquire: pairs with the go store
      const double begin = thread_cpu_seconds();
      body();
      cpu_seconds = thread_cpu_seconds() - begin;
    };
  };
  std::thread producer(wrap(produce, cpu[0]));
  std::thread consumer(wrap(consume, cpu[1]));
  pin_to_cpu(producer, 0);
  pin_to_cpu(consumer, 1);
  while (ready.load() != 2) std::this_thread::yield();
  const auto start = std::chrono::steady_clock::now();
  go.store(true, std::memory_order_release);
  producer.join();
  consumer.join();
  const double wall = seconds_since(start);
  g_last_cpu_percent = 100.0 * (cpu[0] + cpu[1]) / wall;
  return wall;
}

// Bounded mutex + condition-variable queue: the baseline everyone writes first.
// Threading: push() and pop() from any thread.
template <typename T>
class MutexQueue {
 public:
  explicit MutexQueue(std::size_t capacity) : capacity_(capacity) {}
  void push(T v) {
    std::unique_lock lock(mutex_);
    not_full_.wait(lock, [&] { return items_.size() < capacity_; });
    items_.push_back(std::move(v));
    lock.unlock();
    not_empty_.notify_one();
  }
  T pop() {
    std::unique_lock lock(mutex_);
    not_empty_.wait(lock, [&] { return !items_.empty(); });
    T v = std::move(items_.front());
    items_.pop_front();
    lock.unlock();
    not_full_.notify_one();
    return v;
  }

 private:
  std::size_t capacity_;
  std::mutex mutex_;
  std::condition_variable not_empty_;
  std::condition_variable not_full_;
  std::deque<T> items_;
};

struct Row {
  std::string group;  // peers compared with each other (printed together, ratio to the group's best peer)
  std::string name;
  double value = 0.0;  // higher is better
  bool ours = false;
  std::string note;          // "skipped: ..." rows have no value
  double cpu_percent = 0.0;  // of the run that gave `value`
  bool reference = false;    // the group's ratios are to this row (else to the best non-xacktr row)
};

// Appends a measured row with the CPU share of the run that just produced its value.
inline void add(std::vector<Row>& rows, Row row) {
  row.cpu_percent = g_last_cpu_percent;
  rows.push_back(std::move(row));
}

// Runs rows_of(one round) `runs` times and keeps, per row, the best value (the round least
// disturbed by other processes) together with the sorted values of all rounds (for the spread).
struct RoundResults {
  std::vector<Row> best;
  std::vector<std::vector<double>> values;  // per row, every round's value
};

template <typename RowsOf>
RoundResults best_of_rounds(const Options& o, RowsOf rows_of) {
  Options one = o;
  one.runs = 1;
  RoundResults r;
  for (int round = 0; round < o.runs; ++round) {
    std::vector<Row> rows = rows_of(one);
    if (r.best.empty()) {
      r.best = rows;
      r.values.resize(rows.size());
    }
    for (std::size_t i = 0; i < rows.size(); ++i) {
      r.values[i].push_back(rows[i].value);
      if (rows[i].value > r.best[i].value) r.best[i] = rows[i];
    }
  }
  return r;
}

using xacktr::bench::median;

// Prints the rows group by group: best and median over the rounds, the spread (min..max), the
// CPU share of the best round, and the ratio of the best (and of the median) to the group's
// reference: its `reference` row if any, else its best non-xacktr row.
inline void print(const RoundResults& r, const char* unit) {
  std::printf("  %-64s %9s %9s %17s %5s  %s\n", "", unit, "median", "min..max", "cpu%", "ratio best (median)");
  std::string group;
  for (std::size_t i = 0; i < r.best.size(); ++i) {
    const Row& row = r.best[i];
    if (row.group != group) {
      group = row.group;
      std::printf(" [%s]\n", group.c_str());
    }
    if (!row.note.empty()) {
      std::printf("  %-64s %9s  %s\n", row.name.c_str(), "-", row.note.c_str());
      continue;
    }
    double ref_best = 0.0;
    double ref_median = 0.0;
    for (std::size_t j = 0; j < r.best.size(); ++j) {
      if (r.best[j].group != group || !r.best[j].note.empty()) continue;
      if (r.best[j].reference) {
        ref_best = r.best[j].value;
        ref_median = median(r.values[j]);
        break;
      }
      if (!r.best[j].ours && r.best[j].value > ref_best) {
        ref_best = r.best[j].value;
        ref_median = median(r.values[j]);
      }
    }
    const auto [lo, hi] = std::minmax_element(r.values[i].begin(), r.values[i].end());
    const double med = median(r.values[i]);
    char spread[40];
    std::snprintf(spread, sizeof spread, "%.2f..%.2f", *lo, *hi);
    if (ref_best > 0) {
      std::printf("  %-64s %9.2f %9.2f %17s %5.0f  %.2fx (%.2fx)%s\n", row.name.c_str(), row.value, med, spread,
                  row.cpu_percent, row.value / ref_best, med / ref_median, row.ours ? "  *" : "");
    } else {
      std::printf("  %-64s %9.2f %9.2f %17s %5.0f  -%s\n", row.name.c_str(), row.value, med, spread, row.cpu_percent,
                  row.ours ? "  *" : "");
    }
  }
}

// 1. ring throughput (ring_bench_throughput.cpp), 2. frame transfer (ring_bench_frames.cpp).
std::vector<Row> throughput_rows(const Options& o);
std::vector<Row> frame_rows(const Options& o);

}  // namespace ring_bench

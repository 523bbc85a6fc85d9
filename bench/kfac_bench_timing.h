// Timing helpers shared by kfac_bench's modes (kfac_bench.cpp, kfac_bench_layers.cpp,
// kfac_bench_accuracy.cpp).
#pragma once

#include <algorithm>
#include <chrono>
#include <ctime>
#include <vector>

namespace kfac_bench {

// CPU time of this thread: the machine is shared, and the per-layer phases are single-threaded,
// so CPU time measures the work without the time spent waiting for a core.
inline double thread_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// CPU time of all threads of this process.
inline double process_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

inline double wall_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

inline double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Median thread CPU seconds of `repeats` calls of f.
template <typename F>
double median_seconds(int repeats, F&& f) {
  std::vector<double> t;
  for (int r = 0; r < repeats; ++r) {
    const double start = thread_seconds();
    f();
    t.push_back(thread_seconds() - start);
  }
  return median(std::move(t));
}

}  // namespace kfac_bench

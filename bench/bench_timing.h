// Clocks and the median shared by the plain timed benchmark programs in bench/.
// All functions are safe to call from any thread.
#pragma once

#include <time.h>

#include <algorithm>
#include <chrono>
#include <vector>

namespace xacktr::bench {

// CPU seconds of the calling thread: on a shared machine this measures one thread's work without
// the time it spent waiting for a core.
inline double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// CPU seconds of all threads of this process.
inline double process_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Monotonic wall-clock seconds (steady_clock; only differences mean anything).
inline double wall_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Wall seconds since `start` (steady_clock).
inline double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// The median (the mean of the two middle values for an even count); 0 for an empty vector.
inline double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Median thread CPU seconds of `repeats` calls of f.
template <typename F>
double median_thread_seconds(int repeats, F&& f) {
  std::vector<double> t;
  for (int r = 0; r < repeats; ++r) {
    const double start = thread_cpu_seconds();
    f();
    t.push_back(thread_cpu_seconds() - start);
  }
  return median(std::move(t));
}

// Median time per call of `fn` over 3-7 blocks of calls filling about `seconds` (few long blocks
// when a call is slow, so that a loaded machine does not stretch the run without bound).
template <typename Fn>
double seconds_per_call(Fn&& fn, double seconds) {
  fn();  // warm up (page faults, OpenMP team)
  const auto t0 = std::chrono::steady_clock::now();
  fn();
  const double once = std::max(1e-6, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  const int blocks = std::clamp(static_cast<int>(seconds / once), 3, 7);
  const int per_block = std::max(1, static_cast<int>(seconds / blocks / once));
  std::vector<double> times;
  for (int b = 0; b < blocks; ++b) {
    const auto start = std::chrono::steady_clock::now();
    for (int i = 0; i < per_block; ++i) fn();
    times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() / per_block);
  }
  return median(std::move(times));
}

}  // namespace xacktr::bench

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

}  // namespace xacktr::bench

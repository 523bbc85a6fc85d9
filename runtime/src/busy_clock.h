// BusyClock: one thread's busy time, readable live by another thread (the trainer's health
// reports). Private to runtime/src.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>

namespace xacktr::runtime::detail {

// The busy time of one thread, readable at any moment from another thread (runtime health) and
// exact also while the thread is in the middle of a busy stretch. One atomic word holds either
// 2 * total_ns (idle) or 2 * (start_ns - total_ns) + 1 (busy since start_ns), times in ns since
// the clock's origin; so busy_ns(now) is total_ns, or now - (start_ns - total_ns) while busy.
// Threading: begin()/end() from the owning thread only; busy_ns() from any thread.
class BusyClock {
 public:
  using Clock = std::chrono::steady_clock;
  explicit BusyClock(Clock::time_point origin) : origin_(origin) {}
  void begin() noexcept {
    const std::int64_t total = word_.load(std::memory_order_relaxed) / 2;  // own writes only
    word_.store(2 * (now_ns() - total) + 1, std::memory_order_relaxed);
  }
  void end() noexcept {
    const std::int64_t offset = word_.load(std::memory_order_relaxed) / 2;  // own writes only
    word_.store(2 * (now_ns() - offset), std::memory_order_relaxed);
  }
  // Relaxed: a statistic; the reader needs no ordering with the owner's other memory.
  [[nodiscard]] std::int64_t busy_ns() const noexcept {
    const std::int64_t word = word_.load(std::memory_order_relaxed);
    return (word & 1) != 0 ? now_ns() - word / 2 : word / 2;
  }

 private:
  [[nodiscard]] std::int64_t now_ns() const noexcept {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - origin_).count();
  }
  Clock::time_point origin_;
  std::atomic<std::int64_t> word_{0};
};

}  // namespace xacktr::runtime::detail

// Out-of-line parts of the ring machinery (wait.h): the parking slow path, the wake-up, the
// capacity check, and explicit instantiations of the rings for the index types the runtime
// moves (32- and 64-bit indices).
#include <bit>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>

#if defined(__linux__)
#include <linux/membarrier.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif

#include "xacktr/core/error.h"
#include "xacktr/rings/mpmc_ring.h"
#include "xacktr/rings/spsc_ring.h"
#include "xacktr/rings/wait.h"

namespace xacktr::rings {

void ParkingSpot::wake(bool all) noexcept {
  // (c) seq_cst: a waiter whose (2) reads this value synchronizes with it and then sees (a); a
  // waiter whose (2) read the old value is unblocked by the notify below (the epoch changed).
  epoch_.fetch_add(1, std::memory_order_seq_cst);
  if (all) {
    epoch_.notify_all();
  } else {
    epoch_.notify_one();
  }
}

void ParkingSpot::park_impl(bool (*ready)(void*), void* ctx, bool asymmetric) {
  // (1) seq_cst: announces this waiter before the probe (3); pairs with the notifier's load (b).
  waiters_.fetch_add(1, std::memory_order_seq_cst);
  // (1') every notifier now either sees (1) in its step (b) or has its publication (a) visible to
  // the probes below (wait.h, asymmetric protocol). Once per park: it stays registered until it leaves.
  if (asymmetric) detail::heavy_barrier();
  for (;;) {
    // (2) seq_cst: read before the probe, so a wake between the probe and the wait is not missed.
    const std::uint32_t epoch = epoch_.load(std::memory_order_seq_cst);
    if (ready(ctx)) break;  // (3)
    // (4) blocks while epoch_ == epoch; returns after a wake (or spuriously) and re-probes.
    epoch_.wait(epoch, std::memory_order_seq_cst);
  }
  // relaxed: only makes later notifiers skip the wake; a stale nonzero value costs one futex call.
  waiters_.fetch_sub(1, std::memory_order_relaxed);
}

namespace detail {

namespace {

bool register_heavy_barrier() noexcept {
#if defined(__linux__) && defined(SYS_membarrier)
  if (const char* portable = std::getenv("XACKTR_RING_PORTABLE");
      portable != nullptr && std::strcmp(portable, "1") == 0) {
    return false;
  }
  const long commands = syscall(SYS_membarrier, MEMBARRIER_CMD_QUERY, 0, 0);
  if (commands < 0 || (commands & MEMBARRIER_CMD_PRIVATE_EXPEDITED) == 0) return false;
  return syscall(SYS_membarrier, MEMBARRIER_CMD_REGISTER_PRIVATE_EXPEDITED, 0, 0) == 0;
#else
  return false;
#endif
}

}  // namespace

bool heavy_barrier_available() noexcept {
  static const bool available = register_heavy_barrier();  // thread-safe one-time initialisation
  return available;
}

void heavy_barrier() noexcept {
#if defined(__linux__) && defined(SYS_membarrier)
  // Cannot fail once registered (EINVAL/EPERM only for unsupported or unregistered commands);
  // should it ever, the rings would lose wake-ups, so stop loudly rather than hang silently.
  if (syscall(SYS_membarrier, MEMBARRIER_CMD_PRIVATE_EXPEDITED, 0, 0) != 0) std::abort();
#else
  std::abort();  // heavy_barrier_available() is false here: never called
#endif
}

std::size_t checked_ring_capacity(std::size_t requested, const char* ring) {
  if (requested == 0) throw_invalid_argument(std::string(ring) + ": capacity must be at least 1");
  if (requested > kMaxRingCapacity) {
    throw_invalid_argument(std::string(ring) + ": capacity " + std::to_string(requested) + " exceeds the maximum " +
                           std::to_string(kMaxRingCapacity));
  }
  return std::bit_ceil(requested);
}

}  // namespace detail

// The index rings the runtime instantiates everywhere: compiled once here, and so checked for
// every member even where a header user calls only a few.
template class BlockingRing<detail::SpscCore<std::uint32_t>>;
template class BlockingRing<detail::SpscCore<std::uint64_t>>;
template class BlockingRing<detail::MpmcCore<std::uint32_t>>;
template class BlockingRing<detail::MpmcCore<std::uint64_t>>;

}  // namespace xacktr::rings

// Private: OpenMP work sharing for nn's loops, a no-op when built without OpenMP (XACKTR_OPENMP off,
// sanitizer builds).
#pragma once

#include <cstddef>

#if defined(_OPENMP)
#include <omp.h>
// Needs a bool `parallel_worthwhile` in scope: small loops stay on the calling thread (a parallel
// region costs microseconds, and far more when the other core is busy).
#define XACKTR_NN_PARALLEL_FOR _Pragma("omp parallel for schedule(static) if (parallel_worthwhile)")
// Splits sample chunks over `team` threads (in scope), each running its GEMMs single-threaded
// (Eigen never parallelises a product: EIGEN_DONT_PARALLELIZE, root CMakeLists). Needs `parallel_worthwhile` too.
#define XACKTR_NN_PARALLEL_CHUNKS \
  _Pragma("omp parallel for schedule(static) num_threads(team) if (parallel_worthwhile)")
#else
#define XACKTR_NN_PARALLEL_FOR
#define XACKTR_NN_PARALLEL_CHUNKS
#endif

namespace xacktr::nn::detail {

// Elements a lowering loop must touch before it is split across threads.
inline constexpr std::size_t kParallelMinElements = std::size_t{1} << 17U;

// For its lifetime, parallel regions the calling thread starts without a num_threads clause (the
// lowering loops of layers.cpp) get `threads` threads, as the network's own regions do; the
// thread's previous setting comes back at the end. Without it a network set to one thread still
// forked the OpenMP default team in every im2col call (on 2 cores a forward at batch 32 ran at 0.6x
// of one thread's speed). Only the team size changes, never the results: those loops split rows
// of copies, not sums.
class TeamSizeScope {
 public:
  explicit TeamSizeScope(int threads) noexcept {
#if defined(_OPENMP)
    previous_ = omp_get_max_threads();
    omp_set_num_threads(threads);
#else
    (void)threads;
#endif
  }
  ~TeamSizeScope() {
#if defined(_OPENMP)
    omp_set_num_threads(previous_);
#endif
  }
  TeamSizeScope(const TeamSizeScope&) = delete;
  TeamSizeScope& operator=(const TeamSizeScope&) = delete;

 private:
  int previous_ = 1;
};

// Team size a parallel region started now by the calling thread would get (1 without OpenMP).
inline int max_threads() noexcept {
#if defined(_OPENMP)
  return omp_get_max_threads();
#else
  return 1;
#endif
}

// Index of the calling thread in its team (0 outside parallel regions and without OpenMP).
inline int thread_index() noexcept {
#if defined(_OPENMP)
  return omp_get_thread_num();
#else
  return 0;
#endif
}

}  // namespace xacktr::nn::detail

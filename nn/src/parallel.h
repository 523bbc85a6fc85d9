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

// Sets the OpenMP team size for parallel regions started by the calling thread (its own ICV; other
// threads are unaffected). threads <= 0 leaves the current setting.
inline void use_threads(int threads) noexcept {
#if defined(_OPENMP)
  if (threads > 0) omp_set_num_threads(threads);
#else
  (void)threads;
#endif
}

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

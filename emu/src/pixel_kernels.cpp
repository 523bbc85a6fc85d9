// The byte kernels at each level and the level dispatch (contract: pixel_kernels.h). Each kernel
// is one always-inlined loop body, compiled three times: without vectorization (kScalar), for the
// baseline target (kSse2; the compiler vectorizes it) and, on portable x86-64 builds, for AVX2
// (the baseline SSE2 cannot vectorize the RGB de-interleave of the luma: it needs SSSE3 shuffles).
#include "pixel_kernels.h"

#include <algorithm>
#include <atomic>

namespace xacktr::emu::detail {
namespace {

[[gnu::always_inline]] inline std::uint8_t luma(unsigned r, unsigned g, unsigned b) noexcept {
  return static_cast<std::uint8_t>((77U * r + 150U * g + 29U * b + 128U) >> 8U);
}

[[gnu::always_inline]] inline void luma_body(const std::uint8_t* __restrict rgb, std::uint8_t* __restrict out,
                                             std::size_t pixels) noexcept {
  for (std::size_t i = 0; i < pixels; ++i) out[i] = luma(rgb[3 * i], rgb[3 * i + 1], rgb[3 * i + 2]);
}

[[gnu::always_inline]] inline void luma_of_max_body(const std::uint8_t* __restrict a, const std::uint8_t* __restrict b,
                                                    std::uint8_t* __restrict out, std::size_t pixels) noexcept {
  for (std::size_t i = 0; i < pixels; ++i) {
    out[i] =
        luma(std::max(a[3 * i], b[3 * i]), std::max(a[3 * i + 1], b[3 * i + 1]), std::max(a[3 * i + 2], b[3 * i + 2]));
  }
}

[[gnu::always_inline]] inline void max_body(const std::uint8_t* __restrict a, const std::uint8_t* __restrict b,
                                            std::uint8_t* __restrict out, std::size_t n) noexcept {
  for (std::size_t i = 0; i < n; ++i) out[i] = std::max(a[i], b[i]);
}

// ---- kScalar -------------------------------------------------------------------------------------

[[gnu::optimize("no-tree-vectorize")]] void luma_scalar(const std::uint8_t* rgb, std::uint8_t* out,
                                                        std::size_t pixels) noexcept {
  luma_body(rgb, out, pixels);
}
[[gnu::optimize("no-tree-vectorize")]] void luma_of_max_scalar(const std::uint8_t* a, const std::uint8_t* b,
                                                               std::uint8_t* out, std::size_t pixels) noexcept {
  luma_of_max_body(a, b, out, pixels);
}
[[gnu::optimize("no-tree-vectorize")]] void max_scalar(const std::uint8_t* a, const std::uint8_t* b, std::uint8_t* out,
                                                       std::size_t n) noexcept {
  max_body(a, b, out, n);
}

// ---- kSse2 (the baseline target) -----------------------------------------------------------------

void luma_base(const std::uint8_t* rgb, std::uint8_t* out, std::size_t pixels) noexcept { luma_body(rgb, out, pixels); }
void luma_of_max_base(const std::uint8_t* a, const std::uint8_t* b, std::uint8_t* out, std::size_t pixels) noexcept {
  luma_of_max_body(a, b, out, pixels);
}
void max_base(const std::uint8_t* a, const std::uint8_t* b, std::uint8_t* out, std::size_t n) noexcept {
  max_body(a, b, out, n);
}

// ---- kAvx2 ---------------------------------------------------------------------------------------

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__AVX2__)
#define XACKTR_PREPROCESS_AVX2 1
[[gnu::target("avx2")]] void luma_avx2(const std::uint8_t* rgb, std::uint8_t* out, std::size_t pixels) noexcept {
  luma_body(rgb, out, pixels);
}
[[gnu::target("avx2")]] void luma_of_max_avx2(const std::uint8_t* a, const std::uint8_t* b, std::uint8_t* out,
                                              std::size_t pixels) noexcept {
  luma_of_max_body(a, b, out, pixels);
}
[[gnu::target("avx2")]] void max_avx2(const std::uint8_t* a, const std::uint8_t* b, std::uint8_t* out,
                                      std::size_t n) noexcept {
  max_body(a, b, out, n);
}
#endif

// ---- the level in force --------------------------------------------------------------------------

constexpr std::uint8_t kNotForced = 0xFF;
// The forced level, or kNotForced. Relaxed: it pairs with nothing; any level gives the same bytes,
// so a kernel that sees the old value for a while still computes the right result.
constinit std::atomic<std::uint8_t> forced_level{kNotForced};

}  // namespace

const char* kernel_level_name(KernelLevel level) noexcept {
  switch (level) {
    case KernelLevel::kScalar:
      return "scalar";
    case KernelLevel::kSse2:
      return "sse2";
    case KernelLevel::kAvx2:
      return "avx2";
  }
  return "unknown";
}

bool kernel_level_available(KernelLevel level) noexcept {
  switch (level) {
    case KernelLevel::kScalar:
    case KernelLevel::kSse2:
      return true;
    case KernelLevel::kAvx2:
#ifdef XACKTR_PREPROCESS_AVX2
      return __builtin_cpu_supports("avx2") != 0;
#else
      return false;
#endif
  }
  return false;
}

KernelLevel best_kernel_level() noexcept {
  static const KernelLevel best = kernel_level_available(KernelLevel::kAvx2) ? KernelLevel::kAvx2 : KernelLevel::kSse2;
  return best;
}

KernelLevel kernel_level() noexcept {
  const std::uint8_t forced = forced_level.load(std::memory_order_relaxed);
  return forced == kNotForced ? best_kernel_level() : static_cast<KernelLevel>(forced);
}

bool force_kernel_level(std::optional<KernelLevel> level) noexcept {
  if (level && !kernel_level_available(*level)) return false;
  forced_level.store(level ? static_cast<std::uint8_t>(*level) : kNotForced, std::memory_order_relaxed);
  return true;
}

void luma_row(const std::uint8_t* rgb, std::uint8_t* out, std::size_t pixels) noexcept {
  switch (kernel_level()) {
    case KernelLevel::kScalar:
      return luma_scalar(rgb, out, pixels);
#ifdef XACKTR_PREPROCESS_AVX2
    case KernelLevel::kAvx2:
      return luma_avx2(rgb, out, pixels);
#endif
    default:
      return luma_base(rgb, out, pixels);
  }
}

void luma_of_max_row(const std::uint8_t* a, const std::uint8_t* b, std::uint8_t* out, std::size_t pixels) noexcept {
  switch (kernel_level()) {
    case KernelLevel::kScalar:
      return luma_of_max_scalar(a, b, out, pixels);
#ifdef XACKTR_PREPROCESS_AVX2
    case KernelLevel::kAvx2:
      return luma_of_max_avx2(a, b, out, pixels);
#endif
    default:
      return luma_of_max_base(a, b, out, pixels);
  }
}

void max_bytes(const std::uint8_t* a, const std::uint8_t* b, std::uint8_t* out, std::size_t n) noexcept {
  switch (kernel_level()) {
    case KernelLevel::kScalar:
      return max_scalar(a, b, out, n);
#ifdef XACKTR_PREPROCESS_AVX2
    case KernelLevel::kAvx2:
      return max_avx2(a, b, out, n);
#endif
    default:
      return max_base(a, b, out, n);
  }
}

}  // namespace xacktr::emu::detail

// Byte kernels of the preprocessing wrappers (luma, channel-wise max) and the kernel level every
// preprocessing kernel dispatches on (these and the area filter's, area_resize.h). Private to emu/.
//
// Levels: each kernel exists as plain scalar code (compiled without vectorization: the reference),
// as the code of the build's baseline target (kSse2: SSE2 in the portable x86-64 build; whatever
// -march allows in a native build), and on x86-64 portable builds also compiled for AVX2, used when
// the CPU has it. The level in force is the best one available unless a test forces another. All
// kernels are integer code or the same float operations in the same order at every level, so every
// level gives the same bytes (tests/emu/preprocess_kernels_test.cpp checks this).
//
// Layout: RGB is interleaved (r, g, b per pixel), tightly packed; counts are pixels or bytes as
// named. Input and output ranges must not overlap.
//
// Threading: everything here may be called from any thread. The kernels are pure functions; the
// forced level is an atomic, read once per kernel call (once per frame by AreaResize::run). As
// every level gives the same bytes, forcing a level while kernels run elsewhere changes only speed.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>

namespace xacktr::emu::detail {

enum class KernelLevel : std::uint8_t {
  kScalar,  // plain loops, not vectorized
  kSse2,    // the build's baseline vector code
  kAvx2,    // AVX2 variants chosen at run time (portable x86-64 builds on an AVX2 CPU only)
};

[[nodiscard]] const char* kernel_level_name(KernelLevel level) noexcept;
// Whether this build and CPU have `level` (kScalar and kSse2 always).
[[nodiscard]] bool kernel_level_available(KernelLevel level) noexcept;
// The fastest available level: what runs unless a level is forced.
[[nodiscard]] KernelLevel best_kernel_level() noexcept;
// The level the kernels use now.
[[nodiscard]] KernelLevel kernel_level() noexcept;
// Tests only: makes every preprocessing kernel run at `level` (nullopt: back to the best one).
// Returns false and changes nothing when `level` is not available.
bool force_kernel_level(std::optional<KernelLevel> level) noexcept;

// out[i] = (77 r + 150 g + 29 b + 128) >> 8 of RGB pixel i.
void luma_row(const std::uint8_t* rgb, std::uint8_t* out, std::size_t pixels) noexcept;
// The luma of the channel-wise max of two RGB rows (max first: ActionRepeat pools RGB, then
// Grayscale).
void luma_of_max_row(const std::uint8_t* a, const std::uint8_t* b, std::uint8_t* out, std::size_t pixels) noexcept;
// out[i] = max(a[i], b[i]).
void max_bytes(const std::uint8_t* a, const std::uint8_t* b, std::uint8_t* out, std::size_t n) noexcept;

}  // namespace xacktr::emu::detail

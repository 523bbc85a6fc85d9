// The area filter's kernels, private to emu/. AreaResize itself is declared in the public
// xacktr/emu/preprocess.h (Resize holds one) and implemented with these in area_resize.cpp.
//
// Contract of the float arithmetic (what makes AreaResize bit for bit cv::resize INTER_AREA): the
// very float operations of OpenCV's general area path, in its order. Per source row, each
// destination column accumulates weight * pixel over its taps left to right, starting from the
// first product; per destination row, the source rows' results accumulate weight * value top to
// bottom from 0; then round half to even and saturate to 0..255. No contraction into fused
// multiply-adds (GCC contracts by default, also under -march=native), no reassociation.
//
// Levels (pixel_kernels.h): kScalar runs every source row through the one-row horizontal pass and
// all loops unvectorized; kSse2 passes single-channel rows four at a time, one row per SSE2 lane
// (so each lane does exactly the scalar sequence) and rounds four sums per instruction; kAvx2 has
// no kernels of its own here and runs the kSse2 ones. AreaResize::run reads the level once per call.
//
// Units and layout: widths and heights in pixels, images 8-bit interleaved and tightly packed.
// Threading: the functions are pure, callable from any thread; an AreaResize object is used by
// one thread at a time (it owns its scratch buffers).
#pragma once

#include <cstdint>

#include "pixel_kernels.h"

namespace xacktr::emu::detail {

// out[i] = saturate_cast<uchar>(sum[i]) for i < n: round half to even (the default rounding
// mode), clamp to 0..255. Defined for |sum[i]| < 2^31 (the area sums lie within 0..256).
void round_saturate(KernelLevel level, const float* sum, std::uint8_t* out, int n) noexcept;

}  // namespace xacktr::emu::detail

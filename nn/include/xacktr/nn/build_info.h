// What the nn module was compiled for: the SIMD instruction sets Eigen uses in its kernels, and
// whether the running CPU could use wider ones (a portable build on an AVX2 machine). Pure
// functions, safe from any thread.
#pragma once

#include <string>

namespace xacktr::nn {

// Eigen::SimdInstructionSetsInUse() as compiled into the nn library, e.g. "SSE, SSE2" for the
// portable preset or "AVX512, FMA, AVX2, ..." for release-native.
[[nodiscard]] std::string simd_instruction_sets();

// True when the nn library was compiled without AVX2+FMA but the CPU it runs on has both: the
// release-native preset would be several times faster here (docs/BENCHMARKS.md, end to end).
[[nodiscard]] bool native_build_would_be_faster();

}  // namespace xacktr::nn

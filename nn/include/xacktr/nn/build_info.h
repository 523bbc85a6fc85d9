// What the nn kernels in this process were compiled for: the SIMD instruction sets Eigen uses, the
// x86-64 level of the library the loader chose (portable builds, docs/CONTRIBUTING.md "ISA
// variants"), and whether the CPU could run wider kernels than those. Pure functions, any thread.
#pragma once

#include <string>

namespace xacktr::nn {

// Eigen::SimdInstructionSetsInUse() as compiled into the loaded nn library, e.g. "SSE, SSE2" for
// the baseline library or "AVX512, FMA, AVX2, ..." for x86-64-v4 and release-native.
[[nodiscard]] std::string simd_instruction_sets();

// The x86-64 level of the loaded nn library ("x86-64-v4", "x86-64-v3" or "baseline"; see
// loaded_isa_level in xacktr/core/isa_level.h), or "" in a build without ISA variants (native or
// sanitizer builds: one ISA, the one it was compiled for).
[[nodiscard]] std::string isa_level();

// The level (as isa_level) of the object holding the float GEMM that nn's own matrix products
// call (Eigen's general_matrix_matrix_product instantiation). It equals isa_level() when nn binds
// its calls to its own copies (-Bsymbolic-functions, docs/CONTRIBUTING.md "ISA variants");
// otherwise the loader may bind them to the executable's baseline copy of the same template.
[[nodiscard]] std::string gemm_isa_level();

// True when the loaded nn kernels lack AVX2 + FMA but the CPU has both (as glibc sees it: a
// GLIBC_TUNABLES mask that hides them is a choice, not a fault): a portable build whose
// glibc-hwcaps variants are missing, or one configured without XACKTR_ISA_VARIANTS, about 2x
// slower end to end than it could be (docs/BENCHMARKS.md).
[[nodiscard]] bool faster_kernels_unused();

}  // namespace xacktr::nn

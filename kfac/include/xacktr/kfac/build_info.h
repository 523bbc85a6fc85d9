// What the K-FAC kernels in this process were compiled for, as nn's build_info.h says for the
// network: kfac is built in the same ISA variants and the loader chooses its library alike
// (docs/CONTRIBUTING.md, "ISA variants"). Pure functions, any thread.
#pragma once

#include <string>

namespace xacktr::kfac {

// Eigen::SimdInstructionSetsInUse() as compiled into the loaded kfac library.
[[nodiscard]] std::string simd_instruction_sets();

// "x86-64-v4", "x86-64-v3" or "baseline" (the loaded kfac library's level), or "" in a build
// without ISA variants.
[[nodiscard]] std::string isa_level();

}  // namespace xacktr::kfac

#include "xacktr/nn/build_info.h"

#include <Eigen/Core>

#include "xacktr/core/isa_level.h"

namespace xacktr::nn {

std::string simd_instruction_sets() { return Eigen::SimdInstructionSetsInUse(); }

std::string isa_level() { return loaded_isa_level(reinterpret_cast<const void*>(&simd_instruction_sets)); }

bool faster_kernels_unused() {
#if defined(__AVX2__) && defined(__FMA__)
  return false;
#else
  return cpu_has_avx2_fma();
#endif
}

}  // namespace xacktr::nn

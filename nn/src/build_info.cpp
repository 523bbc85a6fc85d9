#include "xacktr/nn/build_info.h"

#include <Eigen/Core>

#include "xacktr/core/isa_level.h"

namespace xacktr::nn {

std::string simd_instruction_sets() { return Eigen::SimdInstructionSetsInUse(); }

std::string isa_level() { return loaded_isa_level(reinterpret_cast<const void*>(&simd_instruction_sets)); }

std::string gemm_isa_level() {
  // The instantiation behind Eigen::MatrixXf products (column-major float operands and result).
  using Gemm = Eigen::internal::general_matrix_matrix_product<Eigen::Index, float, Eigen::ColMajor, false, float,
                                                              Eigen::ColMajor, false, Eigen::ColMajor, 1>;
  return loaded_isa_level(reinterpret_cast<const void*>(&Gemm::run));
}

bool faster_kernels_unused() {
#if defined(__AVX2__) && defined(__FMA__)
  return false;
#else
  return cpu_has_avx2_fma();
#endif
}

}  // namespace xacktr::nn

#include "xacktr/nn/build_info.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <string>

#include "isa_variants.h"
#include "xacktr/core/isa_level.h"

namespace xacktr::nn {
namespace {

#if defined(XACKTR_ISA_VARIANT_LEVELS)
// A portable build: the loader took the highest nn variant this CPU runs (or the one the ctest
// run's mask allows), and its kernels are that level's.
TEST(BuildInfo, LoadedNnLibraryIsTheHighestVariantTheCpuRuns) {
  const std::string level = isa_level();
  EXPECT_EQ(level, test::expected_isa_level(XACKTR_ISA_VARIANT_LEVELS));
  const std::string simd = simd_instruction_sets();
  if (level == "x86-64-v4") {
    EXPECT_NE(simd.find("AVX512"), std::string::npos) << simd;
  } else if (level == "x86-64-v3") {  // Eigen names AVX2 kernels "AVX"
    EXPECT_NE(simd.find("AVX"), std::string::npos) << simd;
    EXPECT_EQ(simd.find("AVX512"), std::string::npos) << simd;
  } else {
    EXPECT_EQ(simd.find("AVX"), std::string::npos) << simd;
  }
  EXPECT_EQ(faster_kernels_unused(), level == "baseline" && test::isa_rank(cpu_isa_level()) >= 3);
}

// This test program holds a baseline copy of the float GEMM instantiation nn calls and exports it
// (the nn tests link with -rdynamic, tests/CMakeLists.txt), so the loader could bind nn's calls to
// it; nn must run its own variant's.
TEST(BuildInfo, NnCallsItsOwnGemmNotTheExecutables) {
  using Gemm = Eigen::internal::general_matrix_matrix_product<Eigen::Index, float, Eigen::ColMajor, false, float,
                                                              Eigen::ColMajor, false, Eigen::ColMajor, 1>;
  const void* own = reinterpret_cast<const void*>(&Gemm::run);
  ASSERT_EQ(loaded_isa_level(own), "") << "the test program's copy is the executable's";
  EXPECT_EQ(gemm_isa_level(), isa_level());
}
#else
TEST(BuildInfo, OneIsaBuildReportsNoLevel) {
  EXPECT_EQ(isa_level(), "");
  EXPECT_FALSE(simd_instruction_sets().empty());
  EXPECT_EQ(gemm_isa_level(), "");  // linked in: the executable's one copy
}
#endif

}  // namespace
}  // namespace xacktr::nn

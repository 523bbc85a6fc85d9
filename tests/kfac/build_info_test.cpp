#include "xacktr/kfac/build_info.h"

#include <gtest/gtest.h>

#include <string>

#include "isa_variants.h"

namespace xacktr::kfac {
namespace {

#if defined(XACKTR_ISA_VARIANT_LEVELS)
TEST(KfacBuildInfo, LoadedKfacLibraryIsTheHighestVariantTheCpuRuns) {
  const std::string level = isa_level();
  EXPECT_EQ(level, test::expected_isa_level(XACKTR_ISA_VARIANT_LEVELS));
  const std::string simd = simd_instruction_sets();
  EXPECT_EQ(simd.find("AVX512") != std::string::npos, level == "x86-64-v4") << simd;
  // Eigen names AVX2 kernels "AVX".
  EXPECT_EQ(simd.find("AVX") != std::string::npos, level == "x86-64-v4" || level == "x86-64-v3") << simd;
}
#else
TEST(KfacBuildInfo, OneIsaBuildReportsNoLevel) { EXPECT_EQ(isa_level(), ""); }
#endif

}  // namespace
}  // namespace xacktr::kfac

#include "xacktr/runtime/kernels.h"

#include <gtest/gtest.h>

#include <string>

#include "xacktr/core/isa_level.h"
#include "xacktr/kfac/build_info.h"
#include "xacktr/nn/build_info.h"

namespace xacktr::runtime {
namespace {

// The description names what each library reports about itself, and the CPU only in builds with
// variants; what ranks compare (loaded_kernels) never names the CPU, so hosts of different CPUs
// pinned to one level agree.
TEST(Kernels, TheDescriptionNamesTheLoadedVariantsAndTheCpu) {
  const std::string loaded = loaded_kernels();
  const std::string line = kernels_description();
  EXPECT_EQ(line.rfind("kernels: " + loaded, 0), 0U) << line;
  EXPECT_EQ(loaded.find("CPU"), std::string::npos) << loaded;
  EXPECT_NE(loaded.find(nn::simd_instruction_sets()), std::string::npos) << loaded;
  if (nn::isa_level().empty()) {
    EXPECT_NE(loaded.find("(one ISA: a build without ISA variants)"), std::string::npos) << loaded;
    EXPECT_EQ(line, "kernels: " + loaded);
  } else {
    EXPECT_EQ(loaded.rfind("nn " + nn::isa_level() + " (", 0), 0U) << loaded;
    EXPECT_NE(loaded.find(", kfac " + kfac::isa_level()), std::string::npos) << loaded;
    EXPECT_EQ(line, "kernels: " + loaded + ", on a " + cpu_isa_level() + " CPU");
  }
  // One variant level for both libraries: they are built and loaded alike.
  EXPECT_EQ(nn::isa_level(), kfac::isa_level());
  if (kfac::simd_instruction_sets() == nn::simd_instruction_sets()) {
    EXPECT_EQ(loaded.find(kfac::simd_instruction_sets(), loaded.find("kfac")), std::string::npos) << loaded;
  }
}

}  // namespace
}  // namespace xacktr::runtime

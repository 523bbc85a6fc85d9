#include "xacktr/core/isa_level.h"

#include <dlfcn.h>
#include <gtest/gtest.h>

#include <set>
#include <string>

namespace xacktr {
namespace {

int function_in_the_test_program() { return 1; }

TEST(IsaLevel, CpuLevelIsOneOfTheKnownLevelsAndMatchesItsFeatures) {
  const std::string level = cpu_isa_level();
  EXPECT_TRUE((std::set<std::string>{"baseline", "x86-64-v2", "x86-64-v3", "x86-64-v4"}.contains(level))) << level;
#if defined(__x86_64__) && defined(__GNUC__)
  // glibc's view may be lower than CPUID's (a VM hiding a feature, a GLIBC_TUNABLES mask), never higher.
  if (level == "x86-64-v4") {
    EXPECT_TRUE(__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
                __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512dq"));
  }
  if (level == "x86-64-v4" || level == "x86-64-v3") {
    EXPECT_TRUE(__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"));
    EXPECT_TRUE(cpu_has_avx2_fma());
  }
#endif
}

TEST(IsaLevel, LoadedLevelTellsTheMainProgramFromASharedObject) {
  EXPECT_EQ(loaded_isa_level(reinterpret_cast<const void*>(&function_in_the_test_program)), "");
  const void* in_libc = dlsym(RTLD_DEFAULT, "gnu_get_libc_version");  // no sanitizer intercepts it
  ASSERT_NE(in_libc, nullptr);
  EXPECT_EQ(loaded_isa_level(in_libc), "baseline");  // libc.so.6, not from a glibc-hwcaps folder
  EXPECT_EQ(loaded_isa_level(nullptr), "");
}

}  // namespace
}  // namespace xacktr

#include "xacktr/core/isa_level.h"

#include <dlfcn.h>
// glibc 2.33+: CPU features as glibc (and its loader) sees them. The header uses C's _Bool, which
// clang does not take in C++: clang builds (the fuzz preset) read CPUID, which masks do not change.
#if defined(__x86_64__) && !defined(__clang__) && __has_include(<sys/platform/x86.h>)
#include <sys/platform/x86.h>
#define XACKTR_GLIBC_CPU_FEATURES 1
#else
#define XACKTR_GLIBC_CPU_FEATURES 0
#endif

#include <string_view>

namespace xacktr {

std::string cpu_isa_level() {
#if XACKTR_GLIBC_CPU_FEATURES
  // glibc's own lists for the levels (the x86-64 psABI), cumulative as its loader checks them.
  const bool v2 = CPU_FEATURE_ACTIVE(CMPXCHG16B) && CPU_FEATURE_ACTIVE(LAHF64_SAHF64) && CPU_FEATURE_ACTIVE(POPCNT) &&
                  CPU_FEATURE_ACTIVE(SSE3) && CPU_FEATURE_ACTIVE(SSE4_1) && CPU_FEATURE_ACTIVE(SSE4_2) &&
                  CPU_FEATURE_ACTIVE(SSSE3);
  const bool v3 = v2 && CPU_FEATURE_ACTIVE(AVX) && CPU_FEATURE_ACTIVE(AVX2) && CPU_FEATURE_ACTIVE(BMI1) &&
                  CPU_FEATURE_ACTIVE(BMI2) && CPU_FEATURE_ACTIVE(F16C) && CPU_FEATURE_ACTIVE(FMA) &&
                  CPU_FEATURE_ACTIVE(LZCNT) && CPU_FEATURE_ACTIVE(MOVBE) && CPU_FEATURE_ACTIVE(OSXSAVE);
  const bool v4 = v3 && CPU_FEATURE_ACTIVE(AVX512F) && CPU_FEATURE_ACTIVE(AVX512BW) && CPU_FEATURE_ACTIVE(AVX512CD) &&
                  CPU_FEATURE_ACTIVE(AVX512DQ) && CPU_FEATURE_ACTIVE(AVX512VL);
  if (v4) return "x86-64-v4";
  if (v3) return "x86-64-v3";
  if (v2) return "x86-64-v2";
#elif defined(__x86_64__) && defined(__GNUC__)
  // CPUID through the compiler: the features both GCC and clang can query.
  const bool v2 = __builtin_cpu_supports("sse3") && __builtin_cpu_supports("ssse3") &&
                  __builtin_cpu_supports("sse4.1") && __builtin_cpu_supports("sse4.2") &&
                  __builtin_cpu_supports("popcnt");
  const bool v3 = v2 && __builtin_cpu_supports("avx") && __builtin_cpu_supports("avx2") &&
                  __builtin_cpu_supports("bmi") && __builtin_cpu_supports("bmi2") && __builtin_cpu_supports("fma");
  const bool v4 = v3 && __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
                  __builtin_cpu_supports("avx512cd") && __builtin_cpu_supports("avx512dq") &&
                  __builtin_cpu_supports("avx512vl");
  if (v4) return "x86-64-v4";
  if (v3) return "x86-64-v3";
  if (v2) return "x86-64-v2";
#endif
  return "baseline";
}

bool cpu_has_avx2_fma() {
#if XACKTR_GLIBC_CPU_FEATURES
  return CPU_FEATURE_ACTIVE(AVX2) && CPU_FEATURE_ACTIVE(FMA);
#elif defined(__x86_64__) && defined(__GNUC__)
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#else
  return false;
#endif
}

std::string loaded_isa_level(const void* address) {
  Dl_info info{};
  if (dladdr(address, &info) == 0 || info.dli_fname == nullptr) return "";
  const std::string_view path = info.dli_fname;
  const std::string_view name = path.substr(path.rfind('/') + 1);  // npos + 1 == 0: the whole path
  // The main program, or a module such as Python's _xacktr*.so that has the libraries linked in.
  if (!name.starts_with("lib") || name.find(".so") == std::string_view::npos) return "";
  constexpr std::string_view kHwcaps = "/glibc-hwcaps/";
  const std::size_t at = path.rfind(kHwcaps);
  if (at == std::string_view::npos) return "baseline";
  const std::size_t begin = at + kHwcaps.size();
  return std::string(path.substr(begin, path.find('/', begin) - begin));
}

}  // namespace xacktr

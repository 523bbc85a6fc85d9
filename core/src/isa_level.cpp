#include "xacktr/core/isa_level.h"

#include <dlfcn.h>

#include <string_view>

namespace xacktr {

std::string cpu_isa_level() {
#if defined(__x86_64__) && defined(__GNUC__)
  // The levels' defining features (the x86-64 psABI) that both GCC and clang can query; the few
  // others (MOVBE, LZCNT, XSAVE, ...) come with these on every CPU that has them.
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

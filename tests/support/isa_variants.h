// What a portable build's tests expect of the ISA variants (docs/CONTRIBUTING.md, "ISA variants"):
// the level of the nn / kfac library the loader should have chosen, also in the ctest runs that hold
// the loader to a lower level with GLIBC_TUNABLES masks.
#pragma once

#include <algorithm>
#include <string>
#include <string_view>

#include "xacktr/core/isa_level.h"

namespace xacktr::test {

// Levels ordered low to high; "baseline" is 0.
inline int isa_rank(std::string_view level) {
  if (level == "x86-64-v4") return 4;
  if (level == "x86-64-v3") return 3;
  if (level == "x86-64-v2") return 2;
  return 0;
}

// The highest level among `built` (space-separated, XACKTR_ISA_VARIANT_LEVELS) that the CPU runs
// as glibc sees it (cpu_isa_level: GLIBC_TUNABLES masks included, as the loader obeys them), else
// "baseline".
inline std::string expected_isa_level(std::string_view built) {
  const int limit = isa_rank(cpu_isa_level());
  std::string best = "baseline";
  std::size_t begin = 0;
  while (begin < built.size()) {
    const std::size_t end = std::min(built.find(' ', begin), built.size());
    const std::string_view level = built.substr(begin, end - begin);
    if (isa_rank(level) <= limit && isa_rank(level) > isa_rank(best)) best = std::string(level);
    begin = end + 1;
  }
  return best;
}

}  // namespace xacktr::test

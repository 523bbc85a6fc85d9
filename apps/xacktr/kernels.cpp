#include <string>

#include "commands.h"
#include "xacktr/core/isa_level.h"
#include "xacktr/kfac/build_info.h"
#include "xacktr/nn/build_info.h"

namespace xacktr::cli {

std::string kernels_description() {
  const std::string nn_level = nn::isa_level();
  if (nn_level.empty())
    return "kernels: nn " + nn::simd_instruction_sets() + " (one ISA: a build without ISA variants)";
  return "kernels: nn " + nn_level + " (" + nn::simd_instruction_sets() + "), kfac " + kfac::isa_level() + ", on a " +
         cpu_isa_level() + " CPU";
}

}  // namespace xacktr::cli

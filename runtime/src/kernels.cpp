#include "xacktr/runtime/kernels.h"

#include "xacktr/core/isa_level.h"
#include "xacktr/kfac/build_info.h"
#include "xacktr/nn/build_info.h"

namespace xacktr::runtime {

std::string loaded_kernels() {
  const std::string nn_sets = nn::simd_instruction_sets();
  const std::string kfac_sets = kfac::simd_instruction_sets();
  const std::string nn_level = nn::isa_level();
  if (nn_level.empty()) {
    std::string text = "nn " + nn_sets + " (one ISA: a build without ISA variants)";
    if (kfac_sets != nn_sets) text += ", kfac " + kfac_sets;
    return text;
  }
  std::string text = "nn " + nn_level + " (" + nn_sets + "), kfac " + kfac::isa_level();
  if (kfac_sets != nn_sets) text += " (" + kfac_sets + ")";
  return text;
}

std::string kernels_description() {
  std::string text = "kernels: " + loaded_kernels();
  if (!nn::isa_level().empty()) text += ", on a " + cpu_isa_level() + " CPU";
  return text;
}

}  // namespace xacktr::runtime

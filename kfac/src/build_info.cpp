#include "xacktr/kfac/build_info.h"

#include <Eigen/Core>

#include "xacktr/core/isa_level.h"

namespace xacktr::kfac {

std::string simd_instruction_sets() { return Eigen::SimdInstructionSetsInUse(); }

std::string isa_level() { return loaded_isa_level(reinterpret_cast<const void*>(&simd_instruction_sets)); }

}  // namespace xacktr::kfac

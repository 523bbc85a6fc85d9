// Private to runtime/src: the first-order optimizers behind runtime::Optimizer (optimizer.h):
// momentum SGD and Baselines' A2C RMSprop, both on the global-norm-clipped gradient.
#pragma once

#include <cstddef>
#include <memory>

#include "xacktr/runtime/optimizer.h"

namespace xacktr::runtime {

[[nodiscard]] std::unique_ptr<Optimizer> make_sgd_optimizer(const SgdConfig& config, std::size_t param_count);
[[nodiscard]] std::unique_ptr<Optimizer> make_rmsprop_optimizer(const RmspropConfig& config, std::size_t param_count);

}  // namespace xacktr::runtime

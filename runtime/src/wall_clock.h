// Private to runtime/src: the wall-clock interval the trainer, learner and optimizers time their
// phases with (diagnostics only; nothing depends on it).
#pragma once

#include <chrono>

namespace xacktr::runtime::detail {

// Seconds of std::chrono::steady_clock since `start`.
[[nodiscard]] inline double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace xacktr::runtime::detail

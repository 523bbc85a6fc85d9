// Private: a scheduled refresh of KfacOptimizer, shared by the optimizer (kfac_optimizer.cpp)
// and its state serialisation (kfac_state.cpp).
#pragma once

#include <cstdint>
#include <memory>

#include "xacktr/kfac/kfac_optimizer.h"
#include "xacktr/kfac/preconditioner.h"

namespace xacktr::kfac {

struct KfacOptimizer::Pending {
  std::int64_t consume_at = 0;
  bool in_flight = false;                     // the job is owned by worker_
  std::unique_ptr<PreconditionerSet> result;  // set when !in_flight
};

}  // namespace xacktr::kfac

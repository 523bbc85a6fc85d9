// The learner's optimizer: what turns one update's gradient (A2C + lambda * expert, on the
// network's flat parameter layout) into new parameters. Chosen once per run from
// TrainConfig::optimizer by make_optimizer; the learner knows only this interface.
//   kfac     ACKTR's K-FAC (kfac::KfacOptimizer): natural-gradient steps in a KL trust region, its
//            Fisher statistics from a sampled-Fisher pass over part of the live rollout
//            (observe_rollout), its first cold_iterations updates clipped momentum SGD.
//   sgd      momentum SGD on the global-norm-clipped gradient: v <- m v + g, w <- w - lr v.
//   rmsprop  Baselines' A2C optimizer (TensorFlow's RMSProp): ms <- a ms + (1 - a) g^2 (ms starts
//            at 1), w <- w - lr g / sqrt(ms + eps), on the global-norm-clipped gradient.
// Adding one: docs/CONTRIBUTING.md, "How to add an optimizer".
// Threading: one thread (the learner's) calls everything; an implementation may own threads of
// its own (K-FAC's refresh worker) and joins them before its methods return or in its destructor.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>

#include "xacktr/core/binary_io.h"
#include "xacktr/nn/network.h"
#include "xacktr/runtime/communicator.h"
#include "xacktr/runtime/rollout.h"
#include "xacktr/runtime/train_config.h"

namespace xacktr::kfac {
class KfacOptimizer;
}

namespace xacktr::runtime {

struct StepReport {
  enum class Kind : std::uint8_t {
    kFirstOrder,      // a first-order step (sgd, rmsprop, and K-FAC's cold steps)
    kPreconditioned,  // a natural-gradient step (K-FAC)
    kSkipped,         // non-finite gradient or update: parameters and state unchanged
  };
  Kind kind = Kind::kSkipped;
  std::int64_t update_index = 0;  // index of this update (skipped ones count)
  float learning_rate = 0.0F;     // after any decay
  // The factor the step was multiplied by to respect the optimizer's bound, 1 = unbounded:
  // K-FAC's KL trust region, min(1, sqrt(kl_clip / (lr^2 p.g))); a gradient-norm clip,
  // min(1, max_norm / |g|), for first-order steps.
  float step_scale = 1.0F;
  double gradient_norm = 0.0;  // global L2 norm of the raw gradient
  std::string skip_reason;     // kSkipped only
};

// What observe_rollout measured (diagnostics: the samples used and wall seconds).
struct RolloutObservation {
  int samples = 0;  // rollout samples that entered the optimizer's statistics (0: none this update)
  double fisher_seconds = 0;
  double statistics_seconds = 0;
};

class Optimizer {
 public:
  virtual ~Optimizer() = default;
  [[nodiscard]] virtual OptimizerKind kind() const noexcept = 0;
  // After the rollout's training forward (`ws` holds its rollout.samples() samples), before the
  // loss gradients are computed into the network's workspace: whatever the optimizer learns from
  // the live rollout itself. May run backward passes on `ws` (not into parameter gradients). In a
  // data-parallel run `rollout` is this rank's slice, and what is learned must come out the same
  // on every rank.
  virtual RolloutObservation observe_rollout(nn::Network& network, nn::Workspace& ws, const Rollout& rollout) = 0;
  // One update of `network`'s parameters, in place, from `grads` (its flat parameter layout).
  virtual StepReport step(nn::Network& network, std::span<const float> grads) = 0;
  // Blocks until background work (K-FAC's refresh in flight) is done; results do not change.
  virtual void finish_background_work() {}

  // Checkpoint state (the parameters are the checkpoint's own): save, and a two-phase load that
  // parses and validates everything (Error(kBadInput) via the reader, nothing changed) and returns
  // the commit that installs it (does not throw).
  virtual void save_state(ByteWriter& out) const = 0;
  [[nodiscard]] virtual std::function<void()> stage_state(ByteReader& in) = 0;
};

// The optimizer config.optimizer names, for `layout`, its random draws seeded with `seed`.
// `ranks`: the learner thread's communicator of a data-parallel run (each rank holding
// config.num_envs / size envs; communicator.h), null for one process. Not owned; it outlives the
// optimizer.
[[nodiscard]] std::unique_ptr<Optimizer> make_optimizer(const TrainConfig& config, const nn::NetworkLayout& layout,
                                                        std::uint64_t seed, Communicator* ranks = nullptr);

// The K-FAC optimizer inside `optimizer`, or null when it is another kind (tests, benchmarks).
[[nodiscard]] kfac::KfacOptimizer* kfac_of(Optimizer& optimizer) noexcept;

}  // namespace xacktr::runtime

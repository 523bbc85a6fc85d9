// The learner's update (paper, Algorithm 1): from a rollout and an expert minibatch, the A2C
// gradient plus lambda_expert times the expert gradient, preconditioned by K-FAC whose Fisher
// statistics come from the rollout only (a sampled-Fisher backward pass).
//
// Per update, on the learner's own network and workspaces:
//   1. forward(rollout obs), training mode
//   2. only when the optimizer's statistics are due (kfac stats_interval_updates): a random
//      subset of the rollout (kfac::statistics_sample_count(batch, config.kfac) samples, drawn
//      with the Fisher Rng) has its forward results from step 1 gathered into a small workspace
//      (Workspace::gather_examples, no second forward; the whole rollout's workspace when the
//      count is the whole batch), sampled-Fisher
//      output gradients (kfac/sampled_fisher.h) -> backward without parameter gradients ->
//      per-layer accumulate_statistics(layer_inputs, output_grads)
//   3. n-step returns with bootstrap, A2C loss output gradients -> backward into grads
//   4. forward(expert obs) -> expert loss output gradients (scaled by lambda) -> backward,
//      accumulated into grads
//   5. K-FAC step on every layer, in place on the network's column-major parameters and
//      gradients (no copies); the new parameters are the network's params().
// Threading: one thread (the learner thread) owns a Learner.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "xacktr/core/binary_io.h"
#include "xacktr/core/rng.h"
#include "xacktr/expert/sampler.h"
#include "xacktr/kfac/kfac_optimizer.h"
#include "xacktr/nn/network.h"
#include "xacktr/runtime/rollout.h"
#include "xacktr/runtime/train_config.h"

namespace xacktr::runtime {

// Wall seconds of the phases of one update (diagnostics only; nothing depends on them).
struct LearnerPhaseSeconds {
  double forward = 0;     // rollout forward
  double fisher = 0;      // statistics subset choice and gather + sampled-Fisher backward
  double statistics = 0;  // accumulate_statistics, all layers
  double backward = 0;    // returns, A2C loss and its backward
  double expert = 0;      // expert forward, loss and backward
  double step = 0;        // K-FAC step (includes waiting for a scheduled refresh)
};

struct LearnerStats {
  double policy_loss = 0;
  double value_loss = 0;
  double entropy = 0;
  double expert_loss = 0;  // -(1/k) sum adv_expert log pi(a_expert | s_expert)
  kfac::UpdateReport report;
  int statistics_samples = 0;  // rollout samples that entered the statistics (0: not due)
  LearnerPhaseSeconds seconds;
};

class Learner {
 public:
  Learner(const nn::Architecture& arch, const TrainConfig& config, std::span<const float> initial_params,
          std::uint64_t seed);
  ~Learner();

  // One update. `expert` may be null (plain ACKTR) or hold the minibatch to merge.
  LearnerStats update(const Rollout& rollout, const expert::ExpertBatch* expert);

  [[nodiscard]] std::span<const float> params() const noexcept { return network_.params(); }
  [[nodiscard]] const nn::Network& network() const noexcept { return network_; }
  [[nodiscard]] kfac::KfacOptimizer& optimizer() noexcept { return *optimizer_; }

  // Optimizer state and the Fisher-sampling Rng (parameters are saved by the checkpoint itself).
  void save_state(ByteWriter& out) const;
  void load_state(ByteReader& in);
  void set_params(std::span<const float> params) { network_.set_params(params); }

 private:
  // Steps 2 of the header comment; returns the number of samples used.
  int accumulate_fisher_statistics(int batch, LearnerPhaseSeconds& seconds);
  void fisher_pass(nn::Workspace& ws, int batch);

  TrainConfig config_;
  nn::Network network_;
  std::unique_ptr<kfac::KfacOptimizer> optimizer_;
  Rng fisher_rng_;
  nn::Workspace rollout_ws_;
  std::unique_ptr<nn::Workspace> expert_ws_;
  std::vector<float> grads_;
  std::vector<float> d_logits_;
  std::vector<float> d_values_;
  std::vector<float> returns_;
  std::vector<float> advantages_;
  // Statistics subset (when fewer than the rollout's samples): its workspace (gathered from
  // rollout_ws_) and sample indices.
  std::unique_ptr<nn::Workspace> stats_ws_;
  std::vector<std::uint32_t> stats_pick_;
};

// The K-FAC layer shapes of a network layout, in layer order.
[[nodiscard]] std::vector<kfac::LayerShape> kfac_shapes(const nn::NetworkLayout& layout);

}  // namespace xacktr::runtime

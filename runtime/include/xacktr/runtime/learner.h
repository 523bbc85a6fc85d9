// The learner's update (paper, Algorithm 1): from a rollout and an expert minibatch, a2c_coef
// times the A2C gradient plus lambda_expert times the expert gradient, turned into new parameters
// by the run's Optimizer (optimizer.h; ACKTR: K-FAC, whose Fisher statistics come from the
// rollout only, a sampled-Fisher backward pass).
//
// Per update, on the learner's own network and workspaces:
//   1. forward(rollout obs), training mode: in synchronous mode T forwards of N (one per step,
//      nn forward parts), which are the inference thread's own forwards bit for bit, so that
//      when it already wrote them into rollout_workspace() (Rollout::forward_in_learner) this
//      step is skipped with the same result; in pipelined mode one forward of T * N
//   2. Optimizer::observe_rollout. For K-FAC, only when its statistics are due (kfac
//      stats_interval_updates): a random
//      subset of the rollout (kfac::statistics_sample_count(batch, config.kfac) samples, drawn
//      with the Fisher Rng) has its forward results from step 1 gathered into a small workspace
//      (Workspace::gather_examples, no second forward; the whole rollout's workspace when the
//      count is the whole batch), sampled-Fisher
//      output gradients (kfac/sampled_fisher.h) -> backward without parameter gradients ->
//      per-layer accumulate_statistics(layer_inputs, output_grads)
//   3. n-step returns with bootstrap, A2C loss output gradients (scaled by a2c_coef; skipped at
//      0) -> backward into grads
//   4. forward(expert obs) -> expert loss output gradients (scaled by lambda) -> backward,
//      accumulated into grads
//   5. Optimizer::step, in place on the network's parameters (K-FAC: per layer, on the
//      column-major matrices, no copies); the new parameters are the network's params().
// Data-parallel runs (communicator.h): each rank's learner is a replica holding config.num_envs /
// ranks envs and config.expert_batch / ranks expert samples; its losses are scaled by 1 / ranks,
// the gradient (and the reported losses) summed over the ranks before step 5, and every
// kParameterCheckInterval updates the ranks compare a hash of their parameters (a mismatch
// throws Error(kInternal)).
// Threading: one thread (the learner thread) owns a Learner and uses its communicator.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "xacktr/core/binary_io.h"
#include "xacktr/core/rng.h"
#include "xacktr/expert/sampler.h"
#include "xacktr/kfac/config.h"
#include "xacktr/nn/network.h"
#include "xacktr/runtime/communicator.h"
#include "xacktr/runtime/optimizer.h"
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
  double step = 0;        // optimizer step (K-FAC: includes waiting for a scheduled refresh)
};

struct LearnerStats {
  double policy_loss = 0;
  double value_loss = 0;
  double entropy = 0;
  double expert_loss = 0;  // -(1/k) sum adv_expert log pi(a_expert | s_expert)
  StepReport report;
  int statistics_samples = 0;   // rollout samples that entered the optimizer's statistics (0: none)
  bool forward_reused = false;  // the rollout forward was the inference thread's (forward_in_learner)
  LearnerPhaseSeconds seconds;
};

inline constexpr std::int64_t kParameterCheckInterval = 50;

class Learner {
 public:
  // `ranks`: the learner thread's communicator of a data-parallel run, null (or one rank) for
  // one process; not owned, it outlives the learner.
  Learner(const nn::Architecture& arch, const TrainConfig& config, std::span<const float> initial_params,
          std::uint64_t seed, Communicator* ranks = nullptr);
  ~Learner();

  // One update. `expert` may be null (plain ACKTR) or hold the minibatch to merge. With
  // rollout.forward_in_learner, rollout_workspace() must hold that forward (batch() ==
  // rollout.samples()), else Error(kInternal).
  LearnerStats update(const Rollout& rollout, const expert::ExpertBatch* expert);

  // The workspace step 1 forwards the rollout into. Threading: the synchronous inference thread
  // writes it (InferencePolicy::record_into) only while the learner thread waits for the rollout
  // it then hands over; nobody else touches it.
  [[nodiscard]] nn::Workspace& rollout_workspace() noexcept { return rollout_ws_; }

  [[nodiscard]] std::span<const float> params() const noexcept { return network_.params(); }
  [[nodiscard]] const nn::Network& network() const noexcept { return network_; }
  [[nodiscard]] Optimizer& optimizer() noexcept { return *optimizer_; }
  [[nodiscard]] const Optimizer& optimizer() const noexcept { return *optimizer_; }

  // The optimizer's state (parameters are saved by the checkpoint itself). load_state parses
  // all of it before changing anything: a damaged blob leaves the learner unchanged.
  void save_state(ByteWriter& out) const;
  void load_state(ByteReader& in);
  void set_params(std::span<const float> params) { network_.set_params(params); }

 private:
  static constexpr std::size_t kReportedLosses = 4;  // summed after the gradient
  void forward_rollout(const Rollout& rollout, LearnerStats& stats);
  void sum_across_ranks(LearnerStats& stats);
  void check_ranks_agree(const LearnerStats& stats);
  // Collective (every rank, in the constructor): Error(kInvalidArgument) unless all ranks loaded the same kernels.
  void check_ranks_run_the_same_kernels();

  TrainConfig config_;
  Communicator* ranks_;  // null: one process
  float share_;          // 1 / ranks
  nn::Network network_;
  std::unique_ptr<Optimizer> optimizer_;
  nn::Workspace rollout_ws_;
  std::unique_ptr<nn::Workspace> expert_ws_;
  std::vector<float> grads_;
  std::vector<float> d_logits_;
  std::vector<float> d_values_;
  std::vector<float> returns_;
};

// total / ranks' size (1 for null); Error(kInvalidArgument) when it does not divide evenly.
[[nodiscard]] int rank_share(int total, const Communicator* ranks);

// The K-FAC layer shapes of a network layout, in layer order.
[[nodiscard]] std::vector<kfac::LayerShape> kfac_shapes(const nn::NetworkLayout& layout);

}  // namespace xacktr::runtime

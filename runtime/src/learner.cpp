#include "xacktr/runtime/learner.h"

#include <algorithm>
#include <chrono>

#include "rank_order_sum.h"
#include "wall_clock.h"
#include "xacktr/core/error.h"
#include "xacktr/core/hash.h"
#include "xacktr/nn/losses.h"
#include "xacktr/runtime/kernels.h"

namespace xacktr::runtime {

using detail::seconds_since;

namespace {

// Collective: whether every rank passed the same hash.
bool every_rank_holds(Communicator& ranks, std::uint64_t hash) {
  const auto* bytes = reinterpret_cast<const std::uint8_t*>(&hash);
  return ranks.all_equal(std::span(bytes, sizeof hash));
}

}  // namespace

Learner::Learner(const nn::Architecture& arch, const TrainConfig& config, std::span<const float> initial_params,
                 std::uint64_t seed, Communicator* ranks)
    : config_(config),
      ranks_(ranks != nullptr && ranks->size() > 1 ? ranks : nullptr),
      share_(1.0F / static_cast<float>(ranks_ != nullptr ? ranks_->size() : 1)),
      network_(arch),
      optimizer_(make_optimizer(config, network_.layout(), seed, ranks_)),
      rollout_ws_(network_.layout(), rank_share(config.num_envs, ranks_) * config.rollout_steps,
                  nn::WorkspaceMode::kTraining) {
  if (ranks_ != nullptr) check_ranks_run_the_same_kernels();
  network_.set_params(initial_params);
  network_.set_threads(config.nn_threads);
  const int expert_batch = rank_share(config.expert_batch, ranks_);
  if (!config.expert_path.empty() || config.expert_coef > 0.0F) {
    expert_ws_ = std::make_unique<nn::Workspace>(network_.layout(), expert_batch, nn::WorkspaceMode::kTraining);
  }
  const auto& layout = network_.layout();
  const int rollout_batch = rollout_ws_.max_batch();
  grads_.assign(layout.param_count() + kReportedLosses, 0.0F);
  const auto max_batch = static_cast<std::size_t>(std::max(rollout_batch, expert_batch));
  d_logits_.assign(max_batch * static_cast<std::size_t>(layout.num_actions()), 0.0F);
  d_values_.assign(max_batch, 0.0F);
  returns_.assign(max_batch, 0.0F);
}

Learner::~Learner() = default;

LearnerStats Learner::update(const Rollout& rollout, const expert::ExpertBatch* expert) {
  const auto& layout = network_.layout();
  const int batch = rollout.samples();
  const auto n = static_cast<std::size_t>(batch);
  const auto actions = static_cast<std::size_t>(layout.num_actions());
  if (rollout.obs_bytes != layout.input_size()) throw_invalid_argument("learner: observation size mismatch");
  LearnerStats stats;

  forward_rollout(rollout, stats);
  const RolloutObservation seen = optimizer_->observe_rollout(network_, rollout_ws_, rollout);
  stats.statistics_samples = seen.samples;
  stats.seconds.fisher = seen.fisher_seconds;
  stats.seconds.statistics = seen.statistics_seconds;

  auto start = std::chrono::steady_clock::now();
  nn::discounted_returns<float>(rollout.rewards, rollout.dones, rollout.bootstrap_values, config_.gamma,
                                std::span(returns_.data(), n));
  const std::span<float> d_logits(d_logits_.data(), actions * n);
  const std::span<float> d_values(d_values_.data(), n);
  const nn::LossReport a2c = nn::a2c_loss<float>(
      rollout_ws_.logits(), rollout_ws_.values(), rollout.actions, std::span<const float>(returns_.data(), n),
      {.value_coef = config_.value_coef, .entropy_coef = config_.entropy_coef}, d_logits, d_values);
  // The run's loss is the mean over every rank's samples: this rank's mean times its share.
  const std::span<float> grads(grads_.data(), layout.param_count());
  const float a2c_scale = config_.a2c_coef * share_;
  if (config_.a2c_coef > 0.0F) {
    if (a2c_scale != 1.0F) {
      for (float& d : d_logits) d *= a2c_scale;
      for (float& d : d_values) d *= a2c_scale;
    }
    network_.backward(rollout_ws_, d_logits, d_values, grads);
  } else {
    std::fill(grads.begin(), grads.end(), 0.0F);
  }
  stats.seconds.backward = seconds_since(start);

  stats.policy_loss = a2c.policy;
  stats.value_loss = a2c.value;
  stats.entropy = a2c.entropy;
  if (expert != nullptr && expert->size > 0 && config_.expert_coef > 0.0F) {
    start = std::chrono::steady_clock::now();
    if (!expert_ws_ || expert->size > static_cast<std::size_t>(expert_ws_->max_batch())) {
      throw_invalid_argument("learner: expert batch larger than configured");
    }
    const auto k = expert->size;
    network_.forward(*expert_ws_, expert->observations, static_cast<int>(k));
    const nn::LossReport ex =
        nn::expert_loss<float>(expert_ws_->logits(), expert_ws_->values(), expert->actions, expert->returns,
                               {.advantage = config_.expert_advantage, .lambda = config_.expert_coef * share_},
                               std::span(d_logits_.data(), actions * k));
    network_.backward(*expert_ws_, std::span<const float>(d_logits_.data(), actions * k), {}, grads,
                      {.accumulate = true});
    stats.expert_loss = ex.expert;
    stats.seconds.expert = seconds_since(start);
  }

  if (ranks_ != nullptr) sum_across_ranks(stats);
  start = std::chrono::steady_clock::now();
  stats.report = optimizer_->step(network_, grads);
  stats.seconds.step = seconds_since(start);
  if (ranks_ != nullptr && stats.report.update_index % kParameterCheckInterval == 0) check_ranks_agree(stats);
  return stats;
}

// Step 1: the rollout's forward into rollout_ws_, unless the inference thread wrote it there.
void Learner::forward_rollout(const Rollout& rollout, LearnerStats& stats) {
  const int batch = rollout.samples();
  if (rollout.forward_in_learner) {
    if (rollout_ws_.batch() != batch) {
      throw Error(ErrorKind::kInternal, "learner: the rollout workspace holds " + std::to_string(rollout_ws_.batch()) +
                                            " forwarded samples, the rollout " + std::to_string(batch));
    }
    stats.forward_reused = true;
    return;
  }
  const auto start = std::chrono::steady_clock::now();
  if (config_.mode == TrainMode::kSynchronous) {
    const std::size_t part = static_cast<std::size_t>(rollout.envs) * rollout.obs_bytes;
    for (int t = 0; t < rollout.steps; ++t) {
      network_.forward(rollout_ws_, std::span(rollout.obs).subspan(static_cast<std::size_t>(t) * part, part),
                       rollout.envs, t * rollout.envs);
    }
  } else {
    network_.forward(rollout_ws_, rollout.obs, batch);
  }
  stats.seconds.forward = seconds_since(start);
}

// The gradient and the reported losses, summed over the ranks in one message (the losses are
// per-rank means: their share of the run's mean).
void Learner::sum_across_ranks(LearnerStats& stats) {
  const std::size_t p = network_.layout().param_count();
  grads_[p] = static_cast<float>(stats.policy_loss) * share_;
  grads_[p + 1] = static_cast<float>(stats.value_loss) * share_;
  grads_[p + 2] = static_cast<float>(stats.entropy) * share_;
  grads_[p + 3] = static_cast<float>(stats.expert_loss) * share_;
  ranks_->sum(grads_);
  stats.policy_loss = grads_[p];
  stats.value_loss = grads_[p + 1];
  stats.entropy = grads_[p + 2];
  stats.expert_loss = grads_[p + 3];
}

// Replicas that stop agreeing would go on training different networks: a clear error instead.
void Learner::check_ranks_agree(const LearnerStats& stats) {
  const std::span<const float> params = network_.params();
  if (!every_rank_holds(*ranks_, hash64(detail::bytes_of(params)))) {
    throw Error(ErrorKind::kInternal, "the ranks' parameters differ after update " +
                                          std::to_string(stats.report.update_index) +
                                          " (a rank runs another build, library or config)");
  }
}

// Hosts of one run may differ in CPU: each loads the nn / kfac variant its CPU runs (portable
// builds), and different variants round differently, so the replicas would drift apart. Refused
// at the start instead of 50 updates later.
void Learner::check_ranks_run_the_same_kernels() {
  const std::string kernels = loaded_kernels();
  if (!every_rank_holds(*ranks_, hash64(kernels))) {
    throw_invalid_argument("the ranks run different nn / kfac kernels (this rank: " + kernels +
                           "): hosts with different CPUs load different ISA variants, whose results differ in "
                           "their last bits; pin every rank to one level, e.g. mpirun -x "
                           "GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX512F (docs/scale-out.md)");
  }
}

int rank_share(int total, const Communicator* ranks) {
  const int n = ranks != nullptr ? ranks->size() : 1;
  if (n < 1 || total % n != 0) {
    throw_invalid_argument(std::to_string(total) + " cannot be split evenly over " + std::to_string(n) + " ranks");
  }
  return total / n;
}

void Learner::save_state(ByteWriter& out) const { optimizer_->save_state(out); }

void Learner::load_state(ByteReader& in) {
  const auto commit = optimizer_->stage_state(in);
  commit();
}

}  // namespace xacktr::runtime

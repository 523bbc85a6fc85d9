#include "xacktr/runtime/learner.h"

#include <algorithm>
#include <chrono>

#include "wall_clock.h"
#include "xacktr/core/error.h"
#include "xacktr/nn/losses.h"

namespace xacktr::runtime {

using detail::seconds_since;

Learner::Learner(const nn::Architecture& arch, const TrainConfig& config, std::span<const float> initial_params,
                 std::uint64_t seed)
    : config_(config),
      network_(arch),
      optimizer_(make_optimizer(config, network_.layout(), seed)),
      rollout_ws_(network_.layout(), config.num_envs * config.rollout_steps, nn::WorkspaceMode::kTraining) {
  network_.set_params(initial_params);
  network_.set_threads(config.nn_threads);
  if (!config.expert_path.empty() || config.expert_coef > 0.0F) {
    expert_ws_ = std::make_unique<nn::Workspace>(network_.layout(), config.expert_batch, nn::WorkspaceMode::kTraining);
  }
  const auto& layout = network_.layout();
  const int rollout_batch = config.num_envs * config.rollout_steps;
  grads_.assign(layout.param_count(), 0.0F);
  const auto max_batch = static_cast<std::size_t>(std::max(rollout_batch, config.expert_batch));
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

  auto start = std::chrono::steady_clock::now();
  network_.forward(rollout_ws_, rollout.obs, batch);
  stats.seconds.forward = seconds_since(start);
  const RolloutObservation seen = optimizer_->observe_rollout(network_, rollout_ws_, batch);
  stats.statistics_samples = seen.samples;
  stats.seconds.fisher = seen.fisher_seconds;
  stats.seconds.statistics = seen.statistics_seconds;

  start = std::chrono::steady_clock::now();
  nn::discounted_returns<float>(rollout.rewards, rollout.dones, rollout.bootstrap_values, config_.gamma,
                                std::span(returns_.data(), n));
  const std::span<float> d_logits(d_logits_.data(), actions * n);
  const std::span<float> d_values(d_values_.data(), n);
  const nn::LossReport a2c = nn::a2c_loss<float>(
      rollout_ws_.logits(), rollout_ws_.values(), rollout.actions, std::span<const float>(returns_.data(), n),
      {.value_coef = config_.value_coef, .entropy_coef = config_.entropy_coef}, d_logits, d_values);
  if (config_.a2c_coef > 0.0F) {
    if (config_.a2c_coef != 1.0F) {
      for (float& d : d_logits) d *= config_.a2c_coef;
      for (float& d : d_values) d *= config_.a2c_coef;
    }
    network_.backward(rollout_ws_, d_logits, d_values, grads_);
  } else {
    std::fill(grads_.begin(), grads_.end(), 0.0F);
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
                               {.advantage = config_.expert_advantage, .lambda = config_.expert_coef},
                               std::span(d_logits_.data(), actions * k));
    network_.backward(*expert_ws_, std::span<const float>(d_logits_.data(), actions * k), {}, grads_,
                      {.accumulate = true});
    stats.expert_loss = ex.expert;
    stats.seconds.expert = seconds_since(start);
  }

  start = std::chrono::steady_clock::now();
  stats.report = optimizer_->step(network_, grads_);
  stats.seconds.step = seconds_since(start);
  return stats;
}

void Learner::save_state(ByteWriter& out) const { optimizer_->save_state(out); }

void Learner::load_state(ByteReader& in) {
  const auto commit = optimizer_->stage_state(in);
  commit();
}

}  // namespace xacktr::runtime

#include "xacktr/runtime/learner.h"

#include <algorithm>
#include <chrono>

#include "xacktr/core/error.h"
#include "xacktr/kfac/sampled_fisher.h"
#include "xacktr/nn/losses.h"

namespace xacktr::runtime {
namespace {

kfac::LayerKind kfac_kind(nn::LayerKind kind) {
  return kind == nn::LayerKind::kConv ? kfac::LayerKind::kConv : kfac::LayerKind::kFullyConnected;
}

}  // namespace

std::vector<kfac::LayerShape> kfac_shapes(const nn::NetworkLayout& layout) {
  std::vector<kfac::LayerShape> shapes;
  for (const auto& l : layout.layers()) {
    shapes.push_back({kfac_kind(l.kind), l.in_dim_with_bias(), l.out_dim, l.locations, l.name});
  }
  return shapes;
}

namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

Learner::Learner(const nn::Architecture& arch, const TrainConfig& config, std::span<const float> initial_params,
                 std::uint64_t seed)
    : config_(config),
      network_(arch),
      optimizer_(std::make_unique<kfac::KfacOptimizer>(kfac_shapes(network_.layout()), config.kfac)),
      fisher_rng_(seed),
      rollout_ws_(network_.layout(), config.num_envs * config.rollout_steps, nn::WorkspaceMode::kTraining) {
  network_.set_params(initial_params);
  network_.set_threads(config.nn_threads);
  if (!config.expert_path.empty() || config.expert_coef > 0.0F) {
    expert_ws_ = std::make_unique<nn::Workspace>(network_.layout(), config.expert_batch, nn::WorkspaceMode::kTraining);
  }
  const auto& layout = network_.layout();
  const int rollout_batch = config.num_envs * config.rollout_steps;
  const int stats_batch = kfac::statistics_sample_count(rollout_batch, config.kfac);
  if (stats_batch < rollout_batch) {
    stats_ws_ = std::make_unique<nn::Workspace>(layout, stats_batch, nn::WorkspaceMode::kTraining);
  }
  grads_.assign(layout.param_count(), 0.0F);
  const auto max_batch = static_cast<std::size_t>(std::max(rollout_batch, config.expert_batch));
  d_logits_.assign(max_batch * static_cast<std::size_t>(layout.num_actions()), 0.0F);
  d_values_.assign(max_batch, 0.0F);
  returns_.assign(max_batch, 0.0F);
}

Learner::~Learner() = default;

void Learner::fisher_pass(nn::Workspace& ws, int batch) {
  const auto& layout = network_.layout();
  const auto actions = static_cast<std::size_t>(layout.num_actions());
  const auto n = static_cast<std::size_t>(batch);
  const auto logits = ws.logits();
  kfac::sample_fisher_output_gradients(std::span(logits.data(), actions * n), ws.values(), layout.num_actions(), {},
                                       fisher_rng_, std::span(d_logits_.data(), actions * n),
                                       std::span(d_values_.data(), n));
  network_.backward(ws, std::span<const float>(d_logits_.data(), actions * n),
                    std::span<const float>(d_values_.data(), n), {}, {.param_grads = false});
}

int Learner::accumulate_fisher_statistics(int batch, LearnerPhaseSeconds& seconds) {
  const auto& layout = network_.layout();
  const int picked = kfac::statistics_sample_count(batch, config_.kfac);
  auto start = std::chrono::steady_clock::now();
  nn::Workspace* ws = &rollout_ws_;
  if (picked < batch) {
    if (!stats_ws_ || picked > stats_ws_->max_batch())
      throw_invalid_argument("learner: rollout larger than configured");
    kfac::choose_statistics_samples(batch, picked, fisher_rng_, stats_pick_);
    // The subset's forward results are the rollout forward's: copied, not computed again.
    stats_ws_->gather_examples(rollout_ws_, stats_pick_);
    ws = stats_ws_.get();
  }
  fisher_pass(*ws, picked);
  seconds.fisher += seconds_since(start);
  start = std::chrono::steady_clock::now();
  std::vector<kfac::ConstMatrixView> a_rows;
  std::vector<kfac::ConstMatrixView> g_rows;
  for (std::size_t l = 0; l < layout.num_layers(); ++l) {
    a_rows.push_back(ws->layer_inputs(l));
    g_rows.push_back(ws->output_grads(l));
  }
  (void)optimizer_->accumulate_all_statistics(a_rows, g_rows, picked);
  seconds.statistics = seconds_since(start);
  return picked;
}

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
  if (optimizer_->statistics_due()) stats.statistics_samples = accumulate_fisher_statistics(batch, stats.seconds);

  start = std::chrono::steady_clock::now();
  nn::discounted_returns<float>(rollout.rewards, rollout.dones, rollout.bootstrap_values, config_.gamma,
                                std::span(returns_.data(), n));
  const nn::LossReport a2c = nn::a2c_loss<float>(
      rollout_ws_.logits(), rollout_ws_.values(), rollout.actions, std::span<const float>(returns_.data(), n),
      {.value_coef = config_.value_coef, .entropy_coef = config_.entropy_coef},
      std::span(d_logits_.data(), actions * n), std::span(d_values_.data(), n));
  network_.backward(rollout_ws_, std::span<const float>(d_logits_.data(), actions * n),
                    std::span<const float>(d_values_.data(), n), grads_);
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

  // K-FAC updates the network's column-major out x (in+1) layer matrices in place.
  start = std::chrono::steady_clock::now();
  std::vector<kfac::ColConstMatrixView> grad_views;
  std::vector<kfac::ColMatrixView> weight_views;
  const std::span<const float> grads(grads_);
  for (std::size_t l = 0; l < layout.num_layers(); ++l) {
    const auto g = network_.view(grads, l);
    auto w = network_.layer_params(l);
    grad_views.emplace_back(g.data(), g.rows(), g.cols());
    weight_views.emplace_back(w.data(), w.rows(), w.cols());
  }
  stats.report = optimizer_->step(grad_views, weight_views);
  stats.seconds.step = seconds_since(start);
  return stats;
}

void Learner::save_state(ByteWriter& out) const {
  optimizer_->save_state(out);
  put_rng(out, fisher_rng_);
}

void Learner::load_state(ByteReader& in) {
  // Parse everything, then commit: a damaged blob leaves the learner unchanged.
  auto staged = optimizer_->stage_state(in);
  const Rng rng = get_rng(in);
  optimizer_->commit_state(std::move(staged));
  fisher_rng_ = rng;
}

}  // namespace xacktr::runtime

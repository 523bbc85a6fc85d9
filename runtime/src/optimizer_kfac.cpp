// The K-FAC implementation of runtime::Optimizer: kfac::KfacOptimizer plus what feeds it, the
// sampled-Fisher statistics of a random subset of the live rollout (learner.h, step 2).
#include <chrono>

#include "first_order_optimizers.h"
#include "wall_clock.h"
#include "xacktr/core/error.h"
#include "xacktr/core/rng.h"
#include "xacktr/kfac/kfac_optimizer.h"
#include "xacktr/kfac/sampled_fisher.h"
#include "xacktr/runtime/learner.h"
#include "xacktr/runtime/optimizer.h"

namespace xacktr::runtime {
namespace {

using detail::seconds_since;

kfac::LayerKind kfac_kind(nn::LayerKind kind) {
  return kind == nn::LayerKind::kConv ? kfac::LayerKind::kConv : kfac::LayerKind::kFullyConnected;
}

StepReport::Kind report_kind(kfac::UpdateReport::Kind kind) {
  switch (kind) {
    case kfac::UpdateReport::Kind::kKfac:
      return StepReport::Kind::kPreconditioned;
    case kfac::UpdateReport::Kind::kColdSgd:
      return StepReport::Kind::kFirstOrder;
    case kfac::UpdateReport::Kind::kSkipped:
      break;
  }
  return StepReport::Kind::kSkipped;
}

// Statistics in a data-parallel run: every rank draws the same subset of the whole run's rollout
// (the Fisher Rng is seeded alike everywhere), the ranks all-gather the observations of the
// picked samples they hold, and every rank runs the forward and sampled-Fisher pass on all of
// them: the same factors on every rank, and the same samples a single process of the run's envs
// would pick (only the forward's batch size differs: rounding).
class KfacLearnerOptimizer final : public Optimizer {
 public:
  KfacLearnerOptimizer(const TrainConfig& config, const nn::NetworkLayout& layout, std::uint64_t seed,
                       Communicator* ranks)
      : config_(config.kfac), kfac_(kfac_shapes(layout), config.kfac), fisher_rng_(seed), ranks_(ranks) {
    const int rollout_batch = config.num_envs * config.rollout_steps;
    const int stats_batch = kfac::statistics_sample_count(rollout_batch, config.kfac);
    if (stats_batch < rollout_batch || ranks_ != nullptr) {
      stats_ws_ = std::make_unique<nn::Workspace>(layout, stats_batch, nn::WorkspaceMode::kTraining);
    }
    const auto rows = static_cast<std::size_t>(rollout_batch);
    d_logits_.assign(rows * static_cast<std::size_t>(layout.num_actions()), 0.0F);
    d_values_.assign(rows, 0.0F);
  }

  [[nodiscard]] OptimizerKind kind() const noexcept override { return OptimizerKind::kKfac; }
  [[nodiscard]] kfac::KfacOptimizer& kfac() noexcept { return kfac_; }

  RolloutObservation observe_rollout(nn::Network& network, nn::Workspace& ws, const Rollout& rollout) override {
    if (!kfac_.statistics_due()) return {};
    RolloutObservation seen;
    auto start = std::chrono::steady_clock::now();
    int picked = 0;
    nn::Workspace& stats_ws =
        ranks_ != nullptr ? gather_across_ranks(network, rollout, picked) : gather_local(ws, rollout.samples(), picked);
    fisher_pass(network, stats_ws, picked);
    seen.fisher_seconds = seconds_since(start);
    start = std::chrono::steady_clock::now();
    std::vector<kfac::ConstMatrixView> a_rows;
    std::vector<kfac::ConstMatrixView> g_rows;
    for (std::size_t l = 0; l < network.layout().num_layers(); ++l) {
      a_rows.push_back(stats_ws.layer_inputs(l));
      g_rows.push_back(stats_ws.output_grads(l));
    }
    (void)kfac_.accumulate_all_statistics(a_rows, g_rows, picked);
    seen.statistics_seconds = seconds_since(start);
    seen.samples = picked;
    return seen;
  }

  // K-FAC updates the network's column-major out x (in+1) layer matrices in place.
  StepReport step(nn::Network& network, std::span<const float> grads) override {
    std::vector<kfac::ColConstMatrixView> grad_views;
    std::vector<kfac::ColMatrixView> weight_views;
    for (std::size_t l = 0; l < network.layout().num_layers(); ++l) {
      const auto g = network.view(grads, l);
      auto w = network.layer_params(l);
      grad_views.emplace_back(g.data(), g.rows(), g.cols());
      weight_views.emplace_back(w.data(), w.rows(), w.cols());
    }
    const kfac::UpdateReport r = kfac_.step(grad_views, weight_views);
    return {.kind = report_kind(r.kind),
            .update_index = r.update_index,
            .learning_rate = r.learning_rate,
            .step_scale = r.step_scale,
            .gradient_norm = r.gradient_norm,
            .skip_reason = r.skip_reason};
  }

  void finish_background_work() override { kfac_.finish_background_refresh(); }

  // The K-FAC state, then the Fisher-sampling Rng.
  void save_state(ByteWriter& out) const override {
    kfac_.save_state(out);
    put_rng(out, fisher_rng_);
  }

  std::function<void()> stage_state(ByteReader& in) override {
    auto staged = std::make_shared<kfac::KfacOptimizer::StagedStatePtr>(kfac_.stage_state(in));
    const Rng rng = get_rng(in);
    return [this, staged, rng] {
      kfac_.commit_state(std::move(*staged));
      fisher_rng_ = rng;
    };
  }

 private:
  // The rollout's own workspace, or the picked subset's forward results gathered from it.
  nn::Workspace& gather_local(nn::Workspace& ws, int batch, int& picked) {
    picked = kfac::statistics_sample_count(batch, config_);
    if (picked == batch) return ws;
    if (!stats_ws_ || picked > stats_ws_->max_batch()) throw_invalid_argument("kfac: rollout larger than configured");
    kfac::choose_statistics_samples(batch, picked, fisher_rng_, stats_pick_);
    // The subset's forward results are the rollout forward's: copied, not computed again.
    stats_ws_->gather_examples(ws, stats_pick_);
    return *stats_ws_;
  }

  // The picked samples of the whole run's rollout (rank r holds envs [r n, (r + 1) n) of each
  // step; run index t * N + e), their observations all-gathered and put through a forward.
  nn::Workspace& gather_across_ranks(nn::Network& network, const Rollout& rollout, int& picked) {
    const int ranks = ranks_->size();
    const int run_envs = rollout.envs * ranks;
    const int batch = rollout.samples() * ranks;
    picked = kfac::statistics_sample_count(batch, config_);
    if (!stats_ws_ || picked > stats_ws_->max_batch()) throw_invalid_argument("kfac: rollout larger than configured");
    kfac::choose_statistics_samples(batch, picked, fisher_rng_, stats_pick_);
    const std::size_t bytes = rollout.obs_bytes;
    std::vector<std::uint8_t>& mine = picked_mine_;
    mine.clear();
    for (const std::uint32_t g : stats_pick_) {
      const int t = static_cast<int>(g) / run_envs;
      const int e = static_cast<int>(g) % run_envs;
      if (e / rollout.envs != ranks_->rank()) continue;
      const auto local = (static_cast<std::size_t>(t) * static_cast<std::size_t>(rollout.envs)) +
                         static_cast<std::size_t>(e % rollout.envs);
      mine.insert(mine.end(), rollout.obs.begin() + static_cast<std::ptrdiff_t>(local * bytes),
                  rollout.obs.begin() + static_cast<std::ptrdiff_t>((local + 1) * bytes));
    }
    ranks_->all_gather(mine, gathered_);
    std::vector<std::size_t> cursor(static_cast<std::size_t>(ranks), 0);
    picked_obs_.resize(static_cast<std::size_t>(picked) * bytes);
    auto out = picked_obs_.begin();
    for (const std::uint32_t g : stats_pick_) {
      const auto owner = static_cast<std::size_t>((static_cast<int>(g) % run_envs) / rollout.envs);
      const auto part = gathered_.part(static_cast<int>(owner));
      if (cursor[owner] + bytes > part.size()) throw Error(ErrorKind::kInternal, "kfac: a rank sent too few samples");
      out = std::copy_n(part.begin() + static_cast<std::ptrdiff_t>(cursor[owner]), bytes, out);
      cursor[owner] += bytes;
    }
    network.forward(*stats_ws_, picked_obs_, picked);
    return *stats_ws_;
  }

  void fisher_pass(nn::Network& network, nn::Workspace& ws, int batch) {
    const auto actions = static_cast<std::size_t>(network.layout().num_actions());
    const auto n = static_cast<std::size_t>(batch);
    const auto logits = ws.logits();
    kfac::sample_fisher_output_gradients(std::span(logits.data(), actions * n), ws.values(),
                                         network.layout().num_actions(), {}, fisher_rng_,
                                         std::span(d_logits_.data(), actions * n), std::span(d_values_.data(), n));
    network.backward(ws, std::span<const float>(d_logits_.data(), actions * n),
                     std::span<const float>(d_values_.data(), n), {}, {.param_grads = false});
  }

  kfac::KfacConfig config_;
  kfac::KfacOptimizer kfac_;
  Rng fisher_rng_;
  Communicator* ranks_;                    // data-parallel runs only (learner thread)
  std::vector<std::uint8_t> picked_mine_;  // this rank's picked observations
  Gathered gathered_;                      // every rank's
  std::vector<std::uint8_t> picked_obs_;
  // Statistics subset (when fewer than the rollout's samples): its workspace (gathered from the
  // rollout's) and sample indices; the sampled-Fisher output gradients.
  std::unique_ptr<nn::Workspace> stats_ws_;
  std::vector<std::uint32_t> stats_pick_;
  std::vector<float> d_logits_;
  std::vector<float> d_values_;
};

}  // namespace

std::vector<kfac::LayerShape> kfac_shapes(const nn::NetworkLayout& layout) {
  std::vector<kfac::LayerShape> shapes;
  for (const auto& l : layout.layers()) {
    shapes.push_back({kfac_kind(l.kind), l.in_dim_with_bias(), l.out_dim, l.locations, l.name});
  }
  return shapes;
}

std::unique_ptr<Optimizer> make_optimizer(const TrainConfig& config, const nn::NetworkLayout& layout,
                                          std::uint64_t seed, Communicator* ranks) {
  if (ranks != nullptr && ranks->size() == 1) ranks = nullptr;
  switch (config.optimizer) {
    case OptimizerKind::kKfac:
      return std::make_unique<KfacLearnerOptimizer>(config, layout, seed, ranks);
    case OptimizerKind::kSgd:
      return make_sgd_optimizer(config.sgd, layout.param_count());
    case OptimizerKind::kRmsprop:
      return make_rmsprop_optimizer(config.rmsprop, layout.param_count());
  }
  throw_invalid_argument("unknown optimizer");
}

kfac::KfacOptimizer* kfac_of(Optimizer& optimizer) noexcept {
  auto* k = dynamic_cast<KfacLearnerOptimizer*>(&optimizer);
  return k != nullptr ? &k->kfac() : nullptr;
}

}  // namespace xacktr::runtime

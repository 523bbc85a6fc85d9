// The learner's statistics subset: the K-FAC factors it accumulates from the rollout forward's
// gathered examples equal those of a separate forward on the chosen examples' observations, with
// the same Fisher Rng stream (subset choice, then the sampled-Fisher targets), update after update.
#include "xacktr/runtime/learner.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "xacktr/core/rng.h"
#include "xacktr/kfac/kfac_optimizer.h"
#include "xacktr/kfac/sampled_fisher.h"
#include "xacktr/nn/network.h"

namespace xacktr::runtime {
namespace {

// Three convs like the paper's, small enough for the TSan run: 4x20x20 -> 9x9 -> 7x7 -> 6x6, fc 32,
// 4 actions.
nn::Architecture small_arch() {
  nn::Architecture a = nn::Architecture::paper(4);
  a.in_height = 20;
  a.in_width = 20;
  a.convs = {{8, 4, 2}, {16, 3, 1}, {16, 2, 1}};
  a.fc_units = 32;
  return a;
}

Rollout random_rollout(const nn::NetworkLayout& layout, int steps, int envs, std::uint64_t seed) {
  Rng rng(seed);
  Rollout r;
  r.allocate(steps, envs, layout.input_size());
  for (auto& b : r.obs) b = static_cast<std::uint8_t>(rng.uniform_below(256));
  for (auto& a : r.actions) a = static_cast<std::int32_t>(rng.uniform_below(static_cast<std::uint64_t>(4)));
  for (auto& x : r.rewards) x = static_cast<float>(rng.uniform_below(3)) - 1.0F;
  for (auto& d : r.dones) d = rng.uniform_below(8) == 0 ? 1 : 0;
  for (auto& v : r.bootstrap_values) v = static_cast<float>(rng.normal());
  return r;
}

// The pre-gather learner's Fisher pass, step by step: choose the subset with the Fisher Rng,
// forward exactly those observations, sample the Fisher targets with the same Rng, backward
// without parameter gradients, accumulate.
int reference_statistics(const nn::Network& net, const Rollout& rollout, const kfac::KfacConfig& config, Rng& rng,
                         kfac::KfacOptimizer& optimizer) {
  const nn::NetworkLayout& layout = net.layout();
  const int batch = rollout.samples();
  std::vector<std::uint32_t> pick;
  kfac::choose_statistics_samples(batch, kfac::statistics_sample_count(batch, config), rng, pick);
  const int k = static_cast<int>(pick.size());
  std::vector<std::uint8_t> obs;
  for (const std::uint32_t i : pick) {
    const auto begin = rollout.obs.begin() + static_cast<std::ptrdiff_t>(i * layout.input_size());
    obs.insert(obs.end(), begin, begin + static_cast<std::ptrdiff_t>(layout.input_size()));
  }
  nn::Workspace ws(layout, k, nn::WorkspaceMode::kTraining);
  net.forward(ws, obs, k);
  const auto actions = static_cast<std::size_t>(layout.num_actions());
  std::vector<float> d_logits(actions * pick.size());
  std::vector<float> d_values(pick.size());
  kfac::sample_fisher_output_gradients(std::span(ws.logits().data(), actions * pick.size()), ws.values(),
                                       layout.num_actions(), {}, rng, d_logits, d_values);
  net.backward(ws, d_logits, d_values, {}, {.param_grads = false});
  std::vector<kfac::ConstMatrixView> a_rows;
  std::vector<kfac::ConstMatrixView> g_rows;
  for (std::size_t l = 0; l < layout.num_layers(); ++l) {
    a_rows.push_back(ws.layer_inputs(l));
    g_rows.push_back(ws.output_grads(l));
  }
  (void)optimizer.accumulate_all_statistics(a_rows, g_rows, k);
  return k;
}

double relative_difference(const Eigen::MatrixXf& a, const Eigen::MatrixXf& b) {
  return static_cast<double>((a - b).norm()) / std::max(1e-30F, b.norm());
}

// The learner's statistics over 3 updates of a 24-sample rollout at fraction 0.25 against
// reference_statistics: `expected_count` samples per update.
void check_statistics_against_reference(int min_samples, int expected_count) {
  const nn::Architecture arch = small_arch();
  TrainConfig config;
  config.num_envs = 4;
  config.rollout_steps = 6;  // 24 samples
  config.nn_threads = 1;
  config.expert_coef = 0.0F;
  config.expert_batch = 4;
  config.kfac.stats_sample_fraction = 0.25F;
  config.kfac.stats_min_samples = min_samples;
  config.kfac.compute_threads = 1;  // cold_iterations stays 10: no preconditioner in 3 updates
  const std::uint64_t seed = 77;

  nn::Network init(arch);
  Rng init_rng(5);
  init.init(init_rng);
  Learner learner(arch, config, init.params(), seed);

  nn::Network reference(arch);
  reference.set_threads(1);
  kfac::KfacOptimizer reference_optimizer(kfac_shapes(reference.layout()), config.kfac);
  Rng reference_rng(seed);

  for (int update = 0; update < 3; ++update) {
    SCOPED_TRACE("update " + std::to_string(update));
    const Rollout rollout = random_rollout(reference.layout(), config.rollout_steps, config.num_envs, 100 + update);
    reference.set_params(learner.params());
    const int expected = reference_statistics(reference, rollout, config.kfac, reference_rng, reference_optimizer);
    const LearnerStats stats = learner.update(rollout, nullptr);
    ASSERT_EQ(stats.statistics_samples, expected);
    ASSERT_EQ(expected, expected_count);
    for (std::size_t l = 0; l < reference.layout().num_layers(); ++l) {
      const auto& got = kfac_of(learner.optimizer())->factors(static_cast<int>(l));
      const auto& want = reference_optimizer.factors(static_cast<int>(l));
      const std::string& name = reference.layout().layer(l).name;
      ASSERT_EQ(got.batches(), want.batches()) << name;
      // Float rounding only (the GEMMs of a 24- and a 6-sample forward may block differently).
      EXPECT_LE(relative_difference(got.a(), want.a()), 1e-5) << name;
      EXPECT_LE(relative_difference(got.g(), want.g()), 1e-5) << name;
    }
  }
}

TEST(Learner, StatisticsSubsetIsGatheredFromTheRolloutForwardWithTheSameRngStream) {
  check_statistics_against_reference(1, 6);  // round(0.25 * 24)
}

// The default floor (stats_min_samples 32) takes all of a 24-sample rollout: the rollout's own
// workspace, no subset draw, the Fisher targets still from the same Rng stream.
TEST(Learner, SampleFloorTakesTheWholeSmallRolloutWithTheSameRngStream) {
  check_statistics_against_reference(kfac::KfacConfig{}.stats_min_samples, 24);
}

}  // namespace
}  // namespace xacktr::runtime

#include <gtest/gtest.h>

#include <cmath>

#include "expert_fixtures.h"
#include "xacktr/core/error.h"
#include "xacktr/expert/sampler.h"

namespace xacktr::expert {
namespace {

using testing::fake_maker;
using testing::fake_meta;
using testing::record_fake;

TEST(ExpertReturns, HandValuesRestartAtEpisodeEnds) {
  // Two trajectories concatenated as the sampler sees them: returns restart at the terminal flag.
  const std::vector<float> rewards = {0, 1, 0, 2, 0, 0, 1};
  const std::vector<std::uint8_t> flags = {0, 0, 0, kStepTerminal, 0, 0, 0};
  const auto g = discounted_returns(rewards, flags, 0.5);
  const std::vector<float> expected = {
      0.5F * (1 + 0.5F * (0 + 0.5F * 2)), 1 + 0.5F * (0 + 0.5F * 2), 0.5F * 2, 2, 0.25F, 0.5F, 1};
  ASSERT_EQ(g.size(), expected.size());
  for (std::size_t i = 0; i < g.size(); ++i) EXPECT_FLOAT_EQ(g[i], expected[i]) << i;
  EXPECT_FLOAT_EQ(discounted_returns(std::vector<float>{1, 1}, std::vector<std::uint8_t>{0, 0}, 1.0)[0], 2.0F);
  EXPECT_THROW((void)discounted_returns(rewards, flags, 1.5), Error);
}

TEST(ExpertReturns, RewardSignClipsPointsToMinusOneZeroOne) {
  EXPECT_EQ(reward_sign(250.0F), 1.0F);
  EXPECT_EQ(reward_sign(0.5F), 1.0F);
  EXPECT_EQ(reward_sign(0.0F), 0.0F);
  EXPECT_EQ(reward_sign(-0.0F), 0.0F);
  EXPECT_EQ(reward_sign(-3.0F), -1.0F);
}

TEST(ExpertSampler, ReturnsDoNotLeakAcrossTrajectories) {
  const ExpertDataset d = record_fake(fake_meta(), 3, {20, 7, 60});
  const ExpertSampler sampler(d, SamplerOptions{0.9}, "s", fake_maker());
  ASSERT_EQ(sampler.size(), 77U);
  std::size_t global = 0;
  for (const auto& t : d.trajectories) {
    double g = 0;
    std::vector<double> expect(t.steps());
    for (std::size_t s = t.steps(); s-- > 0;) expect[s] = g = t.rewards[s] + 0.9 * g;
    for (std::size_t s = 0; s < t.steps(); ++s, ++global) {
      EXPECT_NEAR(sampler.discounted_return(global), expect[s], 1e-5);
      EXPECT_EQ(sampler.action(global), t.actions[s]);
    }
  }
}

TEST(ExpertSampler, ObservationsAreTheReplayedStacks) {
  std::vector<std::vector<std::vector<std::uint8_t>>> recorded;
  const ExpertDataset d = record_fake(fake_meta(), 3, {20, 7, 60}, &recorded);
  const ExpertSampler sampler(d, {}, "s", fake_maker());
  EXPECT_EQ(sampler.observation_spec().channels, 4);
  std::vector<std::uint8_t> obs(sampler.observation_spec().bytes());
  for (std::size_t i = 0; i < sampler.size(); ++i) {
    sampler.observation(i, obs);
    ASSERT_EQ(obs, recorded[sampler.trajectory_of(i)][sampler.step_of(i)]) << i;
  }
  const SamplerMemory m = sampler.memory();
  EXPECT_EQ(m.plane_refs, 77U * 4U);
  EXPECT_LT(m.unique_planes, m.plane_refs);  // stacks share planes
}

TEST(ExpertSampler, BatchShapesAndContents) {
  std::vector<std::vector<std::vector<std::uint8_t>>> recorded;
  const ExpertDataset d = record_fake(fake_meta(), 2, {30}, &recorded);
  const ExpertSampler sampler(d, {}, "s", fake_maker());
  Rng rng(7);
  ExpertBatch batch;
  sampler.sample(kDefaultExpertBatchSize, rng, batch);
  const std::size_t obs_bytes = 4U * 16U * 20U;
  EXPECT_EQ(batch.size, 256U);
  EXPECT_EQ(batch.spec.bytes(), obs_bytes);
  EXPECT_EQ(batch.observations.size(), 256U * obs_bytes);
  ASSERT_EQ(batch.actions.size(), 256U);
  ASSERT_EQ(batch.returns.size(), 256U);
  for (std::size_t i = 0; i < batch.size; ++i) {
    const auto& t = d.trajectories[batch.trajectory_ids[i]];
    EXPECT_EQ(batch.actions[i], t.actions[batch.step_ids[i]]);
    const auto& expect = recorded[batch.trajectory_ids[i]][batch.step_ids[i]];
    const auto got = batch.observation(i);
    ASSERT_TRUE(std::equal(got.begin(), got.end(), expect.begin(), expect.end())) << i;
  }
  // Same seed, same batch.
  Rng again(7);
  ExpertBatch second;
  sampler.sample(256, again, second);
  EXPECT_EQ(second.step_ids, batch.step_ids);
  EXPECT_EQ(second.observations, batch.observations);
}

TEST(ExpertSampler, DrawsUniformlyOverAllSteps) {
  const ExpertDataset d = record_fake(fake_meta(), 3, {20, 7, 60});
  const ExpertSampler sampler(d, {}, "s", fake_maker());
  const std::size_t n = sampler.size();  // 77 cells
  std::vector<double> counts(n, 0.0);
  Rng rng(12345);
  ExpertBatch batch;
  const int batches = 120;
  for (int b = 0; b < batches; ++b) {
    sampler.sample(256, rng, batch);
    for (std::size_t i = 0; i < batch.size; ++i) {
      std::size_t global = batch.step_ids[i];
      for (std::uint32_t t = 0; t < batch.trajectory_ids[i]; ++t) global += d.trajectories[t].steps();
      counts[global] += 1;
    }
  }
  const double expected = batches * 256.0 / static_cast<double>(n);
  double chi2 = 0;
  for (const double c : counts) chi2 += (c - expected) * (c - expected) / expected;
  // 76 degrees of freedom: mean 76, sd ~12.3; 130 is beyond p = 0.9999. Fixed seed: deterministic.
  EXPECT_LT(chi2, 130.0);
  EXPECT_GT(chi2, 30.0);  // not suspiciously flat either
}

}  // namespace
}  // namespace xacktr::expert

#include "xacktr/runtime/experience_source.h"

#include <gtest/gtest.h>

#include <cstring>

#include "fake_env.h"
#include "trainer_fixtures.h"
#include "xacktr/core/error.h"
#include "xacktr/emu/preprocess.h"
#include "xacktr/emu/wrapper.h"
#include "xacktr/runtime/actor_pool_source.h"

namespace xacktr::runtime {
namespace {

constexpr int kFrameSkip = 2;

// Rewards times 5 (so clipping shows), otherwise the inner env.
class FiveTimesReward final : public emu::EnvWrapper {
 public:
  explicit FiveTimesReward(std::unique_ptr<emu::Env> inner) : EnvWrapper(std::move(inner), "x5") {}
  emu::StepResult step(int action) override {
    emu::StepResult r = EnvWrapper::step(action);
    r.reward *= 5.0F;
    return r;
  }
};

std::vector<std::unique_ptr<emu::Env>> make_envs(int n) {
  emu::PreprocessConfig config;
  config.width = 8;
  config.height = 6;
  config.frame_skip = kFrameSkip;
  std::vector<std::unique_ptr<emu::Env>> envs;
  for (int i = 0; i < n; ++i) {
    auto core = std::make_unique<FiveTimesReward>(std::make_unique<testing::FakeEnv>(16, 12, 7 + 2 * i, 0, 4, 1));
    envs.push_back(emu::make_preprocessed(std::move(core), config));
  }
  return envs;
}

// A deterministic policy that remembers what it was shown: action (call + i) mod 4, value
// call + i / 8.
class RecordingPolicy final : public ActingPolicy {
 public:
  void act(std::span<const std::uint8_t> obs, std::span<float> values, std::span<std::int32_t> actions) override {
    seen.emplace_back(obs.begin(), obs.end());
    for (std::size_t i = 0; i < values.size(); ++i) values[i] = static_cast<float>(calls) + static_cast<float>(i) / 8;
    for (std::size_t i = 0; i < actions.size(); ++i) actions[i] = static_cast<std::int32_t>((calls + i) % 4);
    ++calls;
  }
  std::size_t calls = 0;
  std::vector<std::vector<std::uint8_t>> seen;
};

Rollout rollout_for(const ExperienceSource& s, int steps) {
  Rollout r;
  r.allocate(steps, s.num_envs(), s.observation_bytes());
  return r;
}

TEST(ActorPoolSource, CollectWritesWhatThePolicyChoseAndSawAndWhatTheEnvsGave) {
  constexpr int kEnvs = 3;
  constexpr int kSteps = 4;
  ActorPoolSource source(make_envs(kEnvs),
                         {.actor_threads = 2, .seed = 9, .frame_skip = kFrameSkip, .clip_rewards = true});
  RecordingPolicy policy;
  std::vector<EpisodeRecord> episodes;
  Rollout r = rollout_for(source, kSteps);
  for (int k = 0; k < 3; ++k) {
    policy.seen.clear();
    const std::size_t first_call = policy.calls;
    r.index = k;
    const std::int64_t frames_before = static_cast<std::int64_t>(k) * kSteps * kEnvs * kFrameSkip;
    source.collect(r, policy, frames_before, [&](const EpisodeRecord& e) { episodes.push_back(e); });
    ASSERT_EQ(policy.seen.size(), static_cast<std::size_t>(kSteps) + 1);  // T steps + the bootstrap
    const std::size_t batch_bytes = kEnvs * r.obs_bytes;
    for (int t = 0; t < kSteps; ++t) {
      EXPECT_EQ(std::memcmp(r.obs.data() + t * batch_bytes, policy.seen[t].data(), batch_bytes), 0) << t;
      for (int i = 0; i < kEnvs; ++i) {
        const std::size_t at = static_cast<std::size_t>(t) * kEnvs + i;
        EXPECT_EQ(r.actions[at], static_cast<std::int32_t>((first_call + t + i) % 4));
        EXPECT_FLOAT_EQ(r.values[at], static_cast<float>(first_call + t) + static_cast<float>(i) / 8);
        // The fake env pays (x5 here) for action 1; clipped to its sign.
        EXPECT_FLOAT_EQ(r.rewards[at], r.actions[at] == 1 ? 1.0F : 0.0F);
      }
    }
    for (int i = 0; i < kEnvs; ++i) {
      EXPECT_FLOAT_EQ(r.bootstrap_values[i], static_cast<float>(first_call + kSteps) + static_cast<float>(i) / 8);
    }
  }
  // Every env finished an episode (the longest lasts 11 env steps, 6 agent steps, of the 12
  // acted); each one's frame counter is that of the agent step it ended at, for all envs.
  std::vector<int> steps_done(kEnvs, 0);
  std::vector<int> finished(kEnvs, 0);
  for (const auto& e : episodes) {
    steps_done[e.env_index] += e.length_steps;
    ++finished[e.env_index];
    EXPECT_EQ(e.frames, static_cast<std::int64_t>(steps_done[e.env_index]) * kEnvs * kFrameSkip);
    EXPECT_GE(e.episode_return, 5.0);  // raw returns: the unclipped reward of action 1
  }
  for (int i = 0; i < kEnvs; ++i) EXPECT_GE(finished[i], 1) << i;
  EXPECT_GE(source.stepping_seconds(), 0.0);
  EXPECT_EQ(source.threads(), 2);
  EXPECT_EQ(source.busy_seconds().size(), 2U);
}

TEST(ActorPoolSource, ASavedStateContinuesWithTheSameRolloutsInAnotherSource) {
  ActorPoolSource a(make_envs(2), {.actor_threads = 1, .seed = 4, .frame_skip = kFrameSkip});
  RecordingPolicy pa;
  Rollout ra = rollout_for(a, 5);
  for (int k = 0; k < 2; ++k) a.collect(ra, pa, 0, {});
  std::vector<std::uint8_t> state;
  ByteWriter w(state);
  a.save_state(w);

  ActorPoolSource b(make_envs(2), {.actor_threads = 0, .seed = 4, .frame_skip = kFrameSkip});
  ByteReader r(state, "state");
  b.load_state(r);
  EXPECT_EQ(r.remaining(), 0U);
  RecordingPolicy pb;
  pb.calls = pa.calls;  // the same actions from here on
  Rollout rb = rollout_for(b, 5);
  a.collect(ra, pa, 0, {});
  b.collect(rb, pb, 0, {});
  EXPECT_EQ(ra.obs, rb.obs);
  EXPECT_EQ(ra.rewards, rb.rewards);
  EXPECT_EQ(ra.dones, rb.dones);
}

TEST(ActorPoolSource, RefusesTheStateOfAnotherEnvCountAndABadRollout) {
  ActorPoolSource two(make_envs(2), {.seed = 1});
  std::vector<std::uint8_t> state;
  ByteWriter w(state);
  two.save_state(w);
  ActorPoolSource three(make_envs(3), {.seed = 1});
  ByteReader r(state, "ckpt");
  try {
    three.load_state(r);
    FAIL() << "loaded a 2-env state into 3 envs";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBadInput);
    EXPECT_NE(std::string(e.what()).find("env count"), std::string::npos) << e.what();
  }
  RecordingPolicy policy;
  Rollout wrong = rollout_for(two, 3);
  EXPECT_THROW(three.collect(wrong, policy, 0, {}), Error);
}

// A source in front of another, counting the rollouts it served: what a plugged-in source (a rank
// of a multi-process run, a Python vector env) looks like to the trainer.
class CountingSource final : public ExperienceSource {
 public:
  explicit CountingSource(std::unique_ptr<ExperienceSource> inner, int* collects)
      : inner_(std::move(inner)), collects_(collects) {}
  int num_envs() const override { return inner_->num_envs(); }
  std::size_t observation_bytes() const override { return inner_->observation_bytes(); }
  std::uint64_t content_hash() const override { return inner_->content_hash(); }
  void collect(Rollout& r, ActingPolicy& p, std::int64_t frames, const EpisodeSink& e) override {
    ++*collects_;
    inner_->collect(r, p, frames, e);
  }
  int threads() const override { return inner_->threads(); }
  std::vector<double> busy_seconds() const override { return inner_->busy_seconds(); }
  double stepping_seconds() const override { return inner_->stepping_seconds(); }
  void save_state(ByteWriter& w) const override { inner_->save_state(w); }
  void load_state(ByteReader& r) override { inner_->load_state(r); }

 private:
  std::unique_ptr<ExperienceSource> inner_;
  int* collects_;
};

TrainerHooks counting_hooks(int* collects, int envs) {
  TrainerHooks hooks = fake_hooks(true);
  hooks.make_experience_source = [collects, envs](const TrainConfig& c) {
    std::vector<std::unique_ptr<emu::Env>> list;
    for (int i = 0; i < envs; ++i) {
      list.push_back(
          emu::make_preprocessed(std::make_unique<testing::FakeEnv>(36, 36, 17 + 3 * i, 0, 4, 1), c.preprocess));
    }
    auto inner =
        std::make_unique<ActorPoolSource>(std::move(list), ActorPoolSourceOptions{.actor_threads = c.actor_threads,
                                                                                  .seed = c.seed,
                                                                                  .frame_skip = c.preprocess.frame_skip,
                                                                                  .clip_rewards = c.clip_rewards});
    return std::make_unique<CountingSource>(std::move(inner), collects);
  };
  return hooks;
}

TEST(TrainerExperienceSource, APluggedSourceTrainsExactlyAsTheDefaultOne) {
  const TrainConfig c = small_config("plugged", kUpdates);
  const std::vector<float> reference = train(small_config("plugged_ref", kUpdates), true);
  int collects = 0;
  Trainer trainer(c, counting_hooks(&collects, c.num_envs));
  const TrainProgress p = trainer.run();
  EXPECT_EQ(p.update, kUpdates);
  EXPECT_EQ(collects, kUpdates);
  const auto params = trainer.params();
  EXPECT_EQ(std::vector<float>(params.begin(), params.end()), reference);

  // Its state is what the checkpoint carries: a resumed run continues through the same source.
  TrainConfig longer = c;
  longer.total_frames += 2 * c.frames_per_update();
  int resumed_collects = 0;
  Trainer resumed(longer, counting_hooks(&resumed_collects, c.num_envs), true);
  EXPECT_EQ(resumed.run().update, kUpdates + 2);
  EXPECT_EQ(resumed_collects, 2);
  std::filesystem::remove_all(c.out_dir);
  std::filesystem::remove_all(small_config("plugged_ref", kUpdates).out_dir);
}

TEST(TrainerExperienceSource, RefusesASourceOfAnotherEnvCount) {
  int collects = 0;
  const TrainConfig c = small_config("plugged_wrong", 1);
  // The source is built before anything is written: the run folder never appears.
  try {
    Trainer trainer(c, counting_hooks(&collects, c.num_envs - 1));
    FAIL() << "accepted a source with the wrong env count";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kInvalidArgument);
  }
  EXPECT_FALSE(std::filesystem::exists(c.out_dir));
}

}  // namespace
}  // namespace xacktr::runtime

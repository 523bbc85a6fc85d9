#include "xacktr/runtime/actor_pool.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "fake_env.h"
#include "room_env.h"
#include "xacktr/core/error.h"
#include "xacktr/core/hash.h"
#include "xacktr/core/rng.h"
#include "xacktr/emu/preprocess.h"

namespace xacktr::runtime {
namespace {

std::vector<std::unique_ptr<emu::Env>> make_envs(int n) {
  std::vector<std::unique_ptr<emu::Env>> envs;
  emu::PreprocessConfig config;
  config.width = 8;
  config.height = 6;
  envs.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    envs.push_back(emu::make_preprocessed(std::make_unique<testing::FakeEnv>(16, 12, 9 + 10 * i, 0), config));
  }
  return envs;
}

struct RunResult {
  std::uint64_t hash = 0;
  std::vector<EpisodeRecord> episodes;
};

RunResult run(int threads, int envs, int steps, bool caller_steps = false) {
  ActorPool pool(make_envs(envs), {.threads = threads, .seed = 42, .caller_steps = caller_steps});
  Rng rng(3);
  std::vector<int> actions(static_cast<std::size_t>(envs));
  RunResult result;
  for (int s = 0; s < steps; ++s) {
    for (auto& a : actions) a = static_cast<int>(rng.uniform_below(4));
    pool.step(actions);
    result.hash = hash64(pool.observations(), result.hash);
    result.hash =
        hash64(std::span(reinterpret_cast<const std::uint8_t*>(pool.rewards().data()), pool.rewards().size_bytes()),
               result.hash);
    result.hash = hash64(pool.dones(), result.hash);
    for (const auto& e : pool.take_finished_episodes()) result.episodes.push_back(e);
  }
  return result;
}

TEST(ActorPool, ResultsAreIdenticalForEveryThreadCount) {
  const RunResult reference = run(0, 7, 60);
  ASSERT_FALSE(reference.episodes.empty());
  for (int threads : {1, 2, 3, 7}) {
    const RunResult r = run(threads, 7, 60);
    EXPECT_EQ(r.hash, reference.hash) << threads;
    ASSERT_EQ(r.episodes.size(), reference.episodes.size()) << threads;
    for (std::size_t i = 0; i < r.episodes.size(); ++i) {
      EXPECT_EQ(r.episodes[i].env_index, reference.episodes[i].env_index);
      EXPECT_EQ(r.episodes[i].episode_return, reference.episodes[i].episode_return);
    }
  }
}

// caller_steps: the driving thread steps share 0 and threads actor threads the rest; the
// results stay those of any other split, and busy_seconds() has one entry per share.
TEST(ActorPool, TheDrivingThreadStepsAShareWithCallerSteps) {
  const RunResult reference = run(0, 7, 60);
  for (int threads : {1, 2, 6, 9}) {
    const RunResult r = run(threads, 7, 60, true);
    EXPECT_EQ(r.hash, reference.hash) << threads;
    ASSERT_EQ(r.episodes.size(), reference.episodes.size()) << threads;
    for (std::size_t i = 0; i < r.episodes.size(); ++i) {
      EXPECT_EQ(r.episodes[i].env_index, reference.episodes[i].env_index);
      EXPECT_EQ(r.episodes[i].episode_return, reference.episodes[i].episode_return);
    }
  }
  ActorPool pool(make_envs(5), {.threads = 2, .seed = 1, .caller_steps = true});
  std::vector<int> actions(5, 1);
  for (int s = 0; s < 20; ++s) pool.step(actions);
  EXPECT_EQ(pool.threads(), 2);
  const std::vector<double> busy = pool.busy_seconds();
  ASSERT_EQ(busy.size(), 3U);
  for (double b : busy) EXPECT_GT(b, 0.0);
  ActorPool single(make_envs(1), {.threads = 3, .caller_steps = true});  // one env: one share
  EXPECT_EQ(single.threads(), 0);
  single.step(std::vector<int>{2});
  EXPECT_EQ(single.busy_seconds().size(), 1U);
}

TEST(ActorPool, EpisodesEndResetAndAreCountedPerEnv) {
  // Env 0's episode is 9 raw steps = 3 agent steps (frame skip 4, terminal inside the repeat).
  ActorPool pool(make_envs(2), {.threads = 2, .seed = 1});
  std::vector<int> actions = {1, 0};
  pool.step(actions);
  pool.step(actions);
  EXPECT_EQ(pool.dones()[0], 0);
  pool.step(actions);
  EXPECT_EQ(pool.dones()[0], 1);
  const auto episodes = pool.take_finished_episodes();
  ASSERT_EQ(episodes.size(), 1U);
  EXPECT_EQ(episodes[0].env_index, 0);
  EXPECT_EQ(episodes[0].length_steps, 3);
  EXPECT_DOUBLE_EQ(episodes[0].episode_return, 9.0);  // reward 1 per raw step with action 1
  EXPECT_EQ(pool.counters()[0].episodes, 1);
  EXPECT_EQ(pool.counters()[0].episode_length, 0);
  EXPECT_TRUE(pool.take_finished_episodes().empty());
}

TEST(ActorPool, ObservationsAreTheEnvFramesInPlace) {
  ActorPool pool(make_envs(3), {.threads = 2, .seed = 5});
  std::vector<int> actions = {0, 1, 2};
  pool.step(actions);
  for (int i = 0; i < 3; ++i) {
    const auto f = pool.env(i).frame();
    EXPECT_EQ(std::memcmp(f.data, pool.observations().data() + pool.observation_bytes() * i, f.spec.bytes()), 0);
  }
  EXPECT_EQ(pool.busy_fractions().size(), 2U);
}

// step(actions, target): the actor threads write the new observations into the caller's buffer,
// which then is observations(); everything else is as with the pool's own buffer.
TEST(ActorPool, StepIntoATargetWritesTheSameObservationsThere) {
  ActorPool own(make_envs(5), {.threads = 0, .seed = 8});
  ActorPool into(make_envs(5), {.threads = 2, .seed = 8});
  const std::size_t batch = into.observation_bytes() * 5;
  std::vector<std::uint8_t> slots(3 * batch, 0xCD);
  Rng rng(4);
  std::vector<int> actions(5);
  for (int s = 0; s < 12; ++s) {
    for (auto& a : actions) a = static_cast<int>(rng.uniform_below(4));
    const std::span<std::uint8_t> slot(slots.data() + static_cast<std::size_t>(s % 3) * batch, batch);
    const auto before = std::vector<std::uint8_t>(into.observations().begin(), into.observations().end());
    own.step(actions);
    if (s % 4 == 3) {
      into.step(actions);  // back to the pool's own buffer now and then
    } else {
      into.step(actions, slot);
      EXPECT_EQ(into.observations().data(), slot.data());
      // The previous batch (another slot or the pool's own buffer) is left as it was.
      if (s % 4 != 0) {
        EXPECT_TRUE(std::equal(before.begin(), before.end(),
                               slots.begin() + static_cast<std::ptrdiff_t>(((s + 2) % 3) * batch)));
      }
    }
    ASSERT_TRUE(std::equal(own.observations().begin(), own.observations().end(), into.observations().begin(),
                           into.observations().end()))
        << s;
    ASSERT_TRUE(std::equal(own.rewards().begin(), own.rewards().end(), into.rewards().begin()));
    ASSERT_TRUE(std::equal(own.dones().begin(), own.dones().end(), into.dones().begin()));
  }
  std::vector<std::uint8_t> wrong(batch - 1);
  EXPECT_THROW(into.step(actions, wrong), Error);
  ASSERT_EQ(into.busy_seconds().size(), 2U);
  EXPECT_GT(into.busy_seconds()[0] + into.busy_seconds()[1], 0.0);
  EXPECT_EQ(into.threads(), 2);
  EXPECT_EQ(own.threads(), 0);
  EXPECT_EQ(own.busy_seconds().size(), 1U);
}

TEST(ActorPool, RejectsBadActionsAndEmptyPools) {
  ActorPool pool(make_envs(2), {.threads = 1});
  std::vector<int> bad = {0, 9};
  EXPECT_THROW(pool.step(bad), Error);
  std::vector<int> short_list = {0};
  EXPECT_THROW(pool.step(short_list), Error);
  EXPECT_THROW(ActorPool({}, {}), Error);
}

// An episode's milestones are those it reached itself: one that a reset_fn starts in a state
// past both (an expert state reset past the key) reports none, also after its counters went
// through counters() / set_counters() as in a checkpoint.
TEST(ActorPool, MilestonesReachedBeforeTheEpisodeStartAreNotItsOwn) {
  auto rooms_envs = [] {
    std::vector<std::unique_ptr<emu::Env>> envs;
    envs.push_back(std::make_unique<testing::RoomEnv>(testing::RoomEnv::cycle(1, 8, 40), 9));
    return envs;
  };
  testing::RoomEnv past(testing::RoomEnv::cycle(1, 8, 40), 9);
  past.reset(0);
  for (int s = 0; s < 7; ++s) (void)past.step(0);  // rooms 0..7 seen: both milestones
  const std::vector<std::uint8_t> snapshot = past.snapshot();
  auto run_to_end = [](ActorPool& pool, int steps) {
    std::vector<EpisodeRecord> ended;
    for (int s = 0; s < steps; ++s) {
      pool.step(std::vector<int>{0});
      for (const auto& e : pool.take_finished_episodes()) ended.push_back(e);
    }
    return ended;
  };
  ActorPool plain(rooms_envs(), {.threads = 0});
  const auto own = run_to_end(plain, 9);
  ASSERT_EQ(own.size(), 1U);
  EXPECT_EQ(own[0].milestones, 0b11U);

  const auto from_past = [&](int, emu::Env& env, std::uint64_t) { env.restore(snapshot); };
  ActorPool started_past(rooms_envs(), {.threads = 0, .reset_fn = from_past});
  const auto ended = run_to_end(started_past, 2);  // steps 8 and 9: the episode ends
  ASSERT_EQ(ended.size(), 1U);
  EXPECT_EQ(ended[0].milestones, 0U);

  // Mid-episode, the counters carry the start's milestones to another pool.
  (void)run_to_end(started_past, 1);
  ActorPool resumed(rooms_envs(), {.threads = 0, .reset_fn = from_past});
  resumed.env(0).restore(started_past.env(0).snapshot());
  resumed.set_counters(started_past.counters());
  EXPECT_EQ(resumed.counters()[0].start_milestones, 0b11U);
  const auto after = run_to_end(resumed, 1);
  ASSERT_EQ(after.size(), 1U);
  EXPECT_EQ(after[0].milestones, 0U);
}

}  // namespace
}  // namespace xacktr::runtime

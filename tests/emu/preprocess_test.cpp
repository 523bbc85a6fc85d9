#include "xacktr/emu/preprocess.h"

#include <gtest/gtest.h>

#include "fake_env.h"
#include "xacktr/core/error.h"
#include "xacktr/core/hash.h"

namespace xacktr::emu {
namespace {

using testing::FakeEnv;

std::uint8_t gray_of(std::uint64_t seed, int step, int x, int y) {
  const unsigned r = FakeEnv::pixel(seed, step, x, y, 0);
  const unsigned g = FakeEnv::pixel(seed, step, x, y, 1);
  const unsigned b = FakeEnv::pixel(seed, step, x, y, 2);
  return static_cast<std::uint8_t>((77U * r + 150U * g + 29U * b + 128U) >> 8U);
}

TEST(ActionRepeat, SumsRewardsAndMaxPoolsTheLastTwoFrames) {
  ActionRepeat env(std::make_unique<FakeEnv>(), 4, true);
  env.reset(5);
  const StepResult r = env.step(1);
  EXPECT_FLOAT_EQ(r.reward, 4.0F);
  EXPECT_EQ(info_value(env, "step"), 4);
  const FrameView f = env.frame();
  ASSERT_EQ(f.spec.width, 16);
  for (int y = 0; y < 12; ++y) {
    for (int x = 0; x < 16; ++x) {
      for (int c = 0; c < 3; ++c) {
        const auto expected = std::max(FakeEnv::pixel(5, 3, x, y, c), FakeEnv::pixel(5, 4, x, y, c));
        ASSERT_EQ(f.data[(y * 16 + x) * 3 + c], expected) << x << "," << y << "," << c;
      }
    }
  }
  EXPECT_EQ(f.data[0], 255);  // the odd-step flicker pixel survives pooling
}

TEST(ActionRepeat, StopsAtTerminal) {
  ActionRepeat env(std::make_unique<FakeEnv>(16, 12, 6), 4, true);
  env.reset(0);
  EXPECT_FALSE(env.step(1).terminal);
  const StepResult r = env.step(1);
  EXPECT_TRUE(r.terminal);
  EXPECT_FLOAT_EQ(r.reward, 2.0F);
  EXPECT_EQ(env.spec().frames_per_second, 15.0);
}

TEST(Preprocess, GrayscaleMaskResizeStackAgainstHandComputedValues) {
  PreprocessConfig config;
  config.frame_skip = 1;
  config.width = 8;
  config.height = 6;
  config.frame_stack = 3;
  auto env = make_preprocessed(std::make_unique<FakeEnv>(), config);
  ASSERT_EQ(env->spec().frame.width, 8);
  ASSERT_EQ(env->spec().frame.height, 6);
  ASSERT_EQ(env->spec().frame.channels, 3);
  ASSERT_EQ(env->spec().frame.layout, PixelLayout::kPlanar);
  env->reset(9);
  env->step(0);
  env->step(0);
  // Planes oldest first: steps 0, 1, 2. HUD rows 0..1 are masked before the 2x2 area average.
  const FrameView f = env->frame();
  for (int plane = 0; plane < 3; ++plane) {
    for (int y = 0; y < 6; ++y) {
      for (int x = 0; x < 8; ++x) {
        unsigned sum = 0;
        for (int dy = 0; dy < 2; ++dy) {
          for (int dx = 0; dx < 2; ++dx) {
            const int sx = 2 * x + dx;
            const int sy = 2 * y + dy;
            sum += sy < 2 ? 0U : gray_of(9, plane, sx, sy);
          }
        }
        const auto expected = static_cast<std::uint8_t>((sum + 2U) >> 2U);
        ASSERT_EQ(f.data[plane * 48 + y * 8 + x], expected) << plane << ":" << x << "," << y;
      }
    }
  }
}

TEST(Preprocess, PaperShapeAndResetFillsTheStack) {
  auto env = make_preprocessed(std::make_unique<FakeEnv>(160, 120), PreprocessConfig{});
  ASSERT_EQ(env->spec().frame.bytes(), 4U * 84U * 84U);
  env->reset(1);
  const FrameView f = env->frame();
  for (int plane = 1; plane < 4; ++plane) {
    EXPECT_EQ(std::memcmp(f.data, f.data + plane * 84 * 84, 84 * 84), 0);
  }
  env->step(2);
  EXPECT_NE(std::memcmp(f.data + 2 * 84 * 84, f.data + 3 * 84 * 84, 84 * 84), 0);
  EXPECT_EQ(std::memcmp(f.data, f.data + 2 * 84 * 84, 84 * 84), 0);
}

std::uint64_t run_hash(Env& env, int steps, std::uint64_t action_seed) {
  Rng rng(action_seed);
  std::uint64_t h = 0;
  for (int i = 0; i < steps; ++i) {
    const StepResult r = env.step(static_cast<int>(rng.uniform_below(4)));
    h = hash64(env.frame().bytes(), h ^ static_cast<std::uint64_t>(r.reward * 16));
    if (r.terminal) env.reset(static_cast<std::uint64_t>(i));
  }
  return h;
}

PreprocessConfig everything_on() {
  PreprocessConfig config;
  config.sticky_action_prob = 0.25;
  config.noop_max = 5;
  config.episodic_life = true;
  config.max_episode_steps = 9;
  return config;
}

TEST(Preprocess, SnapshotRestoreReproducesEveryWrapperExactly) {
  auto env = make_preprocessed(std::make_unique<FakeEnv>(40, 30, 60, 7), everything_on());
  env->reset(3);
  (void)run_hash(*env, 5, 1);
  const auto snap = env->snapshot();
  const std::uint64_t first = run_hash(*env, 40, 2);
  env->restore(snap);
  EXPECT_EQ(run_hash(*env, 40, 2), first);

  auto fresh = make_preprocessed(std::make_unique<FakeEnv>(40, 30, 60, 7), everything_on());
  fresh->reset(77);
  fresh->restore(snap);
  EXPECT_EQ(run_hash(*fresh, 40, 2), first);
}

TEST(Preprocess, DamagedSnapshotIsRejectedAndLeavesTheEnvUnchanged) {
  auto env = make_preprocessed(std::make_unique<FakeEnv>(40, 30, 60, 7), everything_on());
  env->reset(3);
  auto snap = env->snapshot();
  (void)run_hash(*env, 3, 4);
  const auto before = env->snapshot();
  const std::vector<std::size_t> cuts = {0, 10, 39, 40, snap.size() / 2, snap.size() - 1};
  for (std::size_t cut : cuts) {
    EXPECT_THROW(env->restore(std::span(snap.data(), cut)), Error) << cut;
  }
  for (std::size_t i = 40; i < snap.size(); i += 97) {
    auto damaged = snap;
    damaged[i] ^= 0x10;
    EXPECT_THROW(env->restore(damaged), Error) << i;
  }
  // A snapshot of a differently configured stack is foreign.
  auto other = make_preprocessed(std::make_unique<FakeEnv>(40, 30, 60, 7), PreprocessConfig{});
  other->reset(1);
  try {
    env->restore(other->snapshot());
    FAIL() << "foreign snapshot accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBadInput);
    EXPECT_NE(std::string(e.what()).find("snapshot"), std::string::npos);
  }
  EXPECT_EQ(env->snapshot(), before);
}

TEST(ActionRepeat, PooledSnapshotIntoAWrapperWithoutPoolingIsRejected) {
  // Same name and version, so the header accepts it; the pooled flag must not.
  ActionRepeat pooling(std::make_unique<FakeEnv>(), 4, true);
  pooling.reset(2);
  (void)pooling.step(1);
  ActionRepeat plain(std::make_unique<FakeEnv>(), 4, false);
  plain.reset(3);
  (void)plain.step(0);
  const auto before = plain.snapshot();
  try {
    plain.restore(pooling.snapshot());
    FAIL() << "pooled snapshot accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBadInput);
    EXPECT_NE(std::string(e.what()).find("pooled flag"), std::string::npos) << e.what();
  }
  EXPECT_EQ(plain.snapshot(), before);
  pooling.restore(pooling.snapshot());  // and its own still round-trips
}

TEST(StickyActions, RepeatsThePreviousActionWithTheGivenProbability) {
  StickyActions env(std::make_unique<FakeEnv>(4, 4, 1000000), 0.25);
  env.reset(11);
  int kept_previous = 0;
  int previous = 0;
  Rng rng(5);
  constexpr int kSteps = 20000;
  for (int i = 0; i < kSteps; ++i) {
    const int action = static_cast<int>(rng.uniform_below(4));
    env.step(action);
    const auto taken = static_cast<int>(info_value(env, "last_action"));
    if (taken != action) {
      EXPECT_EQ(taken, previous);
      ++kept_previous;
    }
    previous = taken;
  }
  // P(taken != action) = 0.25 * 3/4; bound is about 6 standard deviations.
  EXPECT_NEAR(static_cast<double>(kept_previous) / kSteps, 0.1875, 0.017);
}

TEST(NoopReset, TakesBetweenOneAndNoopMaxSteps) {
  NoopReset env(std::make_unique<FakeEnv>(4, 4, 1000), 6);
  std::array<int, 7> seen{};
  for (std::uint64_t seed = 0; seed < 300; ++seed) {
    env.reset(seed);
    const auto steps = info_value(env, "step");
    ASSERT_GE(steps, 1);
    ASSERT_LE(steps, 6);
    ++seen[static_cast<std::size_t>(steps)];
  }
  for (int n = 1; n <= 6; ++n) EXPECT_GT(seen[static_cast<std::size_t>(n)], 20) << n;
}

TEST(EpisodicLife, LifeLossEndsTheAgentEpisodeButNotTheGame) {
  EpisodicLife env(std::make_unique<FakeEnv>(4, 4, 1000, 5));
  env.reset(0);
  for (int i = 0; i < 4; ++i) EXPECT_FALSE(env.step(0).terminal);
  const StepResult r = env.step(0);
  EXPECT_TRUE(r.terminal);
  EXPECT_TRUE(r.life_lost);
  env.reset(0);
  EXPECT_EQ(info_value(env, "step"), 6);  // continued with one no-op, not restarted
  EXPECT_EQ(info_value(env, "lives"), 2);
  for (int i = 0; i < 20 && info_value(env, "lives") > 0; ++i) (void)env.step(0);
  env.reset(0);
  EXPECT_EQ(info_value(env, "step"), 0);  // after game over, a real reset
}

TEST(TimeLimit, TruncatesAfterMaxSteps) {
  TimeLimit env(std::make_unique<FakeEnv>(4, 4, 1000), 3);
  env.reset(0);
  EXPECT_FALSE(env.step(0).terminal);
  EXPECT_FALSE(env.step(0).terminal);
  const StepResult r = env.step(0);
  EXPECT_TRUE(r.terminal);
  EXPECT_TRUE(r.truncated);
  EXPECT_EQ(env.spec().max_episode_steps, 3);
}

TEST(Preprocess, RejectsBadConfigurations) {
  PreprocessConfig bad;
  bad.frame_skip = 0;
  EXPECT_THROW((void)make_preprocessed(std::make_unique<FakeEnv>(), bad), Error);
  bad = {};
  bad.grayscale = false;
  EXPECT_THROW((void)make_preprocessed(std::make_unique<FakeEnv>(), bad), Error);
  bad = {};
  bad.width = 0;
  EXPECT_THROW((void)make_preprocessed(std::make_unique<FakeEnv>(), bad), Error);
  bad = {};
  bad.sticky_action_prob = 1.5;
  EXPECT_THROW((void)make_preprocessed(std::make_unique<FakeEnv>(), bad), Error);
  bad = {};
  bad.frame_stack = 0;
  EXPECT_THROW((void)make_preprocessed(std::make_unique<FakeEnv>(), bad), Error);
  bad = {};
  bad.width = -5;
  EXPECT_THROW((void)make_preprocessed(std::make_unique<FakeEnv>(), bad), Error);
  EXPECT_THROW((void)make_preprocessed(nullptr, {}), Error);
}

}  // namespace
}  // namespace xacktr::emu

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdio>

#include "expert_fixtures.h"
#include "xacktr/core/error.h"
#include "xacktr/expert/dataset_io.h"
#include "xacktr/expert/replay.h"

namespace xacktr::expert {
namespace {

using testing::fake_maker;
using testing::fake_meta;
using testing::record_fake;

TEST(ExpertReplay, FileReplayReproducesTheRecordedFramesExactly) {
  std::vector<std::vector<std::vector<std::uint8_t>>> recorded;
  const ExpertDataset d = record_fake(fake_meta(), 3, {20, 7, 60}, &recorded);
  const ExpertDataset back = decode_dataset(encode_dataset(d), "rt.xexp");
  std::size_t frames = 0;
  const ReplayReport report = verify_dataset(
      back, "rt.xexp",
      [&](std::size_t t, std::size_t obs, const emu::Env& env) {
        const auto bytes = env.frame().bytes();
        ASSERT_EQ(std::vector<std::uint8_t>(bytes.begin(), bytes.end()), recorded[t][obs]) << t << " " << obs;
        ++frames;
      },
      fake_maker());
  EXPECT_EQ(report.trajectories, 3U);
  EXPECT_EQ(report.steps, 77U);
  EXPECT_EQ(frames, 77U + 3U);
  // 20 steps at H=3: 0,3,...,18,20 -> 8; 7 -> 0,3,6,7 -> 4; 50 -> 0..48 (17) + 50 -> 18
  EXPECT_EQ(report.frame_hashes_checked, 8U + 4U + 18U);
  EXPECT_EQ(report.snapshots_checked, 3U + 1U + 7U);  // K=8: 0,8,16 / 0 / 0..48
}

TEST(ExpertReplay, DifferentFramesAreDetectedByHash) {
  const ExpertDataset d = record_fake(fake_meta(), 2, {30});
  const EnvMaker perturbed = [](std::string_view, const emu::EnvOptions&) -> std::unique_ptr<emu::Env> {
    return std::make_unique<testing::PerturbedFakeEnv>(10, 200);
  };
  try {
    (void)verify_dataset(d, "p.xexp", {}, perturbed);
    FAIL() << "mismatch not detected";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBadInput);
    const std::string m = e.what();
    EXPECT_NE(m.find("p.xexp"), std::string::npos) << m;
    // Raw step 10 is first seen in observation 3 (raw steps 9..12 at frame skip 4), a hashed index.
    EXPECT_NE(m.find("trajectory 0, step 3:"), std::string::npos) << m;
    EXPECT_NE(m.find("frame hash mismatch"), std::string::npos) << m;
  }
  // A perturbation after the last recorded raw step changes nothing that was recorded.
  const EnvMaker late = [](std::string_view, const emu::EnvOptions&) -> std::unique_ptr<emu::Env> {
    return std::make_unique<testing::PerturbedFakeEnv>(1000, 200);
  };
  EXPECT_NO_THROW((void)verify_dataset(d, "p.xexp", {}, late));
}

TEST(ExpertReplay, DivergingDynamicsAreDetected) {
  ExpertDataset d = record_fake(fake_meta(), 1, {30});
  // FakeEnv frames do not depend on actions; rewards do (1 per raw step of action 1).
  d.trajectories[0].actions[5] = d.trajectories[0].actions[5] == 1 ? 0 : 1;
  EXPECT_THROW((void)verify_dataset(d, "x.xexp", {}, fake_maker()), Error);
  d = record_fake(fake_meta(), 1, {30});
  d.trajectories[0].seed += 1;
  EXPECT_THROW((void)verify_dataset(d, "x.xexp", {}, fake_maker()), Error);
}

// A stored reward one bit off is reported with both values exactly (std::to_string printed
// "0.000000 differs from the stored 0.000000").
TEST(ExpertReplay, RewardMismatchPrintsTheValuesThatDiffer) {
  ExpertDataset d = record_fake(fake_meta(), 1, {30});
  float& stored = d.trajectories[0].rewards[2];
  const float replayed = stored;
  stored = std::nextafter(stored, 1.0F);
  try {
    (void)verify_dataset(d, "x.xexp", {}, fake_maker());
    FAIL() << "mismatch not detected";
  } catch (const Error& e) {
    const std::string m = e.what();
    char want[128];
    std::snprintf(want, sizeof want, "reward %.9g (bits 0x%08x) differs from the stored %.9g (bits 0x%08x)",
                  static_cast<double>(replayed), std::bit_cast<std::uint32_t>(replayed), static_cast<double>(stored),
                  std::bit_cast<std::uint32_t>(stored));
    EXPECT_NE(m.find(want), std::string::npos) << m;
  }
}

TEST(ExpertReplay, WrongContentOrPipelineIsRejectedBeforeReplay) {
  ExpertDataset d = record_fake(fake_meta(), 1, {10});
  d.meta.content_hash ^= 1;
  try {
    (void)verify_dataset(d, "c.xexp", {}, fake_maker());
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBadInput);
    EXPECT_NE(std::string(e.what()).find("content"), std::string::npos) << e.what();
  }
  d = record_fake(fake_meta(), 1, {10});
  d.meta.observation.width = 84;
  EXPECT_THROW((void)verify_dataset(d, "s.xexp", {}, fake_maker()), Error);
}

TEST(ExpertReplay, StatsCountStepsAndReturns) {
  const ExpertDataset d = record_fake(fake_meta(), 3, {20, 7, 60});
  const DatasetStats s = dataset_stats(d);
  EXPECT_EQ(s.trajectories, 3U);
  EXPECT_EQ(s.steps, 77U);
  EXPECT_EQ(s.min_length, 7U);
  EXPECT_EQ(s.max_length, 50U);
  EXPECT_EQ(s.terminal, 1U);
  double expected_total = 0;
  for (const auto& t : d.trajectories) {
    for (auto a : t.actions) expected_total += a == 1 ? 4.0 : 0.0;  // 1 per raw step of action 1, skip 4
  }
  EXPECT_DOUBLE_EQ(s.mean_return * 3, expected_total);
  EXPECT_NE(format_stats(s, true).find("trajectories: 3"), std::string::npos);
}

TEST(ExpertRecorder, RejectsMisuse) {
  Recorder r(fake_meta(), fake_maker());
  EXPECT_THROW(r.step(0), Error);
  r.begin_episode(1);
  EXPECT_THROW(r.keep(), Error);  // no steps
  r.begin_episode(1);
  EXPECT_THROW(r.step(4), Error);
  r.step(1);
  EXPECT_EQ(r.episode_steps(), 1U);
  r.discard();
  EXPECT_FALSE(r.in_episode());
  EXPECT_TRUE(r.dataset().trajectories.empty());
  r.begin_episode(2);
  while (!r.episode_over()) r.step(0);
  EXPECT_THROW(r.step(0), Error);
  EXPECT_EQ(r.keep(), 0U);
}

}  // namespace
}  // namespace xacktr::expert

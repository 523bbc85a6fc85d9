#include "xacktr/runtime/trainer.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <optional>

#include "room_env.h"
#include "trainer_fixtures.h"
#include "xacktr/core/error.h"
#include "xacktr/core/file_io.h"
#include "xacktr/core/format_header.h"
#include "xacktr/core/hash.h"
#include "xacktr/emu/wrapper.h"
#include "xacktr/nn/losses.h"
#include "xacktr/runtime/actor_pool.h"
#include "xacktr/runtime/milestone_log.h"
#include "xacktr/runtime/training_log.h"

namespace xacktr::runtime {
namespace {

TEST(Trainer, SynchronousRunIsIdenticalForEveryActorThreadCount) {
  auto c0 = small_config("threads0", kUpdates);
  c0.actor_threads = 0;
  auto c2 = small_config("threads3", kUpdates);
  c2.actor_threads = 3;
  const auto a = train(c0, true);
  const auto b = train(c2, true);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_TRUE(a == b);
  const auto rows = read_progress_csv(c0.out_dir / "progress.csv");
  ASSERT_EQ(rows.size(), static_cast<std::size_t>(kUpdates));
  EXPECT_EQ(rows.back().update, kUpdates);
  EXPECT_EQ(rows.back().frames, kUpdates * c0.frames_per_update());
  EXPECT_GT(rows.back().episodes, 0);
  double expert_loss = 0;
  for (const auto& r : rows) expert_loss += r.expert_loss;
  EXPECT_GT(expert_loss, 0.0);
  std::filesystem::remove_all(c0.out_dir);
  std::filesystem::remove_all(c2.out_dir);
}

// The inference thread's forwards serve the synchronous learner: the same parameters, bit for bit,
// as when the learner forwards the rollout itself (with and without the expert term).
TEST(Trainer, SharedRolloutForwardChangesNoBit) {
  for (const bool expert : {true, false}) {
    SCOPED_TRACE(expert ? "with the expert" : "without");
    const auto shared_config = small_config("shared-forward", kUpdates);
    const auto own_config = small_config("own-forward", kUpdates);
    Trainer shared(shared_config, fake_hooks(expert), false);
    TrainerHooks own_hooks = fake_hooks(expert);
    own_hooks.share_rollout_forward = false;
    Trainer own(own_config, std::move(own_hooks), false);
    (void)shared.run();
    (void)own.run();
    const auto a = shared.params();
    const auto b = own.params();
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(float)), 0);
    EXPECT_EQ(shared.time_breakdown().shared_forwards, kUpdates);
    EXPECT_EQ(own.time_breakdown().shared_forwards, 0);
    std::filesystem::remove_all(shared_config.out_dir);
    std::filesystem::remove_all(own_config.out_dir);
  }
}

TEST(Trainer, ResumeFromCheckpointContinuesBitForBit) {
  const auto straight_config = small_config("straight", kUpdates);
  const auto straight = train(straight_config, true);
  auto first = small_config("resumed", kUpdates / 2);
  (void)train(first, true);
  ASSERT_TRUE(std::filesystem::exists(first.out_dir / "checkpoint.xckpt"));
  // A killed run logs past its checkpoint: the resume drops those rows and logs each update once.
  std::ofstream(first.out_dir / "progress.csv", std::ios::app) << kUpdates / 2 + 1 << ",0,0,0,0,0,0,0,0,0,0,0,0\n";
  auto second = small_config("resumed-second", kUpdates);
  second.out_dir = first.out_dir;
  const auto resumed = train(second, true, /*resume=*/true);
  EXPECT_TRUE(resumed == straight);
  const auto rows = read_progress_csv(second.out_dir / "progress.csv");
  ASSERT_EQ(rows.size(), static_cast<std::size_t>(kUpdates));
  for (std::size_t i = 0; i < rows.size(); ++i) EXPECT_EQ(rows[i].update, static_cast<std::int64_t>(i) + 1);
  std::filesystem::remove_all(straight_config.out_dir);
  std::filesystem::remove_all(first.out_dir);
}

// A TRUN version 4 checkpoint (no per-env start milestones at the end) still resumes bit for bit.
TEST(Trainer, AVersion4CheckpointResumesWithoutStartMilestones) {
  const auto straight_config = small_config("v4-straight", kUpdates);
  const auto straight = train(straight_config, true);
  auto first = small_config("v4-resumed", kUpdates / 2);
  (void)train(first, true);
  const auto path = first.out_dir / "checkpoint.xckpt";
  const std::vector<std::uint8_t> v5 = read_file(path);
  const OpenedFormat opened = open_format(v5, "checkpoint", {.kind = "TRUN", .version = 5});
  const std::size_t tail = static_cast<std::size_t>(first.num_envs) * sizeof(std::uint32_t);
  std::vector<std::uint8_t> v4;
  const std::size_t at = begin_format(v4, "TRUN", 4, opened.header.content_hash);
  v4.insert(v4.end(), opened.payload.begin(), opened.payload.end() - static_cast<std::ptrdiff_t>(tail));
  finish_format(v4, at);
  write_file_atomic(path, v4);
  auto second = small_config("v4-resumed-second", kUpdates);
  second.out_dir = first.out_dir;
  EXPECT_TRUE(train(second, true, /*resume=*/true) == straight);
  std::filesystem::remove_all(straight_config.out_dir);
  std::filesystem::remove_all(first.out_dir);
}

// Env i: episodes of 17 + 2i raw steps (9..12 agent steps at frame skip 2, so they straddle the
// rollouts of 5 and the checkpoint) that walk rooms 0..7, 3 raw steps each.
TrainerHooks room_hooks(std::vector<EpisodeRecord>* episodes) {
  TrainerHooks hooks;
  hooks.make_core_env = [](int i) {
    return std::make_unique<testing::RoomEnv>(testing::RoomEnv::cycle(3, 8, 40), 17 + 2 * i, 36, 36);
  };
  hooks.on_episode = [episodes](const EpisodeRecord& e) { episodes->push_back(e); };
  return hooks;
}

void expect_same_episodes(const std::vector<EpisodeRecord>& a, const std::vector<EpisodeRecord>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    SCOPED_TRACE("episode " + std::to_string(i));
    EXPECT_EQ(a[i].env_index, b[i].env_index);
    EXPECT_EQ(a[i].episode_index, b[i].episode_index);
    EXPECT_EQ(a[i].episode_return, b[i].episode_return);
    EXPECT_EQ(a[i].length_steps, b[i].length_steps);
    EXPECT_EQ(a[i].cells_visited, b[i].cells_visited);
    EXPECT_EQ(a[i].frames, b[i].frames);
    EXPECT_EQ(a[i].milestones, b[i].milestones);
  }
}

// The first episode of `episodes` with milestone bit `m`, as milestones.csv must record it.
std::optional<MilestoneRow> first_with(const std::vector<EpisodeRecord>& episodes, unsigned m, const char* name) {
  for (std::size_t i = 0; i < episodes.size(); ++i) {
    if ((episodes[i].milestones >> m & 1U) != 0) {
      return MilestoneRow{.update = 0,
                          .frames = episodes[i].frames,
                          .episodes = static_cast<std::int64_t>(i) + 1,
                          .milestone = name,
                          .episode_return = episodes[i].episode_return};
    }
  }
  return std::nullopt;
}

TEST(Trainer, EpisodesReportRoomsAndFramesAndResumeKeepsThemIdentical) {
  std::vector<EpisodeRecord> straight;
  auto straight_config = small_config("rooms-straight", kUpdates);
  {
    Trainer t(straight_config, room_hooks(&straight));
    (void)t.run();
  }
  ASSERT_FALSE(straight.empty());
  const std::int64_t per_step = straight_config.num_envs * straight_config.preprocess.frame_skip;
  std::vector<std::int64_t> steps_done(static_cast<std::size_t>(straight_config.num_envs), 0);
  for (const auto& e : straight) {
    // Raw length L = 17 + 2i; the rooms seen are 0..L/3 (every room spans 3 raw steps, the frame
    // skip samples every second one and the last).
    const int raw_length = 17 + 2 * e.env_index;
    EXPECT_EQ(e.cells_visited, std::min(raw_length / 3 + 1, 8)) << e.env_index;
    EXPECT_EQ(e.length_steps, (raw_length + 1) / 2);
    auto& done = steps_done[static_cast<std::size_t>(e.env_index)];
    done += e.length_steps;
    EXPECT_EQ(e.frames, done * per_step) << "the run's frame counter at the episode's last step";
    // Room r is entered at raw step 3r: room 6 by envs 1.. (L >= 18), room 7 by envs 2.. (L >= 21).
    EXPECT_EQ(e.milestones, (raw_length >= 18 ? 1U : 0U) | (raw_length >= 21 ? 2U : 0U)) << e.env_index;
  }
  const auto firsts = read_milestones_csv(straight_config.out_dir / "milestones.csv");
  ASSERT_EQ(firsts.size(), 2U);
  for (unsigned m = 0; m < 2; ++m) {
    auto expected = first_with(straight, m, m == 0 ? "room_6" : "room_7");
    ASSERT_TRUE(expected.has_value());
    expected->update = firsts[m].update;  // checked against the frames below
    EXPECT_EQ(firsts[m], *expected);
    EXPECT_EQ(firsts[m].update, (firsts[m].frames - 1) / (per_step * straight_config.rollout_steps) + 1)
        << "the update whose rollout the episode ended in";
  }

  std::vector<EpisodeRecord> resumed;
  auto first = small_config("rooms-resumed", kUpdates / 2);
  {
    Trainer t(first, room_hooks(&resumed));
    (void)t.run();
  }
  auto second = small_config("rooms-resumed-second", kUpdates);
  second.out_dir = first.out_dir;
  {
    Trainer t(second, room_hooks(&resumed), /*resume=*/true);
    (void)t.run();
  }
  expect_same_episodes(resumed, straight);
  EXPECT_EQ(read_milestones_csv(first.out_dir / "milestones.csv"), firsts);
  std::filesystem::remove_all(straight_config.out_dir);
  std::filesystem::remove_all(first.out_dir);
}

// Trains a 1-update run, lets `damage` change its checkpoint's bytes, and expects resuming to fail
// with kBadInput naming the file and containing `problem`.
void expect_resume_rejected(const std::string& name, const std::function<void(std::vector<std::uint8_t>&)>& damage,
                            const std::string& problem) {
  auto c = small_config(name, 1);
  (void)train(c, false);
  const auto path = c.out_dir / "checkpoint.xckpt";
  auto bytes = read_file(path);
  damage(bytes);
  write_file_atomic(path, bytes);
  try {
    Trainer t(c, fake_hooks(false), true);
    ADD_FAILURE() << name << ": checkpoint resumed";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBadInput);
    const std::string what = e.what();
    EXPECT_NE(what.find("checkpoint.xckpt"), std::string::npos) << what;
    EXPECT_NE(what.find(problem), std::string::npos) << what;
  }
  std::filesystem::remove_all(c.out_dir);
}

// A version-1 checkpoint (before the visit counts) is refused with the file and the version.
TEST(Trainer, OldCheckpointVersionIsRejectedByResumeNamingTheFile) {
  expect_resume_rejected(
      "old-version",
      [](std::vector<std::uint8_t>& bytes) {
        const std::uint32_t v1 = 1;
        std::memcpy(bytes.data() + 8, &v1, sizeof v1);  // header: version at offset 8, outside the checksum
      },
      "TRUN version 1");
}

TEST(Trainer, DamagedCheckpointIsRejectedWithTheFileName) {
  expect_resume_rejected(
      "damaged", [](std::vector<std::uint8_t>& bytes) { bytes[bytes.size() / 2] ^= 0x40; }, "");
}

// The damage is found before the trainer builds its envs: only the probe env is made.
TEST(Trainer, DamagedCheckpointIsRejectedBeforeTheEnvsAreBuilt) {
  auto c = small_config("damaged-early", 1);
  (void)train(c, false);
  const auto path = c.out_dir / "checkpoint.xckpt";
  auto bytes = read_file(path);
  bytes[bytes.size() / 2] ^= 0x40;
  write_file_atomic(path, bytes);
  auto made = std::make_shared<int>(0);
  TrainerHooks hooks = fake_hooks(false);
  hooks.make_core_env = [made](int i) -> std::unique_ptr<emu::Env> {
    ++*made;
    return std::make_unique<testing::FakeEnv>(36, 36, 17 + 3 * i, 0, 4, 1);
  };
  EXPECT_THROW(Trainer(c, std::move(hooks), /*resume=*/true), Error);
  EXPECT_EQ(*made, 1);
  std::filesystem::remove_all(c.out_dir);
}

// A checkpoint whose checksum is valid but whose counters are not (an update count of -1) is
// refused naming the field: the checksum is recomputed after the edit.
TEST(Trainer, CheckpointCountersAreRangeCheckedOnResume) {
  expect_resume_rejected(
      "negative-update",
      [](std::vector<std::uint8_t>& bytes) {
        // After 1 update of small_config: update 1, then frames 40.
        std::vector<std::uint8_t> pattern(16);
        const std::int64_t one = 1, forty = 40, minus_one = -1;
        std::memcpy(pattern.data(), &one, 8);
        std::memcpy(pattern.data() + 8, &forty, 8);
        const auto at = std::search(bytes.begin() + 40, bytes.end(), pattern.begin(), pattern.end());
        ASSERT_NE(at, bytes.end());
        std::memcpy(&*at, &minus_one, 8);
        const std::uint64_t sum = hash64(std::span(bytes).subspan(40));
        std::memcpy(bytes.data() + 32, &sum, 8);
      },
      "update count out of range: -1");
}

// Fraction of synthetic expert observations on which the policy's most probable action is the
// expert's.
double expert_agreement(std::span<const float> params, int fc_units) {
  nn::Architecture arch = nn::Architecture::paper(4);
  arch.in_height = 36;
  arch.in_width = 36;
  arch.fc_units = fc_units;
  nn::Network net(arch);
  net.set_params(params);
  SyntheticExpertSource source(emu::FrameSpec{36, 36, 4, emu::PixelLayout::kPlanar}, 4, 1000);
  expert::ExpertBatch batch;
  Rng rng(99);
  source.next(200, rng, batch);
  nn::Workspace ws(net.layout(), 200, nn::WorkspaceMode::kInference);
  net.forward(ws, batch.observations, 200);
  std::vector<std::int32_t> greedy(200);
  nn::greedy_actions<float>(ws.logits(), greedy);
  int agree = 0;
  for (std::size_t i = 0; i < 200; ++i) agree += greedy[i] == batch.actions[i] ? 1 : 0;
  return agree / 200.0;
}

// A learning-quality test of 50 updates: too slow under TSan, and its threading is exactly that
// of the tests above, which do run there.
TEST(Trainer, ExpertGradientTeachesTheExpertActionsNotUnderTsan) {
  // The same run with and without the expert term (lambda 1 vs 0), in an env without rewards:
  // only the former learns the synthetic expert's observation -> action mapping.
  auto with = small_config("imitate", 25);
  with.expert_advantage = nn::ExpertAdvantage::kSimple;
  with.expert_batch = 32;
  with.kfac.kl_clip = 0.05F;  // a short run: allow larger steps than the paper's 0.001
  auto without = with;
  without.out_dir = temp_run("no-imitate");
  without.expert_coef = 0.0F;
  const double learned = expert_agreement(train(with, true, false, -1), with.fc_units);
  const double baseline = expert_agreement(train(without, true, false, -1), with.fc_units);
  EXPECT_GT(learned, 0.6);
  EXPECT_GT(learned, baseline + 0.2);
  std::filesystem::remove_all(with.out_dir);
  std::filesystem::remove_all(without.out_dir);
}

}  // namespace
}  // namespace xacktr::runtime

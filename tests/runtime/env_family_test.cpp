// A new environment family plugs in by registering it (emu/registry.h) and nothing else: a
// test-only family, made by name through make_env as `xacktr train --env` does (no make_core_env
// hook), trains, checkpoints, evaluates and reports its rooms and milestones, with nothing above
// emu/ knowing it (docs/CONTRIBUTING.md "How to add an environment family").
#include <gtest/gtest.h>

#include <filesystem>

#include "room_env.h"
#include "trainer_fixtures.h"
#include "xacktr/emu/registry.h"
#include "xacktr/runtime/milestone_log.h"
#include "xacktr/runtime/training_log.h"

namespace xacktr::runtime {
namespace {

// "test-rooms:<length>": a RoomEnv walking rooms 0..7 (one raw step each) for <length> raw steps.
void register_test_rooms() {
  static const bool once = [] {
    emu::register_env_family({.prefix = "test-rooms",
                              .description = "test-only scripted rooms (tests/runtime/room_env.h)",
                              .examples = {"test-rooms:9"},
                              .factory = [](std::string_view rest, const emu::EnvOptions&) {
                                const int length = std::stoi(std::string(rest));
                                return std::make_unique<testing::RoomEnv>(testing::RoomEnv::cycle(1, 8, 40), length, 36,
                                                                          36);
                              }});
    return true;
  }();
  (void)once;
}

TEST(EnvFamily, ARegisteredFamilyTrainsThroughMakeEnvAlone) {
  register_test_rooms();
  TrainConfig c = small_config("env-family", 2);
  c.env = "test-rooms:9";
  c.eval_interval_updates = 2;
  c.eval_episodes = 2;
  std::vector<EpisodeRecord> episodes;
  TrainerHooks hooks;  // no make_core_env: the envs come from make_env(c.env)
  hooks.on_episode = [&](const EpisodeRecord& e) { episodes.push_back(e); };
  {
    Trainer trainer(c, std::move(hooks));
    const TrainProgress p = trainer.run();
    EXPECT_EQ(p.update, 2);
    EXPECT_FALSE(p.interrupted);
  }
  EXPECT_TRUE(std::filesystem::exists(c.out_dir / "checkpoint.xckpt"));
  ASSERT_FALSE(episodes.empty());
  for (const auto& e : episodes) {
    // Visits are sampled per agent step (frame skip 2: raw steps 0, 2, 4, 6, 8 and the last, 9),
    // milestones from the info after the last step, which every raw step updates.
    EXPECT_EQ(e.cells_visited, 5);
    EXPECT_EQ(e.milestones, 0b11U) << "rooms 6 and 7 both reached";
  }
  const auto firsts = read_milestones_csv(c.out_dir / "milestones.csv");
  ASSERT_EQ(firsts.size(), 2U);
  EXPECT_EQ(firsts[0].milestone, "room_6");
  EXPECT_EQ(firsts[1].milestone, "room_7");
  EXPECT_EQ(read_eval_csv(c.out_dir / "eval.csv").size(), 1U) << "the evaluation made its envs by name too";
  std::filesystem::remove_all(c.out_dir);
}

}  // namespace
}  // namespace xacktr::runtime

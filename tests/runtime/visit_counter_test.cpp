#include "xacktr/runtime/visit_counter.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "fake_env.h"
#include "room_env.h"
#include "xacktr/core/error.h"
#include "xacktr/emu/maze_env.h"
#include "xacktr/emu/preprocess.h"
#include "xacktr/emu/registry.h"
#include "xacktr/emu/wrapper.h"
#include "xacktr/runtime/actor_pool.h"

namespace xacktr::runtime {
namespace {

using testing::RoomEnv;

std::vector<std::unique_ptr<emu::Env>> room_envs(const std::vector<std::vector<int>>& scripts, int length) {
  std::vector<std::unique_ptr<emu::Env>> envs;
  for (const auto& s : scripts) envs.push_back(std::make_unique<RoomEnv>(s, length));
  return envs;
}

TEST(VisitCounter, CountsTheDistinctRoomsOfTheScript) {
  RoomEnv env({4, 4, 9, 0, 9, 4, 2, 2}, 100);
  VisitCounter visits(env);
  EXPECT_EQ(visits.kind(), VisitKind::kRooms);
  EXPECT_EQ(visits.key_space(), VisitCounter::kMaxRoomKeys);
  visits.clear();
  visits.visit(env);
  EXPECT_EQ(visits.count(), 1);
  std::vector<int> counts;
  for (int s = 0; s < 7; ++s) {
    (void)env.step(0);
    visits.visit(env);
    counts.push_back(visits.count());
  }
  // Rooms after steps 1..7: 4 9 0 9 4 2 2.
  EXPECT_EQ(counts, (std::vector<int>{1, 2, 3, 3, 3, 4, 4}));
  EXPECT_EQ(visits.keys(), (std::vector<std::uint32_t>{0, 2, 4, 9}));
  visits.clear();
  EXPECT_EQ(visits.count(), 0);
  EXPECT_TRUE(visits.keys().empty());
}

TEST(VisitCounter, RoomsOutsideTheKeyRangeAreNotCounted) {
  RoomEnv env({-1, 5000, 3}, 100);
  VisitCounter visits(env);
  for (int s = 0; s < 3; ++s) {
    visits.visit(env);
    (void)env.step(0);
  }
  EXPECT_EQ(visits.count(), 1);
}

TEST(VisitCounter, AnEnvWithoutRoomsCountsNothing) {
  testing::FakeEnv env;
  VisitCounter visits(env);
  EXPECT_EQ(visits.kind(), VisitKind::kNone);
  visits.visit(env);
  EXPECT_EQ(visits.count(), 0);
  EXPECT_THROW(visits.set_keys(std::vector<std::uint32_t>{0}), Error);
}

TEST(VisitCounter, MazeCountsFloorGridCellsAlsoUnderThePreprocessing) {
  auto env = emu::make_preprocessed(emu::make_env("maze:my-way-home"), emu::PreprocessConfig{});
  VisitCounter visits(*env);
  ASSERT_EQ(visits.kind(), VisitKind::kGridCells);
  emu::Env* core = env.get();
  while (auto* w = dynamic_cast<emu::EnvWrapper*>(core)) core = &w->inner();
  auto& maze = dynamic_cast<emu::MazeEnv&>(*core);
  const emu::MazeLevel& level = maze.level();
  EXPECT_EQ(visits.key_space(), static_cast<std::uint32_t>(level.width * level.height));
  const auto room1 = level.room_cells(1);
  const auto room2 = level.room_cells(2);
  ASSERT_GE(room1.size(), 2U);
  auto stand_in = [&](const emu::MazeCellPos& c, double fx, double fy) {
    maze.set_pose({(c.cx + fx) * emu::kMazeCellUnits, (c.cy + fy) * emu::kMazeCellUnits, 0});
    visits.visit(*env);
  };
  visits.clear();
  stand_in(room1[0], 0.5, 0.5);
  stand_in(room1[0], 0.4, 0.6);  // the same cell again
  stand_in(room1[1], 0.5, 0.5);
  stand_in(room2[0], 0.5, 0.4);
  stand_in(room1[1], 0.6, 0.5);
  EXPECT_EQ(visits.count(), 3);
  const auto key = [&](const emu::MazeCellPos& c) { return static_cast<std::uint32_t>(c.cy * level.width + c.cx); };
  std::vector<std::uint32_t> expected = {key(room1[0]), key(room1[1]), key(room2[0])};
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(visits.keys(), expected);
}

TEST(VisitCounter, SetKeysValidatesBeforeChangingAnything) {
  RoomEnv env({1, 2, 3}, 10);
  VisitCounter visits(env);
  visits.set_keys(std::vector<std::uint32_t>{1, 7});
  EXPECT_EQ(visits.count(), 2);
  EXPECT_THROW(visits.set_keys(std::vector<std::uint32_t>{3, 3}), Error);
  EXPECT_THROW(visits.set_keys(std::vector<std::uint32_t>{VisitCounter::kMaxRoomKeys}), Error);
  EXPECT_EQ(visits.keys(), (std::vector<std::uint32_t>{1, 7}));
  visits.visit(env);  // room 1: already there
  EXPECT_EQ(visits.count(), 2);
}

// The pool counts each episode's rooms from its first observation (after reset) to its last step,
// per env, the same for every thread count.
TEST(ActorPool, EpisodeRecordsCarryTheExactRoomCount) {
  // Env 0: 6-step episodes over rooms 0 0 5 5 1 5 0 -> {0, 1, 5} = 3. Env 1: 4-step episodes over
  // 7 8 9 10 11 -> 5. Env 2: 6-step episodes that never leave room 2 -> 1.
  const std::vector<std::vector<int>> scripts = {{0, 0, 5, 5, 1, 5, 0}, {7, 8, 9, 10, 11}, {2}};
  const std::vector<int> lengths = {6, 4, 6};
  for (int threads : {0, 2}) {
    std::vector<std::unique_ptr<emu::Env>> envs;
    for (std::size_t i = 0; i < scripts.size(); ++i) envs.push_back(std::make_unique<RoomEnv>(scripts[i], lengths[i]));
    ActorPool pool(std::move(envs), {.threads = threads, .seed = 3});
    std::vector<int> actions(3, 0);
    std::vector<EpisodeRecord> records;
    for (int s = 0; s < 12; ++s) {
      pool.step(actions);
      for (const auto& e : pool.take_finished_episodes()) records.push_back(e);
    }
    ASSERT_EQ(records.size(), 7U) << threads;  // env 0: 2, env 1: 3, env 2: 2
    for (const auto& e : records) {
      SCOPED_TRACE("threads " + std::to_string(threads) + " env " + std::to_string(e.env_index));
      const int expected[] = {3, 5, 1};
      EXPECT_EQ(e.cells_visited, expected[e.env_index]);
      EXPECT_EQ(e.frames, 0);  // the trainer's to fill in
    }
  }
}

TEST(ActorPool, CountersCarryTheVisitedRoomsOfTheRunningEpisode) {
  ActorPool pool(room_envs({{3, 4, 5, 6, 7, 8}}, 5), {.threads = 1, .seed = 2});
  std::vector<int> actions = {0};
  pool.step(actions);
  pool.step(actions);  // rooms 3, 4, 5 so far
  auto counters = pool.counters();
  ASSERT_EQ(counters.size(), 1U);
  EXPECT_EQ(counters[0].visited, (std::vector<std::uint32_t>{3, 4, 5}));
  EXPECT_EQ(counters[0].episode_length, 2);

  // A second pool, restored to that point (env snapshot + counters), ends the episode with the
  // same count as the first: rooms 3..8 = 6.
  ActorPool copy(room_envs({{3, 4, 5, 6, 7, 8}}, 5), {.threads = 0, .seed = 2});
  copy.env(0).restore(pool.env(0).snapshot());
  auto bad = counters;
  bad[0].visited = {5, 4};
  EXPECT_THROW(copy.set_counters(bad), Error);
  EXPECT_EQ(copy.counters()[0].visited, (std::vector<std::uint32_t>{3}));  // unchanged
  EXPECT_EQ(copy.counters()[0].episode_length, 0);
  copy.set_counters(counters);
  for (ActorPool* p : {&pool, &copy}) {
    for (int s = 0; s < 3; ++s) p->step(actions);
    const auto episodes = p->take_finished_episodes();
    ASSERT_EQ(episodes.size(), 1U);
    EXPECT_EQ(episodes[0].cells_visited, 6);
    EXPECT_EQ(episodes[0].length_steps, 5);
  }
}

}  // namespace
}  // namespace xacktr::runtime

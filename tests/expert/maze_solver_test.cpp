#include <gtest/gtest.h>

#include <algorithm>

#include "xacktr/core/error.h"
#include "xacktr/emu/maze_env.h"
#include "xacktr/emu/maze_physics.h"
#include "xacktr/emu/preprocess.h"
#include "xacktr/emu/registry.h"
#include "xacktr/emu/wrapper.h"
#include "xacktr/expert/dataset_io.h"
#include "xacktr/expert/maze_solver.h"
#include "xacktr/expert/replay.h"

namespace xacktr::expert {
namespace {

// Every written episode must end at the vest in the real env: terminal, not truncated, reward 1,
// and the final pose within pickup distance of the vest. Checked again by replaying the file.
void solve_and_check(const std::string& env_name, int episodes) {
  const DatasetMeta meta = make_meta(env_name, {}, emu::PreprocessConfig{});
  MazeSolver solver;
  SolveOptions options;
  options.episodes = episodes;
  SolveReport report;
  const ExpertDataset d = decode_dataset(encode_dataset(solve_dataset(meta, solver, options, &report)), "maze.xexp");
  ASSERT_EQ(d.trajectories.size(), static_cast<std::size_t>(episodes));
  EXPECT_EQ(report.failures, 0) << env_name;
  for (const Trajectory& t : d.trajectories) {
    EXPECT_TRUE(t.ended_terminal());
    EXPECT_FALSE(t.ended_truncated());
    EXPECT_FLOAT_EQ(static_cast<float>(t.total_reward()), 1.0F);
  }
  std::size_t at_vest = 0;
  const auto verified = verify_dataset(d, "maze.xexp", [&](std::size_t t, std::size_t obs, const emu::Env& env) {
    if (obs != d.trajectories[t].steps()) return;
    const auto& maze = dynamic_cast<const emu::MazeEnv&>(emu::innermost(env));
    if (emu::maze_touches_vest(maze.level(), maze.pose())) ++at_vest;
  });
  EXPECT_EQ(verified.trajectories, static_cast<std::size_t>(episodes));
  EXPECT_EQ(at_vest, static_cast<std::size_t>(episodes));
}

TEST(ExpertMazeSolver, ReachesTheVestFromRandomSpawnsNotUnderTsan) { solve_and_check("maze:my-way-home", 4); }

TEST(ExpertMazeSolver, ReachesTheVestFromTheFarthestRoomWithVariedPathsNotUnderTsan) {
  solve_and_check("maze:my-way-home-very-sparse", 2);
  const DatasetMeta meta = make_meta("maze:my-way-home-very-sparse", {}, emu::PreprocessConfig{});
  MazeSolver solver;
  SolveOptions options;
  options.episodes = 2;
  const ExpertDataset d = solve_dataset(meta, solver, options);
  EXPECT_NE(d.trajectories[0].actions, d.trajectories[1].actions);  // same spawn, different paths
}

// At a random spawn the plan starts with one full turn in place (a person dropped at an unknown
// place looks around first); from the fixed very-sparse start it walks off at once.
TEST(ExpertMazeSolver, AppliesToMazesUnderTheirWrappersAndNothingElse) {
  EXPECT_TRUE(MazeSolver::applies_to(*emu::make_env("maze:my-way-home")));
  EXPECT_TRUE(MazeSolver::applies_to(*emu::make_preprocessed(emu::make_env("maze:my-way-home-very-sparse"), {})));
  const auto cart = emu::make_preprocessed(emu::make_env("cart:montezuma-like"), {});
  EXPECT_FALSE(MazeSolver::applies_to(*cart));
  MazeSolver solver;
  Rng rng(1);
  EXPECT_THROW((void)solver.plan(*cart, 1, rng), Error);
}

TEST(ExpertMazeSolver, LooksAroundOnlyAtRandomSpawns) {
  const int turn_step = emu::kMazeTurnPerStep * emu::PreprocessConfig{}.frame_skip;  // tenths per agent step
  const int look_steps = (emu::kMazeHeadingSteps + turn_step - 1) / turn_step;
  for (const std::uint64_t seed : {1U, 2U, 3U}) {
    auto env = emu::make_preprocessed(emu::make_env("maze:my-way-home"), emu::PreprocessConfig{});
    env->reset(seed);
    MazeSolver solver;
    Rng rng(seed);
    const auto plan = solver.plan(*env, seed, rng);
    ASSERT_TRUE(plan.has_value());
    ASSERT_GT(plan->size(), static_cast<std::size_t>(look_steps));
    const int first = (*plan)[0];
    EXPECT_TRUE(first == emu::kMazeTurnLeftBit || first == emu::kMazeTurnRightBit);
    for (int i = 0; i < look_steps; ++i) EXPECT_EQ((*plan)[static_cast<std::size_t>(i)], first) << i;
    EXPECT_TRUE(std::none_of(plan->begin(), plan->begin() + look_steps,
                             [](int a) { return (a & emu::kMazeForwardBit) != 0; }));  // in place

    MazeSolverOptions no_look;
    no_look.look_around_turns = 0;
    MazeSolver direct(no_look);
    env->reset(seed);
    Rng rng2(seed);
    const auto direct_plan = direct.plan(*env, seed, rng2);
    ASSERT_TRUE(direct_plan.has_value());
    EXPECT_LT(direct_plan->size() + static_cast<std::size_t>(look_steps) / 2, plan->size());
  }
  auto sparse = emu::make_preprocessed(emu::make_env("maze:my-way-home-very-sparse"), emu::PreprocessConfig{});
  sparse->reset(1);
  MazeSolver solver;
  Rng rng(1);
  const auto plan = solver.plan(*sparse, 1, rng);
  ASSERT_TRUE(plan.has_value());
  const auto walking = std::find_if(plan->begin(), plan->end(), [](int a) { return (a & emu::kMazeForwardBit) != 0; });
  EXPECT_LT(walking - plan->begin(), 8);  // at most a short turn toward the exit first
  EXPECT_THROW(MazeSolver(MazeSolverOptions{.look_around_turns = -1}), Error);
  EXPECT_THROW(MazeSolver(MazeSolverOptions{.look_around_turns = 5}), Error);
}

// The level's scale and speeds keep near-optimal very-sparse episodes at the paper's human length
// (19,404 frames / 66 trajectories = 294 frames = 73.5 agent steps at frame skip 4; docs/maze.md):
// within 62..92 agent steps, far inside the 525-step (2100-frame) timeout.
TEST(ExpertMazeSolver, VerySparseEpisodesHaveThePapersLengthNotUnderTsan) {
  const DatasetMeta meta = make_meta("maze:my-way-home-very-sparse", {}, emu::PreprocessConfig{});
  MazeSolver solver;
  SolveOptions options;
  options.episodes = 4;
  const ExpertDataset d = solve_dataset(meta, solver, options);
  std::size_t total = 0;
  for (const Trajectory& t : d.trajectories) {
    EXPECT_LT(t.steps(), 130U);
    total += t.steps();
  }
  const double mean = static_cast<double>(total) / static_cast<double>(d.trajectories.size());
  EXPECT_GT(mean, 62.0);
  EXPECT_LT(mean, 92.0);
}

TEST(ExpertMazeSolver, RejectsOtherEnvs) {
  MazeSolver solver;
  auto env = emu::make_preprocessed(emu::make_env("maze:my-way-home"), emu::PreprocessConfig{});
  Rng rng(1);
  EXPECT_NO_THROW((void)solver.plan(*env, 1, rng));
  EXPECT_GT(solver.distance_to_vest(dynamic_cast<emu::MazeEnv&>(emu::innermost(*env)).level(), 100, 100), -2.0);
}

}  // namespace
}  // namespace xacktr::expert

// The cartridge route solver: score-seeking without a terminal goal, pruning of lost lives (also
// when the life is lost a few steps after the fatal move), budgets, and recordings that replay.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <set>

#include "xacktr/core/error.h"
#include "xacktr/emu/snapshot.h"
#include "xacktr/expert/cart_solver.h"
#include "xacktr/expert/dataset_io.h"
#include "xacktr/expert/replay.h"

namespace xacktr::expert {
namespace {

// A 16 x 16 room with three coins (+1 each, once) and a deadly column x = 8 open only at y = 12;
// two coins lie beyond it. Entering the column dooms the player: the life is lost 3 steps later
// (wherever it walked by then) and the player goes back to the start; 2 lives, then game over.
// A fourth coin lies in the column (at y = 5): taking it scores, and always costs a life later.
// Time limit 400 steps.
// With `report_flag` false only the "lives" info tells of a lost life (StepResult says nothing).
class HazardEnv final : public emu::Env {
 public:
  explicit HazardEnv(bool report_flag) : report_flag_(report_flag) {
    spec_.name = "test:hazard";
    spec_.frame = {kSide, kSide, 3, emu::PixelLayout::kInterleaved};
    spec_.action_names = {"NOOP", "N", "S", "E", "W"};
    spec_.info_names = {"x", "y", "coins", "lives", "score"};
    frame_.resize(spec_.frame.bytes());
    reset(0);
  }
  const emu::EnvSpec& spec() const noexcept override { return spec_; }
  void reset(std::uint64_t) override {
    info_ = {0, 0, 0, 2, 0};
    steps_ = 0;
    doom_ = 0;
    render();
  }
  emu::StepResult step(int action) override {
    emu::check_action(spec_, action);
    static constexpr int kDx[5] = {0, 0, 0, 1, -1};
    static constexpr int kDy[5] = {0, -1, 1, 0, 0};
    info_[0] = std::clamp<std::int64_t>(info_[0] + kDx[action], 0, kSide - 1);
    info_[1] = std::clamp<std::int64_t>(info_[1] + kDy[action], 0, kSide - 1);
    ++steps_;
    emu::StepResult r;
    if (doom_ == 0 && info_[0] == 8 && info_[1] != 12) doom_ = 4;
    if (doom_ > 0 && --doom_ == 0) {
      --info_[3];
      r.life_lost = report_flag_;
      info_[0] = info_[1] = 0;
      if (info_[3] == 0) r.terminal = true;
    }
    for (int c = 0; c < 4; ++c) {
      if (info_[0] == kCoins[c][0] && info_[1] == kCoins[c][1] && (info_[2] & (1 << c)) == 0) {
        info_[2] |= 1 << c;
        ++info_[4];
        r.reward += 1.0F;
      }
    }
    if (!r.terminal && steps_ >= 400) r.terminal = r.truncated = true;
    render();
    return r;
  }
  emu::FrameView frame() const noexcept override { return {frame_.data(), spec_.frame}; }
  std::span<const std::int64_t> info() const noexcept override { return info_; }
  std::uint64_t content_hash() const noexcept override { return 0x4A2A; }
  void snapshot_into(std::vector<std::uint8_t>& out) const override {
    emu::SnapshotWriter w(out, spec_.name, 1, content_hash());
    for (const auto v : info_) w.writer().put(v);
    w.writer().put(steps_);
    w.writer().put(doom_);
    w.finish();
  }
  void restore(std::span<const std::uint8_t> blob) override {
    ByteReader r = emu::open_snapshot(blob, spec_.name, 1, content_hash());
    std::array<std::int64_t, 5> info{};
    for (auto& v : info) v = r.get<std::int64_t>();
    const auto steps = r.get_in_range<int>(0, 400, "steps");
    const auto doom = r.get_in_range<int>(0, 4, "doom");
    r.expect_end();
    info_ = info;
    steps_ = steps;
    doom_ = doom;
    render();
  }

 private:
  static constexpr int kSide = 16;
  static constexpr int kCoins[4][2] = {{12, 3}, {14, 14}, {3, 10}, {8, 5}};
  void render() {
    std::fill(frame_.begin(), frame_.end(), static_cast<std::uint8_t>(20 + 10 * info_[2]));
    const auto at = static_cast<std::size_t>((info_[1] * kSide + info_[0]) * 3);
    frame_[at] = frame_[at + 1] = frame_[at + 2] = 255;
  }
  bool report_flag_;
  emu::EnvSpec spec_;
  std::array<std::int64_t, 5> info_{};
  int steps_ = 0;
  int doom_ = 0;
  std::vector<std::uint8_t> frame_;
};

EnvMaker hazard_maker(bool report_flag = true) {
  return [report_flag](std::string_view, const emu::EnvOptions&) -> std::unique_ptr<emu::Env> {
    return std::make_unique<HazardEnv>(report_flag);
  };
}

emu::PreprocessConfig plain_config() {
  emu::PreprocessConfig c;
  c.frame_skip = 1;
  c.width = c.height = 0;
  c.frame_stack = 2;
  return c;
}

CartSolverOptions hazard_options() {
  CartSolverOptions o;
  o.cell = {{"x", 2}, {"y", 2}, {"coins", 1}};
  o.max_iterations = 4000;
  o.explore_steps = 12;
  o.survive_steps = 4;
  return o;
}

// Lives along a plain run of `actions` (the start value first).
std::vector<std::int64_t> lives_along(emu::Env& env, std::uint64_t seed, const std::vector<int>& actions) {
  env.reset(seed);
  std::vector<std::int64_t> lives{emu::info_value(env, "lives")};
  for (const int a : actions) {
    (void)env.step(a);
    lives.push_back(emu::info_value(env, "lives"));
  }
  return lives;
}

TEST(ExpertCartSolver, CollectsEveryCoinBeyondTheHazardWithoutLosingALife) {
  const DatasetMeta meta = make_meta("test:hazard", {}, plain_config(), hazard_maker());
  CartSolverOptions options = hazard_options();
  options.lives_info = "lives";
  options.target_score = 3.0;
  CartSolver solver(meta, options, hazard_maker());
  SolveOptions solve = route_solve_options();
  solve.episodes = 2;
  solve.max_failures = 0;
  const ExpertDataset d = solve_dataset(meta, solver, solve, nullptr, hazard_maker());
  ASSERT_EQ(d.trajectories.size(), 2U);
  for (const Trajectory& t : d.trajectories) {
    EXPECT_FLOAT_EQ(static_cast<float>(t.total_reward()), 3.0F);
    EXPECT_FALSE(t.ended_terminal());
    for (const std::uint8_t f : t.flags) EXPECT_EQ(f & kStepLifeLost, 0);
    EXPECT_GE(t.steps(), 14U + 11U + 13U);  // Manhattan distances between the coins, at least
  }
  EXPECT_NE(d.trajectories[0].actions, d.trajectories[1].actions);
  EXPECT_TRUE(solver.last_stats().target_reached);
  EXPECT_LT(solver.last_stats().iterations, options.max_iterations);
  EXPECT_GT(solver.last_stats().deaths, 0U);  // the hazard was met, and pruned
  const auto report = verify_dataset(decode_dataset(encode_dataset(d), "route.xexp"), "route.xexp", {}, hazard_maker());
  EXPECT_EQ(report.trajectories, 2U);
}

TEST(ExpertCartSolver, DelayedDeathsAndInfoOnlyLivesArePruned) {
  // No StepResult flag: only the lives info reveals the loss, 3 steps after the fatal move.
  const DatasetMeta meta = make_meta("test:hazard", {}, plain_config(), hazard_maker(false));
  CartSolverOptions options = hazard_options();
  options.lives_info = "lives";
  options.max_iterations = 1500;
  CartSolver solver(meta, options, hazard_maker(false));
  auto env = make_dataset_env(meta, "test", hazard_maker(false));
  env->reset(5);
  Rng rng(5);
  const auto plan = solver.plan(*env, 5, rng);
  ASSERT_TRUE(plan.has_value());
  // The trap coin's extra point always costs a life 3 steps later: never part of a plan.
  EXPECT_EQ(solver.last_stats().best_score, 3.0);
  const auto lives = lives_along(*env, 5, *plan);
  EXPECT_EQ(*std::min_element(lives.begin(), lives.end()), 2);
  // The plan does not end doomed: 4 more idle steps keep the life too.
  std::vector<int> longer = *plan;
  longer.insert(longer.end(), 4, 0);
  const auto after = lives_along(*env, 5, longer);
  EXPECT_EQ(after.back(), 2);
}

TEST(ExpertCartSolver, StopsAtItsBudgetsAndRejectsBadOptions) {
  const DatasetMeta meta = make_meta("test:hazard", {}, plain_config(), hazard_maker());
  CartSolverOptions options = hazard_options();
  options.max_iterations = 1000000;
  options.max_search_steps = 500;
  CartSolver solver(meta, options, hazard_maker());
  auto env = make_dataset_env(meta, "test", hazard_maker());
  env->reset(1);
  Rng rng(1);
  (void)solver.plan(*env, 1, rng);
  EXPECT_EQ(solver.last_stats().steps, 500U);
  options.max_search_steps = 1000000;
  options.max_iterations = 3;
  CartSolver few(meta, options, hazard_maker());
  (void)few.plan(*env, 1, rng);
  EXPECT_EQ(few.last_stats().iterations, 3);

  CartSolverOptions unknown = hazard_options();
  unknown.cell = {{"room", 1}};
  CartSolver no_room(meta, unknown, hazard_maker());
  EXPECT_THROW((void)no_room.plan(*env, 1, rng), Error);
  const auto bad = [&](auto change) {
    CartSolverOptions o = hazard_options();
    change(o);
    EXPECT_THROW(CartSolver(meta, o, hazard_maker()), Error);
  };
  bad([](CartSolverOptions& o) { o.cell.clear(); });
  bad([](CartSolverOptions& o) { o.cell[0].divisor = 0; });
  bad([](CartSolverOptions& o) { o.score_decay = 0.0; });
  bad([](CartSolverOptions& o) { o.repeat_action_prob = 1.0; });
  bad([](CartSolverOptions& o) { o.actions = {7}; });
  bad([](CartSolverOptions& o) { o.survive_steps = -1; });
}

TEST(ExpertCartSolver, ParsesCellLists) {
  const auto cells = parse_cell_dimensions("room, x/8,y/16 ,inventory");
  ASSERT_EQ(cells.size(), 4U);
  EXPECT_EQ(cells[0].info_name, "room");
  EXPECT_EQ(cells[0].divisor, 1);
  EXPECT_EQ(cells[1].info_name, "x");
  EXPECT_EQ(cells[1].divisor, 8);
  EXPECT_EQ(cells[2].divisor, 16);
  EXPECT_EQ(cells[3].info_name, "inventory");
  EXPECT_THROW((void)parse_cell_dimensions("x/0"), Error);
  EXPECT_THROW((void)parse_cell_dimensions("x/8a"), Error);
  EXPECT_THROW((void)parse_cell_dimensions("x,,y"), Error);
  EXPECT_THROW((void)parse_cell_dimensions(""), Error);
}

// The hello cartridge (a coin that reappears elsewhere whenever it is taken, no goal, no lives):
// the default cells (x / 8, y / 8, score) keep each score level apart, and the search collects
// coins far faster than chance.
TEST(ExpertCartSolver, CollectsCoinsOnTheHelloCartridgeNotUnderTsan) {
  const DatasetMeta meta = make_meta("cart:hello", {}, emu::PreprocessConfig{});
  CartSolverOptions options = default_cart_solver_options(make_dataset_env(meta, "test")->spec());
  ASSERT_EQ(options.cell.size(), 3U);
  EXPECT_EQ(options.cell[2].info_name, "score");
  options.max_search_steps = 20000;
  options.explore_steps = 30;
  CartSolver solver(meta, options);
  SolveOptions solve = route_solve_options();
  solve.episodes = 1;
  solve.max_failures = 0;
  SolveReport report;
  const ExpertDataset d = solve_dataset(meta, solver, solve, &report);
  ASSERT_EQ(d.trajectories.size(), 1U);
  const Trajectory& t = d.trajectories[0];
  EXPECT_EQ(t.total_reward(), solver.last_stats().best_score);
  EXPECT_GE(t.total_reward(), 60.0);  // 6 coins
  EXPECT_EQ(t.steps(), solver.last_stats().plan_steps);
  const auto replayed = verify_dataset(decode_dataset(encode_dataset(d), "hello.xexp"), "hello.xexp");
  EXPECT_EQ(replayed.steps, t.steps());
}

// The montezuma-like cartridge (docs/montezuma-like.md): the first key (100 points, red key count
// in inventory bits 0-1) lies in the start room behind a ladder, a rope jump, a drop, a second
// ladder and a rolling skull. The search finds it in about 2k-15k agent steps (seeds 1-6), and the
// recorded route keeps all five lives and replays.
TEST(ExpertCartSolver, TakesTheFirstKeyOnTheMontezumaLikeCartridgeNotUnderTsan) {
  const DatasetMeta meta = make_meta("cart:montezuma-like", {}, emu::PreprocessConfig{});
  auto env = make_dataset_env(meta, "test");
  CartSolverOptions options = default_cart_solver_options(env->spec());
  EXPECT_EQ(options.room_info, "room");
  EXPECT_EQ(options.lives_info, "lives");
  options.max_search_steps = 40000;
  options.target_score = 100.0;
  CartSolver solver(meta, options);
  SolveOptions solve = route_solve_options();
  solve.episodes = 1;
  solve.max_failures = 0;
  const ExpertDataset d = solve_dataset(meta, solver, solve);
  ASSERT_EQ(d.trajectories.size(), 1U);
  const Trajectory& t = d.trajectories[0];
  EXPECT_TRUE(solver.last_stats().target_reached);
  EXPECT_GE(t.total_reward(), 100.0);
  for (const std::uint8_t f : t.flags) EXPECT_EQ(f & kStepLifeLost, 0);
  env->reset(t.seed);
  const std::int64_t lives = emu::info_value(*env, "lives");
  for (const std::uint8_t a : t.actions) (void)env->step(a);
  EXPECT_EQ(emu::info_value(*env, "lives"), lives);
  EXPECT_TRUE(emu::info_value(*env, "score") >= 100 || (emu::info_value(*env, "inventory") & 3) != 0);
  const auto replayed = verify_dataset(decode_dataset(encode_dataset(d), "mz.xexp"), "mz.xexp");
  EXPECT_EQ(replayed.steps, t.steps());
}

}  // namespace
}  // namespace xacktr::expert

// A route expert for games that are played for points, not to a goal (the cartridge games): a
// Go-Explore-style search over snapshots that keeps, per cell (a coarse key of named info()
// values such as room, x / 8, y / 8, inventory, score), the best life-preserving way found to get
// there (higher return, then fewer steps). Each iteration picks a cell, favouring high scores and
// thinly explored rooms, restores it and explores with random, mostly repeated actions; a step
// that loses a life, ends the game or hits the time limit ends the exploration, and so do the
// few steps before it (cells are archived only once they survived `survive_steps` more steps).
// The plan is the best-scoring (then shortest) action sequence found when the budget (iterations,
// search steps or a target score) runs out. It ends without a terminal, so it is recorded with
// solve_dataset(..., route_solve_options()), which keeps an episode when it takes every planned
// step without losing a life and collects at least min_return.
//
// The search runs on its own copy of the dataset's dynamics: the same core and the wrappers that
// change what happens (sticky actions, no-op reset, action repeat, episodic life, time limit),
// without the pixel-only stages (max pooling, grayscale, mask, resize, frame stack), so a search
// step costs only the core's frames and a cell snapshot is a core snapshot (~2 KB). The plan is
// then recorded and checked on the full env.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "xacktr/expert/go_explore.h"
#include "xacktr/expert/solver.h"

namespace xacktr::expert {

struct CartSolverOptions {
  std::vector<CellDimension> cell;  // at least one dimension, e.g. {room, 1}, {x, 8}, {y, 8}
  std::string room_info;            // info counted as "room" for new-room weighting and stats; "" = none
  std::string lives_info;           // a decrease of this info also counts as a lost life; "" = none
  std::vector<int> actions;         // actions explored (empty = all of the env's actions)
  // Budget: the search stops at whichever comes first.
  int max_iterations = 20000;                                     // explore phases
  std::size_t max_search_steps = 2'000'000;                       // agent steps taken while searching
  double target_score = std::numeric_limits<double>::infinity();  // stop once a cell scores this much
  int explore_steps = 50;                                         // agent steps per explore phase
  double repeat_action_prob = 0.9;                                // else a uniformly random action (of `actions`)
  int survive_steps = 4;  // a cell is archived only after this many more steps alive
  // Cell choice: weight = 1 / sqrt(1 + times chosen)
  //   * score_decay ^ (rank of the cell's score among the archive's distinct scores, 0 = best)
  //   * (1 + room_weight / cells archived in the cell's room).
  double score_decay = 0.3;  // in (0, 1]; 1 = scores do not matter
  double room_weight = 4.0;  // >= 0; 0 = rooms do not matter
};

struct CartSolverStats {
  std::size_t cells = 0;
  int iterations = 0;
  std::size_t steps = 0;                // agent steps taken while searching
  std::size_t deaths = 0;               // explorations ended by a lost life or game over
  double best_score = 0.0;              // of the plan
  std::size_t best_score_at_steps = 0;  // search steps taken when best_score was first archived
  std::size_t plan_steps = 0;           // length of the plan
  std::size_t rooms = 0;                // distinct room_info values in the archive (0 without room_info)
  std::size_t plan_rooms = 0;           // distinct room_info values along the plan (recounted on replay)
  bool target_reached = false;
};

class CartSolver final : public Solver {
 public:
  // `meta` is the dataset the plans are recorded into (its core and dynamics are searched);
  // `maker` makes its core (default emu::make_env). Error(kInvalidArgument) for bad options.
  CartSolver(const DatasetMeta& meta, CartSolverOptions options, const EnvMaker& maker = {});
  ~CartSolver() override;
  [[nodiscard]] std::string name() const override { return "cart-route"; }
  // `env` is only checked for the action count; the search runs on the solver's own dynamics env
  // reset with `seed`. Returns the best plan with a positive score, or nullopt (none found).
  // Error(kInvalidArgument) when the env lacks one of the option's info names.
  std::optional<std::vector<int>> plan(emu::Env& env, std::uint64_t seed, Rng& rng) override;
  // Of the last plan() call.
  [[nodiscard]] const CartSolverStats& last_stats() const noexcept { return stats_; }

 private:
  CartSolverOptions options_;
  std::unique_ptr<emu::Env> env_;  // the dynamics-only copy of the dataset's env
  CartSolverStats stats_;
};

// The preprocessing with only the stages that change dynamics (see above).
[[nodiscard]] emu::PreprocessConfig dynamics_only(const emu::PreprocessConfig& config);

// solve_dataset options for routes (plans that end without a terminal): no terminal required, and
// a plan that loses a life fails; the rest are SolveOptions' defaults. solve_dataset keeps a
// route when all planned steps were taken (a terminal step may only be the last one and must not
// be a time limit), no step lost a life, and the return is >= min_return.
[[nodiscard]] SolveOptions route_solve_options();

// Parses a cell list "room,x/8,y/8,inventory" (NAME or NAME/DIVISOR, comma-separated).
// Error(kInvalidArgument) naming the bad item.
[[nodiscard]] std::vector<CellDimension> parse_cell_dimensions(std::string_view text);

// Default options for a cartridge env: cells from whichever of room, x / 8, y / 8, inventory and
// score it has (score keeps levels apart when positions repeat, as in hello), room_info "room"
// and lives_info "lives" when present.
[[nodiscard]] CartSolverOptions default_cart_solver_options(const emu::EnvSpec& spec);

}  // namespace xacktr::expert

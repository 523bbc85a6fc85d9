// The maze expert: shortest paths on the level grid followed by a closed-loop controller that
// issues the env's real agent-level actions. A geodesic distance field to the vest is computed on
// a fine grid (8 map units) over the positions where the player circle fits; each step the
// controller traces the field downhill, aims at the farthest traced point in line of sight (pure
// pursuit: this cuts corners without touching them, and sliding along walls handles the rest),
// turns toward it and moves forward once roughly aligned. A per-episode Rng varies the look-ahead
// and adds rare random actions so that trajectories from the same spawn differ (very-sparse).
// At a random spawn (maze:my-way-home) the expert first looks around: it turns in place through
// `look_around_turns` full turns (direction drawn per episode) before it follows the path, as a
// person dropped at an unknown place and heading does; the fixed very-sparse start needs no look.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "xacktr/emu/maze_env.h"
#include "xacktr/expert/solver.h"

namespace xacktr::expert {

struct MazeSolverOptions {
  double lookahead_units = 112.0;    // pursuit target distance along the path
  double lookahead_jitter = 0.3;     // per episode, lookahead *= 1 +- jitter (uniform)
  double random_action_prob = 0.02;  // per step, a uniformly random action instead
  int stuck_steps = 12;              // no progress for this many steps -> a few random moves
  double look_around_turns = 1.0;    // full turns in place at a random spawn first (0 = none), 0..4
};

class MazeSolver final : public Solver {
 public:
  explicit MazeSolver(MazeSolverOptions options = {});
  [[nodiscard]] std::string name() const override { return "maze"; }
  // True when `env`'s core (under its wrappers) is a maze this solver can plan on.
  [[nodiscard]] static bool applies_to(const emu::Env& env) noexcept;
  // Error(kInvalidArgument) unless applies_to(env).
  std::optional<std::vector<int>> plan(emu::Env& env, std::uint64_t seed, Rng& rng) override;

  // Geodesic distance (map units) from (x, y) to the vest along free positions; < 0 if unknown.
  [[nodiscard]] double distance_to_vest(const emu::MazeLevel& level, double x, double y);

 private:
  struct Field {
    std::uint64_t content_hash = 0;
    int width = 0, height = 0;    // fine nodes
    std::vector<float> distance;  // < 0: blocked or unreachable
  };
  const Field& field_for(const emu::MazeLevel& level);
  [[nodiscard]] int nearest_node(const Field& f, double x, double y) const;

  MazeSolverOptions options_;
  Field field_;
};

}  // namespace xacktr::expert

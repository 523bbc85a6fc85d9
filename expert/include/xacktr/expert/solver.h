// Automatic experts. A Solver plans one episode on a scratch copy of the dataset's env (it may
// step, snapshot and restore it freely: snapshot-search solvers such as Go-Explore need exactly
// that); solve_dataset then records the planned agent-level actions through a Recorder from the same
// reset(seed), keeps the episode only if it succeeds there, and moves on to the next seed.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "xacktr/core/rng.h"
#include "xacktr/expert/replay.h"
#include "xacktr/expert/trajectory.h"

namespace xacktr::expert {

class Solver {
 public:
  virtual ~Solver() = default;
  [[nodiscard]] virtual std::string name() const = 0;
  // `env` is the dataset's preprocessed env right after env.reset(seed). Returns the agent-level
  // actions of a successful episode, or nullopt when none was found. `rng` is seeded per episode
  // (for diversity); a solver must not use any other randomness.
  virtual std::optional<std::vector<int>> plan(emu::Env& env, std::uint64_t seed, Rng& rng) = 0;
};

struct SolveOptions {
  int episodes = 128;            // trajectories to produce
  std::uint64_t first_seed = 1;  // episode seeds are first_seed, first_seed + 1, ...
  int max_failures = 64;         // give up (Error) after this many seeds without success
  double min_return = 1e-9;      // success: terminal, not truncated, and return >= min_return
  bool require_terminal = true;  // false: a plan may stop before the episode ends (routes)
  bool allow_life_loss = true;   // false: a plan whose steps lose a life fails
};

struct SolveReport {
  int episodes = 0;  // kept
  int failures = 0;  // seeds skipped because the plan failed or did not succeed when recorded
  std::size_t steps = 0;
};

// Produces options.episodes successful trajectories. Throws Error(kInternal) naming the solver
// when more than max_failures seeds fail. `progress`, if set, is called after every episode.
[[nodiscard]] ExpertDataset solve_dataset(const DatasetMeta& meta, Solver& solver, const SolveOptions& options,
                                          SolveReport* report = nullptr, const EnvMaker& maker = {},
                                          const std::function<void(const SolveReport&)>& progress = {});

}  // namespace xacktr::expert

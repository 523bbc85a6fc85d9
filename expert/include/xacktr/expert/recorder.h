// Records expert episodes (a person at the keyboard, or a solver) through exactly the agent's
// pipeline: the Recorder owns the preprocessed env, steps it with agent-level actions and captures
// everything a trajectory stores. The CLI (`xacktr expert record`) shows core().frame() in a window,
// maps keys to actions, calls step(), and keep()/discard() at the end of an episode; save() writes
// the kept trajectories atomically (call it after every keep so a crash loses at most one episode).
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "xacktr/emu/wrapper.h"
#include "xacktr/expert/replay.h"
#include "xacktr/expert/trajectory.h"

namespace xacktr::expert {

class Recorder {
 public:
  // Makes the env described by `meta` (see make_meta). Throws like make_dataset_env.
  explicit Recorder(DatasetMeta meta, const EnvMaker& maker = {});

  // The preprocessed env (what the agent sees) and its core (what a person wants to look at).
  // Read-only: stepping them behind the recorder's back would desynchronize the trajectory.
  [[nodiscard]] const emu::Env& env() const noexcept { return *env_; }
  [[nodiscard]] const emu::Env& core() const noexcept { return emu::innermost(*env_); }
  [[nodiscard]] const DatasetMeta& meta() const noexcept { return dataset_.meta; }

  // Resets the env with `seed` and starts a new trajectory (an unfinished one is discarded).
  void begin_episode(std::uint64_t seed, std::string source = "human");
  // Steps the env with an agent-level action. Error(kInvalidArgument) outside an episode, after
  // the terminal step, or for an action out of range (the env is then unchanged).
  emu::StepResult step(int action);

  [[nodiscard]] bool in_episode() const noexcept { return in_episode_; }
  // True once the env reported terminal: only keep() or discard() remain.
  [[nodiscard]] bool episode_over() const noexcept { return in_episode_ && current_.ended_terminal(); }
  // True when the episode ended by a time limit (terminal and truncated).
  [[nodiscard]] bool episode_truncated() const noexcept { return in_episode_ && current_.ended_truncated(); }
  [[nodiscard]] std::size_t episode_steps() const noexcept { return current_.steps(); }
  [[nodiscard]] double episode_return() const noexcept { return current_.total_reward(); }

  // Ends the episode and adds it to the dataset (at least one step, else Error). Returns its index.
  std::size_t keep();
  // Ends the episode without keeping it.
  void discard() noexcept;

  [[nodiscard]] const ExpertDataset& dataset() const noexcept { return dataset_; }
  // Writes the kept trajectories to `path` atomically.
  void save(const std::filesystem::path& path) const;

 private:
  void capture_observation();

  ExpertDataset dataset_;
  std::unique_ptr<emu::Env> env_;
  Trajectory current_;
  bool in_episode_ = false;
};

}  // namespace xacktr::expert

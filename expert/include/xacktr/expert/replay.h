// Deterministic replay of expert trajectories: rebuilds the recording's env (same core, options,
// preprocessing), re-runs the stored actions from reset(seed) and checks every stored frame hash,
// core snapshot, reward and step flag. Any difference is an Error(kBadInput) naming the dataset,
// the trajectory and the step. The sampler and the state resetter get their observations and
// snapshots through the same replay, so data the learner sees is always verified.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "xacktr/emu/env.h"
#include "xacktr/emu/registry.h"
#include "xacktr/expert/trajectory.h"

namespace xacktr::expert {

// Makes a core env by name; the default is emu::make_env. Tests inject their own cores.
using EnvMaker = std::function<std::unique_ptr<emu::Env>(std::string_view name, const emu::EnvOptions& options)>;

// The DatasetMeta for recording `env_name` with `options` through `preprocess` (content hash,
// observation spec and action count are read from a freshly made env).
[[nodiscard]] DatasetMeta make_meta(std::string_view env_name, const emu::EnvOptions& options,
                                    const emu::PreprocessConfig& preprocess, const EnvMaker& maker = {});

// Builds the preprocessed env a dataset was recorded with. Throws Error(kBadInput) naming `source`
// when the env's content hash, action count or observation spec differ from the dataset's.
[[nodiscard]] std::unique_ptr<emu::Env> make_dataset_env(const DatasetMeta& meta, const std::string& source,
                                                         const EnvMaker& maker = {});

// Called once per observation index 0..steps() after it was checked; `env` shows observation
// `obs_index` (env.frame()) and may be read or snapshotted, not stepped.
using ObservationVisitor = std::function<void(std::size_t obs_index, const emu::Env& env)>;

// Replays trajectory number `index` of a dataset on `env` (made by make_dataset_env).
void replay_trajectory(emu::Env& env, const DatasetMeta& meta, const Trajectory& trajectory, std::size_t index,
                       const std::string& source, const ObservationVisitor& visit = {});

struct ReplayReport {
  std::size_t trajectories = 0;
  std::size_t steps = 0;
  std::size_t frame_hashes_checked = 0;
  std::size_t snapshots_checked = 0;
};

// For `xacktr expert replay --video`: every observation of every trajectory, in order.
using FrameCallback = std::function<void(std::size_t trajectory, std::size_t obs_index, const emu::Env& env)>;

// Replays and verifies every trajectory; throws Error(kBadInput) at the first mismatch.
[[nodiscard]] ReplayReport verify_dataset(const ExpertDataset& dataset, const std::string& source,
                                          const FrameCallback& on_frame = {}, const EnvMaker& maker = {});

struct DatasetStats {
  std::string env_name;
  std::size_t trajectories = 0;
  std::size_t steps = 0;            // agent steps (= expert state-action pairs)
  std::size_t terminal = 0;         // trajectories that end with the env's terminal
  std::size_t truncated = 0;        // ... of which by a time limit
  std::size_t positive_return = 0;  // trajectories with total reward > 0
  std::size_t min_length = 0, max_length = 0;
  double mean_length = 0.0;
  double min_return = 0.0, max_return = 0.0, mean_return = 0.0;
  std::vector<std::size_t> lengths;  // per trajectory
  std::vector<double> returns;       // per trajectory (undiscounted)
  std::size_t snapshot_bytes = 0;    // stored core snapshots
};

[[nodiscard]] DatasetStats dataset_stats(const ExpertDataset& dataset);
// Human-readable summary (several lines, no trailing newline), for `xacktr expert info`.
[[nodiscard]] std::string format_stats(const DatasetStats& stats, bool per_trajectory = false);

}  // namespace xacktr::expert

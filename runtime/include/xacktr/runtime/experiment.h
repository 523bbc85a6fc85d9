// Experiments: a grid of training runs (settings x seeds) described by a JSON spec, each run a
// plain `xacktr train` run folder, each finished one evaluated on held-out episode seeds, and a
// summary over seeds per setting (docs/experiments.md).
//
// Spec (configs/experiments/*.json; unknown keys are an error):
//   { "name": "very-sparse-maze",
//     "seeds": [1, 2, 3],                          // training seeds (TrainConfig::seed)
//     "base": { ...train config keys... },          // applied to every setting
//     "settings": [ {"name": "expert-acktr", "config": { ... }}, ... ],  // over base, key by key;
//                                                  // a setting may name its own "seeds"
//     "dataset": {"env": "maze:...", "episodes": 66},  // optional: made once by `expert solve`
//                                                  // into DIR/dataset.xexp, the "expert" of every
//                                                  // setting that does not name its own ("" = none)
//     "threshold": 0.9,                            // report the frames to this training mean
//     "eval": {"episodes": 20, "seed": 9001, "greedy": false} }
// Layout: DIR/<setting>/seed-<s>/ holds setting.json (the run's config input), the train run
// folder's files, train.log, and final_eval.json once the run is finished.
// Held-out evaluation: training episode k of env i uses episode_seed(run seed, i, k); the final
// evaluation's episode j uses episode_seed(eval seed, j, 0), and the eval seed must differ from
// every training seed of the spec.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "xacktr/emu/env.h"
#include "xacktr/runtime/train_config.h"

namespace xacktr::runtime {

struct ExperimentSetting {
  std::string name;                  // [A-Za-z0-9._-]+, unique in the spec
  std::string config_json;           // base merged with the setting's config (a JSON object)
  std::vector<std::uint64_t> seeds;  // its own seeds; empty: the spec's
};

struct ExperimentSpec {
  std::string name;
  std::vector<std::uint64_t> seeds;
  std::vector<ExperimentSetting> settings;
  std::string dataset_env;                // empty: no dataset
  int dataset_episodes = 0;               // with dataset_env
  std::optional<emu::Rect> dataset_mask;  // "mask": [x, y, width, height] for expert solve --mask; none: the HUD
  std::optional<double> threshold;
  int eval_episodes = 20;
  std::uint64_t eval_seed = 9001;
  bool eval_greedy = false;
};

// Error(kBadInput) naming the file and the key on a malformed spec.
[[nodiscard]] ExperimentSpec load_experiment_spec(const std::filesystem::path& path);

struct ExperimentRun {
  std::string setting;
  std::uint64_t seed = 0;
  std::filesystem::path dir;  // DIR/<setting>/seed-<seed>
};
// Every (setting, seed) in spec order: settings outer, seeds inner (the setting's or the spec's).
[[nodiscard]] std::vector<ExperimentRun> experiment_runs(const ExperimentSpec& spec, const std::filesystem::path& out);

enum class RunState { kPending, kInterrupted, kTrained, kFinished };
// kPending: no checkpoint; kInterrupted: a checkpoint short of total_frames; kTrained: trained to
// total_frames, no final evaluation yet; kFinished: final_eval.json exists.
[[nodiscard]] RunState run_state(const std::filesystem::path& run_dir);

// Writes <run.dir>/setting.json: the setting's config with the run's seed, out and (when the
// config names none) the dataset as expert; returns its path. Atomic.
std::filesystem::path write_run_config(const ExperimentSpec& spec, const ExperimentRun& run,
                                       const std::filesystem::path& dataset);

struct FinalEvaluation {
  int episodes = 0;
  std::uint64_t seed = 0;
  bool greedy = false;
  std::int64_t update = 0;
  std::int64_t frames = 0;
  double mean_return = 0;
  double median_return = 0;
  std::vector<double> returns;
  // Per milestone of the env (EnvSpec::milestones), the episodes that reached it; none for an env
  // without milestones or a final_eval.json written before milestones were counted.
  std::vector<std::pair<std::string, int>> milestones;
};
// Evaluates the run's checkpoint as the spec says and writes <run_dir>/final_eval.json.
FinalEvaluation evaluate_finished_run(const ExperimentSpec& spec, const std::filesystem::path& run_dir);
[[nodiscard]] FinalEvaluation read_final_evaluation(const std::filesystem::path& path);

// Writes DIR/summary.md, DIR/summary.csv and DIR/curves.png from the runs' folders (finished
// runs count in the evaluation columns; unfinished ones are listed as such). `command` is the
// command line to quote in summary.md.
void summarize_experiment(const ExperimentSpec& spec, const std::filesystem::path& out, const std::string& command);

}  // namespace xacktr::runtime

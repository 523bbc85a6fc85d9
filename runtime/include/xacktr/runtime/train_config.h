// Everything `xacktr train` can be told, with the paper's defaults. Loaded from a JSON file
// (nlohmann-json) whose keys are the field names below, in objects for the nested structs
// ("kfac", "sgd", "rmsprop", "preprocess"); unknown keys are an error. Every key, its type and
// its range are declared once, in the schema (runtime/src/train_config_keys.cpp).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "xacktr/emu/preprocess.h"
#include "xacktr/kfac/config.h"
#include "xacktr/nn/losses.h"

namespace xacktr::runtime {

using ExpertAdvantage = nn::ExpertAdvantage;  // reward | actor-critic | simple (paper, Section 3)
enum class TrainMode { kSynchronous, kPipelined };
enum class OptimizerKind { kKfac, kSgd, kRmsprop };  // "kfac" | "sgd" | "rmsprop" (optimizer.h)
[[nodiscard]] const char* to_string(OptimizerKind kind) noexcept;
// Error(kInvalidArgument) naming the allowed values for anything else.
[[nodiscard]] OptimizerKind parse_optimizer(const std::string& text);

// Momentum SGD (not tuned for the paper's setting: an interface check and a baseline).
struct SgdConfig {
  float learning_rate = 0.001F;
  float momentum = 0.9F;
  float max_grad_norm = 0.5F;  // global L2 norm clip; 0 = none
};
// Baselines' A2C optimizer (a2c.py defaults): RMSprop lr 7e-4, alpha 0.99, epsilon 1e-5,
// gradient-norm clip 0.5, constant learning rate.
struct RmspropConfig {
  float learning_rate = 7e-4F;
  float alpha = 0.99F;
  float epsilon = 1e-5F;
  float max_grad_norm = 0.5F;  // global L2 norm clip; 0 = none
};

// A thread count of "auto" in the config file: chosen from the machine's cores (resolve_threads).
inline constexpr int kAutoThreads = -1;

struct TrainConfig {
  std::string env = "maze:my-way-home-very-sparse";
  std::string expert_path;  // expert dataset (empty: plain ACKTR)
  std::filesystem::path out_dir = "runs/default";
  std::int64_t total_frames = 5'000'000;  // raw frames (agent steps x frame skip)
  std::uint64_t seed = 1;

  int num_envs = 32;       // paper
  int rollout_steps = 20;  // T, paper
  float gamma = 0.99F;     // paper
  // Learn from sign(reward) (Baselines' ClipRewardEnv for Atari; use it for cartridges, whose
  // rewards are 100..1000 points). Applies to rollout returns and expert returns alike; reported
  // episode returns stay in raw points.
  bool clip_rewards = false;
  // Weight of the A2C term (policy gradient, value and entropy losses) in the update's gradient:
  // 1 for ACKTR, 0 for behavioural cloning (the expert loss alone; the agent still acts, and
  // K-FAC's statistics still come from its rollouts).
  float a2c_coef = 1.0F;
  float value_coef = 0.5F;      // Baselines
  float entropy_coef = 0.001F;  // paper
  float expert_coef = 1.0F;     // lambda_expert, paper
  int expert_batch = 256;       // k, paper
  ExpertAdvantage expert_advantage = ExpertAdvantage::kActorCritic;
  bool expert_state_resets = false;       // paper, Section 5.1
  float expert_reset_probability = 1.0F;  // fraction of episode starts that use an expert state

  int fc_units = 512;  // width of the fully connected layer (paper: 512)

  TrainMode mode = TrainMode::kSynchronous;
  int actor_threads = kAutoThreads;                // emulator threads (0: the inference thread steps)
  int nn_threads = kAutoThreads;                   // threads of the network's calls (0: OpenMP's count)
  OptimizerKind optimizer = OptimizerKind::kKfac;  // ACKTR (paper)
  kfac::KfacConfig kfac;                           // lr 0.125 (paper), momentum 0.9, kl_clip 0.001, ...
  SgdConfig sgd;
  RmspropConfig rmsprop;
  emu::PreprocessConfig preprocess;  // frame skip 4, 84x84 gray, stack 4

  int log_interval_updates = 10;  // progress line + CSV row
  int checkpoint_interval_updates = 500;
  int eval_interval_updates = 0;  // 0 = no periodic evaluation
  int eval_episodes = 5;
  // The run ends (finished, not interrupted) after the first periodic evaluation whose mean return
  // reaches this; 0 = never. Needs eval_interval_updates.
  double stop_at_eval_mean = 0.0;
  bool progress_bar = true;  // terminal progress bar with ETA (stdout is a TTY)

  // Throws Error(kInvalidArgument) naming the first bad field.
  void validate() const;
  [[nodiscard]] std::int64_t frames_per_update() const noexcept {
    return static_cast<std::int64_t>(num_envs) * rollout_steps * preprocess.frame_skip;
  }
};

// `config` with its "auto" thread counts chosen for a machine of `cores` hardware threads (0: this
// one's, std::thread::hardware_concurrency): nn_threads = min(cores, 8) (the learner bounds
// training; 8 is where the paper's net at batch 640 is expected to stop scaling, unmeasured
// beyond 2), actor_threads = 1 up to 8 cores, else cores / 8 (the envs need a few per cent of a
// core per 1,000 agent steps/s, docs/BENCHMARKS.md). Explicit counts are kept.
[[nodiscard]] TrainConfig resolve_threads(TrainConfig config, unsigned cores = 0);

// Reads a JSON config file on top of `base` (only the keys present change). Error(kBadInput)
// naming the file and the key on a parse error, a wrong type or an unknown key.
[[nodiscard]] TrainConfig load_train_config(const std::filesystem::path& path, TrainConfig base = {});
// The same for JSON text; `source` names it in messages.
[[nodiscard]] TrainConfig parse_train_config(std::string_view text, const std::string& source, TrainConfig base = {});
// The complete config as JSON text (written into every run folder as config.json).
[[nodiscard]] std::string train_config_json(const TrainConfig& config);
// One key set from "KEY=VALUE" (`xacktr train --set kfac.kl_clip=0.01`): KEY a path of the
// schema ("num_envs", "kfac.kl_clip", "preprocess.frame_stack"), VALUE JSON (a number, true,
// "quoted") or else plain text; text keys (names, paths) take any other VALUE verbatim.
// Error(kInvalidArgument) naming the assignment (or `origin`, e.g. "--frames 5X", when given)
// for an unknown key or a value of the wrong type; ranges are validate()'s.
[[nodiscard]] TrainConfig set_train_config_key(TrainConfig config, std::string_view assignment,
                                               std::string_view origin = {});
// Every key of the config file, as the paths set_train_config_key takes (the schema's order).
[[nodiscard]] std::vector<std::string> train_config_keys();

// What the schema says of one key: docs/training.md's table and `xacktr train`'s flags come
// from these.
struct TrainConfigKeyInfo {
  std::string path;           // "num_envs"
  std::string default_value;  // TrainConfig{}'s value as config.json writes it ("32", "\"auto\"")
  std::string range;          // allowed values ("1..4096"), or "" when the type says it all
  std::string doc;            // one line (Markdown)
  std::string flag;           // the `xacktr train` flag without "--" ("envs"), or ""
  bool is_switch = false;     // a boolean: its flag takes no value and sets true
};
[[nodiscard]] std::vector<TrainConfigKeyInfo> train_config_schema();
// docs/training.md's configuration table: one row per key, in the schema's order.
[[nodiscard]] std::string train_config_table();

// A frame count as users write it: "5M", "200k", "1.5M", "1000000". Error(kInvalidArgument)
// saying what is wrong for anything else or a count outside 1..1e13.
[[nodiscard]] std::int64_t parse_frame_count(const std::string& text);

}  // namespace xacktr::runtime

// What a Trainer is built from: made by its constructor (trainer.cpp), driven by its run loop
// (training_run.cpp). Private to runtime/src.
// Threading: the inference thread owns everything here except what a running LearnerThread
// borrows (the learner, the rollout buffers it was handed, the expert source, Rng and batch).
#pragma once

#include <array>
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "train_checkpoint.h"
#include "xacktr/nn/network.h"
#include "xacktr/runtime/communicator.h"
#include "xacktr/runtime/experience_source.h"
#include "xacktr/runtime/learner.h"
#include "xacktr/runtime/parameter_channel.h"
#include "xacktr/runtime/trainer.h"

namespace xacktr::runtime::detail {

// Where a rank's actions sit in the run's draws: the action Rng draws one number per env of the
// run and step, in run env order; a rank skips the draws of the envs before and after its own,
// so its actions (and the Rng's state) are those one process of the run's envs would have.
struct ActionDraws {
  int skip_before = 0;
  int skip_after = 0;
};

// The acting policy: the inference thread's copy of the network at batch N, with the parameter
// version it holds; actions sampled with the run's action Rng.
class InferencePolicy final : public ActingPolicy {
 public:
  InferencePolicy(const nn::Architecture& arch, int batch, int threads, Rng& action_rng, ActionDraws draws = {});

  void act(std::span<const std::uint8_t> obs, std::span<float> values, std::span<std::int32_t> actions) override;
  // From now on, the act() calls that sample actions forward in training mode into consecutive
  // parts of `rollout_ws` (the k-th such call into samples k * batch..), the synchronous
  // learner's rollout workspace, instead of this policy's own; the bootstrap calls (no actions)
  // keep using its own. Null: its own for every call. Restarts the part count.
  void record_into(nn::Workspace* rollout_ws) noexcept {
    record_ = rollout_ws;
    recorded_ = 0;
  }
  // act() calls written into the record_into workspace since record_into.
  [[nodiscard]] int recorded_parts() const noexcept { return recorded_; }
  // Blocks until it holds version `at_least` or newer; returns early when the channel closes.
  void fetch(ParameterChannel& channel, std::uint64_t at_least);
  // Takes a newer published version if one is there at once.
  void fetch_newest(ParameterChannel& channel);

  [[nodiscard]] nn::Network& network() noexcept { return net_; }
  [[nodiscard]] std::uint64_t version() const noexcept { return version_; }
  void set_version(std::uint64_t v) noexcept { version_ = v; }
  // Seconds inside act() since construction.
  [[nodiscard]] double seconds() const noexcept { return seconds_; }

 private:
  nn::Network net_;
  nn::Workspace ws_;
  nn::Workspace* record_ = nullptr;
  int recorded_ = 0;
  Rng& action_rng_;
  ActionDraws draws_;
  std::vector<float> params_;
  std::uint64_t version_ = 0;
  double seconds_ = 0;
};

struct TrainerParts {
  TrainConfig config;
  TrainerHooks hooks;
  // This process's rank of the run (a single-process communicator without hooks.ranks), used on
  // the inference thread, and the learner thread's own (split from it).
  std::unique_ptr<Communicator> ranks;
  std::unique_ptr<Communicator> learner_ranks;
  int local_envs = 0;  // this rank's envs: config.num_envs / ranks
  nn::Architecture arch;
  std::vector<std::string> milestone_names;  // the env's (EnvSpec::milestones, in bit order)
  // Counters, recent returns and the action and expert RNGs: what the checkpoint carries
  // besides the learner and the source.
  RunBook book;
  std::unique_ptr<ExperienceSource> source;
  std::unique_ptr<InferencePolicy> policy;
  std::unique_ptr<Learner> learner;
  expert::ExpertBatch expert_batch;
  std::array<Rollout, 2> rollouts;
  std::unique_ptr<ParameterChannel> channel;
  LearnerStats last_stats;

  // Env i of the run under its preprocessing: the hooks' core env (tests) or the config's.
  [[nodiscard]] std::unique_ptr<emu::Env> make_env(int i) const;
  // Collective: every rank builds the state, rank 0 alone writes it.
  void save_checkpoint() const;
  // Rank 0 alone writes the run folder (logs, checkpoint, config.json, evaluations, progress).
  [[nodiscard]] bool writes_files() const { return ranks->rank() == 0; }
  [[nodiscard]] std::filesystem::path checkpoint_path() const { return config.out_dir / "checkpoint.xckpt"; }
};

}  // namespace xacktr::runtime::detail

// What a Trainer is built from: made by its constructor (trainer.cpp), driven by its run loop
// (training_run.cpp). Private to runtime/src.
// Threading: the inference thread owns everything here except what a running LearnerThread
// borrows (the learner, the rollout buffers it was handed, the expert source, Rng and batch).
#pragma once

#include <array>
#include <chrono>
#include <memory>
#include <vector>

#include "train_checkpoint.h"
#include "xacktr/nn/network.h"
#include "xacktr/runtime/experience_source.h"
#include "xacktr/runtime/learner.h"
#include "xacktr/runtime/parameter_channel.h"
#include "xacktr/runtime/trainer.h"

namespace xacktr::runtime::detail {

// The acting policy: the inference thread's copy of the network at batch N, with the parameter
// version it holds; actions sampled with the run's action Rng.
class InferencePolicy final : public ActingPolicy {
 public:
  InferencePolicy(const nn::Architecture& arch, int batch, int threads, Rng& action_rng);

  void act(std::span<const std::uint8_t> obs, std::span<float> values, std::span<std::int32_t> actions) override;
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
  Rng& action_rng_;
  std::vector<float> params_;
  std::uint64_t version_ = 0;
  double seconds_ = 0;
};

struct TrainerParts {
  TrainConfig config;
  TrainerHooks hooks;
  nn::Architecture arch;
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
  void save_checkpoint() const;
  [[nodiscard]] std::filesystem::path checkpoint_path() const { return config.out_dir / "checkpoint.xckpt"; }
};

}  // namespace xacktr::runtime::detail

// The in-process experience source: N envs stepped by an ActorPool's actor threads, the acting
// policy run on the driving thread at batch N. The actor threads write each step's observations
// straight into the rollout's slot t+1; only slot 0 is copied, once per rollout, from the pool's
// own buffer, where the last step of the previous rollout left it (the learner may still read
// that rollout's buffer).
// Expert state resets (paper 5.1): with a resetter, an episode starts from a uniformly drawn
// demonstration state with probability reset_probability, from env.reset(seed) otherwise; each
// env draws from its own Rng (part of the state), so runs stay independent of the thread count.
// Threading: as ExperienceSource; the resets run on the actor threads (one env per thread).
#pragma once

#include <memory>

#include "xacktr/core/rng.h"
#include "xacktr/expert/state_reset.h"
#include "xacktr/runtime/actor_pool.h"
#include "xacktr/runtime/experience_source.h"

namespace xacktr::runtime {

struct ActorPoolSourceOptions {
  int actor_threads = 1;  // ActorPoolOptions::threads
  // ActorPoolOptions::caller_steps: the driving thread steps the first share itself instead of
  // sleeping through each step (the synchronous trainer: its inference thread has nothing else
  // to do then).
  bool caller_steps = false;
  std::uint64_t seed = 0;  // run seed: episode reset seeds and reset draws
  int frame_skip = 1;      // raw frames per agent step, for EpisodeRecord::frames
  // Data-parallel runs: the run's index of env 0 (ActorPoolOptions::first_env_index) and the
  // run's env count (frames per agent step = run_envs * frame_skip); 0: this source's own count.
  int first_env_index = 0;
  int run_envs = 0;
  bool clip_rewards = false;  // rollout rewards are sign(reward) (the envs' episode returns stay raw)
  std::shared_ptr<const expert::ExpertStateResetter> resetter;  // none: plain resets
  float reset_probability = 0;
};

class ActorPoolSource final : public ExperienceSource {
 public:
  // `envs`: the run's envs under its preprocessing, all with one observation size.
  ActorPoolSource(std::vector<std::unique_ptr<emu::Env>> envs, ActorPoolSourceOptions options);

  [[nodiscard]] int num_envs() const override { return pool_->size(); }
  [[nodiscard]] std::size_t observation_bytes() const override { return pool_->observation_bytes(); }
  [[nodiscard]] std::uint64_t content_hash() const override { return pool_->env(0).content_hash(); }
  void collect(Rollout& r, ActingPolicy& policy, std::int64_t frames_before, const EpisodeSink& episodes) override;
  [[nodiscard]] int threads() const override { return pool_->threads(); }
  [[nodiscard]] std::vector<double> busy_seconds() const override { return pool_->busy_seconds(); }
  [[nodiscard]] double stepping_seconds() const override { return stepping_seconds_; }
  void save_state(ByteWriter& w) const override;
  void load_state(ByteReader& r) override;

  // The pool itself (tests, between collect() calls).
  [[nodiscard]] ActorPool& pool() noexcept { return *pool_; }

 private:
  ActorPoolSourceOptions options_;
  std::vector<Rng> reset_rngs_;  // per env, with a resetter; before pool_: its constructor resets
  std::unique_ptr<ActorPool> pool_;
  std::vector<std::int32_t> actions_;
  std::vector<int> step_actions_;
  std::vector<float> values_;
  double stepping_seconds_ = 0;
};

}  // namespace xacktr::runtime

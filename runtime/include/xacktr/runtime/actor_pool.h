// N environments stepped in lock-step by M actor threads (and, with caller_steps, the driving
// thread too), each owning a contiguous slice. The observations of all envs land in one
// batch-major buffer that the inference side reads in place (no copy): obs(i) is env i's current
// preprocessed observation. By default that buffer is the pool's own; step(actions, target) makes
// the stepping threads write the new observations straight into a caller's buffer instead (e.g.
// slot t+1 of a rollout), so nothing is copied.
//
// Usage (one driving thread):
//   ActorPool pool(std::move(envs), {.threads = 2, .seed = 7});   // resets every env
//   policy_forward(pool.observations());                          // read in place
//   pool.step(actions);                                           // all envs, in parallel
//   pool.step(actions, rollout_slot);                             // ... writing into rollout_slot
//   pool.rewards(), pool.dones(), pool.take_finished_episodes()
//
// Determinism: env i's k-th episode is reset with seed derived only from (seed, i, k), so the
// results are identical whatever the number of threads.
// Threading: all member functions are for the one driving thread, except busy_seconds() and
// busy_fractions() (any thread: relaxed loads of per-thread counters); the actor threads are
// internal. step() returns only when every env has stepped (a barrier on two atomics: the
// generation counter, release on publish / acquire in the actors, and the pending counter,
// acq_rel in the actors / acquire in the driver). The actions and the observation target are
// written before the generation's release, so the actors see them; the actors' writes into the
// target are visible to the driver after the barrier.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <thread>
#include <vector>

#include "xacktr/emu/env.h"
#include "xacktr/runtime/episode_record.h"
#include "xacktr/runtime/visit_counter.h"

namespace xacktr::runtime {

struct ActorPoolOptions {
  int threads = 1;         // actor threads; 0 = step on the driving thread
  std::uint64_t seed = 0;  // run seed
  // The driving thread steps the first share of the envs itself instead of sleeping until the
  // actor threads are done (threads + 1 shares). For a driver with nothing else to do during a
  // step (a Python VectorEnv): one wake-up fewer per step, and no wake-up latency on its share.
  bool caller_steps = false;
  // The run's index of this pool's env 0 (a data-parallel rank holds envs first..first+size-1):
  // reset seeds and EpisodeRecord::env_index use run indices; reset_fn gets the pool's own.
  int first_env_index = 0;
  // Optional: replaces env.reset(seed) at episode start (e.g. expert state resets). Called on the
  // thread that steps the env; must be safe to call concurrently for different envs.
  std::function<void(int env_index, emu::Env& env, std::uint64_t seed)> reset_fn;
};

class ActorPool {
 public:
  ActorPool(std::vector<std::unique_ptr<emu::Env>> envs, ActorPoolOptions options);
  ~ActorPool();
  ActorPool(const ActorPool&) = delete;
  ActorPool& operator=(const ActorPool&) = delete;

  [[nodiscard]] int size() const noexcept { return static_cast<int>(envs_.size()); }
  [[nodiscard]] std::size_t observation_bytes() const noexcept { return obs_bytes_; }
  [[nodiscard]] const emu::EnvSpec& spec() const noexcept { return envs_.front()->spec(); }

  // size() * observation_bytes() bytes, env-major: the pool's own buffer, or the target of the
  // last step(actions, target). Valid until the next step() (and, for a target, while the caller
  // keeps that buffer alive and unchanged).
  [[nodiscard]] std::span<const std::uint8_t> observations() const noexcept { return current_; }

  // Steps env i with actions[i]; an env whose episode ended is reset at once, so observations()
  // then holds the first observation of its next episode and dones()[i] is 1. The new
  // observations go into the pool's own buffer.
  void step(std::span<const int> actions);
  // The same, but the actor threads write the new observations straight into `target` (exactly
  // size() * observation_bytes() bytes, else Error(kInvalidArgument)), which then is
  // observations(). The bytes come from the envs' own frames, so the previous observations()
  // stay intact unless `target` is that same buffer.
  void step(std::span<const int> actions, std::span<std::uint8_t> target);

  [[nodiscard]] std::span<const float> rewards() const noexcept { return rewards_; }
  [[nodiscard]] std::span<const std::uint8_t> dones() const noexcept { return dones_; }
  // 1 where the episode that ended on the last step ended by a time limit (dones()[i] is 1 too).
  [[nodiscard]] std::span<const std::uint8_t> truncated() const noexcept { return truncated_; }
  // Episodes finished since the last call, in env order within each step.
  [[nodiscard]] std::vector<EpisodeRecord> take_finished_episodes();

  // Fraction of wall time each stepping thread spent stepping envs since construction (health).
  [[nodiscard]] std::vector<double> busy_fractions() const;
  // Seconds each stepping thread spent stepping its envs (emulation + preprocessing + resets)
  // since construction, one entry per share: the driving thread's first when it steps a share
  // (threads = 0, or caller_steps), then the actor threads'.
  [[nodiscard]] std::vector<double> busy_seconds() const;
  // Actor threads: 0 when the driving thread steps every env itself; with caller_steps it steps
  // one share besides these.
  [[nodiscard]] int threads() const noexcept { return static_cast<int>(threads_.size()); }

  // Direct access for checkpoints and tests (driving thread, between steps).
  [[nodiscard]] emu::Env& env(int i) { return *envs_.at(static_cast<std::size_t>(i)); }
  [[nodiscard]] const emu::Env& env(int i) const { return *envs_.at(static_cast<std::size_t>(i)); }
  // Per-env counters that checkpoints must carry to resume exactly.
  struct EnvCounters {
    std::int64_t episodes = 0;
    double episode_return = 0;
    int episode_length = 0;
    std::vector<std::uint32_t> visited;  // VisitCounter::keys() of the current episode
    // emu::reached_milestones right after the current episode's reset: EpisodeRecord::milestones
    // counts only the others (a reset_fn may start past some).
    std::uint32_t start_milestones = 0;
  };
  [[nodiscard]] std::vector<EnvCounters> counters() const;
  // What env i's visit counter counts, and its key range (checkpoint validation).
  [[nodiscard]] const VisitCounter& visits(int i) const { return visits_.at(static_cast<std::size_t>(i)); }
  // Restores counters and refreshes observations() from the envs' current frames. Error
  // (kInvalidArgument), with nothing changed, for a wrong count or out-of-range visit keys.
  void set_counters(const std::vector<EnvCounters>& counters);

 private:
  void reset_env(int i, std::uint8_t* target);
  void copy_observation(int i, std::uint8_t* target);
  void step_slice(int thread, std::span<const int> actions, std::uint8_t* target);
  void step_into(std::span<const int> actions, std::uint8_t* target);
  void actor_main(int thread);

  std::vector<std::unique_ptr<emu::Env>> envs_;
  ActorPoolOptions options_;
  std::size_t obs_bytes_ = 0;
  std::vector<std::uint8_t> obs_;          // the pool's own observation buffer
  std::span<const std::uint8_t> current_;  // observations(): obs_ or the last step's target
  std::vector<float> rewards_;
  std::vector<std::uint8_t> dones_;
  std::vector<std::uint8_t> truncated_;
  struct Counters {  // the hot part of EnvCounters
    std::int64_t episodes = 0;
    double episode_return = 0;
    int episode_length = 0;
    std::uint32_t start_milestones = 0;
  };
  std::vector<Counters> counters_;
  std::vector<VisitCounter> visits_;             // per env
  std::vector<EpisodeRecord> finished_scratch_;  // per env, valid where dones_[i]
  std::vector<EpisodeRecord> finished_;

  // Share t is [slice_begin_[t], slice_begin_[t+1]); the driving thread steps share 0 when it
  // steps at all, actor threads the others (actor k: share first_actor_share_ + k).
  std::vector<int> slice_begin_;
  int first_actor_share_ = 0;
  std::vector<std::thread> threads_;
  std::span<const int> pending_actions_;    // written before generation_ release
  std::uint8_t* pending_target_ = nullptr;  // likewise
  std::atomic<std::uint32_t> generation_{0};
  std::atomic<int> pending_{0};
  std::atomic<bool> stop_{false};
  std::vector<std::unique_ptr<std::atomic<std::int64_t>>> busy_ns_;  // per thread, relaxed
  std::int64_t start_ns_ = 0;
};

// The reset seed of env `env_index`'s episode `episode` in a run seeded `run_seed`.
[[nodiscard]] std::uint64_t episode_seed(std::uint64_t run_seed, int env_index, std::int64_t episode) noexcept;

}  // namespace xacktr::runtime

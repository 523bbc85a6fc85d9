// One synchronous rollout: T steps of N envs, time-major (step t, env i at index t * N + i), as
// the learner consumes it. obs[t] is the observation the action at t was chosen from.
// Threading: filled by the inference thread (observation slots 1..T-1 by the actor threads, inside
// the inference thread's ActorPool::step calls, ordered by that call's barrier), then handed
// (through a ring) to the learner thread, which owns it until it hands it back; never shared
// concurrently.
#pragma once

#include <cstdint>
#include <vector>

namespace xacktr::runtime {

struct Rollout {
  int steps = 0;  // T
  int envs = 0;   // N
  std::size_t obs_bytes = 0;
  std::uint64_t policy_version = 0;  // parameter version the actions were sampled with
  std::int64_t index = 0;            // rollouts since the start of the run
  // The learner's rollout workspace already holds the forward of obs, step by step (T forwards
  // of N, nn forward parts t * N), under the parameters of policy_version: written by the
  // synchronous inference thread while it acted (Learner::rollout_workspace), so the learner
  // skips its own rollout forward.
  bool forward_in_learner = false;

  std::vector<std::uint8_t> obs;        // T*N*obs_bytes
  std::vector<std::int32_t> actions;    // T*N
  std::vector<float> rewards;           // T*N
  std::vector<std::uint8_t> dones;      // T*N: the episode ended after step t
  std::vector<float> values;            // T*N: V(obs[t]) under the acting policy
  std::vector<float> bootstrap_values;  // N: V(observation after the last step)

  void allocate(int t, int n, std::size_t bytes) {
    steps = t;
    envs = n;
    obs_bytes = bytes;
    const auto tn = static_cast<std::size_t>(t) * static_cast<std::size_t>(n);
    obs.assign(tn * bytes, 0);
    actions.assign(tn, 0);
    rewards.assign(tn, 0.0F);
    dones.assign(tn, 0);
    values.assign(tn, 0.0F);
    bootstrap_values.assign(static_cast<std::size_t>(n), 0.0F);
  }
  [[nodiscard]] int samples() const noexcept { return steps * envs; }
};

}  // namespace xacktr::runtime

// Evaluation episodes of a policy: `episodes` envs run side by side (one batched forward per
// step) until each has finished one episode. Sampled (stochastic, the paper's evaluation) or
// greedy actions. Deterministic given the seed.
// Threading: single-threaded (the caller's thread).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "xacktr/emu/env.h"
#include "xacktr/nn/network.h"

namespace xacktr::runtime {

struct EvalOptions {
  int episodes = 5;
  std::uint64_t seed = 12345;
  bool greedy = false;
  int max_steps = 27000;  // agent steps per episode before it is cut (ALE's 108k frames / 4)
  // Called after every step of episode 0's env (for videos and visit maps), with its env.
  std::function<void(const emu::Env& env)> on_step_env0;
  // Called once per env right after its reset (the episode's first state), then after every step
  // of every env that is still in its episode (visit maps).
  std::function<void(int episode, const emu::Env& env)> on_step;
};

struct EvalResult {
  std::vector<double> returns;
  std::vector<int> lengths;
  double mean_return = 0;
  double median_return = 0;
  std::vector<std::string> milestone_names;  // the env's (EnvSpec::milestones), in bit order
  std::vector<std::uint32_t> milestones;     // per episode: emu::reached_milestones at its end
  // How many episodes reached milestone m.
  [[nodiscard]] int episodes_reaching(std::size_t m) const noexcept;
};

// "key 14, door 3, jewel 9 of 20 episodes": how many episodes reached each milestone; "" for an
// env without milestones.
[[nodiscard]] std::string milestones_text(const EvalResult& result);

// make_env(i) returns the preprocessed env for episode i (the same pipeline as training).
[[nodiscard]] EvalResult evaluate_policy(const nn::Network& network,
                                         const std::function<std::unique_ptr<emu::Env>(int)>& make_env,
                                         const EvalOptions& options);

}  // namespace xacktr::runtime

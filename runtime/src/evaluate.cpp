#include "xacktr/runtime/evaluate.h"

#include <cstring>

#include "xacktr/core/error.h"
#include "xacktr/core/rng.h"
#include "xacktr/nn/losses.h"
#include "xacktr/runtime/actor_pool.h"
#include "xacktr/runtime/training_log.h"

namespace xacktr::runtime {

int EvalResult::episodes_reaching(std::size_t m) const noexcept {
  if (m >= emu::kMaxMilestones) return 0;
  int n = 0;
  for (const std::uint32_t bits : milestones) n += static_cast<int>((bits >> m) & 1U);
  return n;
}

std::string milestones_text(const EvalResult& result) {
  std::string text;
  for (std::size_t m = 0; m < result.milestone_names.size(); ++m) {
    text += (m > 0 ? ", " : "") + result.milestone_names[m] + " " + std::to_string(result.episodes_reaching(m));
  }
  return text.empty() ? text : text + " of " + std::to_string(result.milestones.size()) + " episodes";
}

EvalResult evaluate_policy(const nn::Network& network, const std::function<std::unique_ptr<emu::Env>(int)>& make_env,
                           const EvalOptions& options) {
  if (options.episodes < 1) throw_invalid_argument("evaluation needs at least one episode");
  const int n = options.episodes;
  std::vector<std::unique_ptr<emu::Env>> envs;
  for (int i = 0; i < n; ++i) {
    envs.push_back(make_env(i));
    envs.back()->reset(episode_seed(options.seed, i, 0));
    if (options.on_step) options.on_step(i, *envs.back());
  }
  const std::size_t obs_bytes = envs.front()->spec().frame.bytes();
  if (obs_bytes != network.layout().input_size()) {
    throw_invalid_argument("evaluation: the env's observation does not match the network input");
  }
  nn::Workspace ws(network.layout(), n, nn::WorkspaceMode::kInference);
  std::vector<std::uint8_t> obs(obs_bytes * static_cast<std::size_t>(n));
  std::vector<std::int32_t> actions(static_cast<std::size_t>(n));
  std::vector<std::uint8_t> running(static_cast<std::size_t>(n), 1);
  EvalResult result;
  result.returns.assign(static_cast<std::size_t>(n), 0.0);
  result.lengths.assign(static_cast<std::size_t>(n), 0);
  Rng rng(options.seed ^ 0xE7A1ULL);
  int left = n;
  for (int step = 0; left > 0 && step < options.max_steps; ++step) {
    for (int i = 0; i < n; ++i) {
      std::memcpy(obs.data() + obs_bytes * static_cast<std::size_t>(i), envs[static_cast<std::size_t>(i)]->frame().data,
                  obs_bytes);
    }
    network.forward(ws, obs, n);
    if (options.greedy) {
      nn::greedy_actions<float>(ws.logits(), actions);
    } else {
      nn::sample_actions<float>(ws.logits(), rng, actions);
    }
    for (int i = 0; i < n; ++i) {
      const auto u = static_cast<std::size_t>(i);
      if (running[u] == 0) continue;
      const emu::StepResult r = envs[u]->step(actions[u]);
      result.returns[u] += r.reward;
      ++result.lengths[u];
      if (options.on_step) options.on_step(i, *envs[u]);
      if (i == 0 && options.on_step_env0) options.on_step_env0(*envs[u]);
      if (r.terminal) {
        running[u] = 0;
        --left;
      }
    }
  }
  result.milestone_names = emu::milestone_names(envs.front()->spec().milestones);
  for (const auto& env : envs) result.milestones.push_back(emu::reached_milestones(*env));
  const Summary s = summarize(result.returns);
  result.mean_return = s.mean;
  result.median_return = s.median;
  return result;
}

}  // namespace xacktr::runtime

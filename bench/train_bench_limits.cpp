#include "train_bench_limits.h"

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <initializer_list>
#include <string>
#include <vector>

#include "bench_timing.h"
#include "xacktr/core/rng.h"
#include "xacktr/emu/env.h"
#include "xacktr/emu/preprocess.h"
#include "xacktr/emu/registry.h"
#include "xacktr/nn/architecture.h"
#include "xacktr/nn/losses.h"
#include "xacktr/nn/network.h"
#include "xacktr/runtime/learner.h"
#include "xacktr/runtime/rollout.h"

namespace train_bench {
namespace {

using Clock = std::chrono::steady_clock;
namespace emu = xacktr::emu;
namespace nn = xacktr::nn;
namespace rt = xacktr::runtime;
namespace ex = xacktr::expert;

using xacktr::bench::seconds_since;

// Runs batch() (which does `units` units of work) repeatedly for about `seconds` (at least twice);
// returns the best units per second: on a shared machine the least disturbed batch.
double best_rate(double seconds, double units, const std::function<void()>& batch) {
  double best = 0.0;
  const auto end = Clock::now() + std::chrono::duration<double>(seconds);
  int batches = 0;
  do {
    const auto t0 = Clock::now();
    batch();
    best = std::max(best, units / seconds_since(t0));
    ++batches;
  } while (Clock::now() < end || batches < 2);
  return best;
}

volatile std::uint64_t g_sink = 0;

// The network the Trainer builds for `config` (trainer.cpp: the paper's net on the preprocessed
// observation shape).
nn::Architecture trainer_architecture(const rt::TrainConfig& config, emu::FrameSpec& frame_out) {
  const auto probe = emu::make_preprocessed(emu::make_env(config.env), config.preprocess);
  frame_out = probe->spec().frame;
  nn::Architecture arch = nn::Architecture::paper(static_cast<int>(probe->spec().action_names.size()));
  arch.in_channels = frame_out.channels;
  arch.in_height = frame_out.height;
  arch.in_width = frame_out.width;
  arch.fc_units = config.fc_units;
  return arch;
}

// Best steps/s of `env` under uniformly random actions (Rng(rng_seed)), in batches of `batch`
// steps for about `seconds`, resetting with seeds 1, 2, ... at episode ends.
double random_steps_per_second(emu::Env& env, std::uint64_t rng_seed, int batch, double seconds) {
  const auto actions = static_cast<std::uint64_t>(env.spec().action_names.size());
  xacktr::Rng rng(rng_seed);
  std::uint64_t seed = 1;
  env.reset(seed);
  return best_rate(seconds, batch, [&] {
    for (int i = 0; i < batch; ++i) {
      const emu::StepResult r = env.step(static_cast<int>(rng.uniform_below(actions)));
      g_sink = g_sink + env.frame().data[static_cast<std::size_t>(i) % 64];
      if (r.terminal) env.reset(++seed);
    }
  });
}

}  // namespace

Limits measure_limits(const rt::TrainConfig& base, int envs, double limit_seconds, const ex::ExpertSampler* sampler) {
  Limits l;
  // Core env alone: one step is one raw frame. Preprocessed stack: one agent step (frame_skip raw frames).
  l.core_frames_per_second = random_steps_per_second(*emu::make_env(base.env), 11, 400, limit_seconds);
  l.env_steps_per_second = random_steps_per_second(*emu::make_preprocessed(emu::make_env(base.env), base.preprocess),
                                                   12, 100, limit_seconds);
  emu::FrameSpec frame;
  const nn::Architecture arch = trainer_architecture(base, frame);
  nn::Network net(arch);
  xacktr::Rng init(base.seed);
  net.init(init);
  net.set_threads(base.nn_threads);
  const std::size_t obs_bytes = frame.bytes();
  {  // inference: forward at batch = envs + action sampling, as the inference thread does per step
    nn::Workspace ws(net.layout(), envs, nn::WorkspaceMode::kInference);
    std::vector<std::uint8_t> obs(static_cast<std::size_t>(envs) * obs_bytes);
    xacktr::Rng rng(13);
    for (auto& b : obs) b = static_cast<std::uint8_t>(rng.uniform_below(256));
    std::vector<std::int32_t> actions(static_cast<std::size_t>(envs));
    l.inference_steps_per_second = best_rate(limit_seconds, envs, [&] {
      net.forward(ws, obs, envs);
      nn::sample_actions<float>(ws.logits(), rng, actions);
      g_sink = g_sink + static_cast<std::uint64_t>(actions[0]);
    });
  }
  {  // learner: one update on a rollout of random observations (dense GEMMs: data-independent cost)
    rt::TrainConfig config = base;
    config.num_envs = envs;
    rt::Rollout rollout;
    rollout.allocate(config.rollout_steps, config.num_envs, obs_bytes);
    xacktr::Rng rng(14);
    for (auto& b : rollout.obs) b = static_cast<std::uint8_t>(rng.uniform_below(256));
    const auto num_actions = static_cast<std::uint64_t>(arch.num_actions);
    for (auto& a : rollout.actions) a = static_cast<std::int32_t>(rng.uniform_below(num_actions));
    for (std::size_t i = 0; i < rollout.rewards.size(); i += 97) rollout.rewards[i] = 1.0F;
    const double samples = rollout.samples();
    const double seconds = std::max(limit_seconds, 0.1);
    {
      rt::Learner learner(arch, config, net.params(), 15);
      l.learner_steps_per_second = best_rate(seconds, samples, [&] { (void)learner.update(rollout, nullptr); });
    }
    if (sampler != nullptr) {
      rt::Learner learner(arch, config, net.params(), 15);
      ex::ExpertBatch batch;
      xacktr::Rng erng(16);
      l.learner_expert_steps_per_second = best_rate(seconds, samples, [&] {
        sampler->sample(static_cast<std::size_t>(config.expert_batch), erng, batch);
        (void)learner.update(rollout, &batch);
      });
    }
  }
  return l;
}

void print_limits(const Limits& l, int skip, int envs, int steps, int nn_threads) {
  std::printf(
      "\nA. machine limits, each stage alone (envs on one thread, the network on %d nn thread(s); best batch over "
      "the measuring time), agent steps/s:\n",
      nn_threads);
  std::printf("  %-58s %10.0f  (%.0f raw frames/s)\n", "emulation only: core env, 1 raw frame per step / skip",
              l.core_frames_per_second / skip, l.core_frames_per_second);
  std::printf("  %-58s %10.0f  (%.0f frames/s)\n", "preprocessed env stack (emulation + preprocessing)",
              l.env_steps_per_second, l.env_steps_per_second * skip);
  std::printf("  %-58s %10.0f\n", ("inference forward + sampling, batch " + std::to_string(envs)).c_str(),
              l.inference_steps_per_second);
  std::printf("  %-58s %10.0f  (%.3f s per update of %d x %d)\n", "learner update (A2C + K-FAC), no expert",
              l.learner_steps_per_second, envs * steps / l.learner_steps_per_second, steps, envs);
  if (l.learner_expert_steps_per_second > 0) {
    std::printf("  %-58s %10.0f  (%.3f s per update)\n", "learner update + expert minibatch (sample + merge)",
                l.learner_expert_steps_per_second, envs * steps / l.learner_expert_steps_per_second);
  }
  // A synchronous update runs acting (env stack + inference, in series on the critical path) and
  // then the learner; pipelined overlaps the two on the two cores, so its bound is the slower one.
  auto serial = [](std::initializer_list<double> rates) {
    double s = 0;
    for (double r : rates) s += r > 0 ? 1.0 / r : 0.0;
    return s > 0 ? 1.0 / s : 0.0;
  };
  const double acting = serial({l.env_steps_per_second, l.inference_steps_per_second});
  for (int e = 0; e < 2; ++e) {
    const double learner = e == 0 ? l.learner_steps_per_second : l.learner_expert_steps_per_second;
    if (learner <= 0) continue;
    const double sync = serial({acting, learner});
    const double piped = std::min(acting, learner);
    const char* bound = learner < acting ? "learner" : "acting (env stack + inference)";
    std::printf(
        "  => %s: synchronous bound %.0f agent steps/s (%.0f fps), pipelined bound %.0f (%.0f fps); "
        "slowest stage: %s\n",
        e == 0 ? "no expert" : "expert   ", sync, sync * skip, piped, piped * skip, bound);
  }
  std::printf(
      "     (bounds assume each stage has its threads' cores to itself; the stages share the machine's cores, with\n"
      "     each other and with other jobs)\n");
}

}  // namespace train_bench

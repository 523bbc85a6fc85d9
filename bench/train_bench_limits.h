// train_bench part A: the machine limits of each training stage alone on one thread (core env,
// preprocessed env stack, inference forward + sampling, learner update with and without the expert
// minibatch), as agent steps/s, and the pipeline bounds they imply. train_bench.cpp runs part B.
#pragma once

#include "xacktr/expert/sampler.h"
#include "xacktr/runtime/train_config.h"

namespace train_bench {

struct Limits {
  double core_frames_per_second = 0;  // raw frames (core env steps) per second
  double env_steps_per_second = 0;    // preprocessed agent steps per second
  double inference_steps_per_second = 0;
  double learner_steps_per_second = 0;         // without expert minibatch
  double learner_expert_steps_per_second = 0;  // with
};

// Each stage for about limit_seconds (the learner at least 0.1 s), best batch; `envs` is the
// inference batch and the learner's env count; the expert row only when sampler is not null.
Limits measure_limits(const xacktr::runtime::TrainConfig& base, int envs, double limit_seconds,
                      const xacktr::expert::ExpertSampler* sampler);

// Part A's report; skip = frame skip, steps = rollout steps, nn_threads = the network's team.
void print_limits(const Limits& l, int skip, int envs, int steps, int nn_threads);

}  // namespace train_bench

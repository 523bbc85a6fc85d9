// Agent steps/s of the runtime's ActorPool: N preprocessed envs (the training preprocessing:
// frame skip 4 with max-pool, grayscale, 84x84, stack of 4) stepped together by M actor threads
// with random actions, each step's observations written into an alternating pair of batch
// buffers, as the trainer and the Python VectorEnv do. The C++ side of
// bench/python_env_bench.py, which runs this program and the Python loops in one run.
//
//   actor_pool_bench [env] [num_envs] [threads] [seconds] [repeats]
//   (defaults: maze:my-way-home-very-sparse 32 2 3 3)
// Prints one line per repeat, then the median: `median <agent steps/s>`.
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "bench_timing.h"
#include "xacktr/core/rng.h"
#include "xacktr/emu/preprocess.h"
#include "xacktr/emu/registry.h"
#include "xacktr/runtime/actor_pool.h"

namespace {

using xacktr::bench::wall_seconds;

double steps_per_second(const std::string& env, int n, int threads, double seconds) {
  std::vector<std::unique_ptr<xacktr::emu::Env>> envs;
  envs.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) envs.push_back(xacktr::emu::make_preprocessed(xacktr::emu::make_env(env), {}));
  xacktr::runtime::ActorPool pool(std::move(envs), {.threads = threads, .seed = 1});
  const auto actions_n = static_cast<std::uint64_t>(pool.spec().action_names.size());
  std::vector<std::vector<std::uint8_t>> buffers(2, std::vector<std::uint8_t>(pool.observation_bytes() * n));
  std::vector<int> actions(static_cast<std::size_t>(n));
  xacktr::Rng rng(7);
  long steps = 0;
  const double start = wall_seconds();
  while (wall_seconds() - start < seconds) {
    for (auto& a : actions) a = static_cast<int>(rng.uniform_below(actions_n));
    pool.step(actions, buffers[static_cast<std::size_t>(steps & 1)]);
    ++steps;
  }
  return static_cast<double>(steps) * n / (wall_seconds() - start);
}

}  // namespace

int main(int argc, char** argv) {
  const std::string env = argc > 1 ? argv[1] : "maze:my-way-home-very-sparse";
  const int n = argc > 2 ? std::atoi(argv[2]) : 32;
  const int threads = argc > 3 ? std::atoi(argv[3]) : 2;
  const double seconds = argc > 4 ? std::atof(argv[4]) : 3.0;
  const int repeats = argc > 5 ? std::atoi(argv[5]) : 3;
  std::vector<double> rates;
  for (int r = 0; r < repeats; ++r) {
    rates.push_back(steps_per_second(env, n, threads, seconds));
    std::printf("%s, %d envs, %d actor threads: %.0f agent steps/s\n", env.c_str(), n, threads, rates.back());
  }
  std::printf("median %.0f\n", xacktr::bench::median(rates));
  return 0;
}

// Agent steps/s of the runtime's ActorPool: N preprocessed envs (the training preprocessing:
// frame skip 4 with max-pool, grayscale, 84x84, stack of 4) stepped together by M actor threads
// with random actions, each step's observations written into an alternating pair of batch
// buffers, as the trainer and the Python VectorEnv do. The C++ side of
// bench/python_env_bench.py, which runs this program and the Python loops in one run.
//
//   actor_pool_bench [env] [num_envs] [threads] [seconds] [repeats] [caller_steps] [gap_us]
//   (defaults: maze:my-way-home-very-sparse 32 2 3 3 0 0)
// threads: actor threads; caller_steps 1: the driving thread steps a share too
// (ActorPoolOptions::caller_steps); gap_us: busy-waits that long between steps, the caller's own
// work (a Python caller spends ~11 us between VectorEnv.step calls).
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

struct Setup {
  std::string env = "maze:my-way-home-very-sparse";
  int envs = 32;
  int threads = 2;
  double seconds = 3.0;
  bool caller_steps = false;
  double gap_seconds = 0.0;
};

double steps_per_second(const Setup& s) {
  const int n = s.envs;
  std::vector<std::unique_ptr<xacktr::emu::Env>> envs;
  envs.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) envs.push_back(xacktr::emu::make_preprocessed(xacktr::emu::make_env(s.env), {}));
  xacktr::runtime::ActorPool pool(std::move(envs), {.threads = s.threads, .seed = 1, .caller_steps = s.caller_steps});
  const auto actions_n = static_cast<std::uint64_t>(pool.spec().action_names.size());
  std::vector<std::vector<std::uint8_t>> buffers(2, std::vector<std::uint8_t>(pool.observation_bytes() * n));
  std::vector<int> actions(static_cast<std::size_t>(n));
  xacktr::Rng rng(7);
  long steps = 0;
  const double start = wall_seconds();
  while (wall_seconds() - start < s.seconds) {
    for (auto& a : actions) a = static_cast<int>(rng.uniform_below(actions_n));
    pool.step(actions, buffers[static_cast<std::size_t>(steps & 1)]);
    ++steps;
    const double stepped = wall_seconds();
    while (wall_seconds() - stepped < s.gap_seconds) {
    }
  }
  return static_cast<double>(steps) * n / (wall_seconds() - start);
}

}  // namespace

int main(int argc, char** argv) {
  Setup s;
  if (argc > 1) s.env = argv[1];
  if (argc > 2) s.envs = std::atoi(argv[2]);
  if (argc > 3) s.threads = std::atoi(argv[3]);
  if (argc > 4) s.seconds = std::atof(argv[4]);
  const int repeats = argc > 5 ? std::atoi(argv[5]) : 3;
  if (argc > 6) s.caller_steps = std::atoi(argv[6]) != 0;
  if (argc > 7) s.gap_seconds = std::atof(argv[7]) * 1e-6;
  std::vector<double> rates;
  for (int r = 0; r < repeats; ++r) {
    rates.push_back(steps_per_second(s));
    std::printf("%s, %d envs, %d actor threads%s, %.0f us between steps: %.0f agent steps/s\n", s.env.c_str(), s.envs,
                s.threads, s.caller_steps ? " + the driving thread" : "", s.gap_seconds * 1e6, rates.back());
  }
  std::printf("median %.0f\n", xacktr::bench::median(rates));
  return 0;
}

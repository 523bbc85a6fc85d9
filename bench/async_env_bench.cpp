// What the asynchronous env pool buys when env costs are uneven: agent steps/s of N envs stepped
// by M threads, side by side, alternating in each repeat:
//   sync   ActorPool: every step waits for all N envs (a barrier per step)
//   async  AsyncEnvPool, batch N/2: the driver takes the first N/2 envs that finished and sends
//          them their next actions at once (EnvPool's batch_size < num_envs)
// Envs: the preprocessed very-sparse maze; with `slow_ms` > 0, one step in 20 (a per-env random
// draw) also busy-waits slow_ms milliseconds (a reset, a heavy cartridge frame, a level load).
//
//   async_env_bench [num_envs] [threads] [slow_ms] [seconds] [repeats]   (defaults 32 2 2 3 3)
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <vector>

#include "bench_timing.h"
#include "xacktr/core/rng.h"
#include "xacktr/emu/preprocess.h"
#include "xacktr/emu/registry.h"
#include "xacktr/emu/wrapper.h"
#include "xacktr/runtime/actor_pool.h"
#include "xacktr/runtime/async_env_pool.h"

namespace {

using xacktr::bench::wall_seconds;

// One step in 20 busy-waits `slow_ms` on top of the env's own cost (spinning: a core stays busy).
class UnevenCost final : public xacktr::emu::EnvWrapper {
 public:
  UnevenCost(std::unique_ptr<xacktr::emu::Env> inner, double slow_ms, std::uint64_t seed)
      : EnvWrapper(std::move(inner), "uneven"), slow_seconds_(slow_ms * 1e-3), rng_(seed) {}
  xacktr::emu::StepResult step(int action) override {
    if (slow_seconds_ > 0 && rng_.uniform_below(20) == 0) {
      const double until = wall_seconds() + slow_seconds_;
      while (wall_seconds() < until) {
      }
    }
    return EnvWrapper::step(action);
  }

 private:
  double slow_seconds_;
  xacktr::Rng rng_;
};

std::vector<std::unique_ptr<xacktr::emu::Env>> make_envs(int n, double slow_ms) {
  std::vector<std::unique_ptr<xacktr::emu::Env>> envs;
  envs.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    auto core = xacktr::emu::make_preprocessed(xacktr::emu::make_env("maze:my-way-home-very-sparse"), {});
    envs.push_back(std::make_unique<UnevenCost>(std::move(core), slow_ms, 100 + static_cast<std::uint64_t>(i)));
  }
  return envs;
}

double sync_rate(int n, int threads, double slow_ms, double seconds) {
  xacktr::runtime::ActorPool pool(make_envs(n, slow_ms), {.threads = threads, .seed = 1});
  std::vector<int> actions(static_cast<std::size_t>(n));
  xacktr::Rng rng(7);
  long steps = 0;
  const double start = wall_seconds();
  while (wall_seconds() - start < seconds) {
    for (auto& a : actions) a = static_cast<int>(rng.uniform_below(8));
    pool.step(actions);
    steps += n;
  }
  return static_cast<double>(steps) / (wall_seconds() - start);
}

double async_rate(int n, int threads, double slow_ms, double seconds) {
  xacktr::runtime::AsyncEnvPool pool(make_envs(n, slow_ms), {.threads = threads, .seed = 1, .batch_size = n / 2});
  pool.reset();
  std::vector<int> actions(static_cast<std::size_t>(n / 2));
  std::vector<int> ids(static_cast<std::size_t>(n / 2));
  xacktr::Rng rng(7);
  long steps = 0;
  const double start = wall_seconds();
  while (wall_seconds() - start < seconds) {
    const auto& b = pool.recv();
    ids.assign(b.env_ids.begin(), b.env_ids.end());
    for (auto& a : actions) a = static_cast<int>(rng.uniform_below(8));
    pool.send(actions, ids);
    steps += n / 2;
  }
  return static_cast<double>(steps) / (wall_seconds() - start);
}

}  // namespace

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 32;
  const int threads = argc > 2 ? std::atoi(argv[2]) : 2;
  const double slow_ms = argc > 3 ? std::atof(argv[3]) : 2.0;
  const double seconds = argc > 4 ? std::atof(argv[4]) : 3.0;
  const int repeats = argc > 5 ? std::atoi(argv[5]) : 3;
  std::vector<double> sync, async;
  for (int r = 0; r < repeats; ++r) {
    sync.push_back(sync_rate(n, threads, slow_ms, seconds));
    async.push_back(async_rate(n, threads, slow_ms, seconds));
    std::printf("repeat %d: sync %.0f, async %.0f agent steps/s\n", r, sync.back(), async.back());
  }
  const double s = xacktr::bench::median(sync);
  const double a = xacktr::bench::median(async);
  std::printf("%d envs, %d threads, 1 step in 20 +%.1f ms: sync median %.0f, async (batch %d) median %.0f: %.2fx\n", n,
              threads, slow_ms, s, n / 2, a, a / s);
  return 0;
}

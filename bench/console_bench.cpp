// XC-8 console throughput on one core with the hello cartridge, side by side in one run:
//   raw      Env steps of cart:hello (one step = one console frame: CPU + render), random actions
//   preproc  the same Env under make_preprocessed() defaults (frame skip 4 with max pool,
//            grayscale, HUD mask, 84x84 INTER_AREA resize, stack of 4), counted in raw frames
//   render   the video chip alone: full redraw (render_reference) vs the cached render() of a
//            frame where only the sprite moved
//   snapshot snapshot_into() into a reused buffer, restore(), blob size
// Best of `runs` repetitions, in thread CPU time (the machine is shared).
//
//   console_bench [cart name or path, default hello] [frames, default 200000] [runs, default 3]
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <vector>

#include "bench_timing.h"
#include "xacktr/core/error.h"
#include "xacktr/core/rng.h"
#include "xacktr/emu/console_env.h"
#include "xacktr/emu/console_input.h"
#include "xacktr/emu/preprocess.h"
#include "xacktr/emu/registry.h"

namespace {

using xacktr::emu::Env;

// CPU time of this thread: the machine is shared, so wall-clock time would count other processes.
struct Clock {
  using time_point = double;
  static double now() { return xacktr::bench::thread_cpu_seconds(); }
};

double seconds_since(double start) { return Clock::now() - start; }

std::vector<int> random_actions(std::size_t n) {
  xacktr::Rng rng(1);
  std::vector<int> actions(n);
  for (auto& a : actions) a = static_cast<int>(rng.uniform_below(xacktr::emu::kConsoleActions));
  return actions;
}

// Steps `env` through `actions` (resetting on terminal); returns seconds.
double drive(Env& env, const std::vector<int>& actions, std::uint64_t* checksum) {
  env.reset(1);
  std::uint64_t seed = 1;
  const auto start = Clock::now();
  for (int a : actions) {
    const auto r = env.step(a);
    if (r.terminal) env.reset(++seed);
  }
  const double s = seconds_since(start);
  *checksum += env.frame().data[env.frame().spec.bytes() / 2];
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string cart = argc > 1 ? argv[1] : "hello";
    const std::size_t frames = argc > 2 ? std::strtoull(argv[2], nullptr, 10) : 200000;
    const int runs = argc > 3 ? std::atoi(argv[3]) : 3;
    std::uint64_t checksum = 0;

    auto raw_env = xacktr::emu::make_env("cart:" + cart);
    auto pre_env =
        xacktr::emu::make_preprocessed(xacktr::emu::make_env("cart:" + cart), xacktr::emu::PreprocessConfig{});
    const int skip = xacktr::emu::PreprocessConfig{}.frame_skip;
    const auto raw_actions = random_actions(frames);
    const auto pre_actions = random_actions(frames / static_cast<std::size_t>(skip));

    double raw_best = 1e30, pre_best = 1e30;
    for (int run = 0; run < runs; ++run) {
      raw_best = std::min(raw_best, drive(*raw_env, raw_actions, &checksum));
      pre_best = std::min(pre_best, drive(*pre_env, pre_actions, &checksum));
    }
    const double raw_fps = static_cast<double>(raw_actions.size()) / raw_best;
    const double pre_fps = static_cast<double>(pre_actions.size() * static_cast<std::size_t>(skip)) / pre_best;

    // CPU load of the cartridge: average busy cycles per frame over a short random run.
    auto& console = dynamic_cast<xacktr::emu::ConsoleEnv&>(*raw_env);
    console.reset(1);
    std::uint64_t busy = 0;
    const std::size_t sample = std::min<std::size_t>(frames, 10000);
    for (std::size_t i = 0; i < sample; ++i) {
      if (console.step(raw_actions[i]).terminal) console.reset(i);
      busy += console.machine().last_frame_busy_cycles();
    }

    // Video chip alone.
    std::vector<std::uint8_t> memory(console.machine().memory(), console.machine().memory() + 65536);
    std::vector<std::uint8_t> rgb(xacktr::emu::ConsoleVideo::kFrameBytes);
    const int render_n = 20000;
    auto start = Clock::now();
    for (int i = 0; i < render_n; ++i) {
      memory[xacktr::emu::hw::kRegSprX] = static_cast<std::uint8_t>(8 + i % 140);
      checksum += xacktr::emu::ConsoleVideo::render_reference(memory.data(), rgb.data()).sprite;
    }
    const double full_us = seconds_since(start) * 1e6 / render_n;
    xacktr::emu::ConsoleVideo video;
    start = Clock::now();
    for (int i = 0; i < render_n; ++i) {
      memory[xacktr::emu::hw::kRegSprX] = static_cast<std::uint8_t>(8 + i % 140);
      checksum += video.render(memory.data()).sprite;
    }
    const double cached_us = seconds_since(start) * 1e6 / render_n;

    // Snapshot and restore.
    std::vector<std::uint8_t> blob;
    const int snap_n = 50000;
    double snap_best = 1e30, restore_best = 1e30;
    for (int run = 0; run < runs; ++run) {
      start = Clock::now();
      for (int i = 0; i < snap_n; ++i) {
        blob.clear();
        raw_env->snapshot_into(blob);
      }
      snap_best = std::min(snap_best, seconds_since(start));
      start = Clock::now();
      for (int i = 0; i < snap_n; ++i) raw_env->restore(blob);
      restore_best = std::min(restore_best, seconds_since(start));
    }
    start = Clock::now();
    for (int i = 0; i < snap_n / 10; ++i) {
      raw_env->restore(blob);
      raw_env->step(0);
    }
    const double restore_step_us = seconds_since(start) * 1e6 / static_cast<double>(snap_n / 10);

    std::printf("console_bench cart:%s, %zu frames, best of %d, one core\n", cart.c_str(), frames, runs);
    std::printf("  raw env steps (frames/s)            %12.0f\n", raw_fps);
    std::printf("  preprocessed (raw frames/s)         %12.0f   (%.2fx of raw; %.0f agent steps/s)\n", pre_fps,
                pre_fps / raw_fps, pre_fps / skip);
    std::printf("  cartridge CPU load (cycles/frame)   %12.0f   of %llu\n",
                static_cast<double>(busy) / static_cast<double>(sample),
                static_cast<unsigned long long>(xacktr::emu::hw::kFrameCycles));
    std::printf("  render full redraw (us)             %12.2f\n", full_us);
    std::printf("  render cached, sprite moved (us)    %12.2f   (%.1fx faster)\n", cached_us, full_us / cached_us);
    std::printf("  snapshot_into (us)                  %12.3f\n", snap_best * 1e6 / snap_n);
    std::printf("  restore (us)                        %12.3f\n", restore_best * 1e6 / snap_n);
    std::printf("  restore + first step (us)           %12.2f   (full redraw after restore)\n", restore_step_us);
    std::printf("  snapshot size (bytes)               %12zu\n", blob.size());
    std::printf("  (checksum %llu)\n", static_cast<unsigned long long>(checksum));
    return 0;
  } catch (const xacktr::Error& e) {
    std::fprintf(stderr, "console_bench: %s\n", e.what());
    return static_cast<int>(e.exit_code());
  }
}

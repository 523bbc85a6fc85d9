// End-to-end training throughput (runtime/trainer.h) on this machine, side by side in one run:
//
//   A. machine limits (train_bench_limits.cpp), each stage alone on one thread (best of short
//      batches over --limit-seconds): core env steps (emulation only, raw frames/s), the
//      preprocessed env stack (frame skip 4, max-pool, grayscale, resize, stack: agent steps/s),
//      the inference forward + sampling at batch = envs, and one learner update (A2C + K-FAC,
//      with and without the expert minibatch), all as agent steps/s, so the report says which
//      stage bounds the pipeline;
//   B. the real Trainer on the very-sparse maze with the paper's net, --envs envs (32), T = 20,
//      in synchronous and pipelined mode, without and with an expert source (an in-process maze
//      expert dataset of --expert-episodes trajectories, or --expert FILE): agent steps/s,
//      frames/s (frame skip 4), the ratio to the paper's anchor (about 1,500 frames/s, "about 1,070
//      agent steps/s", i7 + GTX 1080) and the Trainer's TimeBreakdown. The core envs are wrapped in a
//      timing shim (same spec, frames, snapshots) that adds up the emulation seconds spent in the
//      actor threads; the rest of the acting time is preprocessing and the actor hand-over.
//
// Each Trainer configuration runs --runs times, interleaved (run 1 of every configuration, then
// run 2, ...); the table gives the median and the spread (min..max) of agent steps/s. Every run
// trains --warmup + --updates updates from scratch (a fresh Trainer, fresh temporary run folder)
// and times the last --updates (from the progress row of update --warmup to the last one): the
// steady state. The first K-FAC updates are not: updates 1-9 precondition nothing, update 10
// computes the first preconditioner inline, and the closing checkpoint (60 MB written and synced,
// after waiting for a pending background refresh: 0.5-0.9 s on the 2-core box) is written once
// per run here, once per 500 updates in a real one. The default warm-up, 20, is past the first
// scheduled refresh's use; --warmup 0 times the whole run() instead.
//
//   train_bench [--config FILE] [--env NAME] [--envs N] [--updates N] [--warmup N] [--runs N] [--actor-threads N]
//               [--nn-threads N] [--expert FILE | --expert-episodes N] [--modes sync,pipelined]
//               [--experts none,expert] [--limit-seconds S] [--no-limits] [--no-train]
//
// Default (about 2 minutes on the 2-core box): 20 warm-up + 3 timed updates x 4 configurations x
// 1 run. The figures in docs/BENCHMARKS.md: --updates 10 --runs 3 --no-limits.
#include <stdlib.h>  // mkdtemp

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <numeric>
#include <string>
#include <thread>
#include <vector>

#include "bench_timing.h"
#include "train_bench_limits.h"
#include "xacktr/core/error.h"
#include "xacktr/emu/env.h"
#include "xacktr/emu/preprocess.h"
#include "xacktr/emu/registry.h"
#include "xacktr/expert/dataset_io.h"
#include "xacktr/expert/maze_solver.h"
#include "xacktr/expert/replay.h"
#include "xacktr/expert/sampler.h"
#include "xacktr/expert/solver.h"
#include "xacktr/kfac/config.h"
#include "xacktr/runtime/expert_source.h"
#include "xacktr/runtime/kernels.h"
#include "xacktr/runtime/train_config.h"
#include "xacktr/runtime/trainer.h"

namespace {

using Clock = std::chrono::steady_clock;
namespace emu = xacktr::emu;
namespace rt = xacktr::runtime;
namespace ex = xacktr::expert;

// The paper's own code (i7 + GTX 1080), as quoted by issue 7.
constexpr double kPaperFramesPerSecond = 1500.0;
constexpr double kPaperAgentStepsPerSecond = 1070.0;

struct Options {
  std::string config_file;  // JSON (docs/training.md) under the flags below, e.g. kfac settings
  std::string env = "maze:my-way-home-very-sparse";
  int envs = 32;
  int updates = 3;
  int warmup = 20;
  int runs = 1;
  int actor_threads = 1;
  int nn_threads = 2;
  std::string expert_file;
  int expert_episodes = 8;
  bool sync = true;
  bool pipelined = true;
  bool without_expert = true;
  bool with_expert = true;
  double limit_seconds = 1.0;
  bool limits = true;
  bool train = true;
};

using xacktr::bench::seconds_since;

using xacktr::bench::median;

// A transparent timing shim around a core env: same spec, frames, info, content hash and
// snapshots (delegated unchanged), plus the seconds spent in step()/reset(). Threading: like any
// Env, one thread at a time (the actor thread owning it); `emulation_ns` is read by the
// benchmark's main thread after Trainer::run() (relaxed: the run's thread joins/barriers order it).
class TimedEnv final : public emu::Env {
 public:
  TimedEnv(std::unique_ptr<emu::Env> inner, std::atomic<std::int64_t>* emulation_ns)
      : inner_(std::move(inner)), emulation_ns_(emulation_ns) {}
  [[nodiscard]] const emu::EnvSpec& spec() const noexcept override { return inner_->spec(); }
  void reset(std::uint64_t seed) override {
    const auto t0 = Clock::now();
    inner_->reset(seed);
    account(t0);
  }
  emu::StepResult step(int action) override {
    const auto t0 = Clock::now();
    const emu::StepResult r = inner_->step(action);
    account(t0);
    return r;
  }
  [[nodiscard]] emu::FrameView frame() const noexcept override { return inner_->frame(); }
  [[nodiscard]] std::span<const std::int64_t> info() const noexcept override { return inner_->info(); }
  [[nodiscard]] std::uint64_t content_hash() const noexcept override { return inner_->content_hash(); }
  void snapshot_into(std::vector<std::uint8_t>& out) const override { inner_->snapshot_into(out); }
  void restore(std::span<const std::uint8_t> snapshot) override { inner_->restore(snapshot); }

 private:
  void account(Clock::time_point t0) {
    const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count();
    emulation_ns_->fetch_add(ns, std::memory_order_relaxed);  // relaxed: a sum read after the run
  }
  std::unique_ptr<emu::Env> inner_;
  std::atomic<std::int64_t>* emulation_ns_;
};

struct RunResult {
  double steps_per_second = 0;        // over the timed updates (after the warm-up)
  double whole_steps_per_second = 0;  // over the whole run(): warm-up, timed updates, closing checkpoint
  double seconds = 0;                 // the whole run()
  std::int64_t frames = 0;
  rt::TimeBreakdown t;
  double emulation = 0;  // seconds in core env step/reset, summed over the actor threads
};

RunResult run_trainer(const Options& o, rt::TrainConfig config, const std::shared_ptr<const ex::ExpertSampler>& sampler,
                      bool expert, rt::TrainMode mode) {
  char tmpl[] = "/tmp/xacktr-train-bench-XXXXXX";
  const char* dir = mkdtemp(tmpl);
  if (dir == nullptr) xacktr::throw_io(tmpl, "cannot create a temporary run folder");
  config.out_dir = dir;
  config.mode = mode;
  config.total_frames = static_cast<std::int64_t>(o.warmup + o.updates) * config.frames_per_update();
  // Progress rows at the start and the end of the timed updates (and between).
  config.log_interval_updates = o.warmup > 0 ? std::gcd(o.warmup, o.updates) : o.updates;
  if (!expert) config.expert_path.clear();
  auto emulation_ns = std::make_unique<std::atomic<std::int64_t>>(0);
  rt::TrainerHooks hooks;
  std::map<std::int64_t, rt::ProgressRow> rows;  // written on the inference thread, read after run()
  hooks.on_progress = [&rows](const rt::ProgressRow& row) { rows[row.update] = row; };
  std::atomic<std::int64_t>* counter = emulation_ns.get();
  const std::string env_name = config.env;
  hooks.make_core_env = [counter, env_name](int) {
    return std::make_unique<TimedEnv>(emu::make_env(env_name), counter);
  };
  if (expert && sampler) hooks.expert_source = std::make_unique<rt::SamplerExpertSource>(sampler);
  RunResult result;
  {
    rt::Trainer trainer(config, std::move(hooks));
    counter->store(0, std::memory_order_relaxed);  // construction resets every env: not training time
    const auto t0 = Clock::now();
    const rt::TrainProgress p = trainer.run();
    result.seconds = seconds_since(t0);
    result.frames = p.frames;
    result.t = trainer.time_breakdown();
  }
  result.emulation = static_cast<double>(counter->load(std::memory_order_relaxed)) * 1e-9;
  const double skip = config.preprocess.frame_skip;
  result.whole_steps_per_second = static_cast<double>(result.frames) / skip / std::max(1e-9, result.seconds);
  result.steps_per_second = result.whole_steps_per_second;
  if (o.warmup > 0) {
    const auto from = rows.find(o.warmup);
    const auto to = rows.find(o.warmup + o.updates);
    if (from == rows.end() || to == rows.end())
      throw xacktr::Error(xacktr::ErrorKind::kInternal, "train_bench: a timed update was not logged");
    result.steps_per_second = static_cast<double>(to->second.frames - from->second.frames) / skip /
                              std::max(1e-9, to->second.seconds - from->second.seconds);
  }
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
  return result;
}

std::shared_ptr<const ex::ExpertSampler> make_sampler(const Options& o, const rt::TrainConfig& base) {
  const auto t0 = Clock::now();
  if (!o.expert_file.empty()) {
    const auto dataset = ex::read_dataset(o.expert_file);
    auto s = std::make_shared<ex::ExpertSampler>(dataset, ex::SamplerOptions{.gamma = base.gamma}, o.expert_file);
    std::printf("expert: %s, %zu steps (loaded in %.1f s)\n", o.expert_file.c_str(), s->size(), seconds_since(t0));
    return s;
  }
  if (base.env.rfind("maze:", 0) != 0) {
    xacktr::throw_invalid_argument("train_bench: no in-process expert for '" + base.env + "'; pass --expert FILE");
  }
  const auto meta = ex::make_meta(base.env, {}, base.preprocess);
  ex::MazeSolver solver;
  ex::SolveReport report;
  const auto dataset = ex::solve_dataset(meta, solver, {.episodes = o.expert_episodes, .first_seed = 1}, &report);
  auto s =
      std::make_shared<ex::ExpertSampler>(dataset, ex::SamplerOptions{.gamma = base.gamma}, "in-process maze expert");
  std::printf("expert: in-process maze solver, %d trajectories, %zu steps (made in %.1f s)\n", report.episodes,
              s->size(), seconds_since(t0));
  return s;
}

int parse_int(const std::string& flag, const std::string& text, int lo, int hi) {
  char* end = nullptr;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (end == text.c_str() || *end != '\0' || v < lo || v > hi) {
    std::fprintf(stderr, "train_bench: %s needs an integer in [%d, %d], got '%s'\n", flag.c_str(), lo, hi,
                 text.c_str());
    std::exit(2);
  }
  return static_cast<int>(v);
}

bool has_word(const std::string& list, const std::string& word) {
  std::size_t pos = 0;
  while (pos <= list.size()) {
    const std::size_t comma = std::min(list.find(',', pos), list.size());
    if (list.substr(pos, comma - pos) == word) return true;
    pos = comma + 1;
  }
  return false;
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--no-limits") {
      o.limits = false;
      continue;
    }
    if (arg == "--no-train") {
      o.train = false;
      continue;
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr,
                   "usage: train_bench [--config FILE] [--env NAME] [--envs N] [--updates N] [--warmup N] [--runs N] "
                   "[--actor-threads N] "
                   "[--nn-threads N] [--expert FILE | --expert-episodes N] [--modes sync,pipelined] "
                   "[--experts none,expert] [--limit-seconds S] [--no-limits] [--no-train]\n");
      std::exit(2);
    }
    const std::string v = argv[++i];
    if (arg == "--config") {
      o.config_file = v;
    } else if (arg == "--env") {
      o.env = v;
    } else if (arg == "--envs") {
      o.envs = parse_int(arg, v, 1, 4096);
    } else if (arg == "--updates") {
      o.updates = parse_int(arg, v, 1, 1000000);
    } else if (arg == "--warmup") {
      o.warmup = parse_int(arg, v, 0, 1000000);
    } else if (arg == "--runs") {
      o.runs = parse_int(arg, v, 1, 1000);
    } else if (arg == "--actor-threads") {
      o.actor_threads = parse_int(arg, v, 0, 256);
    } else if (arg == "--nn-threads") {
      o.nn_threads = parse_int(arg, v, 0, 256);
    } else if (arg == "--expert") {
      o.expert_file = v;
    } else if (arg == "--expert-episodes") {
      o.expert_episodes = parse_int(arg, v, 1, 100000);
    } else if (arg == "--modes") {
      o.sync = has_word(v, "sync");
      o.pipelined = has_word(v, "pipelined");
    } else if (arg == "--experts") {
      o.without_expert = has_word(v, "none");
      o.with_expert = has_word(v, "expert");
    } else if (arg == "--limit-seconds") {
      o.limit_seconds = std::strtod(v.c_str(), nullptr);
      if (!(o.limit_seconds > 0 && o.limit_seconds < 3600)) {
        std::fprintf(stderr, "train_bench: --limit-seconds needs a positive number, got '%s'\n", v.c_str());
        std::exit(2);
      }
    } else {
      std::fprintf(stderr, "train_bench: unknown option '%s'\n", arg.c_str());
      std::exit(2);
    }
  }
  if ((!o.sync && !o.pipelined) || (!o.without_expert && !o.with_expert)) {
    std::fprintf(stderr, "train_bench: --modes takes sync and/or pipelined, --experts none and/or expert\n");
    std::exit(2);
  }
  return o;
}

int run(int argc, char** argv) {
  const Options o = parse(argc, argv);
  rt::TrainConfig base = o.config_file.empty() ? rt::TrainConfig{} : rt::load_train_config(o.config_file);
  base.env = o.env;
  base.num_envs = o.envs;
  base.actor_threads = o.actor_threads;
  base.nn_threads = o.nn_threads;
  base.progress_bar = false;
  base.log_interval_updates = 1000000;  // one progress line per run (the last update)
  base.checkpoint_interval_updates = 1000000;
  base.eval_interval_updates = 0;
  base.validate();
  double load1 = 0.0;
  if (std::FILE* f = std::fopen("/proc/loadavg", "r")) {
    if (std::fscanf(f, "%lf", &load1) != 1) load1 = 0.0;
    std::fclose(f);
  }
  std::printf(
      "train_bench: %s, %d envs x T=%d, paper net, frame skip %d, %d actor thread(s), %d nn threads, "
      "K-FAC statistics on %d of the %d rollout samples; load average %.1f on %u hardware threads\n",
      o.env.c_str(), o.envs, base.rollout_steps, base.preprocess.frame_skip, o.actor_threads, o.nn_threads,
      xacktr::kfac::statistics_sample_count(o.envs * base.rollout_steps, base.kfac), o.envs * base.rollout_steps, load1,
      std::thread::hardware_concurrency());
  std::printf("%s\n", rt::kernels_description().c_str());

  std::shared_ptr<const ex::ExpertSampler> sampler;
  if (o.with_expert) sampler = make_sampler(o, base);
  if (o.limits)
    train_bench::print_limits(train_bench::measure_limits(base, o.envs, o.limit_seconds, sampler.get()),
                              base.preprocess.frame_skip, o.envs, base.rollout_steps, base.nn_threads);
  if (!o.train) return 0;

  struct Case {
    rt::TrainMode mode;
    bool expert;
    std::string name;
    std::vector<RunResult> runs;
  };
  std::vector<Case> cases;
  for (int e = 0; e < 2; ++e) {
    if ((e == 0 && !o.without_expert) || (e == 1 && !o.with_expert)) continue;
    if (o.sync) cases.push_back({rt::TrainMode::kSynchronous, e == 1, e == 1 ? "sync + expert" : "sync", {}});
    if (o.pipelined) {
      cases.push_back({rt::TrainMode::kPipelined, e == 1, e == 1 ? "pipelined + expert" : "pipelined", {}});
    }
  }
  std::printf(
      "\nB. Trainer::run(), %d updates (%lld frames) timed after %d warm-up updates per run, %d run(s) per "
      "configuration, interleaved:\n",
      o.updates, static_cast<long long>(o.updates) * static_cast<long long>(base.frames_per_update()), o.warmup,
      o.runs);
  std::fflush(stdout);
  for (int r = 0; r < o.runs; ++r) {
    for (Case& c : cases) c.runs.push_back(run_trainer(o, base, sampler, c.expert, c.mode));
  }

  const int skip = base.preprocess.frame_skip;
  std::printf("\n  %-20s %16s %18s %9s %9s  %-16s %s\n", "configuration", "agent steps/s", "(min..max)", "frames/s",
              "vs 1500", "vs 1070 steps/s", "whole run()");
  for (const Case& c : cases) {
    std::vector<double> sps, whole;
    for (const RunResult& rr : c.runs) {
      sps.push_back(rr.steps_per_second);
      whole.push_back(rr.whole_steps_per_second);
    }
    const double med = median(sps);
    char vs_steps[16];
    std::snprintf(vs_steps, sizeof vs_steps, "%.2fx", med / kPaperAgentStepsPerSecond);
    std::printf("  %-20s %16.0f %8.0f..%-9.0f %9.0f %8.2fx  %-16s %.0f\n", c.name.c_str(), med,
                *std::min_element(sps.begin(), sps.end()), *std::max_element(sps.begin(), sps.end()), med * skip,
                med * skip / kPaperFramesPerSecond, vs_steps, median(whole));
  }
  std::printf("\n  time breakdown of the median run, the whole run(), seconds (%% of wall):\n");
  std::printf("  %-20s %7s | %-42s %16s %16s %16s | %16s %16s\n", "configuration", "wall",
              "acting | actors busy | core env", "inference", "waiting", "checkpoint", "learner busy", "learner idle");
  for (const Case& c : cases) {
    std::vector<const RunResult*> order;
    for (const RunResult& rr : c.runs) order.push_back(&rr);
    std::sort(order.begin(), order.end(),
              [](const RunResult* a, const RunResult* b) { return a->steps_per_second < b->steps_per_second; });
    const RunResult& m = *order[order.size() / 2];  // a real run: the upper middle one for an even count
    const double w = std::max(1e-9, m.t.wall);
    auto pct = [w](double s) { return 100.0 * s / w; };
    char acting[80];
    std::snprintf(acting, sizeof acting, "%6.1f (%3.0f%%) actors %5.1f core %5.1f", m.t.acting, pct(m.t.acting),
                  m.t.emulation, m.emulation);
    std::printf(
        "  %-20s %7.1f | %-42s %8.1f (%3.0f%%) %8.1f (%3.0f%%) %8.2f (%3.0f%%) | %8.1f (%3.0f%%) %8.1f (%3.0f%%)\n",
        c.name.c_str(), m.t.wall, acting, m.t.inference, pct(m.t.inference), m.t.waiting, pct(m.t.waiting),
        m.t.checkpointing, pct(m.t.checkpointing), m.t.learner, pct(m.t.learner), m.t.learner_idle,
        pct(m.t.learner_idle));
  }
  std::printf(
      "\n  acting = the inference thread waiting for the actor threads to step the envs; actors busy = the actor\n"
      "  threads stepping the envs (emulation + preprocessing + resets, summed; TimeBreakdown::emulation); core env =\n"
      "  seconds inside the core envs' step/reset alone (emulation without preprocessing, this benchmark's shim); "
      "inference =\n"
      "  policy forward + sampling (0 when the Trainer does not split it out); waiting = for parameters or a free\n"
      "  rollout buffer; checkpoint = the run's closing checkpoint (it waits for a pending K-FAC refresh). Paper "
      "anchor: about 1,500 frames/s (quoted as about 1,070 agent steps/s) on i7 + GTX 1080.\n");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "train_bench: %s\n", e.what());
    return 1;
  }
}

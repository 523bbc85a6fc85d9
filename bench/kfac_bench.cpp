// Cost of K-FAC on the paper's network (4x84x84 input, 18 actions, batch 640 = 32 envs x 20
// steps), two parts:
// 1. (default) Full learner updates side by side in one run: runtime::Learner::update (forward,
//    sampled-Fisher pass on the statistics subset, statistics, A2C backward, K-FAC step with the
//    amortized background refresh) against a plain momentum-SGD learner update (forward, A2C
//    backward, SGD step) on the same network, threads and rollout, split by phase, as a ratio,
//    and against the PyTorch K-FAC anchor of issue 6 (2.9 s per update on this machine).
//    The two sides run in alternating blocks of one refresh interval (each K-FAC block ends by
//    waiting for its refresh), so host drift hits both alike. Wall seconds per phase (mean over
//    the timed updates) and process CPU seconds per update (all threads: network threads and the
//    refresh worker; run with OMP_WAIT_POLICY=passive so spinning idle OpenMP workers do not
//    count).
// 2. (--layers) The optimizer alone with random data, per layer: statistics, refresh with exact
//    (eigen) vs factored (Cholesky) vs low-rank factored damping, preconditioning; thread CPU
//    seconds (median) (kfac_bench_layers.cpp).
// 3. (--accuracy) The low-rank A side against the exact factored damping on the fc layer
//    (kfac_bench_accuracy.cpp), synthetic and, with --checkpoint FILE, live factors.
// Usage: kfac_bench [--updates N] [--warmup W] [--block B] [--threads T] [--refresh-interval I]
//                   [--nice N] [--inline-refresh] [--full-stats] [--fraction F]
//                   [--stride S] [--stats-interval K] [--rank K] [--power-iterations Q]
//                   [--no-low-rank] [--layers [--batch N] [--repeats R] [--interval I]
//                   [--no-eigen-fc]] [--accuracy [--checkpoint FILE [--previous FILE]] [--spectrum]]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <span>
#include <string>
#include <vector>

#include "bench_timing.h"
#include "xacktr/core/rng.h"
#include "xacktr/kfac/kfac_optimizer.h"
#include "xacktr/nn/architecture.h"
#include "xacktr/nn/losses.h"
#include "xacktr/nn/network.h"
#include "xacktr/runtime/kernels.h"
#include "xacktr/runtime/learner.h"
#include "xacktr/runtime/rollout.h"
#include "xacktr/runtime/train_config.h"

using namespace xacktr::kfac;

// kfac_bench_accuracy.cpp and kfac_bench_layers.cpp.
int run_accuracy(const std::string& checkpoint, const std::string& previous, float damping, bool spectrum);
int run_layers(int batch, int repeats, int interval, bool eigen_fc, const KfacConfig& base);
using xacktr::bench::median;
using xacktr::bench::process_cpu_seconds;
using xacktr::bench::wall_seconds;

namespace {

using xacktr::runtime::Learner;
using xacktr::runtime::LearnerPhaseSeconds;
using xacktr::runtime::Rollout;
using xacktr::runtime::TrainConfig;

// A rollout of random frames (uint8 noise with a per-env brightness, so frames differ in
// structure), random actions, sparse rewards and a few episode ends.
Rollout random_rollout(xacktr::Rng& rng, int steps, int envs, std::size_t obs_bytes, int actions) {
  Rollout r;
  r.allocate(steps, envs, obs_bytes);
  for (int t = 0; t < steps; ++t) {
    for (int e = 0; e < envs; ++e) {
      const std::size_t i =
          (static_cast<std::size_t>(t) * static_cast<std::size_t>(envs)) + static_cast<std::size_t>(e);
      const auto base = static_cast<std::uint32_t>(40 + 5 * e);
      for (std::size_t b = 0; b < obs_bytes; ++b) {
        r.obs[i * obs_bytes + b] = static_cast<std::uint8_t>(base + rng.uniform_below(120));
      }
      r.actions[i] = static_cast<std::int32_t>(rng.uniform_below(static_cast<std::uint64_t>(actions)));
      r.rewards[i] = rng.uniform_float() < 0.05F ? 1.0F : 0.0F;
      r.dones[i] = rng.uniform_float() < 0.01F ? 1 : 0;
    }
  }
  for (auto& v : r.bootstrap_values) v = rng.uniform_float();
  return r;
}

// Wall seconds of one learner update by phase (SGD: fisher and statistics stay 0).
struct UpdateSeconds {
  double forward = 0.0, fisher = 0.0, statistics = 0.0, backward = 0.0, step = 0.0, total = 0.0;
};

// Every update of one side and, per timed block, its wall and process CPU seconds.
struct Side {
  std::vector<UpdateSeconds> updates;
  std::vector<double> block_wall, block_cpu;
  double finish_wall = 0.0;  // seconds in the blocks' `finish` (K-FAC: the refresh still running)
  int kfac_steps = 0;        // K-FAC side: timed updates that were K-FAC steps (not cold / skipped)
};

// Plain momentum-SGD learner update on the same network: forward, A2C loss + backward,
// v = m v + g, w -= lr v.
class SgdLearner {
 public:
  SgdLearner(const xacktr::nn::Architecture& arch, std::span<const float> params, int threads, int batch)
      : net_(arch),
        ws_(net_.layout(), batch, xacktr::nn::WorkspaceMode::kTraining),
        grads_(net_.layout().param_count()),
        velocity_(net_.layout().param_count(), 0.0F),
        d_logits_(static_cast<std::size_t>(batch) * static_cast<std::size_t>(arch.num_actions)),
        d_values_(static_cast<std::size_t>(batch)),
        returns_(static_cast<std::size_t>(batch)) {
    net_.set_params(params);
    net_.set_threads(threads);
  }

  UpdateSeconds update(const Rollout& rollout) {
    const int batch = rollout.samples();
    UpdateSeconds s;
    const double t0 = wall_seconds();
    net_.forward(ws_, rollout.obs, batch);
    const double t1 = wall_seconds();
    xacktr::nn::discounted_returns<float>(rollout.rewards, rollout.dones, rollout.bootstrap_values, 0.99, returns_);
    (void)xacktr::nn::a2c_loss<float>(ws_.logits(), ws_.values(), rollout.actions, returns_, {}, d_logits_, d_values_);
    net_.backward(ws_, d_logits_, d_values_, grads_);
    const double t2 = wall_seconds();
    auto params = net_.params();
    for (std::size_t i = 0; i < params.size(); ++i) {
      velocity_[i] = 0.9F * velocity_[i] + grads_[i];
      params[i] -= 1e-4F * velocity_[i];
    }
    const double t3 = wall_seconds();
    s.forward = t1 - t0;
    s.backward = t2 - t1;
    s.step = t3 - t2;
    s.total = t3 - t0;
    return s;
  }

 private:
  xacktr::nn::Network net_;
  xacktr::nn::Workspace ws_;
  std::vector<float> grads_, velocity_, d_logits_, d_values_, returns_;
};

UpdateSeconds kfac_update(Learner& learner, const Rollout& rollout, int& kfac_steps) {
  const double t0 = wall_seconds();
  const auto stats = learner.update(rollout, nullptr);
  const LearnerPhaseSeconds& p = stats.seconds;
  UpdateSeconds s;
  s.total = wall_seconds() - t0;
  s.forward = p.forward;
  s.fisher = p.fisher;
  s.statistics = p.statistics;
  s.backward = p.backward;
  s.step = p.step;
  kfac_steps += stats.report.kind == xacktr::runtime::StepReport::Kind::kPreconditioned ? 1 : 0;
  return s;
}

// Runs `count` updates of one side as a timed block. `finish` runs inside the block's timing
// after its last update (the K-FAC side: wait for a background refresh still in flight, so none
// of its work spills into the other side's block).
template <typename Update, typename Finish>
void timed_block(Side& side, int count, Update&& update, Finish&& finish) {
  const double cpu0 = process_cpu_seconds();
  const double wall0 = wall_seconds();
  for (int i = 0; i < count; ++i) side.updates.push_back(update());
  const double finish0 = wall_seconds();
  finish();
  side.finish_wall += wall_seconds() - finish0;
  side.block_wall.push_back(wall_seconds() - wall0);
  side.block_cpu.push_back(process_cpu_seconds() - cpu0);
}

double sum(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return s;
}

double mean_of(const std::vector<UpdateSeconds>& v, double UpdateSeconds::*field) {
  double s = 0.0;
  for (const auto& u : v) s += u.*field;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

double median_of(const std::vector<UpdateSeconds>& v, double UpdateSeconds::*field) {
  std::vector<double> x;
  x.reserve(v.size());
  for (const auto& u : v) x.push_back(u.*field);
  return median(x);
}

void print_row(const char* name, double kfac, double sgd) {
  if (sgd > 0.0) {
    std::printf("  %-44s %9.4f %9.4f %8.3fx\n", name, kfac, sgd, kfac / sgd);
  } else {
    std::printf("  %-44s %9.4f %9s %9s\n", name, kfac, "-", "-");
  }
}

// K-FAC (the runtime's own learner update) and plain SGD learner updates on the same network,
// threads and rollout, timed in alternating blocks of `block` updates (K-FAC first in even
// rounds, SGD first in odd ones), so slow drift of a shared host's speed hits both sides alike.
// K-FAC warms up to a refresh boundary and its blocks start at one, so each block requests one
// refresh and waits for it at its end: its time includes a whole refresh's work.
int run_learner(int updates, int warmup, int block, int threads, const KfacConfig& kfac) {
  constexpr int kSteps = 20, kEnvs = 32, kActions = 18;
  constexpr double kTorchKfacSeconds = 2.9;  // issue 6: ikostrikov-style PyTorch K-FAC, this machine
  const auto arch = xacktr::nn::Architecture::paper(kActions);
  xacktr::nn::Network init_net(arch);
  xacktr::Rng rng(7);
  init_net.init(rng);
  const auto& layout = init_net.layout();
  const Rollout rollout = random_rollout(rng, kSteps, kEnvs, layout.input_size(), kActions);
  const int batch = rollout.samples();
  if (block <= 0) block = kfac.refresh_interval_updates;
  const int rounds = std::max(1, (updates + block - 1) / block);
  // Warm-up ends on a refresh boundary: updates cold + j * interval install a refresh.
  int kfac_warmup = std::max(warmup, kfac.cold_iterations + kfac.refresh_interval_updates);
  kfac_warmup +=
      (kfac.refresh_interval_updates - (kfac_warmup - kfac.cold_iterations) % kfac.refresh_interval_updates) %
      kfac.refresh_interval_updates;
  std::printf(
      "learner update: paper net, batch %d, %d nn threads, Eigen %d.%d.%d\n%s\n"
      "timing: %d K-FAC / %d SGD warm-up updates, then %d rounds of one %d-update block per side, alternating\n",
      batch, threads, EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION, EIGEN_MINOR_VERSION,
      xacktr::runtime::kernels_description().c_str(), kfac_warmup, warmup, rounds, block);
  std::printf(
      "kfac: stats_sample_fraction %.4g (%d samples), stats_conv_location_stride %d, stats_interval_updates %d, "
      "refresh every %d (lag %d, %s, nice %d), eigen_max_dim %d, low_rank_a_rank %d (power iterations %d)\n",
      static_cast<double>(kfac.stats_sample_fraction), statistics_sample_count(batch, kfac),
      kfac.stats_conv_location_stride, kfac.stats_interval_updates, kfac.refresh_interval_updates,
      kfac.refresh_lag_updates, kfac.background_refresh ? "background" : "inline", kfac.refresh_thread_nice,
      kfac.eigen_max_dim, kfac.low_rank_a_rank, kfac.low_rank_power_iterations);

  SgdLearner sgd_learner(arch, init_net.params(), threads, batch);
  TrainConfig tc;
  tc.num_envs = kEnvs;
  tc.rollout_steps = kSteps;
  tc.nn_threads = threads;
  tc.expert_coef = 0.0F;  // no expert term on either side
  tc.kfac = kfac;
  Learner learner(arch, tc, init_net.params(), 99);

  int ignored = 0;
  for (int u = 0; u < kfac_warmup; ++u) (void)kfac_update(learner, rollout, ignored);
  learner.optimizer().finish_background_work();
  for (int u = 0; u < warmup; ++u) (void)sgd_learner.update(rollout);

  Side kf, sgd;
  auto kfac_block = [&] {
    timed_block(
        kf, block, [&] { return kfac_update(learner, rollout, kf.kfac_steps); },
        [&] { learner.optimizer().finish_background_work(); });
  };
  auto sgd_block = [&] {
    timed_block(
        sgd, block, [&] { return sgd_learner.update(rollout); }, [] {});
  };
  for (int r = 0; r < rounds; ++r) {
    if (r % 2 == 0) {
      kfac_block();
      sgd_block();
    } else {
      sgd_block();
      kfac_block();
    }
  }
  const int timed = rounds * block;
  std::printf("timed K-FAC updates that were K-FAC steps (not cold/skipped): %d of %d\n", kf.kfac_steps, timed);

  // Mean (not median) for phases that do not run every update (statistics interval, refreshes).
  std::printf("\nper update, wall seconds (mean)                   K-FAC       SGD    ratio\n");
  print_row("forward (rollout)", mean_of(kf.updates, &UpdateSeconds::forward),
            mean_of(sgd.updates, &UpdateSeconds::forward));
  print_row("sampled-Fisher pass (subset gather + bwd)", mean_of(kf.updates, &UpdateSeconds::fisher), 0.0);
  print_row("statistics (all layers)", mean_of(kf.updates, &UpdateSeconds::statistics), 0.0);
  print_row("A2C loss + backward", mean_of(kf.updates, &UpdateSeconds::backward),
            mean_of(sgd.updates, &UpdateSeconds::backward));
  print_row("optimizer step (K-FAC: + refresh waits)", mean_of(kf.updates, &UpdateSeconds::step),
            mean_of(sgd.updates, &UpdateSeconds::step));
  print_row("waiting at block ends for the refresh", kf.finish_wall / timed, 0.0);
  const double kf_wall = sum(kf.block_wall) / timed, sgd_wall = sum(sgd.block_wall) / timed;
  const double kf_cpu = sum(kf.block_cpu) / timed, sgd_cpu = sum(sgd.block_cpu) / timed;
  print_row("full update, wall (timed blocks)", kf_wall, sgd_wall);
  print_row("full update, wall (median update)", median_of(kf.updates, &UpdateSeconds::total),
            median_of(sgd.updates, &UpdateSeconds::total));
  print_row("full update, process CPU (all threads)", kf_cpu, sgd_cpu);
  std::vector<double> round_ratios;
  std::printf("\nK-FAC / SGD wall per round:");
  for (int r = 0; r < rounds; ++r) {
    round_ratios.push_back(kf.block_wall[static_cast<std::size_t>(r)] / sgd.block_wall[static_cast<std::size_t>(r)]);
    std::printf(" %.3fx", round_ratios.back());
  }
  std::printf(" (median %.3fx)\n", median(round_ratios));
  std::printf("K-FAC / SGD full update: %.3fx wall, %.3fx CPU (goal <= 1.15x)\n", kf_wall / sgd_wall, kf_cpu / sgd_cpu);
  std::printf("PyTorch K-FAC anchor %.1f s / K-FAC update: %.2fx faster (wall; goal >= 2x)\n", kTorchKfacSeconds,
              kTorchKfacSeconds / kf_wall);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  int batch = 640, repeats = 3, interval = 10, updates = 30, warmup = 3, block = 0, threads = 2;
  bool eigen_fc = true, layers = false, accuracy = false, spectrum = false;
  std::string checkpoint, previous;
  KfacConfig kfac;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const bool more = i + 1 < argc;
    if (arg == "--batch" && more)
      batch = std::stoi(argv[++i]);
    else if (arg == "--repeats" && more)
      repeats = std::stoi(argv[++i]);
    else if (arg == "--interval" && more)
      interval = std::stoi(argv[++i]);
    else if (arg == "--no-eigen-fc")
      eigen_fc = false;
    else if (arg == "--layers")
      layers = true;
    else if (arg == "--updates" && more)
      updates = std::stoi(argv[++i]);
    else if (arg == "--warmup" && more)
      warmup = std::stoi(argv[++i]);
    else if (arg == "--threads" && more)
      threads = std::stoi(argv[++i]);
    else if (arg == "--block" && more)
      block = std::stoi(argv[++i]);
    else if (arg == "--refresh-interval" && more) {
      kfac.refresh_interval_updates = std::stoi(argv[++i]);
      kfac.refresh_lag_updates = kfac.refresh_interval_updates;
    } else if (arg == "--nice" && more)
      kfac.refresh_thread_nice = std::stoi(argv[++i]);
    else if (arg == "--inline-refresh")
      kfac.background_refresh = false;
    else if (arg == "--full-stats") {
      kfac.stats_sample_fraction = 1.0F;
      kfac.stats_conv_location_stride = 1;
      kfac.stats_interval_updates = 1;
    } else if (arg == "--fraction" && more)
      kfac.stats_sample_fraction = std::stof(argv[++i]);
    else if (arg == "--stride" && more)
      kfac.stats_conv_location_stride = std::stoi(argv[++i]);
    else if (arg == "--stats-interval" && more)
      kfac.stats_interval_updates = std::stoi(argv[++i]);
    else if (arg == "--rank" && more)
      kfac.low_rank_a_rank = std::stoi(argv[++i]);
    else if (arg == "--power-iterations" && more)
      kfac.low_rank_power_iterations = std::stoi(argv[++i]);
    else if (arg == "--no-low-rank")
      kfac.low_rank_a_rank = 0;
    else if (arg == "--accuracy")
      accuracy = true;
    else if (arg == "--checkpoint" && more)
      checkpoint = argv[++i];
    else if (arg == "--previous" && more)
      previous = argv[++i];
    else if (arg == "--spectrum")
      spectrum = true;
    else {
      std::fprintf(stderr,
                   "usage: kfac_bench [--updates N] [--warmup W] [--block B] [--threads T] [--refresh-interval I]\n"
                   "                  [--nice N] [--inline-refresh] [--full-stats] [--fraction F] [--stride S]\n"
                   "                  [--stats-interval K] [--rank K] [--power-iterations Q] [--no-low-rank]\n"
                   "                  [--layers [--batch N] [--repeats R] [--interval I] [--no-eigen-fc]]\n"
                   "                  [--accuracy [--checkpoint FILE [--previous FILE]] [--spectrum]]\n");
      return 2;
    }
  }
  kfac.validate();
  if (accuracy) return run_accuracy(checkpoint, previous, kfac.damping, spectrum);
  if (layers) return run_layers(batch, repeats, interval, eigen_fc, kfac);
  return run_learner(updates, warmup, block, threads, kfac);
}

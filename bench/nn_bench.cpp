// nn_bench: the paper network's throughput next to the machine's Eigen GEMM throughput, measured in
// the same run with the same thread count:
//   forward, batch 32 (inference: one step of 32 envs)
//   forward + backward, batch 640 (training: 32 envs x 20 steps)
//   learner step, batch 640: forward + sampled-Fisher backward (G side only) + loss backward
// Each line prints samples/s, GFLOP/s and the fraction of the GEMM roof.
//
//   build/release/bench/nn_bench [--threads N] [--actions A] [--seconds S] [--profile forward32|fwd-bwd640]
// --profile runs only that measurement, for --seconds, without the roof: a target for
// `perf record` (docs/BENCHMARKS.md, "Where the network's time goes").
// Plain timed main (medians of interleaved rounds); linked through xacktr_add_bench.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#if defined(_OPENMP)
#include <omp.h>
#endif

#include "bench_timing.h"
#include "gemm_roof.h"
#include "xacktr/core/rng.h"
#include "xacktr/nn/build_info.h"
#include "xacktr/nn/losses.h"
#include "xacktr/nn/network.h"

namespace {

using xacktr::bench::seconds_per_call;
using namespace xacktr;

struct Options {
  int threads = 2;
  int actions = 18;
  double seconds = 2.0;  // per measurement, over all rounds
  std::string profile;   // "" (the whole report), "forward32" or "fwd-bwd640"
};

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const auto value = [&]() -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "nn_bench: %s needs a value\n", arg.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (arg == "--threads") {
      o.threads = std::atoi(value());
    } else if (arg == "--actions") {
      o.actions = std::atoi(value());
    } else if (arg == "--seconds") {
      o.seconds = std::atof(value());
    } else if (arg == "--profile") {
      o.profile = value();
      if (o.profile != "forward32" && o.profile != "fwd-bwd640") {
        std::fprintf(stderr, "nn_bench: --profile takes forward32 or fwd-bwd640\n");
        std::exit(2);
      }
    } else {
      std::fprintf(stderr,
                   "usage: nn_bench [--threads N] [--actions A] [--seconds S] [--profile forward32|fwd-bwd640]\n");
      std::exit(2);
    }
  }
  if (o.threads < 1 || o.actions < 1 || o.seconds <= 0) {
    std::fprintf(stderr, "nn_bench: threads, actions and seconds must be positive\n");
    std::exit(2);
  }
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  const Options opt = parse(argc, argv);
#if defined(_OPENMP)
  const char* parallel = "OpenMP";
#else
  const char* parallel = "no OpenMP: 1 thread";
#endif

  // Eigen's kernels never start threads of their own (EIGEN_DONT_PARALLELIZE), so the roof's and
  // nn's GEMMs are single-threaded inside their teams. Nothing lowers this thread's OpenMP team
  // size: nn workspaces size their per-thread scratch for it when constructed (network.h), and a
  // workspace made under omp_set_num_threads(1) would run every "2-thread" forward on one thread.

  nn::Network net(nn::Architecture::paper(opt.actions));
  Rng rng(1);
  net.init(rng);
  net.set_threads(opt.threads);
  const nn::NetworkLayout& layout = net.layout();
  const double fwd_flops = 2.0 * layout.macs_per_sample();
  const double conv1_input_grad = 2.0 * layout.layer(0).macs_per_sample();  // not computed
  const double fwd_bwd_flops = 3.0 * fwd_flops - conv1_input_grad;
  // + a backward without the weight-gradient GEMMs: only input gradients, none for conv1.
  const double learner_flops = fwd_bwd_flops + (fwd_flops - conv1_input_grad);

  std::vector<std::uint8_t> obs(layout.input_size() * 640);
  for (auto& x : obs) x = static_cast<std::uint8_t>(rng.uniform_below(256));
  nn::Workspace infer(layout, 32, nn::WorkspaceMode::kInference);
  nn::Workspace train(layout, 640, nn::WorkspaceMode::kTraining);
  std::vector<float> grads(net.params().size());
  std::vector<float> d_logits(static_cast<std::size_t>(opt.actions) * 640), d_values(640);
  std::vector<std::int32_t> actions(640);
  std::vector<float> returns(640, 1.0F);
  const auto loss_grads = [&] {
    nn::sample_actions<float>(train.logits(), rng, actions);
    (void)nn::a2c_loss<float>(train.logits(), train.values(), actions, returns, {}, d_logits, d_values);
  };
  const auto forward32 = [&] { net.forward(infer, std::span(obs).first(layout.input_size() * 32), 32); };
  const auto fwd_bwd = [&] {
    net.forward(train, obs, 640);
    loss_grads();
    net.backward(train, d_logits, d_values, grads);
  };
  const auto learner = [&] {
    net.forward(train, obs, 640);
    loss_grads();
    net.backward(train, d_logits, d_values, grads, {.param_grads = false});  // stands in for Fisher targets
    net.backward(train, d_logits, d_values, grads);
  };

  if (!opt.profile.empty()) {
    const bool fwd = opt.profile == "forward32";
    const double per_call = fwd ? seconds_per_call(forward32, opt.seconds) : seconds_per_call(fwd_bwd, opt.seconds);
    std::printf("nn_bench --profile %s: %.0f samples/s\n", opt.profile.c_str(), (fwd ? 32 : 640) / per_call);
    return 0;
  }

  // The roof: a large square float GEMM in the kernels the network runs (gemm_roof.h).
  const int g = 1536;
  bench::GemmRoof roof_gemm_kernel(g, opt.threads);
  const auto roof_gemm = [&] { roof_gemm_kernel.run(); };

  // Rounds interleave the roof with the measurements, so that load from other processes hits both;
  // each round's ratio is taken within the round and the median round is reported.
  constexpr int kRounds = 5;
  const double slice = opt.seconds / kRounds;
  std::vector<double> roof_g, fwd_r, fb_r, learner_r, fwd_frac, fb_frac, learner_frac;
  for (int round = 0; round < kRounds; ++round) {
    const double roof = roof_gemm_kernel.flops() / seconds_per_call(roof_gemm, slice) / 1e9;
    const double f = 32 / seconds_per_call(forward32, slice);
    const double fb = 640 / seconds_per_call(fwd_bwd, slice);
    const double l = 640 / seconds_per_call(learner, slice);
    roof_g.push_back(roof);
    fwd_r.push_back(f);
    fb_r.push_back(fb);
    learner_r.push_back(l);
    fwd_frac.push_back(f * fwd_flops / 1e9 / roof);
    fb_frac.push_back(fb * fwd_bwd_flops / 1e9 / roof);
    learner_frac.push_back(l * learner_flops / 1e9 / roof);
  }
  using xacktr::bench::median;
  const double roof = median(roof_g);

  std::printf(
      "nn_bench: paper network (%d actions, %.2f MFLOP/sample forward), %d thread(s), %s, median of %d rounds\n"
      "kernels: nn %s (%s)\n",
      opt.actions, fwd_flops / 1e6, opt.threads, parallel, kRounds,
      nn::isa_level().empty() ? "one ISA" : nn::isa_level().c_str(), nn::simd_instruction_sets().c_str());
  std::printf("%-50s %10s %9s %8s\n", "measurement", "samples/s", "GFLOP/s", "of roof");
  std::printf("%-50s %10s %9.1f %7.1f%%\n", "Eigen GEMM 1536^3 float (roof)", "-", roof, 100.0);
  const auto line = [&](const char* name, const std::vector<double>& rates, const std::vector<double>& fracs,
                        double flops) {
    const double rate = median(rates);
    std::printf("%-50s %10.0f %9.1f %7.1f%%\n", name, rate, rate * flops / 1e9, 100.0 * median(fracs));
  };
  line("forward, batch 32 (inference)", fwd_r, fwd_frac, fwd_flops);
  line("forward+backward, batch 640 (training)", fb_r, fb_frac, fwd_bwd_flops);
  line("learner step, batch 640 (fwd + G-only + full bwd)", learner_r, learner_frac, learner_flops);
  std::printf("roof-limited: forward %.0f samples/s, forward+backward %.0f samples/s\n", roof * 1e9 / fwd_flops,
              roof * 1e9 / fwd_bwd_flops);
  return 0;
}

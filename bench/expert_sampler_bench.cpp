// Expert minibatch sampler: memory held and time per 256-sample minibatch at the paper's
// Montezuma dataset size (170,000 expert steps), on maze data made by the maze solver.
//
//   expert_sampler_bench [--steps N] [--env maze:my-way-home] [--data FILE] [--save FILE]
//                        [--batches B] [--batch K]
//
// Without --data it solves maze episodes until N steps exist (minutes; --save keeps them).
// Prints the sampler's memory breakdown, process RSS growth, build time, and ms per minibatch
// (mean, median, p99), next to the uncompressed sizes for comparison.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <string>
#include <vector>

#include "bench_timing.h"
#include "xacktr/expert/dataset_io.h"
#include "xacktr/expert/maze_solver.h"
#include "xacktr/expert/plane_codec.h"
#include "xacktr/expert/sampler.h"

namespace {

using Clock = std::chrono::steady_clock;
using xacktr::bench::seconds_since;

std::size_t rss_bytes() {
  std::ifstream statm("/proc/self/statm");
  std::size_t pages = 0, resident = 0;
  statm >> pages >> resident;
  return resident * 4096;
}

// CPU time of this thread: robust against other processes sharing the cores.
using xacktr::bench::thread_cpu_seconds;

double mib(std::size_t bytes) { return static_cast<double>(bytes) / (1024.0 * 1024.0); }

}  // namespace

int main(int argc, char** argv) {
  using namespace xacktr::expert;
  std::size_t target_steps = 170000;
  std::string env_name = "maze:my-way-home";
  std::string data_path, save_path;
  int batches = 400;
  std::size_t batch = kDefaultExpertBatchSize;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--steps")
      target_steps = std::strtoul(argv[i + 1], nullptr, 10);
    else if (a == "--env")
      env_name = argv[i + 1];
    else if (a == "--data")
      data_path = argv[i + 1];
    else if (a == "--save")
      save_path = argv[i + 1];
    else if (a == "--batches")
      batches = std::atoi(argv[i + 1]);
    else if (a == "--batch")
      batch = std::strtoul(argv[i + 1], nullptr, 10);
    else {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return 2;
    }
  }
  try {
    ExpertDataset dataset;
    auto t0 = Clock::now();
    if (!data_path.empty()) {
      dataset = read_dataset(data_path);
    } else {
      const DatasetMeta meta = make_meta(env_name, {}, xacktr::emu::PreprocessConfig{});
      MazeSolver solver;
      SolveOptions options;
      options.first_seed = 1;
      while (dataset.total_steps() < target_steps) {
        options.episodes = 64;
        ExpertDataset part = solve_dataset(meta, solver, options);
        options.first_seed += 100000;  // disjoint seed ranges (failures skip seeds)
        if (dataset.trajectories.empty()) dataset.meta = part.meta;
        for (auto& t : part.trajectories) dataset.trajectories.push_back(std::move(t));
      }
      std::printf("solved %zu trajectories, %zu steps in %.1f s\n", dataset.trajectories.size(), dataset.total_steps(),
                  seconds_since(t0));
      if (!save_path.empty()) write_dataset(save_path, dataset);
    }
    const std::size_t rss_before = rss_bytes();
    t0 = Clock::now();
    const ExpertSampler sampler(dataset, SamplerOptions{}, data_path.empty() ? env_name : data_path);
    const double build_s = seconds_since(t0);
    const std::size_t rss_after = rss_bytes();
    const SamplerMemory m = sampler.memory();
    const std::size_t obs_bytes = sampler.observation_spec().bytes();
    std::printf("dataset: %s, %zu trajectories, %zu expert steps, observation %dx%dx%d\n",
                dataset.meta.env_name.c_str(), dataset.trajectories.size(), m.steps,
                sampler.observation_spec().channels, sampler.observation_spec().height,
                sampler.observation_spec().width);
    std::printf("build (verified replay + dedup + compression): %.1f s (%.0f steps/s)\n", build_s,
                static_cast<double>(m.steps) / build_s);
    std::printf("memory: sampler holds %.1f MiB (RSS grew %.1f MiB)\n", mib(m.total_bytes),
                mib(rss_after > rss_before ? rss_after - rss_before : 0));
    std::printf("  planes: %zu references, %zu unique (%.1f%%), %.1f MiB compressed from %.1f MiB raw (%.2fx)\n",
                m.plane_refs, m.unique_planes, 100.0 * static_cast<double>(m.unique_planes) / m.plane_refs,
                mib(m.stored_bytes), mib(m.raw_plane_bytes),
                static_cast<double>(m.raw_plane_bytes) / static_cast<double>(std::max<std::size_t>(1, m.stored_bytes)));
    std::printf("  for comparison: raw single frames %.1f MiB, raw stacks %.1f MiB\n",
                mib(m.steps * obs_bytes / static_cast<std::size_t>(sampler.observation_spec().channels)),
                mib(m.steps * obs_bytes));
    xacktr::Rng rng(1);
    ExpertBatch out;
    sampler.sample(batch, rng, out);  // warm up buffers
    std::vector<double> ms;
    std::vector<double> cpu_ms;
    ms.reserve(static_cast<std::size_t>(batches));
    std::uint64_t checksum = 0;
    for (int b = 0; b < batches; ++b) {
      const auto t = Clock::now();
      const double c = thread_cpu_seconds();
      sampler.sample(batch, rng, out);
      cpu_ms.push_back((thread_cpu_seconds() - c) * 1e3);
      ms.push_back(seconds_since(t) * 1e3);
      checksum += out.observations[static_cast<std::size_t>(b) % out.observations.size()];
    }
    const auto summarize = [](std::vector<double> v, const char* what) {
      std::sort(v.begin(), v.end());
      double mean = 0;
      for (const double x : v) mean += x;
      mean /= static_cast<double>(v.size());
      const double med = xacktr::bench::median(v);
      std::printf("  %s: mean %.3f ms, median %.3f ms, p99 %.3f ms\n", what, mean, med, v[v.size() * 99 / 100]);
      return med;
    };
    std::printf("minibatch of %zu observations (%zu planes decoded) over %d batches (checksum %llu):\n", batch,
                batch * static_cast<std::size_t>(sampler.observation_spec().channels), batches,
                static_cast<unsigned long long>(checksum));
    const double cpu_median = summarize(cpu_ms, "thread CPU time");
    summarize(ms, "wall time      ");

    // Side by side in the same run: the codec against a plain copy of the same planes.
    const std::size_t plane = obs_bytes / static_cast<std::size_t>(sampler.observation_spec().channels);
    const std::size_t sample_planes = std::min<std::size_t>(4096, sampler.size());
    std::vector<std::uint8_t> raw(sample_planes * plane), stack(obs_bytes);
    std::vector<std::vector<std::uint8_t>> packed(sample_planes);
    std::size_t packed_bytes = 0;
    for (std::size_t i = 0; i < sample_planes; ++i) {
      sampler.observation(i * (sampler.size() / sample_planes), stack);
      std::memcpy(raw.data() + i * plane, stack.data() + obs_bytes - plane, plane);  // newest plane
      compress_plane(std::span(raw.data() + i * plane, plane), packed[i]);
      packed_bytes += packed[i].size();
    }
    std::vector<std::uint8_t> dst(plane);
    double c = thread_cpu_seconds();
    for (int rep = 0; rep < 8; ++rep) {
      for (std::size_t i = 0; i < sample_planes; ++i) decompress_plane(packed[i], dst);
    }
    const double decode_us = (thread_cpu_seconds() - c) * 1e6 / (8.0 * static_cast<double>(sample_planes));
    c = thread_cpu_seconds();
    for (int rep = 0; rep < 8; ++rep) {
      for (std::size_t i = 0; i < sample_planes; ++i) std::memcpy(dst.data(), raw.data() + i * plane, plane);
      checksum += dst[rep];
    }
    const double copy_us = (thread_cpu_seconds() - c) * 1e6 / (8.0 * static_cast<double>(sample_planes));
    std::printf(
        "codec on %zu planes: %.2fx smaller; decode %.2f us/plane vs memcpy %.2f us/plane (%.1fx); "
        "minibatch median CPU %.3f ms = %.2f us per plane\n",
        sample_planes, static_cast<double>(sample_planes * plane) / static_cast<double>(packed_bytes), decode_us,
        copy_us, decode_us / std::max(copy_us, 1e-9), cpu_median,
        cpu_median * 1e3 / static_cast<double>(batch * static_cast<std::size_t>(sampler.observation_spec().channels)));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "expert_sampler_bench: %s\n", e.what());
    return 1;
  }
  return 0;
}

// What the collectives of a data-parallel update cost (docs/scale-out.md), per message kind:
//   gradient  sum() of the paper's network's parameters (+4 loss scalars), every update
//   stats     all_gather() of the K-FAC statistics samples' observations (40 of the run's 640
//             samples, 4x84x84 bytes each, split evenly over the ranks), every update
//   stats-new the same into a fresh buffer each call (what page faults cost on this machine)
//   episodes  all_gather() of a few finished episodes (0.5 KB), every update
//   stop      any() of the stop flag (1 float), every update
//   sum-N     sum() of N floats, for the latency / bandwidth curve of the model
// Median wall microseconds per call over `repeats` calls, printed by rank 0 with the bytes each
// rank sends (a reduce-scatter + all-gather sends 2 (n-1)/n of the data). Run it under mpirun:
//
//   mpirun --oversubscribe -np 2 communicator_bench [repeats]        (default 30)
//
// Without mpirun it measures a 2-thread group in this process (the same code, no transport).
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "bench_timing.h"
#include "xacktr/nn/layout.h"
#include "xacktr/runtime/communicator.h"

namespace {

using xacktr::bench::median;
using xacktr::bench::wall_seconds;
using xacktr::runtime::Communicator;

constexpr int kStatsSamples = 40;
constexpr std::size_t kObservationBytes = 4 * 84 * 84;

double median_us(Communicator& c, int repeats, const std::function<void()>& op) {
  op();  // warm-up: buffers, connections
  std::vector<double> times;
  for (int i = 0; i < repeats; ++i) {
    (void)c.any(false);  // start together
    const double t0 = wall_seconds();
    op();
    times.push_back((wall_seconds() - t0) * 1e6);
  }
  return median(times);
}

void report(Communicator& c, const char* what, double us, double sent_bytes) {
  if (c.rank() != 0) return;
  std::printf("%-10s %10.1f us  %12.0f bytes sent per rank  %8.3f GB/s\n", what, us, sent_bytes,
              us > 0 ? sent_bytes / (us * 1e3) : 0.0);
}

void run(Communicator& c, int repeats) {
  const int n = c.size();
  const double share = 2.0 * (n - 1) / n;
  const std::size_t params = xacktr::nn::NetworkLayout(xacktr::nn::Architecture::paper(8)).param_count() + 4;
  std::vector<float> grads(params, 1.0F);
  report(c, "gradient", median_us(c, repeats, [&] { c.sum(grads); }), share * static_cast<double>(params) * 4);
  const std::vector<std::uint8_t> obs(kStatsSamples / n * kObservationBytes, 7);
  xacktr::runtime::Gathered gathered;  // reused, as the K-FAC statistics path does
  report(c, "stats", median_us(c, repeats, [&] { c.all_gather(obs, gathered); }),
         static_cast<double>(obs.size()) * (n - 1));
  report(c, "stats-new", median_us(c, repeats, [&] { (void)c.all_gather(obs); }),
         static_cast<double>(obs.size()) * (n - 1));
  const std::vector<std::uint8_t> episodes(512, 1);
  report(c, "episodes", median_us(c, repeats, [&] { c.all_gather(episodes, gathered); }), 512.0 * (n - 1));
  report(c, "stop", median_us(c, repeats, [&] { (void)c.any(false); }), share * 4);
  for (std::size_t floats = 16; floats <= (std::size_t{1} << 23); floats *= 8) {
    std::vector<float> v(floats, 1.0F);
    const std::string name = "sum-" + std::to_string(floats);
    report(c, name.c_str(), median_us(c, repeats, [&] { c.sum(v); }), share * static_cast<double>(floats) * 4);
  }
}

}  // namespace

int main(int argc, char** argv) {
  const int repeats = argc > 1 ? std::atoi(argv[1]) : 30;
  if (xacktr::runtime::launched_by_mpirun()) {
    auto world = xacktr::runtime::make_mpi_communicator();
    if (world->rank() == 0)
      std::printf("transport: %s, %d ranks, %d repeats\n", world->transport(), world->size(), repeats);
    run(*world, repeats);
    return 0;
  }
  auto group = xacktr::runtime::make_thread_group(2);
  std::printf("transport: %s, 2 ranks, %d repeats\n", group[0]->transport(), repeats);
  std::thread other([&] { run(*group[1], repeats); });
  run(*group[0], repeats);
  other.join();
  return 0;
}

// Lock-free rings (rings/spsc_ring.h, mpmc_ring.h) against the usual
// queues, side by side in one run (docs/runtime-rings.md):
//
//   1. ring throughput (ring_bench_throughput.cpp): 8-byte items, 1 producer thread + 1 consumer
//      thread, million messages/s, in peer groups: spinning waits, blocking waits, batches, MPMC;
//   2. frame transfer (ring_bench_frames.cpp): 84x84x4-byte observations, GB/s, as "copy into a
//      pool slot, hand the index over, read in place, hand the index back", against limits that
//      do the same work on the same pool (one thread; two threads without per-frame hand-over).
//
// Comparators (each skipped with a note when its Debian package was absent at configure time):
// moodycamel::ReaderWriterQueue, BlockingReaderWriterQueue and BlockingReaderWriterCircularBuffer
// (libreaderwriterqueue-dev), moodycamel::ConcurrentQueue (libconcurrentqueue-dev),
// boost::lockfree::spsc_queue (libboost-dev), and a bounded std::mutex + std::condition_variable
// queue. Every spin loop uses the same backoff (64 pauses, then yield) so that a busy machine
// penalises all queues alike. Each candidate runs once per round, --runs rounds, interleaved in
// time; the table gives the best round (the least disturbed), the median and the spread.
//
//   ring_bench [--items N] [--frames N] [--pool-frames N] [--capacity N] [--runs N]
//              [--only throughput|frames]
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include "ring_bench_harness.h"
#include "xacktr/rings/wait.h"

namespace {

std::uint64_t parse_count(const char* flag, const char* text) {
  char* end = nullptr;
  const unsigned long long v = std::strtoull(text, &end, 10);
  if (end == text || *end != '\0' || v == 0) {
    std::fprintf(stderr, "ring_bench: %s needs a positive integer, got '%s'\n", flag, text);
    std::exit(2);
  }
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  ring_bench::Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (i + 1 >= argc) {
      std::fprintf(stderr,
                   "usage: ring_bench [--items N] [--frames N] [--pool-frames N] [--capacity N] [--runs N] "
                   "[--only throughput|frames]\n");
      return 2;
    }
    const char* value = argv[++i];
    if (arg == "--items") {
      o.items = parse_count("--items", value);
    } else if (arg == "--frames") {
      o.frames = parse_count("--frames", value);
    } else if (arg == "--pool-frames") {
      o.pool_frames = parse_count("--pool-frames", value);
    } else if (arg == "--capacity") {
      o.capacity = parse_count("--capacity", value);
    } else if (arg == "--only" && (std::string(value) == "throughput" || std::string(value) == "frames")) {
      o.only = value;
    } else if (arg == "--runs") {
      o.runs = static_cast<int>(parse_count("--runs", value));
    } else {
      std::fprintf(stderr, "ring_bench: unknown option '%s'\n", arg.c_str());
      return 2;
    }
  }
  double load1 = 0.0;
  if (std::FILE* f = std::fopen("/proc/loadavg", "r")) {
    if (std::fscanf(f, "%lf", &load1) != 1) load1 = 0.0;
    std::fclose(f);
  }
  std::printf(
      "ring_bench: %u hardware threads, load average %.1f; producer pinned to CPU 0, consumer to CPU 1;\n"
      "%d rounds, each round runs every candidate once (interleaved, so load changes hit all alike);\n"
      "kPark protocol: %s\n",
      std::thread::hardware_concurrency(), load1, o.runs,
      xacktr::rings::detail::heavy_barrier_available()
          ? "release publications + membarrier before parking (asymmetric)"
          : "seq_cst publications (membarrier unavailable: same as kParkPortable)");

  if (o.only != "frames") {
    std::printf("\n1. ring throughput: 8-byte items, 1 producer + 1 consumer thread, capacity %zu, %llu items\n",
                o.capacity, static_cast<unsigned long long>(o.items));
    print(ring_bench::best_of_rounds(o, ring_bench::throughput_rows), "Mmsg/s");
  }
  if (o.only != "throughput") {
    std::printf("\n2. frame transfer: %d-byte (84x84x4) observations, pool of %zu frames, %llu frames\n", 84 * 84 * 4,
                o.pool_frames, static_cast<unsigned long long>(o.frames));
    print(ring_bench::best_of_rounds(o, ring_bench::frame_rows), "GB/s");
  }
  std::printf("\n(* = xacktr; ratio = best round / the group's reference, and in brackets median / median)\n");
  return 0;
}

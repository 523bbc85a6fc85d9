// Emulated MHz of the 6502 core (emu/m6502.h) running Klaus Dormann's functional test image on a
// flat 64 KiB RAM bus, best of several runs.
//
//   cpu_bench [path/to/6502_functional_test.bin] [runs]
//
// Default image: <source>/../shared/testdata/6502-functional/6502_functional_test.bin (or
// $XACKTR_TESTDATA/6502-functional/... when set), the same file the tests use. Best = least
// process CPU time (wall time is printed too): on a shared machine CPU time is less disturbed by
// other jobs. The run_until cycle count includes up to 1M cycles spent in the success loop before
// the slice ends; step() stops right after the first trap JMP (96,241,364 + 3 cycles).
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "bench_timing.h"
#include "xacktr/core/error.h"
#include "xacktr/core/file_io.h"
#include "xacktr/emu/m6502.h"

namespace {

using xacktr::bench::process_cpu_seconds;

using xacktr::emu::FlatMemoryBus;
using xacktr::emu::M6502;

std::filesystem::path default_image() {
  std::filesystem::path dir;
  if (const char* env = std::getenv("XACKTR_TESTDATA"); env != nullptr && *env != '\0') {
    dir = env;
  } else {
    dir = std::filesystem::path(XACKTR_BENCH_SOURCE_DIR).parent_path() / "shared" / "testdata";
  }
  return dir / "6502-functional" / "6502_functional_test.bin";
}

struct RunResult {
  std::uint64_t cycles = 0;
  double seconds = 0.0;      // wall clock
  double cpu_seconds = 0.0;  // process CPU time: less disturbed when other jobs share the cores
  std::uint16_t trap_pc = 0;
};

enum class Driver { kRunUntil, kStep };

// One full run: load, start at $0400, run until an instruction jumps to itself. kRunUntil drives
// the core in 1M-cycle slices (how a console runs it per frame), kStep calls step() once per
// instruction (the cost of leaving the dispatch loop after every instruction).
RunResult run_once(const std::vector<std::uint8_t>& image, Driver driver) {
  auto bus = std::make_unique<FlatMemoryBus>();
  std::memcpy(bus->ram.data(), image.data(), bus->ram.size());
  M6502<FlatMemoryBus> cpu(*bus);
  cpu.state().pc = 0x0400;
  cpu.state().s = 0xFF;
  const auto start = std::chrono::steady_clock::now();
  const double cpu_start = process_cpu_seconds();
  if (driver == Driver::kRunUntil) {
    for (;;) {
      cpu.run_until(cpu.state().cycles + 1'000'000);
      const std::uint16_t pc = cpu.state().pc;
      cpu.step();
      if (cpu.state().pc == pc || cpu.state().jammed || cpu.state().cycles > 1'000'000'000) break;
    }
  } else {
    for (;;) {
      const std::uint16_t pc = cpu.state().pc;
      cpu.step();
      if (cpu.state().pc == pc || cpu.state().jammed || cpu.state().cycles > 1'000'000'000) break;
    }
  }
  const double cpu_stop = process_cpu_seconds();
  const auto stop = std::chrono::steady_clock::now();
  return {cpu.state().cycles, std::chrono::duration<double>(stop - start).count(), cpu_stop - cpu_start,
          cpu.state().pc};
}

RunResult best_of(const std::vector<std::uint8_t>& image, Driver driver, int runs) {
  RunResult best;
  for (int i = 0; i < runs; ++i) {
    const RunResult r = run_once(image, driver);
    if (i == 0 || r.cpu_seconds < best.cpu_seconds) best = r;
  }
  return best;
}

double mhz(const RunResult& r) { return static_cast<double>(r.cycles) / r.cpu_seconds / 1e6; }
double wall_mhz(const RunResult& r) { return static_cast<double>(r.cycles) / r.seconds / 1e6; }

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::filesystem::path path = argc > 1 ? std::filesystem::path(argv[1]) : default_image();
    const int runs = argc > 2 ? std::max(1, std::atoi(argv[2])) : 7;
    const std::vector<std::uint8_t> image = xacktr::read_file(path);
    if (image.size() != 65536) {
      std::fprintf(stderr, "cpu_bench: %s: expected a 65536-byte image, got %zu bytes\n", path.c_str(), image.size());
      return 3;
    }
    // Interleaved so that machine load affects both drivers alike.
    RunResult by_run;
    RunResult by_step;
    for (int i = 0; i < runs; ++i) {
      const RunResult r = best_of(image, Driver::kRunUntil, 1);
      const RunResult t = best_of(image, Driver::kStep, 1);
      if (i == 0 || r.cpu_seconds < by_run.cpu_seconds) by_run = r;
      if (i == 0 || t.cpu_seconds < by_step.cpu_seconds) by_step = t;
    }
    const bool ok = by_run.trap_pc == 0x3469 && by_step.trap_pc == 0x3469;
    std::printf("6502 Dormann functional test (%s): trap PC $%04X, best of %d runs each\n", ok ? "success" : "FAILURE",
                by_run.trap_pc, runs);
    std::printf("%-22s %10s %9s %9s %9s %9s %6s\n", "driver", "cycles", "cpu s", "MHz(cpu)", "wall s", "MHz(wall)",
                "ratio");
    const auto row = [](const char* name, const RunResult& r, double ratio) {
      std::printf("%-22s %10llu %9.4f %9.1f %9.4f %9.1f %6.2f\n", name, static_cast<unsigned long long>(r.cycles),
                  r.cpu_seconds, mhz(r), r.seconds, wall_mhz(r), ratio);
    };
    row("run_until (1M slices)", by_run, 1.0);
    row("step() per instruction", by_step, mhz(by_step) / mhz(by_run));
    return ok ? 0 : 1;
  } catch (const xacktr::Error& e) {
    std::fprintf(stderr, "cpu_bench: %s\n", e.what());
    return 4;
  }
}

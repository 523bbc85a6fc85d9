// The run checkpoint (TRUN, train_checkpoint.h load_run_state: what `xacktr train --resume` reads):
// every damaged or foreign file is rejected with Error(kBadInput) and a printable message; an
// accepted one is what the trainer writes back, byte for byte (older versions: after one write,
// the next load and write give the same bytes).
#include <cstring>

#include "fuzz_support.h"
#include "run_state_fixture.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace xacktr;
  static const std::unique_ptr<fuzz::RunStateFixture> f = fuzz::make_run_state_fixture();
  const std::vector<std::uint8_t> bytes = fuzz::repair_checksums(std::span(data, size));
  auto load = [&](std::span<const std::uint8_t> blob) {
    runtime::detail::load_run_state("fuzz TRUN", blob, f->arch, *f->learner, *f->source, f->book, 1);
  };
  if (!fuzz::accepted("fuzz_run_state", [&] { load(bytes); })) return 0;
  const std::vector<std::uint8_t> written = f->state();
  std::uint32_t version = 0;
  std::memcpy(&version, bytes.data() + 8, sizeof version);  // the header's version (accepted: 40+ bytes)
  if (version == runtime::detail::kRunStateVersion) {
    fuzz::check_same_bytes(written, bytes, "fuzz_run_state", "an accepted checkpoint is not what the trainer writes");
    return 0;
  }
  load(written);
  fuzz::check_same_bytes(f->state(), written, "fuzz_run_state", "an upgraded checkpoint does not round-trip");
  return 0;
}

// The K-FAC optimizer state (kfac_optimizer.h load_state, the optimizer part of every run
// checkpoint): a rejected blob leaves the optimizer's state unchanged; an accepted one is what
// save_state then writes, byte for byte.
#include "fuzz_support.h"
#include "xacktr/core/binary_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace xacktr;
  static const std::unique_ptr<kfac::KfacOptimizer> opt = fuzz::trained_kfac(5);
  static const std::vector<std::uint8_t> before = fuzz::kfac_state(*opt);
  const std::span<const std::uint8_t> blob(data, size);
  ByteReader reader(blob, "fuzz K-FAC state");
  if (!fuzz::accepted("fuzz_kfac_state", [&] { opt->load_state(reader); })) {
    fuzz::check(fuzz::kfac_state(*opt) == before, "fuzz_kfac_state", "a rejected state changed the optimizer");
    return 0;
  }
  const std::span<const std::uint8_t> consumed = blob.first(reader.position());
  const std::vector<std::uint8_t> after = fuzz::kfac_state(*opt);
  fuzz::check_same_bytes(after, consumed, "fuzz_kfac_state", "an accepted state is not what save_state writes back");
  ByteReader original(before, "fixture");
  opt->load_state(original);
  return 0;
}

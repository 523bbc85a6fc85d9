// Snapshot restore through every preprocessing wrapper (fuzz_support.h: wrapped_env; each wrapper
// nests the inner snapshot): a rejected blob leaves the env unchanged, an accepted one round-trips
// and replays deterministically.
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::unique_ptr<xacktr::emu::Env> env = xacktr::fuzz::wrapped_env();
  xacktr::fuzz::check_env_restore("fuzz_wrapper_snapshot", *env, {data, size});
  return 0;
}

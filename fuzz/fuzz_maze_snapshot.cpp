// Snapshot restore of the maze env fixture (fuzz_support.h: maze_env): a rejected blob leaves the env
// unchanged, an accepted one round-trips and replays deterministically.
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::unique_ptr<xacktr::emu::Env> env = xacktr::fuzz::maze_env();
  xacktr::fuzz::check_env_restore("fuzz_maze_snapshot", *env, {data, size});
  return 0;
}

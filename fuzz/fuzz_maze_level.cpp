// The maze level parser (emu/maze_level.h): an accepted level builds a MazeEnv that plays, and its
// snapshots round-trip; the content hash is the text's.
#include "fuzz_support.h"
#include "xacktr/core/hash.h"
#include "xacktr/emu/maze_env.h"
#include "xacktr/emu/maze_level.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace xacktr;
  const std::string_view text = fuzz::as_text({data, size});
  emu::MazeLevel level;
  if (!fuzz::accepted("fuzz_maze_level", [&] { level = emu::parse_maze_level(text, "fuzz.maze"); })) return 0;
  fuzz::check(level.content_hash == hash64(text), "fuzz_maze_level", "content hash is not hash64 of the text");
  fuzz::check(level.vest_room >= 1 && level.vest_room <= level.room_count, "fuzz_maze_level", "vest outside a room");
  emu::MazeEnvConfig config;
  config.name = "maze:fuzz";
  config.width = 32;
  config.height = 24;
  emu::MazeEnv env(std::move(level), config);
  env.reset(1);
  fuzz::play(env, 12, 1);
  fuzz::check_env_restore("fuzz_maze_level", env, env.snapshot());
  return 0;
}

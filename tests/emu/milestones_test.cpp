// Milestones (EnvSpec::milestones, reached_milestones): the montezuma-like cartridge declares its
// keys, doors and jewels over the info value "taken", with masks that follow the cartridge's own
// object table (rooms.h, read from the source tree); wrappers keep them; a fresh game reaches none
// (montezuma_like_test's scripted route checks a key and then a door being reached in play).
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

#include "testdata.h"
#include "xacktr/emu/console_env.h"
#include "xacktr/emu/preprocess.h"
#include "xacktr/emu/registry.h"

namespace xacktr::emu {
namespace {

// The characters of rooms.h's object_tile initializer, in object order.
std::string object_tiles_of_rooms_h() {
  std::ifstream in(testing::source_dir() / "roms-free-levels" / "carts" / "montezuma-like" / "rooms.h");
  std::stringstream text;
  text << in.rdbuf();
  const std::string s = text.str();
  const auto at = s.find("object_tile[OBJECT_COUNT] = {");
  if (at == std::string::npos) return {};
  std::string tiles;
  for (auto i = s.find('{', at) + 1; i < s.size() && s[i] != '}'; ++i) {
    if (s[i] == '\'' && i + 2 < s.size()) {
      tiles += s[i + 1];
      i += 2;
    }
  }
  return tiles;
}

std::int64_t mask_of(const std::string& tiles, const std::string& kinds) {
  std::int64_t mask = 0;
  for (std::size_t i = 0; i < tiles.size(); ++i) {
    if (kinds.find(tiles[i]) != std::string::npos) mask |= std::int64_t{1} << i;
  }
  return mask;
}

TEST(Milestones, TheCartridgeDeclaresKeysDoorsAndJewelsFromItsObjectTable) {
  const std::string tiles = object_tiles_of_rooms_h();
  ASSERT_EQ(tiles.size(), 24U) << "rooms.h's object_tile not found or changed shape";
  auto env = make_env("cart:montezuma-like");
  const auto& m = env->spec().milestones;
  ASSERT_EQ(m.size(), 3U);
  const int taken = info_index(env->spec(), "taken");
  ASSERT_GE(taken, 0);
  EXPECT_EQ(m[0].name, "key");
  EXPECT_EQ(m[1].name, "door");
  EXPECT_EQ(m[2].name, "jewel");
  EXPECT_EQ(m[0].mask, mask_of(tiles, "rbg"));
  EXPECT_EQ(m[1].mask, mask_of(tiles, "RBG"));
  EXPECT_EQ(m[2].mask, mask_of(tiles, "$"));
  for (const auto& milestone : m) EXPECT_EQ(milestone.info_index, taken) << milestone.name;
  const auto wrapped = make_preprocessed(make_env("cart:montezuma-like"), {});
  ASSERT_EQ(wrapped->spec().milestones.size(), 3U);
  EXPECT_EQ(wrapped->spec().milestones[1].mask, m[1].mask);
}

TEST(Milestones, AFreshGameReachesNone) {
  auto env = make_env("cart:montezuma-like");
  for (std::uint64_t seed : {1U, 5U}) {
    env->reset(seed);
    EXPECT_EQ(reached_milestones(*env), 0U);
  }
  EXPECT_TRUE(make_env("maze:my-way-home")->spec().milestones.empty());  // the maze declares none
}

}  // namespace
}  // namespace xacktr::emu

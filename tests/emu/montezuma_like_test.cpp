// The montezuma-like cartridge (docs/montezuma-like.md) through the Env: it boots with its spec and
// info; a scripted route collects the first key and crosses five rooms; uniform random play
// almost never scores. Its rules: montezuma_like_rules_test.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "xacktr/core/hash.h"
#include "xacktr/core/rng.h"
#include "xacktr/emu/cartridge.h"
#include "xacktr/emu/console_env.h"
#include "xacktr/emu/console_input.h"
#include "xacktr/emu/console_machine.h"
#include "xacktr/emu/preprocess.h"
#include "xacktr/emu/registry.h"

#include "montezuma_like_pilot.h"

namespace xacktr::emu {
namespace {

using testing::kModeClimb;
using testing::kModeGround;
using testing::kModeRope;
using testing::Pilot;
using testing::start_room_to_key;

TEST(MontezumaLike, BootsWithSpecAndInfo) {
  auto env = make_env("cart:montezuma-like");
  const EnvSpec& spec = env->spec();
  EXPECT_EQ(spec.name, "cart:montezuma-like");
  ASSERT_TRUE(spec.hud.has_value());
  EXPECT_EQ(spec.hud->y, 0);
  EXPECT_EQ(spec.hud->height, 16);
  EXPECT_EQ(spec.max_episode_steps, 27000);
  for (const char* name : {"room", "x", "y", "inventory", "lives", "score", "game_over", "mode", "skull_x"}) {
    EXPECT_GE(info_index(spec, name), 0) << name;
  }
  // Its map of the 12 rooms, with the neighbours of the cartridge's room tables (rooms.h): right
  // of 1 is 2, below 5 is 8, below 7 is 11, left of 8 is 9.
  std::map<std::int64_t, MapPlace> at;
  for (const auto& p : spec.room_map) at[p.room] = p;
  ASSERT_EQ(at.size(), 12U);
  EXPECT_EQ(at[2].col, at[1].col + 1);
  EXPECT_EQ(at[2].row, at[1].row);
  EXPECT_EQ(at[8].row, at[5].row + 1);
  EXPECT_EQ(at[8].col, at[5].col);
  EXPECT_EQ(at[11].col, at[7].col);
  EXPECT_EQ(at[9].col + 1, at[8].col);
  EXPECT_EQ(make_preprocessed(make_env("cart:montezuma-like"), {})->spec().room_map, spec.room_map);
  env->reset(3);
  EXPECT_EQ(info_value(*env, "room"), 1);
  EXPECT_EQ(info_value(*env, "lives"), 5);
  EXPECT_EQ(info_value(*env, "score"), 0);
  EXPECT_EQ(info_value(*env, "game_over"), 0);
  EXPECT_EQ(info_value(*env, "x"), 56);
  EXPECT_EQ(info_value(*env, "y"), 48);
  // The boot frame finished inside the first frame: the CPU halted before the frame's end.
  EXPECT_LT(dynamic_cast<ConsoleEnv&>(*env).machine().last_frame_busy_cycles(), 20000U);
  const auto bytes = env->frame().bytes();
  EXPECT_NE(std::count(bytes.begin(), bytes.end(), bytes[0]), static_cast<std::ptrdiff_t>(bytes.size()));
}

// The route: the first key, the red door, rooms 0, 4, 5, 6, 7 and 11 (the seed moves the skulls
// and the laser phase, so the controller has to adapt).
void play_route(std::uint64_t seed) {
  SCOPED_TRACE("seed " + std::to_string(seed));
  Pilot p(seed);
  start_room_to_key(p);
  if (::testing::Test::HasFatalFailure()) return;
  EXPECT_EQ(reached_milestones(p.env()), 0b001U);  // the key (milestones_test: key, door, jewel)
  // Back up: ladder down, over the skull, ladder up, jump to the rope, climb, jump to the floor.
  ASSERT_TRUE(p.walk_to(128));
  ASSERT_TRUE(p.hold_until_mode("DOWN", kModeClimb));
  ASSERT_TRUE(p.hold_until_mode("DOWN", kModeGround));
  ASSERT_TRUE(p.walk_to(24));
  ASSERT_TRUE(p.hold_until_mode("UP", kModeClimb));
  ASSERT_TRUE(p.hold_until_mode("UP", kModeGround));
  ASSERT_TRUE(p.walk_to(48));
  p.step("NOOP");  // stand still: fire right after walking would jump sideways
  p.jump("FIRE");
  ASSERT_EQ(p.mode(), kModeRope);
  ASSERT_TRUE(p.hold_until("UP", [&] { return p.y() <= 84; }));
  p.jump("RIGHTFIRE");
  ASSERT_EQ(p.mode(), kModeGround);
  ASSERT_EQ(p.y(), 88);
  ASSERT_TRUE(p.walk_to(80));
  ASSERT_TRUE(p.hold_until_mode("UP", kModeClimb));
  ASSERT_TRUE(p.hold_until_mode("UP", kModeGround));
  ASSERT_EQ(p.y(), 48);
  // Over the gap to the left ledge, through the red door (it takes the key) into room 0.
  ASSERT_TRUE(p.walk_to(44));
  p.jump("LEFTFIRE");
  ASSERT_EQ(p.mode(), kModeGround);
  ASSERT_EQ(p.y(), 48);
  ASSERT_TRUE(p.hold_until("LEFT", [&] { return p.room() == 0; }));
  EXPECT_EQ(p.get("score"), 400);
  EXPECT_EQ(p.get("inventory"), 0);
  EXPECT_EQ(reached_milestones(p.env()), 0b011U);  // and the door
  // Room 0: wait by the first laser gate until the gates switch off, then run to the ladder.
  ASSERT_TRUE(p.walk_to(84));
  ASSERT_TRUE(p.hold_until(
      "NOOP", [&] { return p.get("laser_on") == 1; }, 200));
  ASSERT_TRUE(p.hold_until(
      "NOOP", [&] { return p.get("laser_on") == 0; }, 200));
  ASSERT_TRUE(p.walk_to(32));
  ASSERT_TRUE(p.hold_until_mode("DOWN", kModeClimb));
  ASSERT_TRUE(p.hold_until_mode("DOWN", kModeGround));
  ASSERT_EQ(p.y(), 160);
  // The blue key by the exit ladder, past the skull; down into room 4.
  ASSERT_TRUE(p.walk_to(128));
  EXPECT_EQ(p.get("score"), 500);
  EXPECT_EQ(p.get("inventory"), 4);  // one blue key
  ASSERT_TRUE(p.hold_until("DOWN", [&] { return p.room() == 4; }));
  ASSERT_TRUE(p.hold_until_mode("DOWN", kModeGround));
  ASSERT_EQ(p.y(), 160);
  // Right into room 5, past its skull into room 6.
  ASSERT_TRUE(p.hold_until("RIGHT", [&] { return p.room() == 5; }));
  ASSERT_TRUE(p.walk_to(152));
  ASSERT_TRUE(p.hold_until("RIGHT", [&] { return p.room() == 6; }));
  EXPECT_EQ(p.rooms(), (std::set<int>{0, 1, 4, 5, 6}));
  // Room 6: through the two laser gates of the floor, each in an off phase, into room 7.
  const auto wait_for_lasers_off = [&] {
    return p.hold_until(
               "NOOP", [&] { return p.get("laser_on") == 1; }, 200) &&
           p.hold_until(
               "NOOP", [&] { return p.get("laser_on") == 0; }, 200);
  };
  ASSERT_TRUE(p.walk_to(33));
  ASSERT_TRUE(wait_for_lasers_off());
  ASSERT_TRUE(p.walk_to(60));
  ASSERT_TRUE(p.walk_to(97));
  ASSERT_TRUE(wait_for_lasers_off());
  ASSERT_TRUE(p.hold_until("RIGHT", [&] { return p.room() == 7; }));
  // Room 7: the ladder by the entrance goes down into the vault (room 11).
  ASSERT_TRUE(p.walk_to(24));
  ASSERT_TRUE(p.hold_until("DOWN", [&] { return p.room() == 11; }));
  ASSERT_TRUE(p.hold_until_mode("DOWN", kModeGround));
  EXPECT_EQ(p.y(), 160);
  EXPECT_EQ(p.rooms(), (std::set<int>{0, 1, 4, 5, 6, 7, 11}));
  EXPECT_EQ(p.lives_lost(), 0);
  EXPECT_EQ(p.get("lives"), 5);
  EXPECT_EQ(p.reward(), 500.0F);
  EXPECT_FALSE(p.terminal());
}

TEST(MontezumaLike, ScriptedRouteCollectsTheKeyAndVisitsSevenRooms) {
  for (std::uint64_t seed : {11U, 12U, 13U}) {
    play_route(seed);
    if (HasFatalFailure()) return;
  }
}

// Uniform random play from the start over many seeds: the fraction of 10,000-step runs that score
// at all. Montezuma's Revenge is hard because this is (almost) zero.
double random_scoring_fraction(int seeds, int steps, std::uint64_t first_seed) {
  int scored = 0;
  for (int s = 0; s < seeds; ++s) {
    auto env = make_env("cart:montezuma-like");
    const std::uint64_t seed = first_seed + static_cast<std::uint64_t>(s);
    env->reset(seed);
    Rng rng(seed * 7919U + 1U);
    float total = 0;
    for (int t = 0; t < steps; ++t) {
      const StepResult r = env->step(static_cast<int>(rng.uniform_below(kConsoleActions)));
      total += r.reward;
      if (r.terminal) env->reset(seed + 1000U * static_cast<std::uint64_t>(t + 1));
    }
    if (total > 0) ++scored;
  }
  return static_cast<double>(scored) / seeds;
}

TEST(MontezumaLike, UniformRandomPlayRarelyScoresNotUnderTsan) {
  const double fraction = random_scoring_fraction(50, 10000, 1000);
  std::printf("random play: fraction of 50 seeds x 10000 steps with score > 0: %.4f\n", fraction);
  EXPECT_LE(fraction, 0.05);
}

TEST(MontezumaLike, UniformRandomPlayRarelyScoresShort) {
  const double fraction = random_scoring_fraction(4, 2500, 77);
  EXPECT_LE(fraction, 0.25);
}

}  // namespace
}  // namespace xacktr::emu

// The montezuma-like cartridge's rules through the Env (docs/montezuma-like.md): the jump arc,
// deaths by falls, the skull and fire, the fifth death ending the episode, invariants under long
// random play, deterministic frames and snapshots, what the seed changes, and every room's picture.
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
using testing::kModeDying;
using testing::kModeGround;
using testing::kRooms;
using testing::Pilot;
using testing::start_room_to_bottom_floor;

// The jump arc is fixed: 20 frames, 12 pixels up and back; sideways with left/right held, or with
// fire alone right after walking (so that keyboard play, one key at a time, can jump sideways).
TEST(MontezumaLike, JumpsFollowAFixedArc) {
  Pilot p(2);
  p.repeat("RIGHT", 4);  // x 60
  p.repeat("NOOP", 2);
  std::vector<int> ys;
  p.step("FIRE");
  for (int i = 0; i < 20; ++i) {  // the fire frame starts it, 20 frames of arc follow
    ys.push_back(p.y());
    p.step("NOOP");
  }
  EXPECT_EQ(p.x(), 60);  // straight up
  EXPECT_EQ(*std::min_element(ys.begin(), ys.end()), 48 - 12);
  EXPECT_EQ(p.y(), 48);
  EXPECT_EQ(p.mode(), kModeGround);
  p.step("RIGHTFIRE");
  p.repeat("NOOP", 20);
  EXPECT_EQ(p.x(), 80);  // 20 pixels sideways
  EXPECT_EQ(p.y(), 48);
  EXPECT_EQ(p.mode(), kModeGround);
  p.repeat("LEFT", 3);  // x 77, walking
  p.step("FIRE");
  p.repeat("NOOP", 20);
  EXPECT_EQ(p.x(), 57);
  EXPECT_EQ(p.y(), 48);
  EXPECT_EQ(p.lives_lost(), 0);
}

TEST(MontezumaLike, HighFallsCostLivesAndTheFifthDeathEndsTheEpisode) {
  Pilot p(5);
  for (int life = 1; life <= 5; ++life) {
    ASSERT_EQ(p.room(), 1);
    ASSERT_EQ(p.x(), 56) << "each life restarts where the room was entered";
    ASSERT_EQ(p.get("lives"), 6 - life);
    // Walk off the start platform's left end into the gap: a fall of 72 pixels.
    StepResult r;
    int steps = 0;
    while (!r.life_lost && steps++ < 400) r = p.step("LEFT");
    ASSERT_TRUE(r.life_lost) << "life " << life;
    EXPECT_EQ(p.y(), 120);  // it died on the ledge below
    EXPECT_EQ(p.get("lives"), 5 - life);
    if (life < 5) {
      EXPECT_FALSE(r.terminal);
      EXPECT_EQ(p.mode(), kModeDying);
      EXPECT_EQ(p.get("game_over"), 0);
      for (int i = 0; i < 60 && p.mode() == kModeDying; ++i) p.step("NOOP");
    } else {
      EXPECT_TRUE(r.terminal);
      EXPECT_FALSE(r.truncated);
      EXPECT_EQ(p.get("game_over"), 1);
    }
  }
  EXPECT_EQ(p.lives_lost(), 5);
  EXPECT_EQ(p.reward(), 0.0F);
}

TEST(MontezumaLike, TheSkullKills) {
  Pilot p(21);
  start_room_to_bottom_floor(p);
  if (HasFatalFailure()) return;
  StepResult r;
  for (int i = 0; i < 400 && !r.life_lost; ++i) r = p.step("RIGHT");  // no jump: walk into it
  ASSERT_TRUE(r.life_lost);
  EXPECT_EQ(p.get("lives"), 4);
  EXPECT_LT(std::abs(static_cast<int>(p.get("skull_x")) - p.x()), 6);
  // The next life starts at the room's entry point (the start), not where it died.
  for (int i = 0; i < 60 && p.mode() == kModeDying; ++i) p.step("NOOP");
  EXPECT_EQ(p.mode(), kModeGround);
  EXPECT_EQ(p.x(), 56);
  EXPECT_EQ(p.y(), 48);
}

TEST(MontezumaLike, FireKillsAndTheLifeRestartsOnTheEntryLadder) {
  Pilot p(8);
  start_room_to_bottom_floor(p);
  if (HasFatalFailure()) return;
  ASSERT_TRUE(p.walk_to(80));
  ASSERT_TRUE(p.hold_until("DOWN", [&] { return p.room() == 5; }));
  EXPECT_EQ(p.mode(), kModeClimb);
  EXPECT_EQ(p.y(), 16);
  ASSERT_TRUE(p.hold_until_mode("DOWN", kModeGround));
  ASSERT_EQ(p.y(), 88);
  StepResult r;
  for (int i = 0; i < 100 && !r.life_lost; ++i) r = p.step("LEFT");  // into the fire at column 6
  ASSERT_TRUE(r.life_lost);
  EXPECT_GE(p.x(), 43);
  EXPECT_LE(p.x(), 53);
  for (int i = 0; i < 60 && p.mode() == kModeDying; ++i) p.step("NOOP");
  EXPECT_EQ(p.room(), 5);
  EXPECT_EQ(p.mode(), kModeClimb);
  EXPECT_EQ(p.y(), 16);  // where it first held the ladder in this room
}

// Uniform random play, resetting at each episode end: the CPU never jams, the game halts inside
// every frame, and the info stays in range; terminal means game over or the time limit.
void random_play_keeps_invariants(std::uint64_t seed, int steps) {
  auto env = make_env("cart:montezuma-like");
  auto& console = dynamic_cast<ConsoleEnv&>(*env);
  const EnvSpec& spec = env->spec();
  const int room = info_index(spec, "room"), x = info_index(spec, "x"), y = info_index(spec, "y");
  const int lives = info_index(spec, "lives"), over = info_index(spec, "game_over"), mode = info_index(spec, "mode");
  const int score = info_index(spec, "score"), inventory = info_index(spec, "inventory");
  env->reset(seed);
  Rng rng(seed);
  std::int64_t last_lives = 5;
  std::int64_t last_score = 0;
  std::set<std::int64_t> rooms;
  int episodes = 0;
  for (int t = 0; t < steps; ++t) {
    const StepResult r = env->step(static_cast<int>(rng.uniform_below(kConsoleActions)));
    const auto info = env->info();
    ASSERT_FALSE(console.machine().jammed()) << t;
    ASSERT_LT(console.machine().last_frame_busy_cycles(), 20000U) << t;
    ASSERT_GE(info[lives], 0);
    ASSERT_LE(info[lives], 5);
    ASSERT_TRUE(info[lives] == last_lives || info[lives] == last_lives - 1) << t;
    ASSERT_EQ(r.life_lost, info[lives] < last_lives) << t;
    ASSERT_GE(info[score], last_score);
    ASSERT_EQ(r.reward, static_cast<float>(info[score] - last_score));
    ASSERT_LT(info[room], kRooms);
    ASSERT_LE(info[x], 152);
    ASSERT_GE(info[y], 16);
    ASSERT_LE(info[y], 176);
    ASSERT_LE(info[mode], 6);
    ASSERT_EQ(info[inventory] & 0xC0, 0);
    ASSERT_EQ(info[over] != 0, info[lives] == 0) << t;
    ASSERT_EQ(r.terminal, info[over] != 0 || r.truncated) << t;
    rooms.insert(info[room]);
    last_lives = info[lives];
    last_score = info[score];
    if (r.terminal) {
      ++episodes;
      env->reset(seed + static_cast<std::uint64_t>(t));
      last_lives = 5;
      last_score = 0;
    }
  }
  EXPECT_GE(episodes, 1);
}

TEST(MontezumaLike, RandomPlayKeepsInvariants) { random_play_keeps_invariants(3, 12000); }

TEST(MontezumaLike, LongRandomPlayKeepsInvariantsNotUnderTsan) {
  for (std::uint64_t seed = 100; seed < 105; ++seed) random_play_keeps_invariants(seed, 60000);
}

TEST(MontezumaLike, DeterministicFramesAndInfoAndSnapshots) {
  Rng rng(4);
  std::vector<int> actions(2500);
  for (auto& a : actions) a = static_cast<int>(rng.uniform_below(kConsoleActions));
  std::vector<std::uint64_t> hashes[2];
  for (int run = 0; run < 2; ++run) {
    auto env = make_env("cart:montezuma-like");
    env->reset(42);
    for (std::size_t t = 0; t < actions.size(); ++t) {
      const StepResult r = env->step(actions[t]);
      std::uint64_t h = t % 4 == 0 ? hash64(env->frame().bytes()) : 0;  // every 4th picture
      for (std::int64_t v : env->info()) h = h * 1000003U ^ static_cast<std::uint64_t>(v);
      hashes[run].push_back(h ^ static_cast<std::uint64_t>(r.reward));
      if (r.terminal) env->reset(43);
    }
  }
  EXPECT_EQ(hashes[0], hashes[1]);
  EXPECT_GT(std::set<std::uint64_t>(hashes[0].begin(), hashes[0].end()).size(), 100U);
  // A restored snapshot replays the same frames.
  auto env = make_env("cart:montezuma-like");
  auto replay = make_env("cart:montezuma-like");
  env->reset(42);
  for (int t = 0; t < 1200; ++t) env->step(actions[static_cast<std::size_t>(t)]);
  replay->restore(env->snapshot());
  for (int t = 1200; t < 2000; ++t) {
    const StepResult a = env->step(actions[static_cast<std::size_t>(t)]);
    const StepResult b = replay->step(actions[static_cast<std::size_t>(t)]);
    ASSERT_TRUE(std::equal(env->info().begin(), env->info().end(), replay->info().begin())) << t;
    if (t % 8 == 0) {
      ASSERT_EQ(hash64(env->frame().bytes()), hash64(replay->frame().bytes())) << t;
    }
    ASSERT_EQ(a.reward, b.reward);
    ASSERT_EQ(a.terminal, b.terminal);
    if (a.terminal) break;
  }
}

TEST(MontezumaLike, SeedsChangeTheLaserPhaseAndSkullsOnly) {
  std::set<std::int64_t> skulls;
  for (std::uint64_t seed = 0; seed < 16; ++seed) {
    auto env = make_env("cart:montezuma-like");
    env->reset(seed);
    EXPECT_EQ(info_value(*env, "x"), 56);
    EXPECT_EQ(info_value(*env, "room"), 1);
    skulls.insert(info_value(*env, "skull_x"));
  }
  EXPECT_GE(skulls.size(), 4U);
}

}  // namespace
}  // namespace xacktr::emu

namespace xacktr::emu {
namespace {

std::uint16_t info_address(const Cartridge& cart, std::string_view name) {
  for (const CartInfoField& f : cart.info) {
    if (f.name == name) return f.address;
  }
  ADD_FAILURE() << "no info " << name;
  return 0;
}

// The `warp` RAM hook teleports to each room: every room draws its own picture within one frame,
// and the player stands there. With MLT_SCREENSHOT_DIR set it also writes room-NN.ppm files (the
// docs' screenshots: docs/montezuma-like.md says how to make the PNGs).
TEST(MontezumaLike, EveryRoomDrawsItsOwnPictureWithinAFrame) {
  const Cartridge cart = load_cartridge(resolve_cart("montezuma-like"));
  ConsoleMachine machine(cart);
  machine.power_on(1);
  machine.run_frame(0);
  const std::uint16_t warp = info_address(cart, "warp");
  const std::uint16_t room = info_address(cart, "room");
  const std::uint16_t mode = info_address(cart, "mode");
  const char* dir = std::getenv("MLT_SCREENSHOT_DIR");
  std::set<std::uint64_t> pictures;
  for (int r = 0; r < kRooms; ++r) {
    machine.poke_ram(warp, static_cast<std::uint8_t>(r + 1));
    machine.run_frame(0);
    EXPECT_LT(machine.last_frame_busy_cycles(), 20000U) << r;
    for (int i = 0; i < 3; ++i) machine.run_frame(0);
    EXPECT_EQ(machine.peek(room), r);
    EXPECT_EQ(machine.peek(warp), 0);
    EXPECT_EQ(machine.peek(mode), kModeGround) << "room " << r << " spawn is on a floor";
    EXPECT_EQ(machine.peek(0x2040), machine.peek(info_address(cart, "x"))) << "the player sprite follows x";
    const std::span<const std::uint8_t> rgb(machine.picture(), 160U * 192U * 3U);
    pictures.insert(hash64(rgb));
    if (dir != nullptr) {
      char name[32];
      std::snprintf(name, sizeof name, "/room-%02d.ppm", r);
      std::ofstream out(std::string(dir) + name, std::ios::binary);
      out << "P6\n160 192\n255\n";
      out.write(reinterpret_cast<const char*>(rgb.data()), static_cast<std::streamsize>(rgb.size()));
    }
  }
  EXPECT_EQ(pictures.size(), static_cast<std::size_t>(kRooms));
}

}  // namespace
}  // namespace xacktr::emu

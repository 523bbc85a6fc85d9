// The montezuma-like cartridge (docs/montezuma-like.md) through the Env: a scripted route collects
// the first key and crosses five rooms; uniform random play almost never scores; long random play
// never jams the CPU and keeps the game's invariants; frames and info are deterministic; hazards
// and high falls cost lives and the fifth death ends the episode.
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

namespace xacktr::emu {
namespace {

constexpr int kModeGround = 0;
constexpr int kModeClimb = 1;
constexpr int kModeRope = 2;
constexpr int kModeDying = 5;
constexpr int kRooms = 12;

int action_id(std::string_view name) {
  for (int i = 0; i < kConsoleActions; ++i) {
    if (kConsoleActionNames[static_cast<std::size_t>(i)] == name) return i;
  }
  ADD_FAILURE() << "no action " << name;
  return 0;
}

// A small controller over the RAM info: macro actions (walk to x, climb until standing, jump and
// wait for the landing) with a step budget, recording rooms, rewards and lost lives.
class Pilot {
 public:
  explicit Pilot(std::uint64_t seed) : env_(make_env("cart:montezuma-like")) {
    env_->reset(seed);
    rooms_.insert(room());
    last_skull_ = get("skull_x");
  }

  [[nodiscard]] std::int64_t get(std::string_view name) const { return info_value(*env_, name); }
  [[nodiscard]] int x() const { return static_cast<int>(get("x")); }
  [[nodiscard]] int y() const { return static_cast<int>(get("y")); }
  [[nodiscard]] int room() const { return static_cast<int>(get("room")); }
  [[nodiscard]] int mode() const { return static_cast<int>(get("mode")); }
  [[nodiscard]] const std::set<int>& rooms() const { return rooms_; }
  [[nodiscard]] int lives_lost() const { return lives_lost_; }
  [[nodiscard]] float reward() const { return reward_; }
  [[nodiscard]] bool terminal() const { return terminal_; }
  [[nodiscard]] Env& env() { return *env_; }
  [[nodiscard]] int steps() const { return steps_; }

  StepResult step(std::string_view action) {
    last_skull_ = get("skull_x");
    const int before = room();
    const StepResult r = env_->step(action_id(action));
    ++steps_;
    if (std::getenv("MLT_TRACE") != nullptr) {
      std::printf("%5d %-12s room %d x %3d y %3d mode %d skull %3d lives %d score %d busy %d\n", steps_,
                  std::string(action).c_str(), room(), x(), y(), mode(), static_cast<int>(get("skull_x")),
                  static_cast<int>(get("lives")), static_cast<int>(get("score")),
                  static_cast<int>(dynamic_cast<ConsoleEnv&>(*env_).machine().last_frame_busy_cycles()));
    }
    reward_ += r.reward;
    if (r.life_lost) ++lives_lost_;
    if (r.terminal) terminal_ = true;
    if (room() != before) last_skull_ = get("skull_x");
    rooms_.insert(room());
    return r;
  }

  // Skull x minus last step's (the skull moves one pixel per frame): -1, 0 or 1.
  [[nodiscard]] int skull_direction() const { return static_cast<int>(get("skull_x") - last_skull_); }

  void repeat(std::string_view action, int n) {
    for (int i = 0; i < n; ++i) step(action);
  }

  // Walks on a floor to x == target; when `dodge` is set, jumps over a skull rolling toward the
  // player on the same floor. Returns false when the budget ran out or a life was lost.
  bool walk_to(int target, bool dodge = true) {
    const int lost = lives_lost_;
    for (int budget = 0; budget < 2000 && lives_lost_ == lost; ++budget) {
      if (mode() == kModeRope) {  // a dodge jump caught a rope: drop once the skull is away
        step(std::abs(static_cast<int>(get("skull_x")) - x()) < 24 ? "NOOP" : "DOWN");
        continue;
      }
      if (mode() != kModeGround) {
        step("NOOP");
        continue;
      }
      const int dx = target - x();
      if (dx == 0) return true;
      const bool right = dx > 0;
      if (dodge && get("skull_x") != 0 && skull_on_my_floor()) {
        const int ahead = right ? static_cast<int>(get("skull_x")) - x() : x() - static_cast<int>(get("skull_x"));
        const int dir = skull_direction();
        const bool toward = right ? dir < 0 : dir > 0;
        if (ahead > 0 && ahead < 40 && std::abs(dx) > ahead - 8) {
          if (toward && ahead <= 22) {
            jump(right ? "RIGHTFIRE" : "LEFTFIRE");
            continue;
          }
          if (!toward && ahead < 30) {
            step("NOOP");  // let it roll away and come back
            continue;
          }
        }
      }
      step(right ? "RIGHT" : "LEFT");
    }
    return false;
  }

  // Jumps and waits until the player stands or hangs again.
  void jump(std::string_view action) {
    step(action);
    for (int i = 0; i < 200 && mode() != kModeGround && mode() != kModeRope && mode() != kModeClimb; ++i) {
      if (mode() == kModeDying) return;
      step("NOOP");
    }
  }

  // Holds `action` until the mode becomes `until_mode` (or a room change when until_room >= 0).
  bool hold_until_mode(std::string_view action, int until_mode, int budget = 800) {
    for (int i = 0; i < budget; ++i) {
      step(action);
      if (mode() == until_mode) return true;
      if (mode() == kModeDying) return false;
    }
    return false;
  }

  bool hold_until(std::string_view action, const std::function<bool()>& done, int budget = 800) {
    for (int i = 0; i < budget; ++i) {
      if (done()) return true;
      step(action);
      if (mode() == kModeDying) return false;
    }
    return done();
  }

 private:
  [[nodiscard]] bool skull_on_my_floor() const {
    // Skulls roll on the floor of row 20 (y 160) except in room 2 (the top floor, y 48).
    const int floor_y = room() == 2 ? 48 : 160;
    return y() == floor_y;
  }

  std::unique_ptr<Env> env_;
  std::set<int> rooms_;
  std::int64_t last_skull_ = 0;
  int lives_lost_ = 0;
  int steps_ = 0;
  float reward_ = 0;
  bool terminal_ = false;
};

// Start room: down the ladder, jump to the rope, drop to the ledge, ladder down, over the skull,
// ladder up to the red key.
void start_room_to_bottom_floor(Pilot& p) {
  ASSERT_EQ(p.room(), 1);
  ASSERT_TRUE(p.walk_to(80));
  ASSERT_TRUE(p.hold_until_mode("DOWN", kModeClimb));
  ASSERT_TRUE(p.hold_until_mode("DOWN", kModeGround));
  ASSERT_EQ(p.y(), 88);
  ASSERT_TRUE(p.walk_to(60));
  p.jump("LEFTFIRE");
  ASSERT_EQ(p.mode(), kModeRope);
  ASSERT_TRUE(p.hold_until_mode("DOWN", kModeGround));
  ASSERT_EQ(p.y(), 120);
  ASSERT_TRUE(p.walk_to(24));
  ASSERT_TRUE(p.hold_until_mode("DOWN", kModeClimb));
  ASSERT_TRUE(p.hold_until_mode("DOWN", kModeGround));
  ASSERT_EQ(p.y(), 160);
}

void start_room_to_key(Pilot& p) {
  start_room_to_bottom_floor(p);
  if (::testing::Test::HasFatalFailure()) return;
  ASSERT_TRUE(p.walk_to(128));
  ASSERT_TRUE(p.hold_until_mode("UP", kModeClimb));
  ASSERT_TRUE(p.hold_until_mode("UP", kModeGround));
  ASSERT_EQ(p.y(), 120);
  ASSERT_TRUE(p.walk_to(142));
  EXPECT_EQ(p.get("score"), 100);
  EXPECT_EQ(p.get("inventory"), 1);  // one red key
}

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

namespace xacktr::emu {
namespace {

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

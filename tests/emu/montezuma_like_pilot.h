// A scripted player of the montezuma-like cartridge for its tests (montezuma_like_test.cpp,
// montezuma_like_rules_test.cpp): macro actions over the game's RAM info (walk to x, climb until
// standing, jump and wait for the landing) and the start room's first moves.
#pragma once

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

namespace xacktr::emu::testing {

inline constexpr int kModeGround = 0;
inline constexpr int kModeClimb = 1;
inline constexpr int kModeRope = 2;
inline constexpr int kModeDying = 5;
inline constexpr int kRooms = 12;

inline int action_id(std::string_view name) {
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
inline void start_room_to_bottom_floor(Pilot& p) {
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

inline void start_room_to_key(Pilot& p) {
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

}  // namespace xacktr::emu::testing

// The XC-8 joystick and its mapping from ALE's full action set: action ids 0..17 in ALE's order,
// each a set of joystick bits (hw::kJoyUp ... hw::kJoyFire).
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

#include "xacktr/emu/console_hw.h"

namespace xacktr::emu {

inline constexpr int kConsoleActions = 18;

inline constexpr std::array<std::string_view, kConsoleActions> kConsoleActionNames = {
    "NOOP",     "FIRE",     "UP",          "RIGHT",      "LEFT",          "DOWN",
    "UPRIGHT",  "UPLEFT",   "DOWNRIGHT",   "DOWNLEFT",   "UPFIRE",        "RIGHTFIRE",
    "LEFTFIRE", "DOWNFIRE", "UPRIGHTFIRE", "UPLEFTFIRE", "DOWNRIGHTFIRE", "DOWNLEFTFIRE"};

inline constexpr std::array<std::uint8_t, kConsoleActions> kConsoleActionJoystick = [] {
  using namespace hw;
  constexpr std::uint8_t kU = kJoyUp, kD = kJoyDown, kL = kJoyLeft, kR = kJoyRight, kF = kJoyFire;
  return std::array<std::uint8_t, kConsoleActions>{
      0,       kF,      kU,      kR,      kL,      kD,           kU | kR,      kU | kL,      kD | kR,
      kD | kL, kU | kF, kR | kF, kL | kF, kD | kF, kU | kR | kF, kU | kL | kF, kD | kR | kF, kD | kL | kF};
}();

}  // namespace xacktr::emu

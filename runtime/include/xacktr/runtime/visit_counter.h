// The distinct places an env's player has been in during the current episode: the number behind
// EpisodeRecord::cells_visited and the DDS EpisodeEnd.cells_visited (docs/metrics.md).
//   - an env whose spec has a place grid (EnvSpec::place_grid; the maze: its floor cells):
//     distinct grid cells, from the info values x and y divided by the grid's cell units;
//   - any other env with a "room" info (console cartridges such as cart:montezuma-like): distinct
//     values of info("room") in 0..kMaxRoomKeys-1 (others are not counted);
//   - an env with neither: nothing is counted (count() stays 0).
// What to count and the info indices are resolved once, in the constructor; visit() reads two
// info values, sets a bit in a fixed bitset and never allocates. The place is sampled after
// reset and after every agent step (with frame skip: the place at the end of the step).
// Threading: single-threaded (one per env, used by the thread that steps that env).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "xacktr/emu/env.h"

namespace xacktr::runtime {

enum class VisitKind : std::uint8_t { kNone, kRooms, kGridCells };

class VisitCounter {
 public:
  static constexpr std::uint32_t kMaxRoomKeys = 1024;

  // Resolves the kind from `env`'s spec (its place grid and info names). `env` is only inspected here.
  explicit VisitCounter(const emu::Env& env);

  [[nodiscard]] VisitKind kind() const noexcept { return kind_; }
  // Keys are 0..key_space()-1: the room, or cy * grid width + cx for maze cells (0 for kNone).
  [[nodiscard]] std::uint32_t key_space() const noexcept { return key_space_; }

  // Forgets the episode's places (call at episode start, before the first visit()).
  void clear() noexcept;
  // Records the place `env` (the env this counter was made for) is in now.
  void visit(const emu::Env& env) noexcept;
  // Distinct places visited since clear().
  [[nodiscard]] int count() const noexcept { return count_; }

  // The visited keys in ascending order (checkpoints).
  [[nodiscard]] std::vector<std::uint32_t> keys() const;
  // Replaces the visited set; Error(kInvalidArgument) (and no change) unless every key is below
  // key_space() and the keys are strictly ascending.
  void set_keys(std::span<const std::uint32_t> keys);

 private:
  VisitKind kind_ = VisitKind::kNone;
  std::size_t room_index_ = 0;  // into info(), kRooms
  std::size_t x_index_ = 0;     // into info(), kGridCells
  std::size_t y_index_ = 0;
  std::int64_t grid_width_ = 0;  // cells, kGridCells
  std::int64_t grid_height_ = 0;
  std::int64_t cell_units_ = 1;  // info units per cell
  std::uint32_t key_space_ = 0;
  std::vector<std::uint64_t> bits_;  // key_space_ bits
  int count_ = 0;
};

}  // namespace xacktr::runtime

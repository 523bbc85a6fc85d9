#include "xacktr/runtime/visit_counter.h"

#include <algorithm>
#include <string>

#include "xacktr/core/error.h"

namespace xacktr::runtime {

VisitCounter::VisitCounter(const emu::Env& env) {
  const emu::EnvSpec& spec = env.spec();
  const int room = emu::info_index(spec, "room");
  const int x = emu::info_index(spec, "x");
  const int y = emu::info_index(spec, "y");
  if (const auto& grid = spec.place_grid;
      grid && x >= 0 && y >= 0 && grid->width > 0 && grid->height > 0 && grid->cell_units > 0) {
    kind_ = VisitKind::kGridCells;
    x_index_ = static_cast<std::size_t>(x);
    y_index_ = static_cast<std::size_t>(y);
    grid_width_ = grid->width;
    grid_height_ = grid->height;
    cell_units_ = grid->cell_units;
    key_space_ = static_cast<std::uint32_t>(grid_width_ * grid_height_);
  } else if (room >= 0) {
    kind_ = VisitKind::kRooms;
    room_index_ = static_cast<std::size_t>(room);
    key_space_ = kMaxRoomKeys;
  }
  bits_.assign((key_space_ + 63) / 64, 0);
}

void VisitCounter::clear() noexcept {
  std::fill(bits_.begin(), bits_.end(), 0);
  count_ = 0;
}

void VisitCounter::visit(const emu::Env& env) noexcept {
  std::int64_t key = -1;
  const std::span<const std::int64_t> info = env.info();
  if (kind_ == VisitKind::kRooms) {
    key = info[room_index_];
  } else if (kind_ == VisitKind::kGridCells) {
    const std::int64_t cx = info[x_index_] / cell_units_;
    const std::int64_t cy = info[y_index_] / cell_units_;
    if (info[x_index_] >= 0 && info[y_index_] >= 0 && cx < grid_width_ && cy < grid_height_)
      key = cy * grid_width_ + cx;
  }
  if (key < 0 || key >= static_cast<std::int64_t>(key_space_)) return;
  const auto k = static_cast<std::uint64_t>(key);
  const std::uint64_t bit = std::uint64_t{1} << (k % 64);
  std::uint64_t& word = bits_[k / 64];
  if ((word & bit) == 0) {
    word |= bit;
    ++count_;
  }
}

std::vector<std::uint32_t> VisitCounter::keys() const {
  std::vector<std::uint32_t> out;
  out.reserve(static_cast<std::size_t>(count_));
  for (std::uint32_t k = 0; k < key_space_; ++k) {
    if ((bits_[k / 64] >> (k % 64) & 1U) != 0) out.push_back(k);
  }
  return out;
}

void VisitCounter::set_keys(std::span<const std::uint32_t> keys) {
  for (std::size_t i = 0; i < keys.size(); ++i) {
    if (keys[i] >= key_space_) {
      throw_invalid_argument("visit key " + std::to_string(keys[i]) + " out of range (" + std::to_string(key_space_) +
                             " places)");
    }
    if (i > 0 && keys[i] <= keys[i - 1]) throw_invalid_argument("visit keys not strictly ascending");
  }
  clear();
  for (const std::uint32_t k : keys) bits_[k / 64] |= std::uint64_t{1} << (k % 64);
  count_ = static_cast<int>(keys.size());
}

}  // namespace xacktr::runtime

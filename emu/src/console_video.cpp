#include "xacktr/emu/console_video.h"

#include <algorithm>
#include <cstring>

namespace xacktr::emu {
namespace {

using namespace hw;

constexpr int kRowBytes = kScreenWidth * 3;

struct Rect {
  int x, y, width, height;
};

// Draws the visible sprites in painter's order 7..0 (sprite 0 ends on top) over `rgb`, reading the
// background pixel values from `bg_index`. `cover` is a zeroed kScreenWidth*kScreenHeight scratch
// buffer that is zero again on return. Records the clipped rectangle of each drawn sprite.
CollisionLatches draw_sprites(const std::uint8_t* memory, const std::uint8_t* bg_index, std::uint8_t* rgb,
                              std::uint8_t* cover, Rect* drawn, int* drawn_count) noexcept {
  CollisionLatches latches;
  int count = 0;
  const std::uint16_t sprite_set = static_cast<std::uint16_t>(memory[kRegSprBase] << 8U);
  std::array<std::array<std::uint8_t, 3>, 16> pal{};
  for (int v = 0; v < 16; ++v) pal[static_cast<std::size_t>(v)] = palette_rgb(memory[kRegSprPal + v]);
  for (int i = kSprites - 1; i >= 0; --i) {
    const std::uint8_t attr = memory[kRegSprAttr + i];
    if ((attr & kAttrVisible) == 0) continue;
    const int x0 = memory[kRegSprX + i];
    const int y0 = memory[kRegSprY + i];
    if (x0 >= kScreenWidth || y0 >= kScreenHeight) continue;
    const int width = std::min(kSpriteWidth, kScreenWidth - x0);
    const int height = std::min(kSpriteHeight, kScreenHeight - y0);
    drawn[count++] = Rect{x0, y0, width, height};
    const std::uint8_t tile = memory[kRegSprTile + i];
    const bool hflip = (attr & kAttrHFlip) != 0;
    const bool vflip = (attr & kAttrVFlip) != 0;
    const bool behind = (attr & kAttrBehind) != 0;
    const auto bit = static_cast<std::uint8_t>(1U << static_cast<unsigned>(i));
    auto own = palette_rgb(memory[kRegSprColor + i]);
    for (int r = 0; r < height; ++r) {
      const int source_row = vflip ? kSpriteHeight - 1 - r : r;
      const auto t = static_cast<std::uint8_t>(tile + (source_row >> 3));
      const auto at = static_cast<std::uint16_t>(sprite_set + t * kTileBytes + (source_row & 7) * 4);
      std::uint8_t pixels[8];
      for (int b = 0; b < 4; ++b) {
        const std::uint8_t byte = memory[static_cast<std::uint16_t>(at + b)];
        pixels[2 * b] = byte >> 4U;
        pixels[2 * b + 1] = byte & 15U;
      }
      const int y = y0 + r;
      for (int c = 0; c < width; ++c) {
        const std::uint8_t v = pixels[hflip ? 7 - c : c];
        if (v == 0) continue;
        const int p = y * kScreenWidth + x0 + c;
        if (cover[p] != 0) latches.sprite |= static_cast<std::uint8_t>(cover[p] | bit);
        cover[p] |= bit;
        if (bg_index[p] != 0) {
          latches.background |= bit;
          if (behind) continue;
        }
        const auto& color = v == 1 ? own : pal[v];
        std::uint8_t* out = rgb + static_cast<std::ptrdiff_t>(p) * 3;
        out[0] = color[0];
        out[1] = color[1];
        out[2] = color[2];
      }
    }
  }
  for (int k = 0; k < count; ++k) {
    for (int r = 0; r < drawn[k].height; ++r) {
      std::memset(cover + (drawn[k].y + r) * kScreenWidth + drawn[k].x, 0, static_cast<std::size_t>(drawn[k].width));
    }
  }
  *drawn_count = count;
  return latches;
}

// RGB of the two pixels of each tile byte (6 bytes used of 8), for one background palette.
using PairLut = std::array<std::array<std::uint8_t, 8>, 256>;

void build_pair_lut(const std::uint8_t* memory, PairLut& lut) noexcept {
  std::array<std::array<std::uint8_t, 3>, 16> colors{};
  for (int v = 0; v < 16; ++v) colors[static_cast<std::size_t>(v)] = palette_rgb(memory[kRegBgPal + v]);
  for (std::size_t byte = 0; byte < 256; ++byte) {
    std::memcpy(lut[byte].data(), colors[byte >> 4U].data(), 3);
    std::memcpy(lut[byte].data() + 3, colors[byte & 15U].data(), 3);
    lut[byte][6] = lut[byte][7] = 0;
  }
}

// Decodes one background cell into pixel values and RGB.
inline void decode_cell(const std::uint8_t* memory, std::uint16_t tile_address, const PairLut& lut, std::uint8_t* index,
                        std::uint8_t* rgb) noexcept {
  std::uint8_t bytes[kTileBytes];
  if (tile_address <= 0x10000 - kTileBytes) {
    std::memcpy(bytes, memory + tile_address, kTileBytes);
  } else {
    for (int i = 0; i < kTileBytes; ++i) bytes[i] = memory[static_cast<std::uint16_t>(tile_address + i)];
  }
  for (int row = 0; row < kTileSize; ++row) {
    std::uint8_t* index_row = index + row * kScreenWidth;
    std::uint8_t* rgb_row = rgb + row * kRowBytes;
    const std::uint8_t* source = bytes + row * 4;
    for (int b = 0; b < 4; ++b) {
      const std::uint8_t byte = source[b];
      index_row[2 * b] = byte >> 4U;
      index_row[2 * b + 1] = byte & 15U;
    }
    // 8-byte stores left to right; the last pair stores 6 so nothing outside the cell changes.
    std::memcpy(rgb_row, lut[source[0]].data(), 8);
    std::memcpy(rgb_row + 6, lut[source[1]].data(), 8);
    std::memcpy(rgb_row + 12, lut[source[2]].data(), 8);
    std::memcpy(rgb_row + 18, lut[source[3]].data(), 6);
  }
}

inline std::uint16_t cell_tile_address(const std::uint8_t* memory, std::uint16_t tile_set, int row, int column) {
  const auto map = static_cast<std::uint16_t>(memory[kRegMapBase] << 8U);
  const std::uint8_t tile = memory[static_cast<std::uint16_t>(map + row * kMapStride + column)];
  return static_cast<std::uint16_t>(tile_set + tile * kTileBytes);
}

}  // namespace

std::array<std::uint8_t, 3> palette_rgb(std::uint8_t color) noexcept {
  return {palette_level(color >> 4U), palette_level(color >> 2U), palette_level(color)};
}

ConsoleVideo::ConsoleVideo()
    : rgb_(kFrameBytes), bg_rgb_(kFrameBytes), bg_index_(kWidth * kHeight), cover_(kWidth * kHeight) {}

CollisionLatches ConsoleVideo::render_reference(const std::uint8_t* memory, std::uint8_t* rgb) {
  std::vector<std::uint8_t> index(kWidth * kHeight);
  std::vector<std::uint8_t> cover(kWidth * kHeight);
  PairLut lut;
  build_pair_lut(memory, lut);
  const auto tile_set = static_cast<std::uint16_t>(memory[kRegTileBase] << 8U);
  for (int row = 0; row < kMapRows; ++row) {
    for (int column = 0; column < kMapColumns; ++column) {
      const std::size_t p = (static_cast<std::size_t>(row) * kWidth + static_cast<std::size_t>(column)) * kTileSize;
      decode_cell(memory, cell_tile_address(memory, tile_set, row, column), lut, index.data() + p, rgb + p * 3);
    }
  }
  std::array<Rect, kSprites> drawn{};
  int count = 0;
  return draw_sprites(memory, index.data(), rgb, cover.data(), drawn.data(), &count);
}

void ConsoleVideo::draw_cell(const std::uint8_t* memory, int row, int column, bool copy) noexcept {
  const std::size_t p = (static_cast<std::size_t>(row) * kWidth + static_cast<std::size_t>(column)) * kTileSize;
  decode_cell(memory, cell_tile_address(memory, tile_set_address_, row, column), pair_lut_, bg_index_.data() + p,
              bg_rgb_.data() + p * 3);
  if (!copy) return;
  for (int r = 0; r < kTileSize; ++r) {
    const std::size_t at = (p + static_cast<std::size_t>(r * kWidth)) * 3;
    std::memcpy(rgb_.data() + at, bg_rgb_.data() + at, kTileSize * 3);
  }
}

CollisionLatches ConsoleVideo::render(const std::uint8_t* memory) noexcept {
  const auto tile_set = static_cast<std::uint16_t>(memory[kRegTileBase] << 8U);
  const std::uint8_t map_page = memory[kRegMapBase];
  const auto map = static_cast<std::uint16_t>(map_page << 8U);
  const bool palette_changed = std::memcmp(cached_bg_palette_.data(), memory + kRegBgPal, 16) != 0;
  if (!valid_ || palette_changed || tile_set != tile_set_address_ || map_page != cached_map_page_) {
    std::memcpy(cached_bg_palette_.data(), memory + kRegBgPal, 16);
    build_pair_lut(memory, pair_lut_);
    tile_set_address_ = tile_set;
    cached_map_page_ = map_page;
    for (int row = 0; row < kMapRows; ++row) {
      for (int column = 0; column < kMapColumns; ++column) {
        cached_map_[static_cast<std::size_t>(row) * kMapColumns + static_cast<std::size_t>(column)] =
            memory[static_cast<std::uint16_t>(map + row * kMapStride + column)];
        draw_cell(memory, row, column, false);
      }
    }
    std::memcpy(rgb_.data(), bg_rgb_.data(), kFrameBytes);
    valid_ = true;
  } else {
    for (int row = 0; row < kMapRows; ++row) {
      std::uint8_t* cached_row = cached_map_.data() + row * kMapColumns;
      const int row_address = map + row * kMapStride;
      const bool wraps = row_address + kMapColumns > 0x10000;
      if (!wraps && !any_dirty_tile_ && std::memcmp(memory + row_address, cached_row, kMapColumns) == 0) continue;
      for (int column = 0; column < kMapColumns; ++column) {
        const std::uint8_t tile = memory[static_cast<std::uint16_t>(map + row * kMapStride + column)];
        if (tile != cached_row[column] || dirty_tiles_.test(tile)) {
          cached_row[column] = tile;
          draw_cell(memory, row, column, true);
        }
      }
    }
    // Restore the background under last frame's sprites.
    for (int k = 0; k < drawn_count_; ++k) {
      const auto& d = drawn_[static_cast<std::size_t>(k)];
      for (int r = 0; r < d.height; ++r) {
        const std::size_t at = (static_cast<std::size_t>(d.y + r) * kWidth + static_cast<std::size_t>(d.x)) * 3;
        std::memcpy(rgb_.data() + at, bg_rgb_.data() + at, static_cast<std::size_t>(d.width) * 3);
      }
    }
  }
  dirty_tiles_.reset();
  any_dirty_tile_ = false;
  std::array<Rect, kSprites> drawn{};
  const CollisionLatches latches =
      draw_sprites(memory, bg_index_.data(), rgb_.data(), cover_.data(), drawn.data(), &drawn_count_);
  for (int k = 0; k < drawn_count_; ++k) {
    const auto& d = drawn[static_cast<std::size_t>(k)];
    drawn_[static_cast<std::size_t>(k)] = SpriteRect{d.x, d.y, d.width, d.height};
  }
  return latches;
}

}  // namespace xacktr::emu

#include "xacktr/emu/maze_render.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>

#include "xacktr/core/error.h"
#include "xacktr/core/rng.h"

namespace xacktr::emu {
namespace {

constexpr int kTexW = kMazeWallTextureWidth;
constexpr int kTexH = kMazeWallTextureHeight;
constexpr int kTexColumn = kTexH + 1;  // stored texels per column: texel 127 repeated at 128
constexpr int kRamp = 16;              // colour indices per texture (dark .. bright)
constexpr int kLightLevels = 48;       // distance bands of the colour maps
constexpr double kLightBandUnits = 32.0;
constexpr double kLightHalfUnits = 500.0;  // distance at which light falls to one half
constexpr double kSideShade = 0.78;        // faces of y-sides (north/south walls) are darker
constexpr int kVestW = 32;
constexpr int kVestH = 24;

double light_scale(double distance_units) { return 1.0 / (1.0 + distance_units / kLightHalfUnits); }

struct Rgbf {
  double r, g, b;
};

enum class Pattern { kBricks, kBlocks, kPlanks, kTiles, kPanels, kRock };

struct TextureStyle {
  Pattern pattern;
  Rgbf color;
};

// Letters A-I: the nine rooms of my-way-home, J: corridors; K-Z: further styles by rotation.
TextureStyle texture_style(int t) {
  static constexpr std::array<TextureStyle, 10> kFixed = {{
      {Pattern::kBricks, {175, 62, 48}},    // A red brick
      {Pattern::kBlocks, {72, 96, 178}},    // B blue stone
      {Pattern::kPlanks, {96, 142, 58}},    // C olive wood
      {Pattern::kTiles, {196, 174, 92}},    // D sand tiles
      {Pattern::kPanels, {136, 84, 168}},   // E purple metal
      {Pattern::kBlocks, {58, 152, 150}},   // F teal stone
      {Pattern::kBricks, {206, 126, 52}},   // G orange brick
      {Pattern::kPanels, {146, 146, 156}},  // H steel
      {Pattern::kRock, {196, 104, 148}},    // I pink rock
      {Pattern::kRock, {126, 100, 74}},     // J brown rock (corridors)
  }};
  if (t < static_cast<int>(kFixed.size())) return kFixed[static_cast<std::size_t>(t)];
  // Hue rotation for the remaining letters.
  const double hue = std::fmod(t * 0.381966, 1.0) * 6.0;
  const int sector = static_cast<int>(hue);
  const double f = hue - sector;
  const double hi = 190;
  const double lo = 70;
  const double mid_up = lo + (hi - lo) * f;
  const double mid_down = hi - (hi - lo) * f;
  Rgbf c{};
  switch (sector % 6) {
    case 0:
      c = {hi, mid_up, lo};
      break;
    case 1:
      c = {mid_down, hi, lo};
      break;
    case 2:
      c = {lo, hi, mid_up};
      break;
    case 3:
      c = {lo, mid_down, hi};
      break;
    case 4:
      c = {mid_up, lo, hi};
      break;
    default:
      c = {hi, lo, mid_down};
      break;
  }
  return {static_cast<Pattern>(t % 6), c};
}

// Intensity 0..1 of texel (u, v) of a pattern; `noise` is per-texel uniform noise in [0, 1).
double pattern_value(Pattern p, int u, int v, double noise, const std::array<double, 64>& cell_noise) {
  switch (p) {
    case Pattern::kBricks: {
      const int row = v / 16;
      const int shifted = u + ((row & 1) != 0 ? 16 : 0);
      const bool mortar = v % 16 < 2 || shifted % 32 < 2;
      if (mortar) return 0.18 + 0.1 * noise;
      const double brick = cell_noise[static_cast<std::size_t>((row * 3 + shifted / 32) % 64)];
      return 0.62 + 0.22 * brick + 0.12 * noise;
    }
    case Pattern::kBlocks: {
      const int bu = u % 32;
      const int bv = v % 32;
      const double block = cell_noise[static_cast<std::size_t>(v / 32) * 2 + static_cast<std::size_t>(u / 32)];
      if (bu < 2 || bv < 2) return 0.95;   // lit top/left bevel
      if (bu > 29 || bv > 29) return 0.2;  // shadowed bottom/right bevel
      return 0.5 + 0.2 * block + 0.15 * noise;
    }
    case Pattern::kPlanks: {
      const int plank = u / 16;
      if (u % 16 == 0) return 0.1;
      const double grain = 0.5 + 0.5 * std::sin(v * 0.35 + plank * 1.7 + (u % 16) * 0.6);
      return 0.45 + 0.25 * grain + 0.15 * cell_noise[static_cast<std::size_t>(plank)] + 0.1 * noise;
    }
    case Pattern::kTiles: {
      if (u % 16 < 1 || v % 16 < 1) return 0.15;
      const bool odd = ((u / 16) + (v / 16)) % 2 != 0;
      return (odd ? 0.55 : 0.8) + 0.12 * noise;
    }
    case Pattern::kPanels: {
      const int pu = u % 64;
      const int pv = v % 64;
      if (pu < 2 || pv < 2 || pu > 61 || pv > 61) return 0.15;
      const bool rivet =
          (pu - 6) * (pu - 6) + (pv - 6) * (pv - 6) < 5 || (pu - 57) * (pu - 57) + (pv - 6) * (pv - 6) < 5 ||
          (pu - 6) * (pu - 6) + (pv - 57) * (pv - 57) < 5 || (pu - 57) * (pu - 57) + (pv - 57) * (pv - 57) < 5;
      if (rivet) return 1.0;
      return 0.5 + 0.08 * std::sin(pv * 1.3) + 0.14 * noise;
    }
    case Pattern::kRock:
      break;
  }
  // Rock: blocky value noise at two scales.
  const double coarse = cell_noise[static_cast<std::size_t>(((v / 16) * 4 + u / 16) % 64)];
  const double fine = cell_noise[static_cast<std::size_t>(((v / 5) * 13 + u / 5) % 64)];
  return 0.3 + 0.35 * coarse + 0.2 * fine + 0.15 * noise;
}

std::uint32_t pack(double r, double g, double b) {
  const auto c = [](double x) { return static_cast<std::uint32_t>(std::clamp(std::lround(x), 0L, 255L)); };
  return c(r) | (c(g) << 8U) | (c(b) << 16U);
}

// Immutable art shared by all renderers (built once, thread-safe static initialisation).
struct MazeArt {
  std::vector<std::uint8_t> texels;           // [texture][u][v]: ramp index, column-major
  std::vector<std::uint32_t> colormaps;       // [texture][side][light][ramp]: RGBx
  std::vector<std::uint8_t> vest_texels;      // [u][v]: 0 transparent, else ramp index
  std::vector<std::uint32_t> vest_colormaps;  // [light][ramp]
  std::array<MazeRgb, kMazeTextureCount> mean{};

  MazeArt() {
    texels.resize(static_cast<std::size_t>(kMazeTextureCount) * kTexW * kTexColumn);
    colormaps.resize(static_cast<std::size_t>(kMazeTextureCount) * 2 * kLightLevels * kRamp);
    for (int t = 0; t < kMazeTextureCount; ++t) {
      const TextureStyle style = texture_style(t);
      Rng rng(0x6D617A65ULL + static_cast<std::uint64_t>(t));  // fixed seed per texture
      std::array<double, 64> cell_noise{};
      for (double& n : cell_noise) n = rng.uniform_double();
      std::array<int, kRamp> histogram{};
      for (int u = 0; u < kTexW; ++u) {
        for (int v = 0; v < kTexH; ++v) {
          const double value = pattern_value(style.pattern, u, v, rng.uniform_double(), cell_noise);
          const int index = std::clamp(static_cast<int>(std::lround(value * (kRamp - 1))), 0, kRamp - 1);
          std::uint8_t* column =
              texels.data() + (static_cast<std::size_t>(t) * kTexW + static_cast<std::size_t>(u)) * kTexColumn;
          column[v] = static_cast<std::uint8_t>(index);
          if (v == kTexH - 1) column[kTexH] = column[v];
          ++histogram[static_cast<std::size_t>(index)];
        }
      }
      double sum_r = 0;
      double sum_g = 0;
      double sum_b = 0;
      for (int side = 0; side < 2; ++side) {
        for (int l = 0; l < kLightLevels; ++l) {
          const double light = light_scale(l * kLightBandUnits) * (side == 0 ? 1.0 : kSideShade);
          for (int i = 0; i < kRamp; ++i) {
            const double k = (0.22 + 0.98 * i / (kRamp - 1)) * light;
            const std::uint32_t c = pack(style.color.r * k, style.color.g * k, style.color.b * k);
            colormaps[((static_cast<std::size_t>(t) * 2 + static_cast<std::size_t>(side)) * kLightLevels +
                       static_cast<std::size_t>(l)) *
                          kRamp +
                      static_cast<std::size_t>(i)] = c;
            if (side == 0 && l == 0) {
              const int n = histogram[static_cast<std::size_t>(i)];
              sum_r += n * static_cast<double>(c & 255U);
              sum_g += n * static_cast<double>((c >> 8U) & 255U);
              sum_b += n * static_cast<double>((c >> 16U) & 255U);
            }
          }
        }
      }
      const double texel_count = kTexW * kTexH;
      mean[static_cast<std::size_t>(t)] = {static_cast<std::uint8_t>(sum_r / texel_count),
                                           static_cast<std::uint8_t>(sum_g / texel_count),
                                           static_cast<std::uint8_t>(sum_b / texel_count)};
    }
    build_vest();
  }

  // Doom's green armour, drawn as a vest: shoulder straps, a V neck, a bright chest plate.
  void build_vest() {
    vest_texels.assign(static_cast<std::size_t>(kVestW) * kVestH, 0);
    Rng rng(0x76657374ULL);
    for (int u = 0; u < kVestW; ++u) {
      for (int v = 0; v < kVestH; ++v) {
        const int du = std::abs(2 * u + 1 - kVestW);  // distance from the centre line, half-texels
        bool inside = false;
        if (v < 5) {
          inside = (du >= 12 && du <= 22);  // shoulder straps
        } else {
          const int half_width = v < 9 ? 25 : 27 - (v - 9) / 4;
          const bool neck = v < 11 && du < 12 - (v - 5);
          inside = du <= half_width && !neck;
        }
        if (!inside) continue;
        int shade = 9 + static_cast<int>(rng.uniform_below(3));
        if (du < 10 && v > 11 && v < 20) shade = 13 + static_cast<int>(rng.uniform_below(2));  // chest plate
        if (v == kVestH - 1 || du >= 24 || (v < 5 && (du == 12 || du == 22))) shade = 4;       // outline
        vest_texels[static_cast<std::size_t>(u) * kVestH + static_cast<std::size_t>(v)] =
            static_cast<std::uint8_t>(shade);
      }
    }
    vest_colormaps.resize(static_cast<std::size_t>(kLightLevels) * kRamp);
    for (int l = 0; l < kLightLevels; ++l) {
      const double light = light_scale(l * kLightBandUnits);
      for (int i = 0; i < kRamp; ++i) {
        const double k = (0.15 + 1.0 * i / (kRamp - 1)) * light;
        vest_colormaps[static_cast<std::size_t>(l) * kRamp + static_cast<std::size_t>(i)] =
            pack(70 * k, 230 * k, 60 * k);
      }
    }
  }

  [[nodiscard]] const std::uint32_t* colormap(int texture, int side, int light) const noexcept {
    return colormaps.data() + ((static_cast<std::size_t>(texture) * 2 + static_cast<std::size_t>(side)) * kLightLevels +
                               static_cast<std::size_t>(light)) *
                                  kRamp;
  }
  [[nodiscard]] const std::uint8_t* column(int texture, int u) const noexcept {
    return texels.data() + (static_cast<std::size_t>(texture) * kTexW + static_cast<std::size_t>(u)) * kTexColumn;
  }
};

const MazeArt& maze_art() {
  static const MazeArt art;
  return art;
}

int light_band(double distance_units) {
  return std::min(kLightLevels - 1, static_cast<int>(distance_units * (1.0 / kLightBandUnits)));
}

template <bool kLastColumn>
inline void put_pixel(std::uint8_t* p, std::uint32_t c) noexcept {
  if constexpr (kLastColumn) {
    p[0] = static_cast<std::uint8_t>(c);
    p[1] = static_cast<std::uint8_t>(c >> 8U);
    p[2] = static_cast<std::uint8_t>(c >> 16U);
  } else {
    // Writes one byte into the next pixel, which is drawn later (columns go left to right).
    std::memcpy(p, &c, 4);
  }
}

using detail::MazeWallSpan;

// Draws the wall rows of column x over the background copy. Where the next column (drawn later,
// columns go left to right) has wall at the same row, a pixel is one 4-byte store whose 4th byte
// lands on that next pixel's red channel; elsewhere (next pixel is background, or x is the last
// column) three 1-byte stores. The texel row v >> 16 is at most 128 (v never exceeds the exact
// position, which ends at 128.0), hence the repeated texel at 128.
void draw_wall(std::uint8_t* column, std::size_t stride, const MazeWallSpan& c, int next_y0, int next_y1) noexcept {
  const std::uint8_t* texels = c.texels;
  const std::uint32_t* colors = c.colors;
  const std::uint32_t step = c.v_step;
  std::uint32_t v = c.v;
  const int wide_begin = std::clamp(next_y0, c.y0, c.y1);
  const int wide_end = std::clamp(next_y1, wide_begin, c.y1);
  std::size_t at = static_cast<std::size_t>(c.y0) * stride;
  const std::size_t at_wide_begin = static_cast<std::size_t>(wide_begin) * stride;
  const std::size_t at_wide_end = static_cast<std::size_t>(wide_end) * stride;
  const std::size_t at_end = static_cast<std::size_t>(c.y1) * stride;
  for (; at < at_wide_begin; at += stride, v += step) put_pixel<true>(column + at, colors[texels[v >> 16U]]);
  for (; at + stride < at_wide_end; at += 2 * stride) {  // two rows per iteration
    put_pixel<false>(column + at, colors[texels[v >> 16U]]);
    put_pixel<false>(column + at + stride, colors[texels[(v + step) >> 16U]]);
    v += 2 * step;
  }
  for (; at < at_wide_end; at += stride, v += step) put_pixel<false>(column + at, colors[texels[v >> 16U]]);
  for (; at < at_end; at += stride, v += step) put_pixel<true>(column + at, colors[texels[v >> 16U]]);
}

}  // namespace

MazeRgb maze_texture_mean_color(int texture) {
  if (texture < 0 || texture >= kMazeTextureCount) throw_invalid_argument("maze texture id out of range");
  return maze_art().mean[static_cast<std::size_t>(texture)];
}

MazeRenderer::MazeRenderer(const MazeLevel& level, int width, int height)
    : level_(&level), width_(width), height_(height), focal_(width / 2.0), horizon_(height / 2.0) {
  if (width < 8 || height < 8 || width > 4096 || height > 4096) {
    throw_invalid_argument("maze renderer: frame size " + std::to_string(width) + "x" + std::to_string(height) +
                           " outside 8..4096");
  }
  (void)maze_art();
  grid_.resize(level.cells.size());
  for (std::size_t i = 0; i < level.cells.size(); ++i) {
    grid_[i] = static_cast<std::uint8_t>(level.cells[i].wall_texture + 1);
  }
  camera_x_.resize(static_cast<std::size_t>(width));
  for (int x = 0; x < width; ++x) camera_x_[static_cast<std::size_t>(x)] = (x + 0.5 - width / 2.0) / focal_;
  background_.resize(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3);
  for (int y = 0; y < height; ++y) {
    const double dy = y + 0.5 - horizon_;
    std::uint32_t color = 0;
    if (dy < 0) {
      const double d = (kMazeWallHeight - kMazeEyeHeight) * focal_ / -dy;
      const double k = light_scale(d);
      color = pack(104 * k, 102 * k, 112 * k);  // grey ceiling
    } else {
      const double d = kMazeEyeHeight * focal_ / dy;
      const double k = light_scale(d);
      color = pack(92 * k, 80 * k, 66 * k);  // brown floor
    }
    for (int x = 0; x < width; ++x) {
      std::memcpy(background_.data() +
                      (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)) * 3,
                  &color, 3);
    }
  }
  spans_.resize(static_cast<std::size_t>(width));
  depth_.resize(static_cast<std::size_t>(width));
}

void MazeRenderer::render(const MazePose& pose, std::span<std::uint8_t> out) {
  if (out.size() != static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_) * 3) {
    throw_invalid_argument("maze renderer: output buffer has the wrong size");
  }
  const MazeArt& art = maze_art();
  const double dir_x = maze_heading_dx(pose.heading);
  const double dir_y = maze_heading_dy(pose.heading);
  const double plane_x = -dir_y;  // to the right of the view, length tan(45 deg) = 1
  const double plane_y = dir_x;
  const double px = pose.x / kMazeCellUnits;
  const double py = pose.y / kMazeCellUnits;
  const int cell_x = static_cast<int>(px);
  const int cell_y = static_cast<int>(py);
  const int grid_w = level_->width;
  const std::size_t stride = static_cast<std::size_t>(width_) * 3;
  const std::uint8_t* grid = grid_.data();
  const double top_units = kMazeWallHeight - kMazeEyeHeight;

  for (int x = 0; x < width_; ++x) {
    const double cam = camera_x_[static_cast<std::size_t>(x)];
    const double ray_x = dir_x + plane_x * cam;
    const double ray_y = dir_y + plane_y * cam;
    const double delta_x = ray_x == 0.0 ? 1e30 : std::abs(1.0 / ray_x);
    const double delta_y = ray_y == 0.0 ? 1e30 : std::abs(1.0 / ray_y);
    int map_x = cell_x;
    int map_y = cell_y;
    int step_x = 0;
    int step_y = 0;
    double side_x = 0;
    double side_y = 0;
    if (ray_x < 0) {
      step_x = -1;
      side_x = (px - map_x) * delta_x;
    } else {
      step_x = 1;
      side_x = (map_x + 1.0 - px) * delta_x;
    }
    if (ray_y < 0) {
      step_y = -1;
      side_y = (py - map_y) * delta_y;
    } else {
      step_y = 1;
      side_y = (map_y + 1.0 - py) * delta_y;
    }
    // The level is enclosed by walls and the player stands on floor, so every ray hits a wall.
    // Branch-free stepping (the x-or-y choice is unpredictable); the loop exit is not.
    int side = 0;
    int tile = 0;
    std::ptrdiff_t cell = static_cast<std::ptrdiff_t>(map_y) * grid_w + map_x;
    const std::ptrdiff_t cell_step_x = step_x;
    const std::ptrdiff_t cell_step_y = static_cast<std::ptrdiff_t>(step_y) * grid_w;
    while (true) {
      const bool x_first = side_x < side_y;
      cell += x_first ? cell_step_x : cell_step_y;
      side = x_first ? 0 : 1;
      const double take_x = static_cast<double>(x_first);
      side_x += delta_x * take_x;
      side_y += delta_y * (1.0 - take_x);
      tile = grid[cell];
      if (tile != 0) break;
    }
    const double perp = side == 0 ? side_x - delta_x : side_y - delta_y;  // cells
    double wall_at = side == 0 ? py + perp * ray_y : px + perp * ray_x;
    wall_at -= std::floor(wall_at);
    int u = std::min(kTexW - 1, static_cast<int>(wall_at * kTexW));
    if ((side == 0 && ray_x > 0) || (side == 1 && ray_y < 0)) u = kTexW - 1 - u;
    const double distance = std::max(perp * kMazeCellUnits, 1e-3);
    depth_[static_cast<std::size_t>(x)] = static_cast<float>(distance);

    const double scale = focal_ / distance;  // pixels per map unit at this distance
    const double top = horizon_ - top_units * scale;
    const double bottom = horizon_ + kMazeEyeHeight * scale;
    MazeWallSpan& column = spans_[static_cast<std::size_t>(x)];
    column.y0 = static_cast<int>(std::clamp(std::ceil(top - 0.5), 0.0, static_cast<double>(height_)));
    column.y1 = static_cast<int>(std::clamp(std::ceil(bottom - 0.5), 0.0, static_cast<double>(height_)));
    const double texels_per_pixel = (kTexH / kMazeWallHeight) / scale;
    const double v0 = std::max(0.0, (column.y0 + 0.5 - top) * texels_per_pixel);
    column.v = static_cast<std::uint32_t>(v0 * 65536.0);
    column.v_step = static_cast<std::uint32_t>(texels_per_pixel * 65536.0);
    column.texels = art.column(tile - 1, u);
    column.colors = art.colormap(tile - 1, side, light_band(distance));
  }
  std::memcpy(out.data(), background_.data(), background_.size());
  for (int x = 0; x < width_; ++x) {
    const MazeWallSpan& span = spans_[static_cast<std::size_t>(x)];
    const bool last = x + 1 == width_;
    const int next_y0 = last ? 0 : spans_[static_cast<std::size_t>(x) + 1].y0;
    const int next_y1 = last ? 0 : spans_[static_cast<std::size_t>(x) + 1].y1;
    draw_wall(out.data() + static_cast<std::size_t>(x) * 3, stride, span, next_y0, next_y1);
  }
  draw_vest(pose, dir_x, dir_y, plane_x, plane_y, out.data());
}

void MazeRenderer::draw_vest(const MazePose& pose, double dir_x, double dir_y, double plane_x, double plane_y,
                             std::uint8_t* out) const {
  const MazeArt& art = maze_art();
  const double sx = maze_cell_center(level_->vest.cx) - pose.x;
  const double sy = maze_cell_center(level_->vest.cy) - pose.y;
  const double depth = sx * dir_x + sy * dir_y;
  if (depth < 2.0) return;
  const double lateral = sx * plane_x + sy * plane_y;
  const double scale = focal_ / depth;
  const double center = width_ / 2.0 + lateral * scale;
  const double half_w = kMazeVestWidth / 2.0 * scale;
  const double left = center - half_w;
  const double top = horizon_ + (kMazeEyeHeight - kMazeVestHeight) * scale;
  const double bottom = horizon_ + kMazeEyeHeight * scale;
  const int x0 = static_cast<int>(std::clamp(std::ceil(left - 0.5), 0.0, static_cast<double>(width_)));
  const int x1 = static_cast<int>(std::clamp(std::ceil(center + half_w - 0.5), 0.0, static_cast<double>(width_)));
  const int y0 = static_cast<int>(std::clamp(std::ceil(top - 0.5), 0.0, static_cast<double>(height_)));
  const int y1 = static_cast<int>(std::clamp(std::ceil(bottom - 0.5), 0.0, static_cast<double>(height_)));
  const double texels_per_pixel = 1.0 / scale * (kVestW / kMazeVestWidth);
  const std::uint32_t* colors = art.vest_colormaps.data() + static_cast<std::size_t>(light_band(depth)) * kRamp;
  const std::size_t stride = static_cast<std::size_t>(width_) * 3;
  for (int x = x0; x < x1; ++x) {
    if (depth >= depth_[static_cast<std::size_t>(x)]) continue;
    const int u = std::clamp(static_cast<int>((x + 0.5 - left) * texels_per_pixel), 0, kVestW - 1);
    const std::uint8_t* column = art.vest_texels.data() + static_cast<std::size_t>(u) * kVestH;
    std::uint8_t* p = out + static_cast<std::size_t>(y0) * stride + static_cast<std::size_t>(x) * 3;
    for (int y = y0; y < y1; ++y, p += stride) {
      const int v = std::clamp(static_cast<int>((y + 0.5 - top) * texels_per_pixel), 0, kVestH - 1);
      const std::uint8_t index = column[v];
      if (index == 0) continue;
      put_pixel<true>(p, colors[index]);
    }
  }
}

}  // namespace xacktr::emu

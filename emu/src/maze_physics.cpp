#include "xacktr/emu/maze_physics.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

namespace xacktr::emu {
namespace {

struct HeadingTable {
  std::array<double, kMazeHeadingSteps> dx{};
  std::array<double, kMazeHeadingSteps> dy{};
  HeadingTable() {
    for (int h = 0; h < kMazeHeadingSteps; ++h) {
      const double radians = h * (2.0 * std::numbers::pi / kMazeHeadingSteps);
      dx[static_cast<std::size_t>(h)] = std::cos(radians);
      dy[static_cast<std::size_t>(h)] = -std::sin(radians);
    }
    // Exact axis directions, so that facing a grid axis never drifts off it.
    for (int q = 0; q < 4; ++q) {
      const auto h = static_cast<std::size_t>(q * kMazeHeadingSteps / 4);
      dx[h] = q == 0 ? 1.0 : q == 2 ? -1.0 : 0.0;
      dy[h] = q == 1 ? -1.0 : q == 3 ? 1.0 : 0.0;
    }
  }
};

const HeadingTable& heading_table() {
  static const HeadingTable table;
  return table;
}

constexpr double kTouchEpsilon = 1e-6;

}  // namespace

double maze_heading_dx(int heading) noexcept { return heading_table().dx[static_cast<std::size_t>(heading)]; }
double maze_heading_dy(int heading) noexcept { return heading_table().dy[static_cast<std::size_t>(heading)]; }

bool maze_circle_free(const MazeLevel& level, double x, double y, double radius) noexcept {
  // Outside the grid is wall; this also keeps the cell arithmetic below in int range (and NaN out).
  if (!(x >= 0.0 && y >= 0.0 && x <= static_cast<double>(level.width) * kMazeCellUnits &&
        y <= static_cast<double>(level.height) * kMazeCellUnits)) {
    return false;
  }
  const double limit = (radius - kTouchEpsilon) * (radius - kTouchEpsilon);
  const int cx0 = static_cast<int>(std::floor((x - radius) / kMazeCellUnits));
  const int cx1 = static_cast<int>(std::floor((x + radius) / kMazeCellUnits));
  const int cy0 = static_cast<int>(std::floor((y - radius) / kMazeCellUnits));
  const int cy1 = static_cast<int>(std::floor((y + radius) / kMazeCellUnits));
  for (int cy = cy0; cy <= cy1; ++cy) {
    for (int cx = cx0; cx <= cx1; ++cx) {
      if (!level.is_wall(cx, cy)) continue;
      const double qx =
          std::clamp(x, static_cast<double>(cx * kMazeCellUnits), static_cast<double>((cx + 1) * kMazeCellUnits));
      const double qy =
          std::clamp(y, static_cast<double>(cy * kMazeCellUnits), static_cast<double>((cy + 1) * kMazeCellUnits));
      const double ddx = x - qx;
      const double ddy = y - qy;
      if (ddx * ddx + ddy * ddy < limit) return false;
    }
  }
  return true;
}

MazePose maze_move(const MazeLevel& level, const MazePose& pose, double dx, double dy) noexcept {
  const double r = kMazePlayerRadius;
  double x = pose.x + dx;
  double y = pose.y + dy;
  for (int iteration = 0; iteration < 4; ++iteration) {
    bool pushed = false;
    const int cx0 = static_cast<int>(std::floor((x - r) / kMazeCellUnits));
    const int cx1 = static_cast<int>(std::floor((x + r) / kMazeCellUnits));
    const int cy0 = static_cast<int>(std::floor((y - r) / kMazeCellUnits));
    const int cy1 = static_cast<int>(std::floor((y + r) / kMazeCellUnits));
    for (int cy = cy0; cy <= cy1; ++cy) {
      for (int cx = cx0; cx <= cx1; ++cx) {
        if (!level.is_wall(cx, cy)) continue;
        const double qx =
            std::clamp(x, static_cast<double>(cx * kMazeCellUnits), static_cast<double>((cx + 1) * kMazeCellUnits));
        const double qy =
            std::clamp(y, static_cast<double>(cy * kMazeCellUnits), static_cast<double>((cy + 1) * kMazeCellUnits));
        const double ddx = x - qx;
        const double ddy = y - qy;
        const double d2 = ddx * ddx + ddy * ddy;
        if (d2 >= r * r) continue;
        if (d2 <= 0.0) return pose;  // centre inside a wall: cannot resolve, stay put
        const double d = std::sqrt(d2);
        const double push = (r - d) / d;
        x += ddx * push;
        y += ddy * push;
        pushed = true;
      }
    }
    if (!pushed) break;
  }
  if (!maze_circle_free(level, x, y)) return pose;
  return {x, y, pose.heading};
}

MazePose maze_apply_action(const MazeLevel& level, const MazePose& pose, int action) noexcept {
  MazePose next = pose;
  int turn = 0;
  if ((action & kMazeTurnLeftBit) != 0) turn += kMazeTurnPerStep;
  if ((action & kMazeTurnRightBit) != 0) turn -= kMazeTurnPerStep;
  next.heading = (next.heading + turn + kMazeHeadingSteps) % kMazeHeadingSteps;
  if ((action & kMazeForwardBit) != 0) {
    next = maze_move(level, next, kMazeForwardUnitsPerStep * maze_heading_dx(next.heading),
                     kMazeForwardUnitsPerStep * maze_heading_dy(next.heading));
  }
  return next;
}

bool maze_touches_vest(const MazeLevel& level, const MazePose& pose) noexcept {
  const double dx = pose.x - maze_cell_center(level.vest.cx);
  const double dy = pose.y - maze_cell_center(level.vest.cy);
  return dx * dx + dy * dy < kMazePickupRadius * kMazePickupRadius;
}

}  // namespace xacktr::emu

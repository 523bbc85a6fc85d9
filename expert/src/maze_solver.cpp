#include "xacktr/expert/maze_solver.h"
#include "xacktr/emu/wrapper.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <queue>

#include "xacktr/core/error.h"

namespace xacktr::expert {
namespace {

constexpr double kNodeUnits = 8.0;  // fine grid resolution
constexpr int kNodesPerCell = static_cast<int>(emu::kMazeCellUnits / kNodeUnits);
constexpr double kClearance = emu::kMazePlayerRadius + 1.0;

int wrap_tenths(int a) {
  a %= emu::kMazeHeadingSteps;
  if (a > emu::kMazeHeadingSteps / 2) a -= emu::kMazeHeadingSteps;
  if (a <= -emu::kMazeHeadingSteps / 2) a += emu::kMazeHeadingSteps;
  return a;
}

// Heading (tenths of a degree, 0 = east, counter-clockwise on the map with y south) toward (dx, dy).
int heading_toward(double dx, double dy) {
  double deg = std::atan2(-dy, dx) * 180.0 / std::numbers::pi;
  if (deg < 0) deg += 360.0;
  return static_cast<int>(std::lround(deg * 10.0)) % emu::kMazeHeadingSteps;
}

bool line_clear(const emu::MazeLevel& level, double x0, double y0, double x1, double y1) {
  const double len = std::hypot(x1 - x0, y1 - y0);
  const int n = std::max(1, static_cast<int>(std::ceil(len / 4.0)));
  for (int i = 1; i <= n; ++i) {
    const double t = static_cast<double>(i) / n;
    if (!emu::maze_circle_free(level, x0 + t * (x1 - x0), y0 + t * (y1 - y0), emu::kMazePlayerRadius)) return false;
  }
  return true;
}

}  // namespace

MazeSolver::MazeSolver(MazeSolverOptions options) : options_(options) {
  if (!(options_.lookahead_units >= kNodeUnits) || !(options_.lookahead_jitter >= 0 && options_.lookahead_jitter < 1) ||
      !(options_.random_action_prob >= 0 && options_.random_action_prob < 1) || options_.stuck_steps < 1 ||
      !(options_.look_around_turns >= 0 && options_.look_around_turns <= 4)) {
    throw_invalid_argument("maze solver: bad options");
  }
}

const MazeSolver::Field& MazeSolver::field_for(const emu::MazeLevel& level) {
  if (!field_.distance.empty() && field_.content_hash == level.content_hash) return field_;
  Field f;
  f.content_hash = level.content_hash;
  f.width = level.width * kNodesPerCell;
  f.height = level.height * kNodesPerCell;
  const auto count = static_cast<std::size_t>(f.width) * static_cast<std::size_t>(f.height);
  std::vector<bool> free(count);
  for (int j = 0; j < f.height; ++j) {
    for (int i = 0; i < f.width; ++i) {
      free[static_cast<std::size_t>(j) * static_cast<std::size_t>(f.width) + static_cast<std::size_t>(i)] =
          emu::maze_circle_free(level, (i + 0.5) * kNodeUnits, (j + 0.5) * kNodeUnits, kClearance);
    }
  }
  f.distance.assign(count, -1.0F);
  // Dijkstra from the vest: 8-connected, diagonals only when both side nodes are free.
  using Item = std::pair<float, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
  const double vx = emu::maze_cell_center(level.vest.cx);
  const double vy = emu::maze_cell_center(level.vest.cy);
  const int vi = static_cast<int>(vx / kNodeUnits);
  const int vj = static_cast<int>(vy / kNodeUnits);
  for (int dj = -2; dj <= 2; ++dj) {
    for (int di = -2; di <= 2; ++di) {
      const int i = vi + di;
      const int j = vj + dj;
      if (i < 0 || j < 0 || i >= f.width || j >= f.height) continue;
      const int n = j * f.width + i;
      if (!free[static_cast<std::size_t>(n)]) continue;
      const auto d = static_cast<float>(std::hypot((i + 0.5) * kNodeUnits - vx, (j + 0.5) * kNodeUnits - vy));
      f.distance[static_cast<std::size_t>(n)] = d;
      queue.emplace(d, n);
    }
  }
  static constexpr int kDi[8] = {1, -1, 0, 0, 1, 1, -1, -1};
  static constexpr int kDj[8] = {0, 0, 1, -1, 1, -1, 1, -1};
  while (!queue.empty()) {
    const auto [d, n] = queue.top();
    queue.pop();
    if (d > f.distance[static_cast<std::size_t>(n)]) continue;
    const int i = n % f.width;
    const int j = n / f.width;
    for (int k = 0; k < 8; ++k) {
      const int ni = i + kDi[k];
      const int nj = j + kDj[k];
      if (ni < 0 || nj < 0 || ni >= f.width || nj >= f.height) continue;
      const int m = nj * f.width + ni;
      if (!free[static_cast<std::size_t>(m)]) continue;
      const int side_a = j * f.width + ni;
      const int side_b = nj * f.width + i;
      if (k >= 4 && (!free[static_cast<std::size_t>(side_a)] || !free[static_cast<std::size_t>(side_b)])) {
        continue;
      }
      const float nd = d + static_cast<float>(k < 4 ? kNodeUnits : kNodeUnits * std::numbers::sqrt2);
      float& cur = f.distance[static_cast<std::size_t>(m)];
      if (cur < 0 || nd < cur) {
        cur = nd;
        queue.emplace(nd, m);
      }
    }
  }
  field_ = std::move(f);
  return field_;
}

int MazeSolver::nearest_node(const Field& f, double x, double y) const {
  const int ci = static_cast<int>(x / kNodeUnits);
  const int cj = static_cast<int>(y / kNodeUnits);
  int best = -1;
  double best_d2 = 1e30;
  for (int r = 0; r <= 4 && best < 0; ++r) {
    for (int dj = -r; dj <= r; ++dj) {
      for (int di = -r; di <= r; ++di) {
        const int i = ci + di;
        const int j = cj + dj;
        if (i < 0 || j < 0 || i >= f.width || j >= f.height) continue;
        const int n = j * f.width + i;
        if (f.distance[static_cast<std::size_t>(n)] < 0) continue;
        const double d2 = std::pow((i + 0.5) * kNodeUnits - x, 2) + std::pow((j + 0.5) * kNodeUnits - y, 2);
        if (d2 < best_d2) {
          best_d2 = d2;
          best = n;
        }
      }
    }
  }
  return best;
}

double MazeSolver::distance_to_vest(const emu::MazeLevel& level, double x, double y) {
  const Field& f = field_for(level);
  const int n = nearest_node(f, x, y);
  return n < 0 ? -1.0 : f.distance[static_cast<std::size_t>(n)];
}

bool MazeSolver::applies_to(const emu::Env& env) noexcept {
  return dynamic_cast<const emu::MazeEnv*>(&emu::innermost(env)) != nullptr;
}

std::optional<std::vector<int>> MazeSolver::plan(emu::Env& env, std::uint64_t /*seed*/, Rng& rng) {
  auto* maze = dynamic_cast<emu::MazeEnv*>(&emu::innermost(env));
  if (maze == nullptr) throw_invalid_argument("maze solver: env '" + env.spec().name + "' is not a maze");
  const emu::MazeLevel& level = maze->level();
  const Field& f = field_for(level);
  const int num_actions = static_cast<int>(env.spec().action_names.size());
  // Measure one agent step's turn (frame skip) on the env itself, then undo it.
  const std::vector<std::uint8_t> start = env.snapshot();
  const int h0 = maze->pose().heading;
  env.step(emu::kMazeTurnLeftBit);
  const int turn_step = std::max(1, std::abs(wrap_tenths(maze->pose().heading - h0)));
  env.restore(start);

  const double lookahead =
      options_.lookahead_units * (1.0 + options_.lookahead_jitter * (2.0 * rng.uniform_double() - 1.0));
  const double vx = emu::maze_cell_center(level.vest.cx);
  const double vy = emu::maze_cell_center(level.vest.cy);
  std::vector<int> actions;
  if (maze->spawn_mode() == emu::MazeSpawn::kRandomRoom && options_.look_around_turns > 0) {
    // Look around first: turn in place (one direction, drawn per episode) through the full turns.
    const int bit = rng.uniform_below(2) == 0 ? emu::kMazeTurnLeftBit : emu::kMazeTurnRightBit;
    const auto target_tenths = static_cast<long>(std::lround(options_.look_around_turns * emu::kMazeHeadingSteps));
    for (long turned = 0; turned < target_tenths; turned += turn_step) {
      actions.push_back(bit);
      const emu::StepResult r = env.step(bit);
      if (r.terminal) return std::nullopt;  // turning in place never reaches the vest (spawns are 72+ away)
    }
  }
  double best_distance = 1e30;
  int since_progress = 0;
  int escape_steps = 0;
  for (int guard = 0; guard < 100000; ++guard) {
    const emu::MazePose pose = maze->pose();
    int action = 0;
    const int node = nearest_node(f, pose.x, pose.y);
    if (node < 0) return std::nullopt;
    const double here = f.distance[static_cast<std::size_t>(node)];
    if (here < best_distance - kNodeUnits) {
      best_distance = here;
      since_progress = 0;
    } else if (++since_progress >= options_.stuck_steps) {
      escape_steps = 3;
      since_progress = 0;
    }
    if (escape_steps > 0) {
      --escape_steps;
      action = static_cast<int>(rng.uniform_below(static_cast<std::uint64_t>(num_actions)));
    } else if (rng.uniform_double() < options_.random_action_prob) {
      action = static_cast<int>(rng.uniform_below(static_cast<std::uint64_t>(num_actions)));
    } else {
      // Trace the field downhill and aim at the farthest traced point in sight.
      double tx = vx;
      double ty = vy;
      if (!(std::hypot(vx - pose.x, vy - pose.y) <= lookahead && line_clear(level, pose.x, pose.y, vx, vy))) {
        int n = node;
        tx = (n % f.width + 0.5) * kNodeUnits;
        const int row = n / f.width;
        ty = (row + 0.5) * kNodeUnits;
        double travelled = 0;
        while (travelled < lookahead) {
          const int i = n % f.width;
          const int j = n / f.width;
          int next = -1;
          float next_d = f.distance[static_cast<std::size_t>(n)];
          for (int dj = -1; dj <= 1; ++dj) {
            for (int di = -1; di <= 1; ++di) {
              const int ni = i + di;
              const int nj = j + dj;
              if ((di == 0 && dj == 0) || ni < 0 || nj < 0 || ni >= f.width || nj >= f.height) continue;
              const int m = nj * f.width + ni;
              const float d = f.distance[static_cast<std::size_t>(m)];
              if (d >= 0 && d < next_d) {
                next_d = d;
                next = m;
              }
            }
          }
          if (next < 0) break;
          travelled += f.distance[static_cast<std::size_t>(n)] - next_d;
          n = next;
          const double px = (n % f.width + 0.5) * kNodeUnits;
          const int row = n / f.width;
          const double py = (row + 0.5) * kNodeUnits;
          if (!line_clear(level, pose.x, pose.y, px, py)) break;
          tx = px;
          ty = py;
        }
      }
      const int err = wrap_tenths(heading_toward(tx - pose.x, ty - pose.y) - pose.heading);
      const int turn = err > 0 ? emu::kMazeTurnLeftBit : emu::kMazeTurnRightBit;
      if (std::abs(err) * 2 <= turn_step) {
        action = emu::kMazeForwardBit;
      } else if (std::abs(err) <= 600) {
        action = emu::kMazeForwardBit | turn;
      } else {
        action = turn;
      }
    }
    actions.push_back(action);
    const emu::StepResult r = env.step(action);
    if (r.terminal) {
      if (r.truncated || r.reward <= 0) return std::nullopt;
      return actions;
    }
  }
  return std::nullopt;
}

}  // namespace xacktr::expert

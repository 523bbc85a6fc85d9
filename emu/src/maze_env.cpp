#include "xacktr/emu/maze_env.h"

#include <cmath>

#include "xacktr/core/error.h"
#include "xacktr/emu/snapshot.h"

namespace xacktr::emu {
namespace {

constexpr std::uint32_t kSnapshotVersion = 1;

std::vector<std::string> maze_action_names() {
  std::vector<std::string> names;
  for (int a = 0; a < kMazeActionCount; ++a) {
    std::string name;
    const auto add = [&](const char* part) { name += (name.empty() ? "" : "_") + std::string(part); };
    if ((a & kMazeForwardBit) != 0) add("FORWARD");
    if ((a & kMazeTurnLeftBit) != 0) add("TURN_LEFT");
    if ((a & kMazeTurnRightBit) != 0) add("TURN_RIGHT");
    names.push_back(name.empty() ? "NOOP" : name);
  }
  return names;
}

}  // namespace

MazeEnv::MazeEnv(MazeLevel level, MazeEnvConfig config)
    : level_(std::move(level)),
      config_(std::move(config)),
      renderer_(level_, config_.width, config_.height),
      vest_field_(maze_distance_field(level_, level_.vest)),
      farthest_room_(maze_farthest_room(level_)) {
  if (!std::isfinite(config_.living_reward)) throw_invalid_argument(config_.name + ": living_reward is not finite");
  spec_.name = config_.name;
  spec_.frame = FrameSpec{config_.width, config_.height, 3, PixelLayout::kInterleaved};
  spec_.action_names = maze_action_names();
  spec_.frames_per_second = 35.0;
  spec_.info_names = {"room", "x", "y", "heading_mdeg", "steps", "vest_cells"};
  spec_.hud = std::nullopt;
  spec_.max_episode_steps = kMazeMaxEpisodeSteps;
  spec_.place_grid = PlaceGrid{level_.width, level_.height, kMazeCellUnits};
  room_cells_.resize(static_cast<std::size_t>(level_.room_count) + 1);
  for (int r = 1; r <= level_.room_count; ++r) room_cells_[static_cast<std::size_t>(r)] = level_.room_cells(r);
  frame_.resize(spec_.frame.bytes());
  reset(0);
}

void MazeEnv::reset(std::uint64_t seed) {
  rng_.reseed(seed);
  MazePose pose;
  if (config_.spawn == MazeSpawn::kFarthestRoom) {
    const MazeCellPos s = level_.room_spawn[static_cast<std::size_t>(farthest_room_)];
    pose = {maze_cell_center(s.cx), maze_cell_center(s.cy), level_.sparse_heading_deg * (kMazeHeadingSteps / 360)};
  } else {
    const auto room = 1 + static_cast<std::size_t>(rng_.uniform_below(static_cast<std::uint64_t>(level_.room_count)));
    const std::vector<MazeCellPos>& cells = room_cells_[room];
    // Inside the cell with the whole circle: never touches a wall. Spawns within two pickup radii
    // of the vest are redrawn (the vest room has other cells, so this ends quickly).
    constexpr double kMargin = kMazePlayerRadius;
    for (int attempt = 0; attempt < 256; ++attempt) {
      const MazeCellPos c = cells[static_cast<std::size_t>(rng_.uniform_below(cells.size()))];
      pose.x = c.cx * kMazeCellUnits + kMargin + rng_.uniform_double() * (kMazeCellUnits - 2 * kMargin);
      pose.y = c.cy * kMazeCellUnits + kMargin + rng_.uniform_double() * (kMazeCellUnits - 2 * kMargin);
      const double dx = pose.x - maze_cell_center(level_.vest.cx);
      const double dy = pose.y - maze_cell_center(level_.vest.cy);
      if (dx * dx + dy * dy >= 4 * kMazePickupRadius * kMazePickupRadius) break;
    }
    pose.heading = static_cast<int>(rng_.uniform_below(kMazeHeadingSteps));
  }
  pose_ = pose;
  steps_ = 0;
  done_ = false;
  refresh();
}

StepResult MazeEnv::step(int action) {
  check_action(spec_, action);
  if (done_) throw_invalid_argument(spec_.name + ": step after the episode ended; call reset first");
  pose_ = maze_apply_action(level_, pose_, action);
  ++steps_;
  StepResult result;
  result.reward = static_cast<float>(config_.living_reward);
  if (maze_touches_vest(level_, pose_)) {
    result.reward += 1.0F;
    result.terminal = true;
  } else if (steps_ >= kMazeMaxEpisodeSteps) {
    result.terminal = true;
    result.truncated = true;
  }
  done_ = result.terminal;
  refresh();
  return result;
}

FrameView MazeEnv::frame() const noexcept { return FrameView{frame_.data(), spec_.frame}; }

void MazeEnv::refresh() {
  renderer_.render(pose_, frame_);
  const MazeCellPos c = maze_cell_of(pose_);
  info_[0] = level_.cell(c.cx, c.cy).room;
  info_[1] = static_cast<std::int64_t>(std::floor(pose_.x));
  info_[2] = static_cast<std::int64_t>(std::floor(pose_.y));
  info_[3] = static_cast<std::int64_t>(pose_.heading) * 100;
  info_[4] = steps_;
  info_[5] = vest_field_[level_.index(c.cx, c.cy)];
}

void MazeEnv::set_pose(const MazePose& pose) {
  if (pose.heading < 0 || pose.heading >= kMazeHeadingSteps) {
    throw_invalid_argument(spec_.name + ": heading " + std::to_string(pose.heading) + " outside 0..3599");
  }
  if (!std::isfinite(pose.x) || !std::isfinite(pose.y) || !maze_circle_free(level_, pose.x, pose.y)) {
    throw_invalid_argument(spec_.name + ": pose (" + std::to_string(pose.x) + ", " + std::to_string(pose.y) +
                           ") overlaps a wall");
  }
  pose_ = pose;
  refresh();
}

void MazeEnv::snapshot_into(std::vector<std::uint8_t>& out) const {
  SnapshotWriter snap(out, spec_.name, kSnapshotVersion, level_.content_hash);
  ByteWriter& w = snap.writer();
  w.put(pose_.x);
  w.put(pose_.y);
  w.put(static_cast<std::int32_t>(pose_.heading));
  w.put(static_cast<std::int32_t>(steps_));
  w.put(static_cast<std::uint8_t>(done_ ? 1 : 0));
  for (const std::uint64_t word : rng_.state()) w.put(word);
  snap.finish();
}

void MazeEnv::restore(std::span<const std::uint8_t> snapshot) {
  ByteReader r = open_snapshot(snapshot, spec_.name, kSnapshotVersion, level_.content_hash);
  MazePose pose;
  pose.x = r.get<double>();
  pose.y = r.get<double>();
  pose.heading = r.get_in_range<std::int32_t>(0, kMazeHeadingSteps - 1, "heading");
  const int steps = r.get_in_range<std::int32_t>(0, kMazeMaxEpisodeSteps, "step count");
  const bool done = r.get_in_range<std::uint8_t>(0, 1, "done flag") != 0;
  std::array<std::uint64_t, 4> rng_state{};
  for (std::uint64_t& word : rng_state) word = r.get<std::uint64_t>();
  r.expect_end();
  if (!std::isfinite(pose.x) || !std::isfinite(pose.y) || !maze_circle_free(level_, pose.x, pose.y)) {
    r.fail("player position overlaps a wall or lies outside the level");
  }
  if (rng_state == std::array<std::uint64_t, 4>{}) r.fail("random generator state is all zero");
  pose_ = pose;
  steps_ = steps;
  done_ = done;
  rng_.set_state(rng_state);
  refresh();
}

std::unique_ptr<Env> make_maze_env(std::string_view rest, const EnvOptions& options) {
  const std::string name = "maze:" + std::string(rest);
  check_env_options(name, options, {"width", "height", "level", "living_reward", "spawn"});
  MazeEnvConfig config;
  config.name = name;
  std::filesystem::path path;
  if (rest == "my-way-home" || rest == "my-way-home-very-sparse") {
    path = maze_content_dir() / "mazes" / "my-way-home.maze";
    config.spawn = rest == "my-way-home" ? MazeSpawn::kRandomRoom : MazeSpawn::kFarthestRoom;
  } else if (rest.size() > 5 && rest.ends_with(".maze")) {
    path = std::string(rest);
  } else {
    throw_invalid_argument("unknown maze env '" + name +
                           "' (known: maze:my-way-home, maze:my-way-home-very-sparse, maze:PATH/TO/level.maze)");
  }
  if (const auto it = options.find("level"); it != options.end()) path = it->second;
  if (const auto it = options.find("spawn"); it != options.end()) {
    if (it->second == "random") {
      config.spawn = MazeSpawn::kRandomRoom;
    } else if (it->second == "farthest") {
      config.spawn = MazeSpawn::kFarthestRoom;
    } else {
      throw_invalid_argument(name + ": option spawn='" + it->second + "' must be 'random' or 'farthest'");
    }
  }
  config.width = env_option_int(options, "width", kMazeDefaultWidth, 8, 4096);
  config.height = env_option_int(options, "height", kMazeDefaultHeight, 8, 4096);
  config.living_reward = env_option_double(options, "living_reward", 0.0);
  if (!(config.living_reward >= -1.0 && config.living_reward <= 1.0)) {
    throw_invalid_argument(name + ": option living_reward must be in -1..1");
  }
  return std::make_unique<MazeEnv>(load_maze_level(path), std::move(config));
}

namespace detail {

void register_maze_env() {
  register_env_family(EnvFamily{
      .prefix = "maze",
      .description = "2.5D raycaster maze like ViZDoom MyWayHome (maze:my-way-home[-very-sparse], maze:FILE.maze)",
      .examples = {"maze:my-way-home", "maze:my-way-home-very-sparse"},
      .factory = make_maze_env,
  });
}

}  // namespace detail
}  // namespace xacktr::emu

#include <gtest/gtest.h>

#include <unistd.h>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <set>

#include "xacktr/core/error.h"
#include "xacktr/core/hash.h"
#include "xacktr/core/rng.h"
#include "xacktr/emu/maze_env.h"
#include "xacktr/emu/registry.h"
#include "xacktr/emu/snapshot.h"

namespace xacktr::emu {
namespace {

std::unique_ptr<MazeEnv> make_maze(const std::string& name, const EnvOptions& options = {}) {
  std::unique_ptr<Env> env = make_env(name, options);
  auto* maze = dynamic_cast<MazeEnv*>(env.get());
  if (maze == nullptr) throw std::runtime_error("not a MazeEnv");
  (void)env.release();
  return std::unique_ptr<MazeEnv>(maze);
}

std::uint64_t frame_hash(const Env& env) { return hash64(env.frame().bytes()); }

std::filesystem::path temp_path(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("xacktr_maze_test_" + std::to_string(::getpid()) + "_" + name);
}

void write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

// Small frames for tests that do not look at pixels (keeps the ThreadSanitizer run short).
const EnvOptions kSmall = {{"width", "32"}, {"height", "24"}};
const EnvOptions kMedium = {{"width", "80"}, {"height", "60"}};

const char* const kTinyLevel =
    "xacktr-maze 1\nname tiny\nsparse-heading 180\ngrid\n"
    "AAAAAAAA\n"
    "A1s1.22A\n"
    "A111A2vA\n"
    "AAAAA2sA\n"
    "AAAAAAAA\n";

// Steers along the BFS distance field: towards the centre of the neighbouring cell one step
// closer to the vest (the vest itself in the vest cell).
int path_action(const MazeEnv& env) {
  const MazeLevel& level = env.level();
  const MazePose& pose = env.pose();
  const MazeCellPos c = maze_cell_of(pose);
  const std::vector<int>& dist = env.vest_distance_field();
  MazeCellPos target = c;
  const int here = dist[level.index(c.cx, c.cy)];
  for (const auto& [dx, dy] : std::array<std::pair<int, int>, 4>{{{1, 0}, {-1, 0}, {0, 1}, {0, -1}}}) {
    if (!level.is_wall(c.cx + dx, c.cy + dy) && dist[level.index(c.cx + dx, c.cy + dy)] == here - 1) {
      target = {c.cx + dx, c.cy + dy};
      break;
    }
  }
  const double tx = maze_cell_center(target.cx) - pose.x;
  const double ty = maze_cell_center(target.cy) - pose.y;
  const double want = std::atan2(-ty, tx) * 1800.0 / std::numbers::pi;  // tenths of a degree
  double diff = std::fmod(want - pose.heading + 3600.0 * 2 + 1800.0, 3600.0) - 1800.0;
  int action = 0;
  if (diff > kMazeTurnPerStep / 2.0) action |= kMazeTurnLeftBit;
  if (diff < -kMazeTurnPerStep / 2.0) action |= kMazeTurnRightBit;
  if (std::abs(diff) < 450) action |= kMazeForwardBit;
  return action;
}

TEST(MazeEnv, SpecAndActions) {
  auto env = make_maze("maze:my-way-home");
  const EnvSpec& spec = env->spec();
  EXPECT_EQ(spec.name, "maze:my-way-home");
  EXPECT_EQ(spec.frame.width, 160);
  EXPECT_EQ(spec.frame.height, 120);
  EXPECT_EQ(spec.frame.channels, 3);
  EXPECT_EQ(spec.max_episode_steps, 2100);
  EXPECT_EQ(spec.frames_per_second, 35.0);
  EXPECT_FALSE(spec.hud.has_value());
  ASSERT_EQ(spec.action_names.size(), 8U);
  EXPECT_EQ(spec.action_names[0], "NOOP");
  EXPECT_EQ(spec.action_names[1], "FORWARD");
  EXPECT_EQ(spec.action_names[3], "FORWARD_TURN_LEFT");
  EXPECT_EQ(spec.action_names[4], "TURN_RIGHT");
  EXPECT_EQ(spec.action_names[7], "FORWARD_TURN_LEFT_TURN_RIGHT");
  EXPECT_THROW((void)env->step(8), Error);
  EXPECT_THROW((void)env->step(-1), Error);
  for (const char* name : {"room", "x", "y", "heading_mdeg", "steps", "vest_cells"}) {
    EXPECT_GE(info_index(spec, name), 0) << name;
  }
  bool found = false;
  for (const EnvFamily& f : env_families()) found = found || f.prefix == "maze";
  EXPECT_TRUE(found);
}

// Doom's walking speeds (docs/maze.md): 8 units forward and 3.5 degrees of turn per tic, so a
// full turn in place takes 103 tics and a 64-unit cell is crossed in 8.
TEST(MazeEnv, SpeedsAreDoomWalkingSpeeds) {
  EXPECT_EQ(kMazeTurnPerStep, 35);
  EXPECT_EQ(kMazeForwardUnitsPerStep, 8.0);
  auto env = make_maze("maze:my-way-home-very-sparse", kSmall);
  const MazePose start = env->pose();
  for (int i = 0; i < 103; ++i) (void)env->step(kMazeTurnRightBit);
  EXPECT_EQ(env->pose().heading, (start.heading - 103 * 35 + 2 * kMazeHeadingSteps) % kMazeHeadingSteps);
  EXPECT_EQ(env->pose().x, start.x);
  EXPECT_EQ(env->pose().y, start.y);
}

TEST(MazeEnv, ActionsMoveAndTurnAsDocumented) {
  auto env = make_maze("maze:my-way-home-very-sparse");
  const MazePose start = env->pose();
  (void)env->step(kMazeTurnLeftBit);
  EXPECT_EQ(env->pose().heading, (start.heading + kMazeTurnPerStep) % kMazeHeadingSteps);
  (void)env->step(kMazeTurnLeftBit | kMazeTurnRightBit);  // both cancel
  EXPECT_EQ(env->pose().heading, (start.heading + kMazeTurnPerStep) % kMazeHeadingSteps);
  (void)env->step(kMazeTurnRightBit);
  EXPECT_EQ(env->pose().heading, start.heading);
  // Open floor east of the spawn: forward moves exactly 8 units.
  env->set_pose({start.x, start.y, 0});
  (void)env->step(kMazeForwardBit);
  EXPECT_DOUBLE_EQ(env->pose().x, start.x + kMazeForwardUnitsPerStep);
  EXPECT_DOUBLE_EQ(env->pose().y, start.y);
  EXPECT_EQ(info_value(*env, "x"), static_cast<std::int64_t>(std::floor(start.x + 8)));
  EXPECT_EQ(info_value(*env, "heading_mdeg"), 0);
  EXPECT_EQ(info_value(*env, "steps"), 4);
}

TEST(MazeEnv, SameSeedAndActionsGiveSameFrames) {
  auto a = make_maze("maze:my-way-home", kMedium);
  auto b = make_maze("maze:my-way-home", kMedium);
  Rng actions(7);
  a->reset(42);
  b->reset(42);
  for (int i = 0; i < 400; ++i) {
    const int action = static_cast<int>(actions.uniform_below(8));
    const StepResult ra = a->step(action);
    const StepResult rb = b->step(action);
    ASSERT_EQ(frame_hash(*a), frame_hash(*b)) << "step " << i;
    ASSERT_EQ(ra.reward, rb.reward);
    ASSERT_EQ(ra.terminal, rb.terminal);
    if (ra.terminal) {
      a->reset(1000 + static_cast<std::uint64_t>(i));
      b->reset(1000 + static_cast<std::uint64_t>(i));
    }
  }
  a->reset(5);
  b->reset(6);
  EXPECT_NE(a->pose(), b->pose());
}

TEST(MazeEnv, SnapshotRestoreReproducesTheFuture) {
  auto env = make_maze("maze:my-way-home", kMedium);
  env->reset(3);
  Rng actions(11);
  for (int i = 0; i < 150; ++i) (void)env->step(static_cast<int>(actions.uniform_below(8)));
  const std::vector<std::uint8_t> snap = env->snapshot();
  const std::uint64_t frame_at_snapshot = frame_hash(*env);
  std::vector<int> plan;
  for (int i = 0; i < 300; ++i) plan.push_back(static_cast<int>(actions.uniform_below(8)));
  const auto run = [&](MazeEnv& e) {
    std::vector<std::uint64_t> out;
    for (int a : plan) {
      if (e.done()) break;
      const StepResult r = e.step(a);
      out.push_back(frame_hash(e) ^ static_cast<std::uint64_t>(r.reward * 1e6F) ^ (r.terminal ? 1U : 0U));
    }
    return out;
  };
  const auto first = run(*env);
  env->restore(snap);
  EXPECT_EQ(frame_hash(*env), frame_at_snapshot);  // re-rendered on restore
  EXPECT_EQ(info_value(*env, "steps"), 150);
  EXPECT_EQ(run(*env), first);
  auto fresh = make_maze("maze:my-way-home", kMedium);
  fresh->restore(snap);
  EXPECT_EQ(fresh->snapshot(), snap);
  EXPECT_EQ(run(*fresh), first);
}

TEST(MazeEnv, RejectsBadSnapshotsAndStaysUnchanged) {
  auto env = make_maze("maze:my-way-home");
  env->reset(9);
  for (int i = 0; i < 30; ++i) (void)env->step(1);
  const std::vector<std::uint8_t> good = env->snapshot();
  for (int i = 0; i < 20; ++i) (void)env->step(3);
  const std::vector<std::uint8_t> before = env->snapshot();
  const std::uint64_t frame_before = frame_hash(*env);

  std::vector<std::vector<std::uint8_t>> bad;
  bad.emplace_back(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(good.size() / 2));  // truncated
  bad.emplace_back(good.begin(), good.end() - 1);
  bad.push_back(good);
  bad.back().push_back(0);  // trailing byte
  for (std::size_t at : {std::size_t{0}, std::size_t{9}, std::size_t{20}, good.size() - 3, good.size() - 40}) {
    bad.push_back(good);
    bad.back()[at] ^= 0x10U;  // header field or payload (checksum)
  }
  bad.emplace_back();                                                    // empty
  bad.push_back(make_maze("maze:my-way-home-very-sparse")->snapshot());  // other env name
  {
    const auto path = temp_path("foreign.maze");
    write_text(path, kTinyLevel);
    bad.push_back(make_maze("maze:my-way-home", {{"level", path.string()}})->snapshot());  // other content
    std::filesystem::remove(path);
  }
  // A well-formed blob whose values are impossible: a heading out of range, a position in a wall.
  const auto crafted = [&](double x, double y, std::int32_t heading) {
    std::vector<std::uint8_t> out;
    SnapshotWriter w(out, "maze:my-way-home", 1, env->content_hash());
    w.writer().put(x);
    w.writer().put(y);
    w.writer().put(heading);
    w.writer().put(std::int32_t{5});
    w.writer().put(std::uint8_t{0});
    for (int i = 0; i < 4; ++i) w.writer().put(std::uint64_t{12345});
    w.finish();
    return out;
  };
  const MazePose p = env->pose();
  ASSERT_NO_THROW(make_maze("maze:my-way-home")->restore(crafted(p.x, p.y, 100)));
  bad.push_back(crafted(p.x, p.y, 3600));
  bad.push_back(crafted(1.0, 1.0, 0));     // inside the border wall
  bad.push_back(crafted(2.0e15, p.y, 0));  // far outside the level (beyond int cell indices)
  bad.push_back(crafted(p.x, -1.0e300, 0));
  bad.push_back(crafted(std::nan(""), p.y, 0));

  for (std::size_t i = 0; i < bad.size(); ++i) {
    SCOPED_TRACE("bad snapshot " + std::to_string(i));
    try {
      env->restore(bad[i]);
      ADD_FAILURE() << "accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::kBadInput);
      EXPECT_NE(std::string(e.what()).find("snapshot (maze:my-way-home)"), std::string::npos) << e.what();
    }
    EXPECT_EQ(env->snapshot(), before);
    EXPECT_EQ(frame_hash(*env), frame_before);
  }
}

TEST(MazeEnv, WallsStopThePlayerAndItSlides) {
  auto env = make_maze("maze:my-way-home", kSmall);
  const MazeLevel& level = env->level();
  // Room 2's spawn, facing east: walk into the east wall for many steps.
  const MazeCellPos s = level.room_spawn[2];
  env->set_pose({maze_cell_center(s.cx), maze_cell_center(s.cy) + 10, 0});
  for (int i = 0; i < 200; ++i) {
    (void)env->step(kMazeForwardBit);
    const MazePose& pose = env->pose();
    ASSERT_FALSE(level.is_wall(maze_cell_of(pose).cx, maze_cell_of(pose).cy));
    ASSERT_TRUE(maze_circle_free(level, pose.x, pose.y));
  }
  // Stopped one radius before the wall face.
  int wall_cx = s.cx;
  while (!level.is_wall(wall_cx + 1, s.cy)) ++wall_cx;
  const double face = (wall_cx + 1) * kMazeCellUnits;
  EXPECT_NEAR(env->pose().x, face - kMazePlayerRadius, 1e-3);
  // Heading 20 degrees north of east: pushing into the wall slides north along it.
  const double y0 = env->pose().y;
  env->set_pose({env->pose().x, y0, 200});
  for (int i = 0; i < 10; ++i) (void)env->step(kMazeForwardBit);
  EXPECT_NEAR(env->pose().x, face - kMazePlayerRadius, 1e-3);
  EXPECT_LT(env->pose().y, y0 - 10 * kMazeForwardUnitsPerStep * std::sin(20 * std::numbers::pi / 180) * 0.99);
  // Corners: random walks never enter walls either.
  Rng actions(5);
  env->reset(77);
  for (int i = 0; i < 2000 && !env->done(); ++i) {
    (void)env->step(static_cast<int>(actions.uniform_below(8)));
    ASSERT_TRUE(maze_circle_free(level, env->pose().x, env->pose().y));
  }
}

TEST(MazeEnv, ReachingTheVestPaysOneAndEnds) {
  for (const char* name : {"maze:my-way-home-very-sparse", "maze:my-way-home"}) {
    SCOPED_TRACE(name);
    auto env = make_maze(name, kSmall);
    for (std::uint64_t seed = 0; seed < 4; ++seed) {
      env->reset(seed);
      float total = 0.0F;
      StepResult r;
      int steps = 0;
      while (!r.terminal) {
        r = env->step(path_action(*env));
        total += r.reward;
        ++steps;
      }
      EXPECT_FALSE(r.truncated);
      EXPECT_EQ(total, 1.0F);
      EXPECT_EQ(r.reward, 1.0F);
      EXPECT_LT(steps, 2100);
      EXPECT_EQ(info_value(*env, "room"), env->level().vest_room);
      EXPECT_LE(info_value(*env, "vest_cells"), 1);
      EXPECT_THROW((void)env->step(0), Error);  // the episode is over
    }
  }
}

TEST(MazeEnv, TimeoutAfter2100StepsWithZeroReward) {
  auto env = make_maze("maze:my-way-home-very-sparse", kSmall);
  for (int i = 1; i < 2100; ++i) {
    const StepResult r = env->step(i % 3 == 0 ? 1 : 2);  // circles in the start room
    ASSERT_FALSE(r.terminal) << i;
    ASSERT_EQ(r.reward, 0.0F);
  }
  const StepResult last = env->step(0);
  EXPECT_TRUE(last.terminal);
  EXPECT_TRUE(last.truncated);
  EXPECT_EQ(last.reward, 0.0F);
  EXPECT_TRUE(env->done());
  env->reset(1);
  EXPECT_FALSE(env->done());
  EXPECT_EQ(env->steps(), 0);
}

TEST(MazeEnv, LivingRewardOption) {
  auto env = make_maze("maze:my-way-home", {{"living_reward", "-0.0001"}});
  EXPECT_FLOAT_EQ(env->step(0).reward, -0.0001F);
}

TEST(MazeEnv, VerySparseStartsInTheFarthestRoomAlways) {
  auto env = make_maze("maze:my-way-home-very-sparse");
  const MazeLevel& level = env->level();
  const int far = maze_farthest_room(level);
  EXPECT_EQ(env->farthest_room(), far);
  env->reset(0);
  const MazePose first = env->pose();
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    env->reset(seed * 7919);
    EXPECT_EQ(env->pose(), first);
    EXPECT_EQ(info_value(*env, "room"), far);
  }
  EXPECT_EQ(first.heading, level.sparse_heading_deg * 10);
  // The start is the farthest room's spawn marker: no other room's marker is as far from the vest.
  const std::vector<int>& dist = env->vest_distance_field();
  const MazeCellPos c = maze_cell_of(first);
  EXPECT_EQ(c, level.room_spawn[static_cast<std::size_t>(far)]);
  EXPECT_EQ(info_value(*env, "vest_cells"), dist[level.index(c.cx, c.cy)]);
  for (int r = 1; r <= level.room_count; ++r) {
    const MazeCellPos s = level.room_spawn[static_cast<std::size_t>(r)];
    if (r != far) {
      EXPECT_LT(dist[level.index(s.cx, s.cy)], dist[level.index(c.cx, c.cy)]) << "room " << r;
    }
  }
}

TEST(MazeEnv, RandomSpawnsCoverAllRooms) {
  auto env = make_maze("maze:my-way-home", kSmall);
  std::set<std::int64_t> rooms;
  std::set<int> headings;
  for (std::uint64_t seed = 0; seed < 300; ++seed) {
    env->reset(seed);
    rooms.insert(info_value(*env, "room"));
    headings.insert(env->pose().heading);
    ASSERT_TRUE(maze_circle_free(env->level(), env->pose().x, env->pose().y));
    ASSERT_FALSE(maze_touches_vest(env->level(), env->pose()));
  }
  EXPECT_EQ(rooms, (std::set<std::int64_t>{1, 2, 3, 4, 5, 6, 7, 8, 9}));
  EXPECT_GT(headings.size(), 250U);
}

TEST(MazeEnv, FramesShowRoomTexturesAndTheVest) {
  auto env = make_maze("maze:my-way-home");
  const MazeLevel& level = env->level();
  const auto mean = [&]() {
    const FrameView f = env->frame();
    double sum[3] = {0, 0, 0};  // over rows 40..59: walls just above the horizon
    const std::size_t row_bytes = static_cast<std::size_t>(f.spec.width) * 3;
    for (std::size_t i = 40 * row_bytes; i < 60 * row_bytes; ++i) sum[i % 3] += f.data[i];
    const double n = 20.0 * f.spec.width;
    return std::array<double, 3>{sum[0] / n, sum[1] / n, sum[2] / n};
  };
  const auto count_green = [&]() {
    const FrameView f = env->frame();
    int n = 0;
    for (std::size_t i = 0; i < f.spec.bytes(); i += 3) {
      n += (f.data[i + 1] > f.data[i] + 60 && f.data[i + 1] > f.data[i + 2] + 60) ? 1 : 0;
    }
    return n;
  };
  // Room 1 (red brick) vs room 2 (blue stone), both looking east from their spawn points.
  const MazeCellPos s1 = level.room_spawn[1];
  const MazeCellPos s2 = level.room_spawn[2];
  env->set_pose({maze_cell_center(s1.cx), maze_cell_center(s1.cy), 1800});
  const auto room1 = mean();
  std::set<std::uint32_t> colors;
  for (std::size_t i = 0; i < env->frame().spec.bytes(); i += 3) {
    const std::uint8_t* p = env->frame().data + i;
    colors.insert(p[0] | (p[1] << 8U) | (p[2] << 16U));
  }
  EXPECT_GT(colors.size(), 12U);  // texture ramp, shading, floor and ceiling gradients
  env->set_pose({maze_cell_center(s2.cx), maze_cell_center(s2.cy), 1800});
  const auto room2 = mean();
  EXPECT_GT(room1[0] - room1[2], 40.0);  // reddish
  EXPECT_GT(room2[2] - room2[0], 40.0);  // bluish
  // The vest in plain view, then hidden behind walls in the same direction.
  const double vx = maze_cell_center(level.vest.cx);
  const double vy = maze_cell_center(level.vest.cy);
  env->set_pose({vx, vy - 150, 2700});  // 150 units north of it in the vest room, facing south
  EXPECT_GT(count_green(), 20);
  const double sx = maze_cell_center(s2.cx);
  const double sy = maze_cell_center(s2.cy);
  const int towards = static_cast<int>(std::lround(std::atan2(-(vy - sy), vx - sx) * 1800.0 / std::numbers::pi));
  env->set_pose({sx, sy, (towards + kMazeHeadingSteps) % kMazeHeadingSteps});
  EXPECT_EQ(count_green(), 0);
  // All wall textures of the nine rooms and the corridors are distinct colours.
  for (int a = 0; a < 10; ++a) {
    for (int b = a + 1; b < 10; ++b) {
      const MazeRgb ca = maze_texture_mean_color(a);
      const MazeRgb cb = maze_texture_mean_color(b);
      const int d = std::abs(ca.r - cb.r) + std::abs(ca.g - cb.g) + std::abs(ca.b - cb.b);
      EXPECT_GT(d, 30) << maze_texture_letter(a) << " vs " << maze_texture_letter(b);
    }
  }
}

TEST(MazeEnv, OptionsAreValidated) {
  auto small = make_maze("maze:my-way-home", {{"width", "84"}, {"height", "64"}});
  EXPECT_EQ(small->spec().frame.width, 84);
  EXPECT_EQ(small->spec().frame.height, 64);
  EXPECT_EQ(small->frame().spec.bytes(), 84U * 64U * 3U);
  const std::vector<std::pair<std::string, EnvOptions>> bad = {
      {"maze:my-way-home", {{"colour", "1"}}},
      {"maze:my-way-home", {{"width", "7"}}},
      {"maze:my-way-home", {{"height", "tall"}}},
      {"maze:my-way-home", {{"spawn", "nowhere"}}},
      {"maze:my-way-home", {{"living_reward", "2"}}},
      {"maze:my-way-home", {{"living_reward", "nan"}}},
      {"maze:no-such-maze", {}},
  };
  for (const auto& [name, options] : bad) {
    try {
      (void)make_env(name, options);
      ADD_FAILURE() << "accepted " << name;
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::kInvalidArgument) << e.what();
    }
  }
  try {
    (void)make_env("maze:/nonexistent/level.maze");
    ADD_FAILURE() << "opened a missing level";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kIo);
  }
}

TEST(MazeEnv, LevelFilesByPathOptionAndContentDir) {
  const auto dir = temp_path("content");
  std::filesystem::create_directories(dir / "mazes");
  const auto tiny = dir / "mazes" / "my-way-home.maze";
  write_text(tiny, kTinyLevel);
  const auto broken = dir / "broken.maze";
  write_text(broken, "xacktr-maze 1\ngrid\nAAA\nA?A\nAAA\n");

  auto by_path = make_maze("maze:" + tiny.string());
  EXPECT_EQ(by_path->level().name, "tiny");
  EXPECT_EQ(by_path->content_hash(), hash64(std::string_view(kTinyLevel)));
  EXPECT_EQ(by_path->spawn_mode(), MazeSpawn::kRandomRoom);
  auto by_option = make_maze("maze:my-way-home-very-sparse", {{"level", tiny.string()}});
  EXPECT_EQ(by_option->level().name, "tiny");
  EXPECT_EQ(by_option->pose().heading, 1800);
  EXPECT_EQ(info_value(*by_option, "room"), 1);
  auto farthest = make_maze("maze:" + tiny.string(), {{"spawn", "farthest"}});
  EXPECT_EQ(farthest->pose(), by_option->pose());

  ASSERT_EQ(::setenv("XACKTR_CONTENT_DIR", dir.c_str(), 1), 0);
  auto by_dir = make_maze("maze:my-way-home");
  ::unsetenv("XACKTR_CONTENT_DIR");
  EXPECT_EQ(by_dir->level().name, "tiny");
  try {
    (void)make_env("maze:" + broken.string());
    ADD_FAILURE() << "accepted a broken level";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBadInput);
    EXPECT_EQ(std::string(e.what()).rfind(broken.string() + ":4:2: unknown cell character '?'", 0), 0U) << e.what();
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace xacktr::emu

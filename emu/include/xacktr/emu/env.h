// The one interface every environment core implements (maze, 8-bit console, wrappers), so that
// runtime, expert tools and CLI never know which core they drive.
//
// Usage loop:
//   auto env = xacktr::emu::make_env("maze:my-way-home");
//   env->reset(seed);
//   while (true) {
//     FrameView f = env->frame();               // borrowed until the next reset/step/restore
//     StepResult r = env->step(choose(f));
//     if (r.terminal) env->reset(++seed);
//   }
//
// Threading: an Env is not thread-safe; one thread at a time may call it. Different Env objects
// share nothing and may be used from different threads concurrently.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace xacktr::emu {

enum class PixelLayout {
  kInterleaved,  // HWC: pixel (x, y) channel c at data[y * row_stride + x * channels + c]
  kPlanar,       // CHW: channel c, pixel (x, y) at data[c * plane_stride + y * row_stride + x]
};

struct FrameSpec {
  int width = 0;
  int height = 0;
  int channels = 0;  // 3 = RGB (in that byte order), 1 = grayscale, k = k stacked gray planes
  PixelLayout layout = PixelLayout::kInterleaved;
  [[nodiscard]] std::size_t bytes() const noexcept {
    return static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * static_cast<std::size_t>(channels);
  }
};

// A borrowed, tightly packed frame (row_stride = width * channels for interleaved, width for
// planar; plane_stride = width * height).
struct FrameView {
  const std::uint8_t* data = nullptr;
  FrameSpec spec;
  [[nodiscard]] std::span<const std::uint8_t> bytes() const noexcept { return {data, spec.bytes()}; }
};

// A screen rectangle in raw-frame pixels (e.g. the HUD strip the preprocessing masks).
struct Rect {
  int x = 0;
  int y = 0;
  int width = 0;
  int height = 0;
  friend bool operator==(const Rect&, const Rect&) = default;
};

// Where a room (the info value "room") sits on the game's map: row 0 at the top, column 0 at the
// left (tools draw visit maps with it, as the paper's Figure 5).
struct MapPlace {
  std::int64_t room = 0;
  int row = 0;
  int col = 0;
  friend bool operator==(const MapPlace&, const MapPlace&) = default;
};

// The places the info values "x" and "y" index: a width x height grid of cells of cell_units
// info units each (the maze's floor cells). Tools count the distinct cells an episode visits.
struct PlaceGrid {
  int width = 0;
  int height = 0;
  std::int64_t cell_units = 1;
};

// A goal a game marks in one of its info values (the cartridge's keys, doors and jewels): reached
// when info()[info_index] has a bit of `mask` set. Declared only on info values that keep every
// bit until the episode ends, so the info after an episode's last step says which it reached.
struct Milestone {
  std::string name;  // e.g. "key"
  int info_index = 0;
  std::int64_t mask = 0;
};
inline constexpr std::size_t kMaxMilestones = 32;

struct EnvSpec {
  std::string name;                       // registry name, e.g. "maze:my-way-home"
  FrameSpec frame;                        // raw frame
  std::vector<std::string> action_names;  // index = action id
  double frames_per_second = 60.0;        // of the underlying game clock, one step = one frame
  std::vector<std::string> info_names;    // index-aligned with Env::info()
  std::optional<Rect> hud;                // score/lives area to mask, when the game has one
  int max_episode_steps = 0;              // the core's own timeout in steps; 0 = none
  std::vector<MapPlace> room_map;         // the game's map of its rooms; empty when it has none
  std::optional<PlaceGrid> place_grid;    // the grid x and y index, when the env has one
  std::vector<Milestone> milestones;      // at most kMaxMilestones; empty when the game marks none
};

struct StepResult {
  float reward = 0.0F;
  bool terminal = false;   // the episode ended (goal, game over or timeout); call reset next
  bool truncated = false;  // terminal because of a time limit, not because of the game
  bool life_lost = false;  // a life was lost on this step (the episode may go on)
};

class Env {
 public:
  virtual ~Env() = default;
  Env() = default;
  Env(const Env&) = delete;
  Env& operator=(const Env&) = delete;

  [[nodiscard]] virtual const EnvSpec& spec() const noexcept = 0;

  // Starts a new episode. All randomness of the episode derives from `seed`.
  virtual void reset(std::uint64_t seed) = 0;

  // Advances one step; `action` must be in [0, spec().action_names.size()), else Error.
  virtual StepResult step(int action) = 0;

  // The current frame; valid until the next reset/step/restore on this Env.
  [[nodiscard]] virtual FrameView frame() const noexcept = 0;

  // Named integers for tools and tests (room, position, lives, score...): never an agent input.
  // Index-aligned with spec().info_names; valid until the next reset/step/restore.
  [[nodiscard]] virtual std::span<const std::int64_t> info() const noexcept = 0;

  // Identity of the content (level file, cartridge) this env runs; part of every snapshot.
  [[nodiscard]] virtual std::uint64_t content_hash() const noexcept = 0;

  // The complete state as a versioned, checksummed blob (core/format_header.h, kind "SNAP"),
  // appended to `out`. restore(snapshot) + the same actions reproduces frames and rewards exactly.
  virtual void snapshot_into(std::vector<std::uint8_t>& out) const = 0;

  // Restores a blob made by snapshot_into of an env of the same name and content. A truncated,
  // corrupted or foreign blob throws Error(kBadInput) and leaves this env unchanged.
  virtual void restore(std::span<const std::uint8_t> snapshot) = 0;

  [[nodiscard]] std::vector<std::uint8_t> snapshot() const {
    std::vector<std::uint8_t> out;
    snapshot_into(out);
    return out;
  }
};

// Index of `name` in spec().info_names, or -1.
[[nodiscard]] int info_index(const EnvSpec& spec, std::string_view name) noexcept;
// The named info value; throws Error(kInvalidArgument) when the env has no such info.
[[nodiscard]] std::int64_t info_value(const Env& env, std::string_view name);

// Bit m set for each milestone m of env.spec().milestones that env's current info reaches.
[[nodiscard]] std::uint32_t reached_milestones(const Env& env) noexcept;
// The names of the milestones in `bits` (bit m: milestones[m]), in order; all of them by default.
[[nodiscard]] std::vector<std::string> milestone_names(std::span<const Milestone> milestones,
                                                       std::uint32_t bits = ~std::uint32_t{0});
// The same names joined by ',': "key,jewel"; "" for none.
[[nodiscard]] std::string milestone_list(std::span<const Milestone> milestones, std::uint32_t bits);

// Throws Error(kInvalidArgument) unless 0 <= action < number of actions.
void check_action(const EnvSpec& spec, int action);

}  // namespace xacktr::emu

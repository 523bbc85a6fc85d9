#include "xacktr/emu/console_env.h"

#include <cstdlib>
#include <string_view>

#include "xacktr/core/error.h"
#include "xacktr/emu/console_input.h"
#include "xacktr/emu/snapshot.h"

#ifndef XACKTR_BUILD_CART_DIR
#define XACKTR_BUILD_CART_DIR ""
#endif

namespace xacktr::emu {
namespace {

std::int64_t read_value(const ConsoleMachine& machine, const CartInfoField& field) noexcept {
  std::uint32_t value = 0;
  for (unsigned i = 0; i < field.size; ++i) {
    value |= std::uint32_t{machine.peek(static_cast<std::uint16_t>(field.address + i))} << (8U * i);
  }
  if ((field.flags & kInfoSigned) != 0 && field.size < 4) {
    const std::uint32_t sign = 1U << (8U * field.size - 1U);
    return static_cast<std::int64_t>(value ^ sign) - static_cast<std::int64_t>(sign);
  }
  if ((field.flags & kInfoSigned) != 0) return static_cast<std::int32_t>(value);
  return value;
}

// The room maps of the cartridges whose rooms form a map, by cartridge title.
// montezuma-like (roms-free-levels/carts/montezuma-like/rooms.h, room_left/right/up/down):
//   row 0:        0  1  2
//   row 1:     3  4  5  6  7
//   row 2:        9  8 10 11
std::vector<MapPlace> cartridge_room_map(const std::string& title) {
  if (title == "montezuma-like") {
    return {{0, 0, 1}, {1, 0, 2}, {2, 0, 3}, {3, 1, 0}, {4, 1, 1},  {5, 1, 2},
            {6, 1, 3}, {7, 1, 4}, {9, 2, 1}, {8, 2, 2}, {10, 2, 3}, {11, 2, 4}};
  }
  return {};
}

// The milestones of the cartridges that mark them, by cartridge title. montezuma-like: object i
// (rooms.h object_tile[i]: a key 'r' 'b' 'g', a door 'R' 'B' 'G' or a jewel '$') is collected or
// opened when bit i of the info value "taken" is set; taken keeps its bits for the whole game.
std::vector<Milestone> cartridge_milestones(const std::string& title, const EnvSpec& spec) {
  const int taken = info_index(spec, "taken");
  if (title != "montezuma-like" || taken < 0) return {};
  constexpr std::string_view kObjectTiles = "$brRRg$$$$rB$$$$G$$r$R$$";
  Milestone key{"key", taken, 0};
  Milestone door{"door", taken, 0};
  Milestone jewel{"jewel", taken, 0};
  for (std::size_t i = 0; i < kObjectTiles.size(); ++i) {
    const char tile = kObjectTiles[i];
    Milestone& kind = tile == '$' ? jewel : (tile >= 'a' && tile <= 'z' ? key : door);
    kind.mask |= std::int64_t{1} << i;
  }
  return {key, door, jewel};
}

}  // namespace

ConsoleEnv::ConsoleEnv(Cartridge cart, std::string name)
    : cart_(std::move(cart)), content_hash_(cart_.content_hash()), machine_(std::make_unique<ConsoleMachine>(cart_)) {
  spec_.name = std::move(name);
  spec_.frame = FrameSpec{.width = hw::kScreenWidth, .height = hw::kScreenHeight, .channels = 3};
  for (auto action : kConsoleActionNames) spec_.action_names.emplace_back(action);
  spec_.frames_per_second = hw::kFramesPerSecond;
  spec_.info_names.emplace_back("frame");
  for (std::size_t i = 0; i < cart_.info.size(); ++i) {
    const auto& field = cart_.info[i];
    spec_.info_names.push_back(field.name);
    const int index = static_cast<int>(i) + 1;
    if (field.role == InfoRole::kScore) score_index_ = index;
    if (field.role == InfoRole::kLives) lives_index_ = index;
    if (field.role == InfoRole::kGameOver) game_over_index_ = index;
  }
  if (cart_.hud_height > 0) spec_.hud = Rect{0, cart_.hud_y, hw::kScreenWidth, cart_.hud_height};
  spec_.room_map = cartridge_room_map(cart_.title);
  spec_.milestones = cartridge_milestones(cart_.title, spec_);
  spec_.max_episode_steps = static_cast<int>(std::min<std::uint32_t>(cart_.max_episode_frames, 1U << 30U));
  info_.assign(spec_.info_names.size(), 0);
  reset(0);
}

void ConsoleEnv::read_info() noexcept {
  info_[0] = static_cast<std::int64_t>(machine_->frame());
  for (std::size_t i = 0; i < cart_.info.size(); ++i) info_[i + 1] = read_value(*machine_, cart_.info[i]);
}

void ConsoleEnv::reset(std::uint64_t seed) {
  machine_->power_on(seed);
  machine_->run_frame(0);  // the boot frame: the game's start-up code draws its first picture
  episode_frames_ = 0;
  read_info();
}

StepResult ConsoleEnv::step(int action) {
  check_action(spec_, action);
  const std::int64_t score_before = score_index_ >= 0 ? info_[static_cast<std::size_t>(score_index_)] : 0;
  const std::int64_t lives_before = lives_index_ >= 0 ? info_[static_cast<std::size_t>(lives_index_)] : 0;
  machine_->run_frame(kConsoleActionJoystick[static_cast<std::size_t>(action)]);
  ++episode_frames_;
  read_info();
  StepResult result;
  if (score_index_ >= 0) {
    result.reward = static_cast<float>(info_[static_cast<std::size_t>(score_index_)] - score_before);
  }
  if (lives_index_ >= 0) result.life_lost = info_[static_cast<std::size_t>(lives_index_)] < lives_before;
  const bool game_over =
      (game_over_index_ >= 0 && info_[static_cast<std::size_t>(game_over_index_)] != 0) || machine_->jammed();
  const bool timeout = cart_.max_episode_frames != 0 && episode_frames_ >= cart_.max_episode_frames;
  result.terminal = game_over || timeout;
  result.truncated = timeout && !game_over;
  return result;
}

FrameView ConsoleEnv::frame() const noexcept { return FrameView{machine_->picture(), spec_.frame}; }

void ConsoleEnv::snapshot_into(std::vector<std::uint8_t>& out) const {
  SnapshotWriter snapshot(out, spec_.name, kConsoleSnapshotVersion, content_hash_);
  snapshot.writer().put(episode_frames_);
  machine_->save(snapshot.writer());
  snapshot.finish();
}

void ConsoleEnv::restore(std::span<const std::uint8_t> blob) {
  ByteReader reader = open_snapshot(blob, spec_.name, kConsoleSnapshotVersion, content_hash_);
  const auto episode_frames = reader.get<std::uint64_t>();
  const ConsoleMachine::Saved saved = ConsoleMachine::parse(reader);
  reader.expect_end();
  machine_->apply(saved);
  episode_frames_ = episode_frames;
  read_info();
}

std::filesystem::path cart_dir() {
  if (const char* dir = std::getenv("XACKTR_CART_DIR"); dir != nullptr && *dir != '\0') return dir;
  return XACKTR_BUILD_CART_DIR;
}

std::filesystem::path resolve_cart(std::string_view rest) {
  if (rest.empty()) throw_invalid_argument("cart: needs a cartridge name or path, e.g. cart:hello");
  const bool is_path = rest.find('/') != std::string_view::npos || rest.ends_with(".xcart");
  if (is_path) return std::filesystem::path(rest);
  const std::filesystem::path dir = cart_dir();
  if (dir.empty()) {
    throw_invalid_argument("cart:" + std::string(rest) + ": no built-in cartridge folder (set XACKTR_CART_DIR)");
  }
  std::filesystem::path path = dir / (std::string(rest) + ".xcart");
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    std::string known;
    for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
      if (entry.path().extension() == ".xcart") known += (known.empty() ? "" : ", ") + entry.path().stem().string();
    }
    throw_invalid_argument("unknown cartridge 'cart:" + std::string(rest) + "': no " + path.string() + " (built-in: " +
                           (known.empty() ? "none" : known) + "; XACKTR_CART_DIR overrides the folder)");
  }
  return path;
}

std::unique_ptr<Env> make_cart_env(std::string_view rest, const EnvOptions& options) {
  const std::string name = "cart:" + std::string(rest);
  check_env_options(name, options, {});
  return std::make_unique<ConsoleEnv>(load_cartridge(resolve_cart(rest)), name);
}

void register_cart_envs() {
  register_env_family(EnvFamily{
      .prefix = "cart",
      .description = "XC-8 8-bit console cartridge: cart:<built-in name> or cart:<path.xcart>",
      .examples = {"cart:hello", "cart:montezuma-like"},
      .factory = make_cart_env,
  });
}

}  // namespace xacktr::emu

namespace xacktr::emu::detail {
void register_cart_env() { register_cart_envs(); }
}  // namespace xacktr::emu::detail

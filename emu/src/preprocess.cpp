// The preprocessing wrappers and make_preprocessed (contract: xacktr/emu/preprocess.h), with the
// fused row source of Resize. Pixel work is done by the kernels of pixel_kernels.h and by
// AreaResize (area_resize.cpp); frames are 8-bit, interleaved unless the spec says planar.
// Threading: like Env, one thread at a time per wrapper chain.
#include "xacktr/emu/preprocess.h"

#include <algorithm>
#include <cstring>

#include "pixel_kernels.h"
#include "xacktr/core/error.h"
#include "xacktr/core/hash.h"

namespace xacktr::emu {
namespace {

using detail::luma_of_max_row;
using detail::luma_row;
using detail::max_bytes;

// Independent RNG stream per wrapper kind from the episode seed.
std::uint64_t stream_seed(std::uint64_t seed, std::string_view salt) noexcept {
  const std::uint64_t words[2] = {seed, hash64(salt)};
  return hash64(std::span(reinterpret_cast<const std::uint8_t*>(words), sizeof words));
}

}  // namespace

// ---- StickyActions -------------------------------------------------------------------------------

StickyActions::StickyActions(std::unique_ptr<Env> inner, double probability)
    : EnvWrapper(std::move(inner), "sticky"), probability_(probability) {
  if (!(probability >= 0.0 && probability < 1.0)) throw_invalid_argument("sticky action probability must be in [0, 1)");
}

void StickyActions::reset(std::uint64_t seed) {
  EnvWrapper::reset(seed);
  rng_.reseed(stream_seed(seed, "sticky"));
  previous_action_ = 0;
}

StepResult StickyActions::step(int action) {
  check_action(spec_, action);
  if (rng_.uniform_double() >= probability_) previous_action_ = action;
  return EnvWrapper::step(previous_action_);
}

void StickyActions::save_state(ByteWriter& w) const {
  put_rng(w, rng_);
  w.put(static_cast<std::int32_t>(previous_action_));
}

std::function<void()> StickyActions::load_state(ByteReader& r) {
  const Rng rng = get_rng(r);
  const auto previous =
      r.get_in_range<std::int32_t>(0, static_cast<std::int32_t>(spec_.action_names.size()) - 1, "previous action");
  return [this, rng, previous] {
    rng_ = rng;
    previous_action_ = previous;
  };
}

// ---- NoopReset -----------------------------------------------------------------------------------

NoopReset::NoopReset(std::unique_ptr<Env> inner, int noop_max)
    : EnvWrapper(std::move(inner), "noop"), noop_max_(noop_max) {
  if (noop_max < 1) throw_invalid_argument("noop_max must be at least 1");
}

void NoopReset::reset(std::uint64_t seed) {
  EnvWrapper::reset(seed);
  Rng rng(stream_seed(seed, "noop"));
  const auto noops = 1 + rng.uniform_below(static_cast<std::uint64_t>(noop_max_));
  for (std::uint64_t i = 0; i < noops; ++i) {
    if (EnvWrapper::step(0).terminal) EnvWrapper::reset(seed + 1);
  }
}

// ---- ActionRepeat --------------------------------------------------------------------------------

ActionRepeat::ActionRepeat(std::unique_ptr<Env> inner, int repeat, bool max_pool)
    : EnvWrapper(std::move(inner), "repeat"), repeat_(repeat), max_pool_(max_pool) {
  if (repeat < 1) throw_invalid_argument("frame skip must be at least 1");
  spec_.frames_per_second = spec_.frames_per_second / repeat;
  if (spec_.max_episode_steps > 0) spec_.max_episode_steps = (spec_.max_episode_steps + repeat - 1) / repeat;
  if (spec_.frame.layout != PixelLayout::kInterleaved && max_pool) {
    throw_invalid_argument("max pooling needs an interleaved raw frame");
  }
  if (max_pool_ && repeat_ > 1) {
    previous_.assign(spec_.frame.bytes(), 0);
    pooled_.assign(spec_.frame.bytes(), 0);
  }
}

void ActionRepeat::reset(std::uint64_t seed) {
  EnvWrapper::reset(seed);
  pool_ = Pool::kNone;
}

StepResult ActionRepeat::step(int action) {
  StepResult total;
  pool_ = Pool::kNone;
  const bool pooling = max_pool_ && repeat_ > 1;
  for (int i = 0; i < repeat_; ++i) {
    if (pooling && i == repeat_ - 1) std::memcpy(previous_.data(), inner().frame().data, previous_.size());
    const StepResult r = EnvWrapper::step(action);
    total.reward += r.reward;
    total.life_lost = total.life_lost || r.life_lost;
    if (r.terminal) {
      total.terminal = true;
      total.truncated = r.truncated;
      break;
    }
  }
  if (pooling && !total.terminal) pool_ = Pool::kPending;
  return total;
}

FrameView ActionRepeat::frame() const noexcept {
  if (pool_ == Pool::kPending) {
    max_bytes(previous_.data(), inner().frame().data, pooled_.data(), pooled_.size());
    pool_ = Pool::kReady;
  }
  if (pool_ == Pool::kReady) return {pooled_.data(), spec_.frame};
  return inner().frame();
}

ActionRepeat::Sources ActionRepeat::sources() const noexcept {
  if (pool_ == Pool::kPending) return {previous_.data(), inner().frame().data};
  return {frame().data, nullptr};
}

void ActionRepeat::save_state(ByteWriter& w) const {
  const bool pooled = pool_ != Pool::kNone;
  w.put(static_cast<std::uint8_t>(pooled ? 1 : 0));
  if (pooled) w.put_array(std::span<const std::uint8_t>(frame().data, pooled_.size()));
}

std::function<void()> ActionRepeat::load_state(ByteReader& r) {
  // Without pooling there is never a pooled frame (and no buffer for one).
  const auto valid = r.get_in_range<std::uint8_t>(0, pooled_.empty() ? 0 : 1, "pooled flag");
  std::vector<std::uint8_t> pooled;
  if (valid == 1) {
    pooled.resize(pooled_.size());
    r.get_array(std::span(pooled), "pooled frame");
  }
  return [this, valid, pooled = std::move(pooled)]() mutable {
    if (valid == 1) {
      pooled_ = std::move(pooled);
      pool_ = Pool::kReady;
    } else {
      pool_ = Pool::kNone;
    }
  };
}

// ---- EpisodicLife --------------------------------------------------------------------------------

EpisodicLife::EpisodicLife(std::unique_ptr<Env> inner) : EnvWrapper(std::move(inner), "episodic-life") {}

void EpisodicLife::reset(std::uint64_t seed) {
  // After a lost life (not game over) the episode goes on with a no-op step, unless that step ends it.
  if (game_over_ || EnvWrapper::step(0).terminal) EnvWrapper::reset(seed);
  game_over_ = false;
}

StepResult EpisodicLife::step(int action) {
  StepResult r = EnvWrapper::step(action);
  game_over_ = r.terminal;
  if (r.life_lost) r.terminal = true;
  return r;
}

void EpisodicLife::save_state(ByteWriter& w) const { w.put(static_cast<std::uint8_t>(game_over_ ? 1 : 0)); }

std::function<void()> EpisodicLife::load_state(ByteReader& r) {
  const bool over = r.get_in_range<std::uint8_t>(0, 1, "game-over flag") == 1;
  return [this, over] { game_over_ = over; };
}

// ---- TimeLimit -----------------------------------------------------------------------------------

TimeLimit::TimeLimit(std::unique_ptr<Env> inner, int max_steps)
    : EnvWrapper(std::move(inner), "time-limit"), max_steps_(max_steps) {
  if (max_steps < 1) throw_invalid_argument("max_episode_steps must be at least 1");
  spec_.max_episode_steps = spec_.max_episode_steps > 0 ? std::min(spec_.max_episode_steps, max_steps) : max_steps;
}

void TimeLimit::reset(std::uint64_t seed) {
  EnvWrapper::reset(seed);
  steps_ = 0;
}

StepResult TimeLimit::step(int action) {
  StepResult r = EnvWrapper::step(action);
  if (++steps_ >= max_steps_ && !r.terminal) {
    r.terminal = true;
    r.truncated = true;
  }
  return r;
}

void TimeLimit::save_state(ByteWriter& w) const { w.put(static_cast<std::int32_t>(steps_)); }

std::function<void()> TimeLimit::load_state(ByteReader& r) {
  const auto steps = r.get_in_range<std::int32_t>(0, max_steps_, "step count");
  return [this, steps] { steps_ = steps; };
}

// ---- FrameTransform and its subclasses -----------------------------------------------------------

void FrameTransform::reset(std::uint64_t seed) {
  EnvWrapper::reset(seed);
  stale_ = true;
}

StepResult FrameTransform::step(int action) {
  stale_ = true;
  return EnvWrapper::step(action);
}

FrameView FrameTransform::frame() const noexcept {
  if (stale_) {
    transform(inner().frame(), buffer_.data());
    stale_ = false;
  }
  return {buffer_.data(), spec_.frame};
}

std::function<void()> FrameTransform::load_state(ByteReader& /*reader*/) {
  return [this] { stale_ = true; };
}

Grayscale::Grayscale(std::unique_ptr<Env> inner) : FrameTransform(std::move(inner), "gray") {
  if (spec_.frame.channels != 3 || spec_.frame.layout != PixelLayout::kInterleaved) {
    throw_invalid_argument("grayscale needs an interleaved RGB frame");
  }
  spec_.frame.channels = 1;
  allocate_buffer();
}

void Grayscale::transform(const FrameView& in, std::uint8_t* out) const noexcept {
  luma_row(in.data, out, static_cast<std::size_t>(in.spec.width) * static_cast<std::size_t>(in.spec.height));
}

MaskRegion::MaskRegion(std::unique_ptr<Env> inner, Rect region) : FrameTransform(std::move(inner), "mask") {
  if (spec_.frame.layout != PixelLayout::kInterleaved) throw_invalid_argument("masking needs an interleaved frame");
  const int x0 = std::clamp(region.x, 0, spec_.frame.width);
  const int y0 = std::clamp(region.y, 0, spec_.frame.height);
  const int x1 = std::clamp(region.x + region.width, 0, spec_.frame.width);
  const int y1 = std::clamp(region.y + region.height, 0, spec_.frame.height);
  region_ = {x0, y0, std::max(0, x1 - x0), std::max(0, y1 - y0)};
  allocate_buffer();
}

void MaskRegion::transform(const FrameView& in, std::uint8_t* out) const noexcept {
  std::memcpy(out, in.data, in.spec.bytes());
  const auto channels = static_cast<std::size_t>(in.spec.channels);
  const std::size_t row_bytes = static_cast<std::size_t>(in.spec.width) * channels;
  for (int y = region_.y; y < region_.y + region_.height; ++y) {
    std::memset(out + static_cast<std::size_t>(y) * row_bytes + static_cast<std::size_t>(region_.x) * channels, 0,
                static_cast<std::size_t>(region_.width) * channels);
  }
}

// ---- Resize --------------------------------------------------------------------------------------

namespace {

AreaResize checked_area(const EnvSpec& inner, int width, int height) {
  if (width < 1 || height < 1 || width > 4096 || height > 4096) throw_invalid_argument("resize size out of range");
  if (inner.frame.layout != PixelLayout::kInterleaved) throw_invalid_argument("resize needs an interleaved frame");
  if (inner.frame.channels > 4) throw_invalid_argument("resize supports at most 4 channels");
  return {inner.frame.width, inner.frame.height, inner.frame.channels, width, height};
}

}  // namespace

Resize::Resize(std::unique_ptr<Env> inner, int width, int height)
    : EnvWrapper(std::move(inner), "resize"), area_(checked_area(spec_, width, height)) {
  const FrameSpec in = spec_.frame;
  spec_.frame.width = width;
  spec_.frame.height = height;
  if (spec_.hud) spec_.hud.reset();  // coordinates no longer apply; masking happens before resizing
  buffer_.assign(spec_.frame.bytes(), 0);

  // Fusion: the inner chain is [MaskRegion] [Grayscale] over a frame whose source we can read
  // directly, ending in a single-channel frame (the kernels' case).
  if (!area_.uses_tables() || in.channels != 1) return;
  Fused f;
  f.width = in.width;
  const Env* env = &this->inner();
  if (const auto* mask = dynamic_cast<const MaskRegion*>(env)) {
    f.mask = mask->region();
    env = &mask->inner();
  }
  if (const auto* gray = dynamic_cast<const Grayscale*>(env)) {
    f.gray = true;
    env = &gray->inner();
  }
  f.raw = env;
  const FrameSpec raw = env->spec().frame;
  if (raw.width != in.width || raw.height != in.height || raw.layout != PixelLayout::kInterleaved ||
      raw.channels != (f.gray ? 3 : 1)) {
    return;
  }
  // EpisodicLife and TimeLimit pass the frame through unchanged.
  while (env != nullptr) {
    if (const auto* repeat = dynamic_cast<const ActionRepeat*>(env)) {
      f.repeat = repeat;
      break;
    }
    if (const auto* life = dynamic_cast<const EpisodicLife*>(env)) {
      env = &life->inner();
    } else if (const auto* limit = dynamic_cast<const TimeLimit*>(env)) {
      env = &limit->inner();
    } else {
      env = nullptr;
    }
  }
  fused_ = f;
}

const std::uint8_t* Resize::Fused::row(int y, std::uint8_t* scratch) const noexcept {
  const bool masked_row = y >= mask.y && y < mask.y + mask.height && mask.width > 0;
  if (masked_row && mask.x == 0 && mask.width == width) return nullptr;
  const std::size_t pixels = static_cast<std::size_t>(width);
  const std::size_t in_row = pixels * (gray ? 3U : 1U) * static_cast<std::size_t>(y);
  const std::uint8_t* a = sources.a + in_row;
  if (sources.b == nullptr) {
    if (!gray && !masked_row) return a;
    if (gray) {
      luma_row(a, scratch, pixels);
    } else {
      std::memcpy(scratch, a, pixels);
    }
  } else if (gray) {
    luma_of_max_row(a, sources.b + in_row, scratch, pixels);
  } else {
    max_bytes(a, sources.b + in_row, scratch, pixels);
  }
  if (masked_row) std::memset(scratch + mask.x, 0, static_cast<std::size_t>(mask.width));
  return scratch;
}

void Resize::reset(std::uint64_t seed) {
  EnvWrapper::reset(seed);
  refresh();
}

StepResult Resize::step(int action) {
  const StepResult r = EnvWrapper::step(action);
  refresh();
  return r;
}

std::function<void()> Resize::load_state(ByteReader& /*reader*/) {
  return [this] { refresh(); };
}

void Resize::refresh() {
  if (fused_) {
    fused_->sources = fused_->repeat != nullptr ? fused_->repeat->sources()
                                                : ActionRepeat::Sources{fused_->raw->frame().data, nullptr};
    area_.run(*fused_, buffer_.data());
  } else {
    area_.run(inner().frame().data, buffer_.data());
  }
}

// ---- FrameStack ----------------------------------------------------------------------------------

FrameStack::FrameStack(std::unique_ptr<Env> inner, int k) : EnvWrapper(std::move(inner), "stack"), k_(k) {
  if (k < 1 || k > 64) throw_invalid_argument("frame stack must be 1..64");
  if (spec_.frame.channels != 1) throw_invalid_argument("frame stacking needs single-channel frames");
  spec_.frame.channels = k;
  spec_.frame.layout = PixelLayout::kPlanar;
  stack_.assign(spec_.frame.bytes(), 0);
}

void FrameStack::reset(std::uint64_t seed) {
  EnvWrapper::reset(seed);
  const FrameView f = inner().frame();
  const std::size_t plane = f.spec.bytes();
  for (int i = 0; i < k_; ++i) std::memcpy(stack_.data() + static_cast<std::size_t>(i) * plane, f.data, plane);
}

StepResult FrameStack::step(int action) {
  const StepResult r = EnvWrapper::step(action);
  push_newest();
  return r;
}

void FrameStack::push_newest() {
  const FrameView f = inner().frame();
  const std::size_t plane = f.spec.bytes();
  std::memmove(stack_.data(), stack_.data() + plane, plane * static_cast<std::size_t>(k_ - 1));
  std::memcpy(stack_.data() + plane * static_cast<std::size_t>(k_ - 1), f.data, plane);
}

void FrameStack::save_state(ByteWriter& w) const { w.put_array(std::span<const std::uint8_t>(stack_)); }

std::function<void()> FrameStack::load_state(ByteReader& r) {
  std::vector<std::uint8_t> stack(stack_.size());
  r.get_array(std::span(stack), "frame stack");
  return [this, stack = std::move(stack)]() mutable { stack_ = std::move(stack); };
}

// ---- the standard stack --------------------------------------------------------------------------

std::unique_ptr<Env> make_preprocessed(std::unique_ptr<Env> core, const PreprocessConfig& c) {
  if (!core) throw_invalid_argument("make_preprocessed needs an env");
  if (c.frame_skip < 1 || c.frame_skip > 64) throw_invalid_argument("frame_skip must be 1..64");
  if (c.noop_max < 0 || c.noop_max > 1000) throw_invalid_argument("noop_max must be 0..1000");
  if (c.max_episode_steps < 0) throw_invalid_argument("max_episode_steps must be >= 0");
  if ((c.width == 0) != (c.height == 0)) throw_invalid_argument("resize needs both width and height (or neither)");
  if (c.width < 0 || c.width > 4096 || c.height < 0 || c.height > 4096) {
    throw_invalid_argument("width and height must be 0 (no resize) or 1..4096");
  }
  if (c.frame_stack < 1 || c.frame_stack > 64) throw_invalid_argument("frame_stack must be 1..64");
  if (!(c.sticky_action_prob >= 0.0 && c.sticky_action_prob <= 1.0)) {
    throw_invalid_argument("sticky_action_prob must be in [0, 1]");
  }
  if (c.frame_stack > 1 && !c.grayscale && core->spec().frame.channels != 1) {
    throw_invalid_argument("frame stacking needs grayscale frames");
  }
  const std::optional<Rect> hud = c.mask ? c.mask : core->spec().hud;
  std::unique_ptr<Env> env = std::move(core);
  if (c.sticky_action_prob > 0.0) env = std::make_unique<StickyActions>(std::move(env), c.sticky_action_prob);
  if (c.noop_max > 0) env = std::make_unique<NoopReset>(std::move(env), c.noop_max);
  if (c.frame_skip > 1) env = std::make_unique<ActionRepeat>(std::move(env), c.frame_skip, c.max_pool);
  if (c.episodic_life) env = std::make_unique<EpisodicLife>(std::move(env));
  if (c.max_episode_steps > 0) env = std::make_unique<TimeLimit>(std::move(env), c.max_episode_steps);
  if (c.grayscale && env->spec().frame.channels == 3) env = std::make_unique<Grayscale>(std::move(env));
  if (c.mask_hud && hud) env = std::make_unique<MaskRegion>(std::move(env), *hud);
  if (c.width > 0) env = std::make_unique<Resize>(std::move(env), c.width, c.height);
  if (c.frame_stack > 1) env = std::make_unique<FrameStack>(std::move(env), c.frame_stack);
  return env;
}

}  // namespace xacktr::emu

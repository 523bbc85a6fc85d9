#include "xacktr/emu/preprocess.h"

#include <algorithm>
#include <cstring>
#include <opencv2/imgproc.hpp>

#include "xacktr/core/error.h"
#include "xacktr/core/hash.h"

namespace xacktr::emu {
namespace {

// Independent RNG stream per wrapper kind from the episode seed.
std::uint64_t stream_seed(std::uint64_t seed, std::string_view salt) noexcept {
  const std::uint64_t words[2] = {seed, hash64(salt)};
  return hash64(std::span(reinterpret_cast<const std::uint8_t*>(words), sizeof words));
}

void copy_frame(const FrameView& frame, std::vector<std::uint8_t>& out) {
  out.assign(frame.data, frame.data + frame.spec.bytes());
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
}

void ActionRepeat::reset(std::uint64_t seed) {
  EnvWrapper::reset(seed);
  pooled_valid_ = false;
}

StepResult ActionRepeat::step(int action) {
  StepResult total;
  pooled_valid_ = false;
  for (int i = 0; i < repeat_; ++i) {
    if (max_pool_ && i == repeat_ - 1 && repeat_ > 1) copy_frame(inner().frame(), previous_);
    const StepResult r = EnvWrapper::step(action);
    total.reward += r.reward;
    total.life_lost = total.life_lost || r.life_lost;
    if (r.terminal) {
      total.terminal = true;
      total.truncated = r.truncated;
      break;
    }
  }
  if (max_pool_ && repeat_ > 1 && !total.terminal) {
    const FrameView now = inner().frame();
    pooled_.resize(now.spec.bytes());
    const std::size_t n = now.spec.bytes();
    for (std::size_t i = 0; i < n; ++i) pooled_[i] = std::max(previous_[i], now.data[i]);
    pooled_valid_ = true;
  }
  return total;
}

FrameView ActionRepeat::frame() const noexcept {
  if (pooled_valid_) return {pooled_.data(), spec_.frame};
  return inner().frame();
}

void ActionRepeat::save_state(ByteWriter& w) const {
  w.put(static_cast<std::uint8_t>(pooled_valid_ ? 1 : 0));
  if (pooled_valid_) w.put_array(std::span<const std::uint8_t>(pooled_));
}

std::function<void()> ActionRepeat::load_state(ByteReader& r) {
  const auto valid = r.get_in_range<std::uint8_t>(0, 1, "pooled flag");
  std::vector<std::uint8_t> pooled;
  if (valid == 1) {
    pooled.resize(spec_.frame.bytes());
    r.get_array(std::span(pooled), "pooled frame");
  }
  return [this, valid, pooled = std::move(pooled)]() mutable {
    pooled_valid_ = valid == 1;
    pooled_ = std::move(pooled);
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
  refresh();
}

StepResult FrameTransform::step(int action) {
  const StepResult r = EnvWrapper::step(action);
  refresh();
  return r;
}

std::function<void()> FrameTransform::load_state(ByteReader& /*reader*/) {
  return [this] { refresh(); };
}

void FrameTransform::refresh() {
  buffer_.resize(spec_.frame.bytes());
  transform(inner().frame(), buffer_.data());
}

Grayscale::Grayscale(std::unique_ptr<Env> inner) : FrameTransform(std::move(inner), "gray") {
  if (spec_.frame.channels != 3 || spec_.frame.layout != PixelLayout::kInterleaved) {
    throw_invalid_argument("grayscale needs an interleaved RGB frame");
  }
  spec_.frame.channels = 1;
}

void Grayscale::transform(const FrameView& in, std::uint8_t* out) {
  const std::size_t pixels = static_cast<std::size_t>(in.spec.width) * static_cast<std::size_t>(in.spec.height);
  const std::uint8_t* rgb = in.data;
  for (std::size_t i = 0; i < pixels; ++i, rgb += 3) {
    out[i] = static_cast<std::uint8_t>((77U * rgb[0] + 150U * rgb[1] + 29U * rgb[2] + 128U) >> 8U);
  }
}

MaskRegion::MaskRegion(std::unique_ptr<Env> inner, Rect region) : FrameTransform(std::move(inner), "mask") {
  if (spec_.frame.layout != PixelLayout::kInterleaved) throw_invalid_argument("masking needs an interleaved frame");
  const int x0 = std::clamp(region.x, 0, spec_.frame.width);
  const int y0 = std::clamp(region.y, 0, spec_.frame.height);
  const int x1 = std::clamp(region.x + region.width, 0, spec_.frame.width);
  const int y1 = std::clamp(region.y + region.height, 0, spec_.frame.height);
  region_ = {x0, y0, std::max(0, x1 - x0), std::max(0, y1 - y0)};
}

void MaskRegion::transform(const FrameView& in, std::uint8_t* out) {
  std::memcpy(out, in.data, in.spec.bytes());
  const auto channels = static_cast<std::size_t>(in.spec.channels);
  const std::size_t row_bytes = static_cast<std::size_t>(in.spec.width) * channels;
  for (int y = region_.y; y < region_.y + region_.height; ++y) {
    std::memset(out + static_cast<std::size_t>(y) * row_bytes + static_cast<std::size_t>(region_.x) * channels, 0,
                static_cast<std::size_t>(region_.width) * channels);
  }
}

Resize::Resize(std::unique_ptr<Env> inner, int width, int height) : FrameTransform(std::move(inner), "resize") {
  if (width < 1 || height < 1 || width > 4096 || height > 4096) throw_invalid_argument("resize size out of range");
  if (spec_.frame.layout != PixelLayout::kInterleaved) throw_invalid_argument("resize needs an interleaved frame");
  if (spec_.frame.channels > 4) throw_invalid_argument("resize supports at most 4 channels");
  spec_.frame.width = width;
  spec_.frame.height = height;
  if (spec_.hud) spec_.hud.reset();  // coordinates no longer apply; masking happens before resizing
}

void Resize::transform(const FrameView& in, std::uint8_t* out) {
  const int type = CV_8UC(in.spec.channels);
  const cv::Mat src(in.spec.height, in.spec.width, type, const_cast<std::uint8_t*>(in.data));
  cv::Mat dst(spec_.frame.height, spec_.frame.width, type, out);
  cv::resize(src, dst, dst.size(), 0, 0, cv::INTER_AREA);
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

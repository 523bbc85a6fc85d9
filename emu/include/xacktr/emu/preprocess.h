// The standard preprocessing (the paper's and OpenAI Baselines' Atari conventions) as composable
// Env wrappers, shared by every core, the runtime and the expert pipeline.
//
// make_preprocessed builds, innermost first:
//   core -> StickyActions -> NoopReset -> ActionRepeat (max over the last two raw frames)
//        -> EpisodicLife -> TimeLimit -> Grayscale -> MaskRegion (HUD) -> Resize (cv::resize,
//        INTER_AREA) -> FrameStack
// so the agent sees a planar k x 84 x 84 uint8 stack, oldest plane first. Each wrapper is optional
// by configuration, and each one's state (buffers, RNG, counters) is part of its snapshot.
// Threading: like Env, one thread at a time.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "xacktr/core/rng.h"
#include "xacktr/emu/env.h"
#include "xacktr/emu/wrapper.h"

namespace xacktr::emu {

struct PreprocessConfig {
  int frame_skip = 4;               // raw steps per agent step (action repeat); 1 = none
  bool max_pool = true;             // frame = pixel-wise max of the last two raw frames
  double sticky_action_prob = 0.0;  // per raw step, probability of repeating the previous action
  int noop_max = 0;                 // on reset, uniform 1..noop_max raw no-op steps (0 = none)
  bool episodic_life = false;       // a lost life ends the agent's episode (not the game)
  int max_episode_steps = 0;        // agent steps before truncation (0 = the core's own limit only)
  bool grayscale = true;            // RGB -> luma, (77 R + 150 G + 29 B + 128) >> 8
  bool mask_hud = true;             // black out spec().hud (or `mask`) before resizing
  std::optional<Rect> mask;         // explicit region to mask instead of spec().hud
  int width = 84;                   // 0 = no resize
  int height = 84;
  int frame_stack = 4;  // 1 = no stacking
};

// Validates the configuration (Error(kInvalidArgument)) and wraps `core`.
[[nodiscard]] std::unique_ptr<Env> make_preprocessed(std::unique_ptr<Env> core, const PreprocessConfig& config);

// ---- the individual wrappers -------------------------------------------------------------------

// With probability p the previous action is repeated instead of the new one (ALE v5 semantics).
class StickyActions final : public EnvWrapper {
 public:
  StickyActions(std::unique_ptr<Env> inner, double probability);
  void reset(std::uint64_t seed) override;
  StepResult step(int action) override;

 protected:
  void save_state(ByteWriter& writer) const override;
  std::function<void()> load_state(ByteReader& reader) override;

 private:
  double probability_;
  Rng rng_;
  int previous_action_ = 0;
};

// After the inner reset, takes a uniform number in [1, noop_max] of action-0 steps.
class NoopReset final : public EnvWrapper {
 public:
  NoopReset(std::unique_ptr<Env> inner, int noop_max);
  void reset(std::uint64_t seed) override;

 private:
  int noop_max_;
};

// Repeats each action `repeat` times, summing rewards and stopping at a terminal; with max_pool
// the frame is the pixel-wise max of the last two raw frames (removes sprite flicker).
class ActionRepeat final : public EnvWrapper {
 public:
  ActionRepeat(std::unique_ptr<Env> inner, int repeat, bool max_pool);
  void reset(std::uint64_t seed) override;
  StepResult step(int action) override;
  [[nodiscard]] FrameView frame() const noexcept override;

 protected:
  void save_state(ByteWriter& writer) const override;
  std::function<void()> load_state(ByteReader& reader) override;

 private:
  int repeat_;
  bool max_pool_;
  bool pooled_valid_ = false;           // frame() is pooled_ (else the inner frame)
  std::vector<std::uint8_t> previous_;  // raw frame before the last raw step
  std::vector<std::uint8_t> pooled_;
};

// A lost life is terminal for the agent; reset() then continues the same game with one action-0
// step unless the game itself was over (Baselines' EpisodicLifeEnv).
class EpisodicLife final : public EnvWrapper {
 public:
  explicit EpisodicLife(std::unique_ptr<Env> inner);
  void reset(std::uint64_t seed) override;
  StepResult step(int action) override;

 protected:
  void save_state(ByteWriter& writer) const override;
  std::function<void()> load_state(ByteReader& reader) override;

 private:
  bool game_over_ = true;
};

// Ends the episode (terminal + truncated) after max_steps steps of this wrapper.
class TimeLimit final : public EnvWrapper {
 public:
  TimeLimit(std::unique_ptr<Env> inner, int max_steps);
  void reset(std::uint64_t seed) override;
  StepResult step(int action) override;

 protected:
  void save_state(ByteWriter& writer) const override;
  std::function<void()> load_state(ByteReader& reader) override;

 private:
  int max_steps_;
  int steps_ = 0;
};

// Base for wrappers whose frame is a pure function of the inner frame: recomputed after every
// reset, step and restore into an owned buffer. Their snapshot holds no state of their own.
class FrameTransform : public EnvWrapper {
 public:
  FrameTransform(std::unique_ptr<Env> inner, const std::string& tag) : EnvWrapper(std::move(inner), tag) {}
  void reset(std::uint64_t seed) override;
  StepResult step(int action) override;
  [[nodiscard]] FrameView frame() const noexcept override { return {buffer_.data(), spec_.frame}; }

 protected:
  std::function<void()> load_state(ByteReader& reader) override;
  virtual void transform(const FrameView& in, std::uint8_t* out) = 0;
  void refresh();
  std::vector<std::uint8_t> buffer_;
};

class Grayscale final : public FrameTransform {
 public:
  explicit Grayscale(std::unique_ptr<Env> inner);

 protected:
  void transform(const FrameView& in, std::uint8_t* out) override;
};

// Sets the pixels of a rectangle (clipped to the frame) to 0 on an interleaved frame.
class MaskRegion final : public FrameTransform {
 public:
  MaskRegion(std::unique_ptr<Env> inner, Rect region);

 protected:
  void transform(const FrameView& in, std::uint8_t* out) override;

 private:
  Rect region_;
};

// cv::resize with INTER_AREA to width x height (interleaved frames, any channel count).
class Resize final : public FrameTransform {
 public:
  Resize(std::unique_ptr<Env> inner, int width, int height);

 protected:
  void transform(const FrameView& in, std::uint8_t* out) override;
};

// Stacks the last k single-channel frames into a planar k x H x W frame, oldest first; on reset
// every plane holds the first frame.
class FrameStack final : public EnvWrapper {
 public:
  FrameStack(std::unique_ptr<Env> inner, int k);
  void reset(std::uint64_t seed) override;
  StepResult step(int action) override;
  [[nodiscard]] FrameView frame() const noexcept override { return {stack_.data(), spec_.frame}; }

 protected:
  void save_state(ByteWriter& writer) const override;
  std::function<void()> load_state(ByteReader& reader) override;

 private:
  void push_newest();
  int k_;
  std::vector<std::uint8_t> stack_;
};

}  // namespace xacktr::emu

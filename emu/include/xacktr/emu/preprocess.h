// The standard preprocessing (the paper's and OpenAI Baselines' Atari conventions) as composable
// Env wrappers, shared by every core, the runtime and the expert pipeline.
//
// make_preprocessed builds, innermost first:
//   core -> StickyActions -> NoopReset -> ActionRepeat (max over the last two raw frames)
//        -> EpisodicLife -> TimeLimit -> Grayscale -> MaskRegion (HUD) -> Resize (INTER_AREA,
//        bit-for-bit cv::resize) -> FrameStack
// so the agent sees a planar k x 84 x 84 uint8 stack, oldest plane first. Each wrapper is optional
// by configuration, and each one's state (buffers, RNG, counters) is part of its snapshot.
//
// Speed (docs/preprocessing.md): the per-step work is done once, at the top. ActionRepeat keeps the
// frame before the last raw step and pools lazily; Grayscale and MaskRegion compute their frames
// only when someone asks for them; Resize, when its inner chain is [MaskRegion] [Grayscale]
// [EpisodicLife/TimeLimit] ActionRepeat, reads the two raw frames itself and makes each source row
// in one pass (max, luma, mask) straight into the area filter (AreaResize). Every wrapper's frame()
// is the same bytes as the chain of plain wrappers would give (preprocess_equivalence_test.cpp).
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
// the frame is the pixel-wise max of the last two raw frames (removes sprite flicker). Only the
// frame before the last raw step is copied; the max is taken when frame() (or a snapshot) first
// needs it, or never when Resize reads sources() instead.
class ActionRepeat final : public EnvWrapper {
 public:
  ActionRepeat(std::unique_ptr<Env> inner, int repeat, bool max_pool);
  void reset(std::uint64_t seed) override;
  StepResult step(int action) override;
  [[nodiscard]] FrameView frame() const noexcept override;

  // frame() as the inputs of the max: pixel i of frame() = max(a[i], b[i]), or a[i] when b is
  // null. Valid until the next reset/step/restore; the layout is spec().frame.
  struct Sources {
    const std::uint8_t* a = nullptr;
    const std::uint8_t* b = nullptr;
  };
  [[nodiscard]] Sources sources() const noexcept;

 protected:
  void save_state(ByteWriter& writer) const override;
  std::function<void()> load_state(ByteReader& reader) override;

 private:
  enum class Pool : std::uint8_t {
    kNone,     // frame() is the inner frame
    kPending,  // frame() is max(previous_, inner frame), not yet computed
    kReady,    // frame() is pooled_
  };
  int repeat_;
  bool max_pool_;
  mutable Pool pool_ = Pool::kNone;
  std::vector<std::uint8_t> previous_;        // raw frame before the last raw step
  mutable std::vector<std::uint8_t> pooled_;  // sized at construction: frame() never allocates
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

// Base for wrappers whose frame is a pure function of the inner frame, computed into an owned
// buffer when frame() is first called after a reset, step or restore (nobody asks: no work).
// Their snapshot holds no state of their own.
class FrameTransform : public EnvWrapper {
 public:
  FrameTransform(std::unique_ptr<Env> inner, const std::string& tag) : EnvWrapper(std::move(inner), tag) {}
  void reset(std::uint64_t seed) override;
  StepResult step(int action) override;
  [[nodiscard]] FrameView frame() const noexcept override;

 protected:
  std::function<void()> load_state(ByteReader& reader) override;
  // Writes spec_.frame.bytes() bytes; must not allocate or throw.
  virtual void transform(const FrameView& in, std::uint8_t* out) const noexcept = 0;
  // Subclass constructors call this once spec_.frame is final.
  void allocate_buffer() { buffer_.assign(spec_.frame.bytes(), 0); }

 private:
  mutable std::vector<std::uint8_t> buffer_;
  mutable bool stale_ = true;
};

class Grayscale final : public FrameTransform {
 public:
  explicit Grayscale(std::unique_ptr<Env> inner);

 protected:
  void transform(const FrameView& in, std::uint8_t* out) const noexcept override;
};

// Sets the pixels of a rectangle (clipped to the frame) to 0 on an interleaved frame.
class MaskRegion final : public FrameTransform {
 public:
  MaskRegion(std::unique_ptr<Env> inner, Rect region);
  [[nodiscard]] const Rect& region() const noexcept { return region_; }  // clipped, may be empty

 protected:
  void transform(const FrameView& in, std::uint8_t* out) const noexcept override;

 private:
  Rect region_;
};

// Shrinks 8-bit interleaved images exactly like cv::resize(src, dst, size, 0, 0, INTER_AREA):
// when both factors are >= 1 and not both integers (OpenCV's general area path), with the same
// float weight tables and the same order of float operations, so the bytes are identical (tests
// check this against cv::resize); otherwise (integer factors, enlarging) it calls cv::resize.
// Tables are built once; run() does not allocate on the table path.
class AreaResize {
 public:
  AreaResize(int src_width, int src_height, int channels, int dst_width, int dst_height);

  // Source rows on demand: row(y, scratch) returns row y (src_width * channels bytes; may be
  // written into `scratch`, which has that size), or nullptr when the row is all zero.
  class RowSource {
   public:
    virtual ~RowSource() = default;
    virtual const std::uint8_t* row(int y, std::uint8_t* scratch) const noexcept = 0;
  };

  // Whether the own tables do the work (else cv::resize).
  [[nodiscard]] bool uses_tables() const noexcept { return !taps_.empty(); }
  // `src` and `dst` are tightly packed.
  void run(const std::uint8_t* src, std::uint8_t* dst);
  // Table path only (uses_tables()).
  void run(const RowSource& source, std::uint8_t* dst);

 private:
  int src_width_, src_height_, channels_, dst_width_, dst_height_;
  int taps_per_column_ = 0;              // source pixels per destination column, padded
  std::vector<std::int32_t> first_;      // per destination column: first source pixel
  std::vector<float> taps_;              // [column][tap] weights, 0 for padding
  std::vector<std::int32_t> row_begin_;  // per destination row: its range in row_src_/row_weight_
  std::vector<std::int32_t> row_src_;
  std::vector<float> row_weight_;
  std::vector<float> line_;        // one source row as float (or four rows interleaved), padded
  std::vector<float> horizontal_;  // [source row][destination column x channel]
  std::vector<float> sum_;
  std::vector<std::uint8_t> zero_row_;  // source row was all zero (not in horizontal_)
  std::vector<std::uint8_t> scratch_;   // four source rows
  std::vector<std::uint8_t> zeros_;     // one all-zero source row
};

// INTER_AREA resize to width x height (interleaved frames, any channel count), computed on every
// reset, step and restore. When the inner chain allows it (see the top of this file), the source
// rows are made from the raw frames directly instead of the inner wrappers' frames.
class Resize final : public EnvWrapper {
 public:
  Resize(std::unique_ptr<Env> inner, int width, int height);
  void reset(std::uint64_t seed) override;
  StepResult step(int action) override;
  [[nodiscard]] FrameView frame() const noexcept override { return {buffer_.data(), spec_.frame}; }
  [[nodiscard]] bool fused() const noexcept { return fused_.has_value(); }

 protected:
  std::function<void()> load_state(ByteReader& reader) override;

 private:
  // The inner frame as a function of raw frames: max of up to two (ActionRepeat::sources), luma
  // when the raw frame is RGB, then the mask.
  struct Fused final : AreaResize::RowSource {
    const Env* raw = nullptr;              // the env below Grayscale (or below MaskRegion)
    const ActionRepeat* repeat = nullptr;  // on the pass-through path below it, or null
    bool gray = false;
    Rect mask;  // clipped; width or height 0 = none
    int width = 0;
    mutable ActionRepeat::Sources sources;
    const std::uint8_t* row(int y, std::uint8_t* scratch) const noexcept override;
  };
  void refresh();
  AreaResize area_;
  std::optional<Fused> fused_;
  std::vector<std::uint8_t> buffer_;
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

// Where the learner's expert minibatches come from. The trainer uses the expert/ sampler; tests
// plug in a synthetic source. An ExpertBatch (expert/sampler.h) holds k planar observations,
// the expert actions and the discounted returns.
// Threading: next() is called from the learner thread only.
#pragma once

#include <memory>

#include "xacktr/core/rng.h"
#include "xacktr/expert/sampler.h"

namespace xacktr::runtime {

class ExpertSource {
 public:
  virtual ~ExpertSource() = default;
  // Fills `out` with k samples; deterministic given the Rng's state.
  virtual void next(std::size_t k, Rng& rng, expert::ExpertBatch& out) = 0;
  [[nodiscard]] virtual std::size_t steps() const noexcept = 0;
};

// Samples uniformly over all expert steps of a loaded dataset.
class SamplerExpertSource final : public ExpertSource {
 public:
  explicit SamplerExpertSource(std::shared_ptr<const expert::ExpertSampler> sampler) : sampler_(std::move(sampler)) {}
  void next(std::size_t k, Rng& rng, expert::ExpertBatch& out) override { sampler_->sample(k, rng, out); }
  [[nodiscard]] std::size_t steps() const noexcept override { return sampler_->size(); }

 private:
  std::shared_ptr<const expert::ExpertSampler> sampler_;
};

// A data-parallel rank's expert minibatches (communicator.h): the run's minibatch of k * ranks
// samples is drawn alike on every rank (the expert Rng is the same everywhere) and rank r takes
// samples [r k, (r + 1) k) of it: disjoint parts of one draw that together are the minibatch one
// process would draw.
class RankSliceExpertSource final : public ExpertSource {
 public:
  RankSliceExpertSource(std::unique_ptr<ExpertSource> inner, int rank, int ranks)
      : inner_(std::move(inner)), rank_(rank), ranks_(ranks) {}
  void next(std::size_t k, Rng& rng, expert::ExpertBatch& out) override;
  [[nodiscard]] std::size_t steps() const noexcept override { return inner_->steps(); }

 private:
  std::unique_ptr<ExpertSource> inner_;
  int rank_;
  int ranks_;
  expert::ExpertBatch whole_;
};

// Synthetic demonstrations for tests: observation i is filled with byte (i * 37) mod 256, the
// expert action is the byte's intensity bin (byte * actions / 256), and the return is 1.
class SyntheticExpertSource final : public ExpertSource {
 public:
  SyntheticExpertSource(emu::FrameSpec spec, int num_actions, std::size_t steps)
      : spec_(spec), num_actions_(num_actions), steps_(steps) {}
  void next(std::size_t k, Rng& rng, expert::ExpertBatch& out) override;
  [[nodiscard]] std::size_t steps() const noexcept override { return steps_; }
  // The expert's action for the synthetic observation filled with `byte`.
  [[nodiscard]] int action_for(std::uint8_t byte) const noexcept { return byte * num_actions_ / 256; }

 private:
  emu::FrameSpec spec_;
  int num_actions_;
  std::size_t steps_;
};

}  // namespace xacktr::runtime

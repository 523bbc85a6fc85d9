// Minibatches of expert data for the learner: k observations (exactly the preprocessed stacks the
// expert saw), expert actions and discounted returns, drawn uniformly over all expert steps.
//
// Observations are regenerated once by verified replay at construction (replay.h) and held as
// deduplicated, compressed single planes (plane_store.h): an observation is its list of plane ids,
// and a minibatch decodes its planes straight into the batch buffer. Memory and speed are measured
// by bench/expert_sampler_bench.cpp (docs/expert.md).
//
// Threading: after construction every const member may be called from any number of threads at
// once, each with its own Rng and ExpertBatch (nothing is mutated).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "xacktr/core/rng.h"
#include "xacktr/expert/plane_store.h"
#include "xacktr/expert/replay.h"
#include "xacktr/expert/trajectory.h"

namespace xacktr::expert {

inline constexpr std::size_t kDefaultExpertBatchSize = 256;

// sign(reward): -1, 0 or 1 (Baselines' ClipRewardEnv). The learner's rollouts and the sampler's
// expert returns use it when TrainConfig::clip_rewards is set.
[[nodiscard]] constexpr float reward_sign(float reward) noexcept {
  return static_cast<float>((reward > 0.0F) - (reward < 0.0F));
}

struct SamplerOptions {
  double gamma = 0.99;        // discount of the returns; restarted at every trajectory's end
  bool clip_rewards = false;  // returns of sign(reward), as the learner sees them (TrainConfig)
};

// What the learner consumes. Buffers are reused across sample() calls (resized, not reallocated).
struct ExpertBatch {
  std::size_t size = 0;                       // k
  emu::FrameSpec spec;                        // per sample: channels x height x width (planar stacks)
  std::vector<std::uint8_t> observations;     // k x spec.bytes(), contiguous, sample-major
  std::vector<std::int32_t> actions;          // k expert actions (agent-level)
  std::vector<float> returns;                 // k discounted returns from that step on
  std::vector<std::uint32_t> trajectory_ids;  // k: index into the dataset's trajectories
  std::vector<std::uint32_t> step_ids;        // k: observation index within that trajectory
  [[nodiscard]] std::span<const std::uint8_t> observation(std::size_t i) const noexcept {
    return std::span(observations).subspan(i * spec.bytes(), spec.bytes());
  }
};

struct SamplerMemory {
  std::size_t steps = 0;            // expert state-action pairs
  std::size_t plane_refs = 0;       // steps x planes per observation
  std::size_t unique_planes = 0;    // after deduplication
  std::size_t raw_plane_bytes = 0;  // what the unique planes would take uncompressed
  std::size_t stored_bytes = 0;     // compressed planes
  std::size_t total_bytes = 0;      // every heap byte the sampler holds
};

class ExpertSampler {
 public:
  // Replays and verifies the whole dataset (Error(kBadInput) naming `source` on a mismatch).
  ExpertSampler(const ExpertDataset& dataset, const SamplerOptions& options, const std::string& source,
                const EnvMaker& maker = {});

  [[nodiscard]] std::size_t size() const noexcept { return actions_.size(); }
  [[nodiscard]] const emu::FrameSpec& observation_spec() const noexcept { return spec_; }
  [[nodiscard]] SamplerMemory memory() const noexcept;

  // Fills `out` with k samples drawn uniformly (with replacement) over all expert steps.
  void sample(std::size_t k, Rng& rng, ExpertBatch& out) const;
  // Fills `out` with the given global step indices (0..size()-1), in order.
  void gather(std::span<const std::size_t> indices, ExpertBatch& out) const;

  // Per global step index (trajectories concatenated in dataset order).
  void observation(std::size_t index, std::span<std::uint8_t> out) const;
  [[nodiscard]] std::int32_t action(std::size_t index) const { return actions_.at(index); }
  [[nodiscard]] float discounted_return(std::size_t index) const { return returns_.at(index); }
  [[nodiscard]] std::uint32_t trajectory_of(std::size_t index) const { return trajectory_.at(index); }
  [[nodiscard]] std::uint32_t step_of(std::size_t index) const { return step_.at(index); }

 private:
  emu::FrameSpec spec_;
  std::size_t planes_per_observation_ = 1;
  PlaneStore planes_;
  std::vector<std::uint32_t> plane_ids_;  // size() x planes_per_observation_
  std::vector<std::int32_t> actions_;
  std::vector<float> returns_;
  std::vector<std::uint32_t> trajectory_;
  std::vector<std::uint32_t> step_;
};

}  // namespace xacktr::expert

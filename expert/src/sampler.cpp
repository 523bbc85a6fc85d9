#include "xacktr/expert/sampler.h"

#include "xacktr/core/error.h"

namespace xacktr::expert {
namespace {

// Planar observations split into their planes; an interleaved one is a single "plane".
std::size_t planes_of(const emu::FrameSpec& spec) {
  return spec.layout == emu::PixelLayout::kPlanar ? static_cast<std::size_t>(spec.channels) : 1;
}

}  // namespace

ExpertSampler::ExpertSampler(const ExpertDataset& dataset, const SamplerOptions& options, const std::string& source,
                             const EnvMaker& maker)
    : spec_(dataset.meta.observation),
      planes_per_observation_(planes_of(spec_)),
      planes_(spec_.bytes() / planes_of(spec_)) {
  if (!(options.gamma >= 0.0 && options.gamma <= 1.0)) throw_invalid_argument("sampler: gamma must be in [0, 1]");
  const std::size_t total = dataset.total_steps();
  if (total == 0) throw_invalid_argument(source + ": expert dataset has no steps");
  if (total > std::size_t{0xFFFFFFFFU}) throw_invalid_argument(source + ": too many expert steps");
  plane_ids_.reserve(total * planes_per_observation_);
  actions_.reserve(total);
  returns_.reserve(total);
  trajectory_.reserve(total);
  step_.reserve(total);
  const std::unique_ptr<emu::Env> env = make_dataset_env(dataset.meta, source, maker);
  const std::size_t plane = planes_.plane_bytes();
  for (std::size_t t = 0; t < dataset.trajectories.size(); ++t) {
    const Trajectory& traj = dataset.trajectories[t];
    replay_trajectory(*env, dataset.meta, traj, t, source, [&](std::size_t obs, const emu::Env& e) {
      if (obs == traj.steps()) return;  // the final observation has no expert action
      const std::span<const std::uint8_t> bytes = e.frame().bytes();
      for (std::size_t p = 0; p < planes_per_observation_; ++p)
        plane_ids_.push_back(planes_.add(bytes.subspan(p * plane, plane)));
    });
    std::vector<float> rewards = traj.rewards;
    if (options.clip_rewards) {
      for (float& r : rewards) r = reward_sign(r);
    }
    const std::vector<float> g = discounted_returns(rewards, traj.flags, options.gamma);
    for (std::size_t s = 0; s < traj.steps(); ++s) {
      actions_.push_back(traj.actions[s]);
      returns_.push_back(g[s]);
      trajectory_.push_back(static_cast<std::uint32_t>(t));
      step_.push_back(static_cast<std::uint32_t>(s));
    }
  }
  planes_.finish();
}

SamplerMemory ExpertSampler::memory() const noexcept {
  SamplerMemory m;
  m.steps = size();
  m.plane_refs = plane_ids_.size();
  m.unique_planes = planes_.unique_planes();
  m.raw_plane_bytes = planes_.unique_planes() * planes_.plane_bytes();
  m.stored_bytes = planes_.stored_bytes();
  m.total_bytes = planes_.memory_bytes() + plane_ids_.capacity() * sizeof(std::uint32_t) +
                  actions_.capacity() * sizeof(std::int32_t) + returns_.capacity() * sizeof(float) +
                  (trajectory_.capacity() + step_.capacity()) * sizeof(std::uint32_t);
  return m;
}

void ExpertSampler::observation(std::size_t index, std::span<std::uint8_t> out) const {
  if (index >= size()) throw_invalid_argument("sampler: step index out of range");
  if (out.size() != spec_.bytes()) throw_invalid_argument("sampler: observation buffer of the wrong size");
  const std::uint32_t* ids = plane_ids_.data() + index * planes_per_observation_;
  for (std::size_t p = 0; p < planes_per_observation_; ++p)
    planes_.decode(ids[p], out.data() + p * planes_.plane_bytes());
}

void ExpertSampler::gather(std::span<const std::size_t> indices, ExpertBatch& out) const {
  const std::size_t k = indices.size();
  const std::size_t obs_bytes = spec_.bytes();
  out.size = k;
  out.spec = spec_;
  out.observations.resize(k * obs_bytes);
  out.actions.resize(k);
  out.returns.resize(k);
  out.trajectory_ids.resize(k);
  out.step_ids.resize(k);
  for (std::size_t i = 0; i < k; ++i) {
    const std::size_t index = indices[i];
    observation(index, std::span(out.observations).subspan(i * obs_bytes, obs_bytes));
    out.actions[i] = actions_[index];
    out.returns[i] = returns_[index];
    out.trajectory_ids[i] = trajectory_[index];
    out.step_ids[i] = step_[index];
  }
}

void ExpertSampler::sample(std::size_t k, Rng& rng, ExpertBatch& out) const {
  // Draw all indices first (same sequence regardless of how the batch is assembled).
  thread_local std::vector<std::size_t> indices;
  indices.resize(k);
  for (auto& index : indices) index = static_cast<std::size_t>(rng.uniform_below(size()));
  gather(indices, out);
}

}  // namespace xacktr::expert

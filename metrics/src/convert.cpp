#include "convert.h"

#include <algorithm>

namespace xacktr::metrics::detail {
namespace {

// The fields a C++ sample and its idlc-generated C struct share by name and type, listed once per
// topic for both directions (to_dds and from_dds): dst.field = src.field for each. Bounded strings
// and sequences are converted apart.
template <class Dst, class Src>
void copy_progress_fields(Dst& dst, const Src& src) noexcept {
  dst.update = src.update;
  dst.frames = src.frames;
  dst.frames_per_second = src.frames_per_second;
  dst.episodes = src.episodes;
  dst.mean_return = src.mean_return;
  dst.median_return = src.median_return;
  dst.policy_loss = src.policy_loss;
  dst.value_loss = src.value_loss;
  dst.entropy = src.entropy;
  dst.expert_loss = src.expert_loss;
  dst.step_scale = src.step_scale;
  dst.learning_rate = src.learning_rate;
  dst.elapsed_seconds = src.elapsed_seconds;
}

template <class Dst, class Src>
void copy_episode_fields(Dst& dst, const Src& src) noexcept {
  dst.env_id = src.env_id;
  dst.frames = src.frames;
  dst.episode_return = src.episode_return;
  dst.length_steps = src.length_steps;
  dst.cells_visited = src.cells_visited;
}

template <class Dst, class Src>
void copy_health_scalars(Dst& dst, const Src& src) noexcept {
  dst.update = src.update;
  dst.parameter_version = src.parameter_version;
  dst.max_parameter_lag = src.max_parameter_lag;
  dst.mean_parameter_lag = src.mean_parameter_lag;
  dst.metrics_published = src.metrics_published;
  dst.metrics_dropped = src.metrics_dropped;
  dst.ranks = src.ranks;
}

}  // namespace

void to_dds(std::string_view run_id, const ProgressSample& in, xacktr_TrainingProgress& out) noexcept {
  copy_bounded(out.run_id, run_id);
  copy_progress_fields(out, in);
}

void to_dds(std::string_view run_id, const EpisodeEndSample& in, xacktr_EpisodeEnd& out) noexcept {
  copy_bounded(out.run_id, run_id);
  copy_episode_fields(out, in);
  copy_bounded(out.milestones, in.milestones);
}

const xacktr_RuntimeHealth& HealthBuffer::fill(std::string_view run_id, const HealthSample& in) {
  copy_bounded(sample_.run_id, run_id);
  copy_health_scalars(sample_, in);
  rings_.resize(std::min(in.rings.size(), kMaxRings));
  for (std::size_t i = 0; i < rings_.size(); ++i) {
    copy_bounded(rings_[i].name, in.rings[i].name);
    rings_[i].depth = in.rings[i].depth;
    rings_[i].capacity = in.rings[i].capacity;
  }
  threads_.resize(std::min(in.threads.size(), kMaxThreads));
  for (std::size_t i = 0; i < threads_.size(); ++i) {
    copy_bounded(threads_[i].name, in.threads[i].name);
    threads_[i].busy_fraction = in.threads[i].busy_fraction;
  }
  sample_.rings._buffer = rings_.data();
  sample_.rings._length = static_cast<std::uint32_t>(rings_.size());
  sample_.rings._maximum = static_cast<std::uint32_t>(rings_.size());
  sample_.rings._release = false;
  sample_.threads._buffer = threads_.data();
  sample_.threads._length = static_cast<std::uint32_t>(threads_.size());
  sample_.threads._maximum = static_cast<std::uint32_t>(threads_.size());
  sample_.threads._release = false;
  return sample_;
}

ProgressSample from_dds(const xacktr_TrainingProgress& in) {
  ProgressSample out;
  copy_progress_fields(out, in);
  return out;
}

EpisodeEndSample from_dds(const xacktr_EpisodeEnd& in) {
  EpisodeEndSample out;
  copy_episode_fields(out, in);
  out.milestones = from_bounded(in.milestones);
  return out;
}

HealthSample from_dds(const xacktr_RuntimeHealth& in) {
  HealthSample out;
  copy_health_scalars(out, in);
  out.rings.reserve(in.rings._length);
  for (std::uint32_t i = 0; i < in.rings._length; ++i) {
    const auto& r = in.rings._buffer[i];
    out.rings.push_back({from_bounded(r.name), r.depth, r.capacity});
  }
  out.threads.reserve(in.threads._length);
  for (std::uint32_t i = 0; i < in.threads._length; ++i) {
    const auto& t = in.threads._buffer[i];
    out.threads.push_back({from_bounded(t.name), t.busy_fraction});
  }
  return out;
}

}  // namespace xacktr::metrics::detail

#include "xacktr/runtime/expert_source.h"

#include <algorithm>

namespace xacktr::runtime {

void SyntheticExpertSource::next(std::size_t k, Rng& rng, expert::ExpertBatch& out) {
  out.size = k;
  out.spec = spec_;
  out.observations.resize(k * spec_.bytes());
  out.actions.resize(k);
  out.returns.assign(k, 1.0F);
  out.trajectory_ids.assign(k, 0);
  out.step_ids.resize(k);
  for (std::size_t i = 0; i < k; ++i) {
    const auto step = static_cast<std::uint32_t>(rng.uniform_below(steps_));
    const auto byte = static_cast<std::uint8_t>((step * 37U) & 0xFFU);
    std::fill_n(out.observations.begin() + static_cast<std::ptrdiff_t>(i * spec_.bytes()), spec_.bytes(), byte);
    out.actions[i] = action_for(byte);
    out.step_ids[i] = step;
  }
}

namespace {

template <typename T>
void take_slice(const std::vector<T>& whole, std::size_t first, std::size_t count, std::vector<T>& out) {
  const auto begin = whole.begin() + static_cast<std::ptrdiff_t>(first);
  out.assign(begin, begin + static_cast<std::ptrdiff_t>(count));
}

}  // namespace

void RankSliceExpertSource::next(std::size_t k, Rng& rng, expert::ExpertBatch& out) {
  inner_->next(k * static_cast<std::size_t>(ranks_), rng, whole_);
  const std::size_t first = k * static_cast<std::size_t>(rank_);
  const std::size_t bytes = whole_.spec.bytes();
  out.size = k;
  out.spec = whole_.spec;
  take_slice(whole_.observations, first * bytes, k * bytes, out.observations);
  take_slice(whole_.actions, first, k, out.actions);
  take_slice(whole_.returns, first, k, out.returns);
  take_slice(whole_.trajectory_ids, first, k, out.trajectory_ids);
  take_slice(whole_.step_ids, first, k, out.step_ids);
}

}  // namespace xacktr::runtime

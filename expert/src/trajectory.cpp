#include "xacktr/expert/trajectory.h"

#include "xacktr/core/error.h"
#include "xacktr/core/hash.h"

namespace xacktr::expert {

double Trajectory::total_reward() const noexcept {
  double sum = 0.0;
  for (const float r : rewards) sum += r;
  return sum;
}

bool same_preprocess(const emu::PreprocessConfig& a, const emu::PreprocessConfig& b) noexcept {
  return a.frame_skip == b.frame_skip && a.max_pool == b.max_pool && a.sticky_action_prob == b.sticky_action_prob &&
         a.noop_max == b.noop_max && a.episodic_life == b.episodic_life && a.max_episode_steps == b.max_episode_steps &&
         a.grayscale == b.grayscale && a.mask_hud == b.mask_hud && a.mask == b.mask && a.width == b.width &&
         a.height == b.height && a.frame_stack == b.frame_stack;
}

bool operator==(const DatasetMeta& a, const DatasetMeta& b) noexcept {
  return a.env_name == b.env_name && a.env_options == b.env_options && same_preprocess(a.preprocess, b.preprocess) &&
         a.content_hash == b.content_hash && a.observation.width == b.observation.width &&
         a.observation.height == b.observation.height && a.observation.channels == b.observation.channels &&
         a.observation.layout == b.observation.layout && a.num_actions == b.num_actions &&
         a.checkpoint_interval_steps == b.checkpoint_interval_steps &&
         a.frame_hash_interval_steps == b.frame_hash_interval_steps;
}

std::size_t ExpertDataset::total_steps() const noexcept {
  std::size_t n = 0;
  for (const auto& t : trajectories) n += t.steps();
  return n;
}

std::vector<std::size_t> frame_hash_steps(std::size_t steps, std::uint32_t interval) {
  if (interval == 0) throw_invalid_argument("frame hash interval must be at least 1");
  std::vector<std::size_t> out;
  for (std::size_t s = 0; s <= steps; s += interval) out.push_back(s);
  if (out.back() != steps) out.push_back(steps);
  return out;
}

std::size_t core_snapshot_count(std::size_t steps, std::uint32_t interval) noexcept {
  return interval == 0 ? 0 : steps / interval + 1;
}

std::uint64_t observation_hash(const emu::FrameView& frame) noexcept { return hash64(frame.bytes()); }

std::vector<float> discounted_returns(std::span<const float> rewards, std::span<const std::uint8_t> flags,
                                      double gamma) {
  if (!(gamma >= 0.0 && gamma <= 1.0)) throw_invalid_argument("gamma must be in [0, 1]");
  if (flags.size() != rewards.size()) throw_invalid_argument("discounted_returns: rewards and flags differ in length");
  std::vector<float> out(rewards.size());
  double g = 0.0;
  for (std::size_t i = rewards.size(); i-- > 0;) {
    if ((flags[i] & kStepTerminal) != 0) g = 0.0;
    g = rewards[i] + gamma * g;
    out[i] = static_cast<float>(g);
  }
  return out;
}

}  // namespace xacktr::expert

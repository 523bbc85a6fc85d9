#include "xacktr/runtime/actor_pool_source.h"

#include <chrono>
#include <limits>

#include "wall_clock.h"
#include "xacktr/core/error.h"
#include "xacktr/expert/sampler.h"

namespace xacktr::runtime {
using detail::seconds_since;

ActorPoolSource::ActorPoolSource(std::vector<std::unique_ptr<emu::Env>> envs, ActorPoolSourceOptions options)
    : options_(std::move(options)) {
  if (options_.frame_skip < 1) throw_invalid_argument("frame_skip must be at least 1");
  const int n = static_cast<int>(envs.size());
  ActorPoolOptions pool_options{.threads = options_.actor_threads,
                                .seed = options_.seed,
                                .caller_steps = options_.caller_steps,
                                .first_env_index = options_.first_env_index};
  if (options_.resetter) {
    for (int i = 0; i < n; ++i) reset_rngs_.emplace_back(episode_seed(options_.seed, options_.first_env_index + i, -1));
    pool_options.reset_fn = [this](int i, emu::Env& env, std::uint64_t seed) {
      Rng& rng = reset_rngs_[static_cast<std::size_t>(i)];
      if (rng.uniform_float() < options_.reset_probability) {
        (void)options_.resetter->reset(env, rng);
      } else {
        env.reset(seed);
      }
    };
  }
  pool_ = std::make_unique<ActorPool>(std::move(envs), std::move(pool_options));
  actions_.assign(static_cast<std::size_t>(n), 0);
  step_actions_.assign(static_cast<std::size_t>(n), 0);
  values_.assign(static_cast<std::size_t>(n), 0.0F);
}

void ActorPoolSource::collect(Rollout& r, ActingPolicy& policy, std::int64_t frames_before,
                              const EpisodeSink& episodes) {
  const auto n = static_cast<std::size_t>(pool_->size());
  if (r.envs != pool_->size() || r.obs_bytes != pool_->observation_bytes()) {
    throw_invalid_argument("rollout is not shaped for this source's envs");
  }
  const std::size_t batch_bytes = n * r.obs_bytes;
  const std::int64_t run_envs = options_.run_envs > 0 ? options_.run_envs : static_cast<std::int64_t>(n);
  const std::int64_t per_step_frames = run_envs * options_.frame_skip;
  auto slot = [&](int t) {
    return std::span<std::uint8_t>(r.obs.data() + static_cast<std::size_t>(t) * batch_bytes, batch_bytes);
  };
  std::copy(pool_->observations().begin(), pool_->observations().end(), slot(0).begin());
  for (int t = 0; t < r.steps; ++t) {
    const auto base = static_cast<std::size_t>(t) * n;
    policy.act(slot(t), values_, actions_);
    for (std::size_t i = 0; i < n; ++i) {
      r.actions[base + i] = actions_[i];
      r.values[base + i] = values_[i];
      step_actions_[i] = actions_[i];
    }
    const auto step_from = std::chrono::steady_clock::now();
    if (t + 1 < r.steps) {
      pool_->step(step_actions_, slot(t + 1));
    } else {
      pool_->step(step_actions_);
    }
    stepping_seconds_ += seconds_since(step_from);
    for (std::size_t i = 0; i < n; ++i) {
      const float reward = pool_->rewards()[i];
      r.rewards[base + i] = options_.clip_rewards ? expert::reward_sign(reward) : reward;
      r.dones[base + i] = pool_->dones()[i];
    }
    for (auto& e : pool_->take_finished_episodes()) {
      e.frames = frames_before + (t + 1) * per_step_frames;  // every env has acted t+1 steps
      if (episodes) episodes(e);
    }
  }
  policy.act(pool_->observations(), r.bootstrap_values, {});
}

// Layout (docs/training.md, TRUN): u32 env count; per env its episode counters, visited places
// and snapshot blob; then, with expert state resets, one Rng per env; then per env a u32, the
// milestones at its episode's start (TRUN 5; a TRUN 4 state ends before them: none).
void ActorPoolSource::save_state(ByteWriter& w) const {
  w.put(static_cast<std::uint32_t>(pool_->size()));
  const std::vector<ActorPool::EnvCounters> counters = pool_->counters();
  std::vector<std::uint8_t> snap;
  for (int i = 0; i < pool_->size(); ++i) {
    const auto& c = counters[static_cast<std::size_t>(i)];
    w.put(c.episodes);
    w.put(c.episode_return);
    w.put(static_cast<std::int32_t>(c.episode_length));
    w.put(static_cast<std::uint32_t>(c.visited.size()));
    for (const std::uint32_t key : c.visited) w.put(key);
    snap.clear();
    pool_->env(i).snapshot_into(snap);
    w.put(static_cast<std::uint32_t>(snap.size()));
    w.put_bytes(snap);
  }
  for (const auto& rng : reset_rngs_) put_rng(w, rng);
  for (const auto& c : counters) w.put(c.start_milestones);
}

void ActorPoolSource::load_state(ByteReader& r) {
  constexpr auto kMax = std::numeric_limits<std::int64_t>::max();
  const auto envs = static_cast<std::uint32_t>(pool_->size());
  const auto n = r.get_in_range<std::uint32_t>(envs, envs, "env count");
  std::vector<ActorPool::EnvCounters> counters(n);
  for (std::uint32_t i = 0; i < n; ++i) {
    auto& c = counters[i];
    c.episodes = r.get_in_range<std::int64_t>(0, kMax, "env episode count");
    c.episode_return = r.get_finite<double>("env episode return");
    c.episode_length = r.get_in_range<std::int32_t>(0, std::numeric_limits<std::int32_t>::max(), "env episode length");
    const std::uint32_t space = pool_->visits(static_cast<int>(i)).key_space();
    const auto visited = r.get_in_range<std::uint32_t>(0, space, "visited places");
    for (std::uint32_t k = 0; k < visited; ++k) {
      const auto key = r.get_in_range<std::uint32_t>(c.visited.empty() ? 0 : c.visited.back() + 1,
                                                     space == 0 ? 0 : space - 1, "visited place");
      c.visited.push_back(key);
    }
    const auto size = r.get<std::uint32_t>();
    pool_->env(static_cast<int>(i)).restore(r.get_bytes(size, "env snapshot"));
  }
  std::vector<Rng> rngs;
  rngs.reserve(reset_rngs_.size());
  for (std::size_t i = 0; i < reset_rngs_.size(); ++i) rngs.push_back(get_rng(r));
  if (r.remaining() > 0) {  // TRUN 5 and later
    for (auto& c : counters) c.start_milestones = r.get<std::uint32_t>();
  }
  pool_->set_counters(counters);
  reset_rngs_ = std::move(rngs);
}

}  // namespace xacktr::runtime

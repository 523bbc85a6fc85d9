#include "xacktr/runtime/actor_pool.h"

#include <chrono>
#include <cstring>
#include <string>

#include "xacktr/core/error.h"
#include "xacktr/core/hash.h"

namespace xacktr::runtime {
namespace {

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace

std::uint64_t episode_seed(std::uint64_t run_seed, int env_index, std::int64_t episode) noexcept {
  const std::uint64_t words[3] = {run_seed, static_cast<std::uint64_t>(env_index), static_cast<std::uint64_t>(episode)};
  return hash64(std::span(reinterpret_cast<const std::uint8_t*>(words), sizeof words), 0xE715EEDULL);
}

ActorPool::ActorPool(std::vector<std::unique_ptr<emu::Env>> envs, ActorPoolOptions options)
    : envs_(std::move(envs)), options_(std::move(options)) {
  if (envs_.empty()) throw_invalid_argument("actor pool needs at least one env");
  for (const auto& e : envs_) {
    if (!e) throw_invalid_argument("actor pool: null env");
    if (e->spec().frame.bytes() != envs_.front()->spec().frame.bytes()) {
      throw_invalid_argument("actor pool: all envs must have the same observation size");
    }
  }
  if (options_.threads < 0 || options_.threads > 256) throw_invalid_argument("actor threads must be 0..256");
  const int n = size();
  obs_bytes_ = envs_.front()->spec().frame.bytes();
  obs_.assign(obs_bytes_ * static_cast<std::size_t>(n), 0);
  rewards_.assign(static_cast<std::size_t>(n), 0.0F);
  dones_.assign(static_cast<std::size_t>(n), 0);
  truncated_.assign(static_cast<std::size_t>(n), 0);
  counters_.assign(static_cast<std::size_t>(n), {});
  visits_.reserve(static_cast<std::size_t>(n));
  for (const auto& e : envs_) visits_.emplace_back(*e);
  finished_scratch_.assign(static_cast<std::size_t>(n), {});
  current_ = obs_;
  for (int i = 0; i < n; ++i) reset_env(i, obs_.data());

  const bool caller = options_.caller_steps && options_.threads > 0;
  const int shares = std::max(std::min(options_.threads + (caller ? 1 : 0), n), 1);
  first_actor_share_ = options_.threads == 0 || caller ? 1 : 0;
  for (int t = 0; t <= shares; ++t) slice_begin_.push_back(n * t / shares);
  for (int t = 0; t < shares; ++t) busy_ns_.push_back(std::make_unique<std::atomic<std::int64_t>>(0));
  start_ns_ = now_ns();
  for (int t = first_actor_share_; t < shares; ++t) threads_.emplace_back([this, t] { actor_main(t); });
}

ActorPool::~ActorPool() {
  stop_.store(true, std::memory_order_relaxed);
  generation_.fetch_add(1, std::memory_order_release);  // pairs with the actors' acquire wait
  generation_.notify_all();
  for (auto& t : threads_) t.join();
}

void ActorPool::reset_env(int i, std::uint8_t* target) {
  auto& env = *envs_[static_cast<std::size_t>(i)];
  const std::uint64_t seed =
      episode_seed(options_.seed, options_.first_env_index + i, counters_[static_cast<std::size_t>(i)].episodes);
  if (options_.reset_fn) {
    options_.reset_fn(i, env, seed);
  } else {
    env.reset(seed);
  }
  auto& visits = visits_[static_cast<std::size_t>(i)];
  visits.clear();
  visits.visit(env);
  // A reset_fn may start the episode in a state past some milestones (an expert state): those
  // are not this episode's.
  counters_[static_cast<std::size_t>(i)].start_milestones = emu::reached_milestones(env);
  copy_observation(i, target);
}

void ActorPool::copy_observation(int i, std::uint8_t* target) {
  const emu::FrameView f = envs_[static_cast<std::size_t>(i)]->frame();
  std::memcpy(target + obs_bytes_ * static_cast<std::size_t>(i), f.data, obs_bytes_);
}

void ActorPool::step_slice(int thread, std::span<const int> actions, std::uint8_t* target) {
  const std::int64_t t0 = now_ns();
  for (int i = slice_begin_[static_cast<std::size_t>(thread)]; i < slice_begin_[static_cast<std::size_t>(thread) + 1];
       ++i) {
    const auto u = static_cast<std::size_t>(i);
    const emu::StepResult r = envs_[u]->step(actions[u]);
    auto& c = counters_[u];
    rewards_[u] = r.reward;
    c.episode_return += r.reward;
    ++c.episode_length;
    dones_[u] = r.terminal ? 1 : 0;
    truncated_[u] = r.terminal && r.truncated ? 1 : 0;
    visits_[u].visit(*envs_[u]);
    if (r.terminal) {
      finished_scratch_[u] = {.env_index = options_.first_env_index + i,
                              .episode_index = c.episodes,
                              .episode_return = c.episode_return,
                              .length_steps = c.episode_length,
                              .truncated = r.truncated,
                              .cells_visited = visits_[u].count(),
                              .milestones = emu::reached_milestones(*envs_[u]) & ~c.start_milestones};
      ++c.episodes;
      c.episode_return = 0;
      c.episode_length = 0;
      reset_env(i, target);
    } else {
      copy_observation(i, target);
    }
  }
  busy_ns_[static_cast<std::size_t>(thread)]->fetch_add(now_ns() - t0, std::memory_order_relaxed);
}

void ActorPool::actor_main(int thread) {
  std::uint32_t seen = 0;
  while (true) {
    generation_.wait(seen, std::memory_order_acquire);  // pairs with step()'s release increment
    seen = generation_.load(std::memory_order_acquire);
    if (stop_.load(std::memory_order_relaxed)) return;
    step_slice(thread, pending_actions_, pending_target_);
    // acq_rel: the release publishes this slice's results; the driver's acquire load of 0 sees
    // every slice through the release sequence of these read-modify-writes.
    if (pending_.fetch_sub(1, std::memory_order_acq_rel) == 1) pending_.notify_one();
  }
}

void ActorPool::step(std::span<const int> actions) { step_into(actions, obs_.data()); }

void ActorPool::step(std::span<const int> actions, std::span<std::uint8_t> target) {
  if (target.size() != obs_.size()) {
    throw_invalid_argument("actor pool: observation target of " + std::to_string(target.size()) + " bytes, expected " +
                           std::to_string(obs_.size()));
  }
  step_into(actions, target.data());
}

void ActorPool::step_into(std::span<const int> actions, std::uint8_t* target) {
  if (actions.size() != envs_.size()) throw_invalid_argument("actor pool: one action per env expected");
  for (std::size_t i = 0; i < actions.size(); ++i) emu::check_action(envs_[i]->spec(), actions[i]);
  if (threads_.empty()) {
    step_slice(0, actions, target);
  } else {
    pending_actions_ = actions;
    pending_target_ = target;
    pending_.store(static_cast<int>(threads_.size()), std::memory_order_relaxed);
    generation_.fetch_add(1, std::memory_order_release);  // publishes actions and pending_
    generation_.notify_all();
    if (first_actor_share_ == 1) step_slice(0, actions, target);
    int left = pending_.load(std::memory_order_acquire);
    while (left != 0) {
      pending_.wait(left, std::memory_order_acquire);
      left = pending_.load(std::memory_order_acquire);
    }
  }
  current_ = std::span<const std::uint8_t>(target, obs_.size());
  for (std::size_t i = 0; i < envs_.size(); ++i) {
    if (dones_[i] != 0) finished_.push_back(finished_scratch_[i]);
  }
}

std::vector<EpisodeRecord> ActorPool::take_finished_episodes() {
  std::vector<EpisodeRecord> out;
  out.swap(finished_);
  return out;
}

std::vector<double> ActorPool::busy_seconds() const {
  std::vector<double> out;
  // Relaxed: statistics, added by the actor threads with relaxed increments.
  for (const auto& b : busy_ns_) out.push_back(static_cast<double>(b->load(std::memory_order_relaxed)) * 1e-9);
  return out;
}

std::vector<double> ActorPool::busy_fractions() const {
  const double elapsed = static_cast<double>(std::max<std::int64_t>(1, now_ns() - start_ns_));
  std::vector<double> out;
  for (const auto& b : busy_ns_) out.push_back(static_cast<double>(b->load(std::memory_order_relaxed)) / elapsed);
  return out;
}

std::vector<ActorPool::EnvCounters> ActorPool::counters() const {
  std::vector<EnvCounters> out;
  out.reserve(counters_.size());
  for (std::size_t i = 0; i < counters_.size(); ++i) {
    const Counters& c = counters_[i];
    out.push_back({.episodes = c.episodes,
                   .episode_return = c.episode_return,
                   .episode_length = c.episode_length,
                   .visited = visits_[i].keys(),
                   .start_milestones = c.start_milestones});
  }
  return out;
}

void ActorPool::set_counters(const std::vector<EnvCounters>& counters) {
  if (counters.size() != counters_.size()) throw_invalid_argument("actor pool: counter count mismatch");
  std::vector<VisitCounter> visits = visits_;
  for (std::size_t i = 0; i < counters.size(); ++i) visits[i].set_keys(counters[i].visited);
  for (std::size_t i = 0; i < counters.size(); ++i) {
    counters_[i] = {.episodes = counters[i].episodes,
                    .episode_return = counters[i].episode_return,
                    .episode_length = counters[i].episode_length,
                    .start_milestones = counters[i].start_milestones};
  }
  visits_ = std::move(visits);
  for (int i = 0; i < size(); ++i) copy_observation(i, obs_.data());
  current_ = obs_;
}

}  // namespace xacktr::runtime

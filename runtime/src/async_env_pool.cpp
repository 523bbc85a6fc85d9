#include "xacktr/runtime/async_env_pool.h"

#include <algorithm>
#include <cstring>
#include <string>

#include "xacktr/core/error.h"
#include "xacktr/runtime/actor_pool.h"

namespace xacktr::runtime {

AsyncEnvPool::AsyncEnvPool(std::vector<std::unique_ptr<emu::Env>> envs, AsyncEnvPoolOptions options)
    : envs_(std::move(envs)),
      options_(options),
      jobs_(std::max<std::size_t>(1, envs_.size())),
      ready_(std::max<std::size_t>(1, envs_.size())) {
  if (envs_.empty()) throw_invalid_argument("async env pool needs at least one env");
  for (const auto& e : envs_) {
    if (!e) throw_invalid_argument("async env pool: null env");
    if (e->spec().frame.bytes() != envs_.front()->spec().frame.bytes()) {
      throw_invalid_argument("async env pool: all envs must have the same observation size");
    }
  }
  if (options_.threads < 1 || options_.threads > 256) throw_invalid_argument("async env pool: threads must be 1..256");
  if (options_.batch_size < 1 || options_.batch_size > size()) {
    throw_invalid_argument("async env pool: batch_size must be 1.." + std::to_string(size()));
  }
  obs_bytes_ = envs_.front()->spec().frame.bytes();
  state_.resize(envs_.size());
  for (auto& s : state_) s.obs.assign(obs_bytes_, 0);
  phase_.assign(envs_.size(), Phase::kIdle);
  const auto b = static_cast<std::size_t>(options_.batch_size);
  ids_.resize(b);
  obs_.resize(b * obs_bytes_);
  rewards_.resize(b);
  dones_.resize(b);
  truncated_.resize(b);
  for (int t = 0; t < options_.threads; ++t) workers_.emplace_back([this] { worker_main(); });
}

AsyncEnvPool::~AsyncEnvPool() {
  jobs_.close();
  for (auto& w : workers_) w.join();
}

void AsyncEnvPool::reset_env(int i) {
  auto& s = state_[static_cast<std::size_t>(i)];
  envs_[static_cast<std::size_t>(i)]->reset(episode_seed(options_.seed, i, s.episodes));
  const emu::FrameView f = envs_[static_cast<std::size_t>(i)]->frame();
  std::memcpy(s.obs.data(), f.data, obs_bytes_);
  s.episode_return = 0;
  s.episode_length = 0;
}

void AsyncEnvPool::step_env(const Job& job) {
  auto& s = state_[static_cast<std::size_t>(job.env)];
  const emu::StepResult r = envs_[static_cast<std::size_t>(job.env)]->step(job.action);
  s.reward = r.reward;
  s.done = r.terminal ? 1 : 0;
  s.truncated = r.terminal && r.truncated ? 1 : 0;
  s.episode_return += r.reward;
  ++s.episode_length;
  s.finished = r.terminal;
  if (r.terminal) {
    s.episode = {.env_index = job.env,
                 .episode_index = s.episodes,
                 .episode_return = s.episode_return,
                 .length_steps = s.episode_length,
                 .truncated = r.truncated,
                 .milestones = emu::reached_milestones(*envs_[static_cast<std::size_t>(job.env)])};
    ++s.episodes;
    reset_env(job.env);
  } else {
    const emu::FrameView f = envs_[static_cast<std::size_t>(job.env)]->frame();
    std::memcpy(s.obs.data(), f.data, obs_bytes_);
  }
}

void AsyncEnvPool::worker_main() {
  Job job;
  while (jobs_.pop(job)) {
    try {
      step_env(job);
    } catch (...) {
      {
        const std::lock_guard lock(failure_mutex_);
        if (!failure_) failure_ = std::current_exception();
      }
      failed_.store(true, std::memory_order_release);
      ready_.close();  // wakes the driver wherever it waits
      jobs_.close();
      return;
    }
    (void)ready_.push(job.env);
  }
}

void AsyncEnvPool::rethrow_failure() const {
  const std::lock_guard lock(failure_mutex_);
  std::rethrow_exception(failure_);
}

void AsyncEnvPool::throw_if_failed() const {
  if (failed_.load(std::memory_order_acquire)) rethrow_failure();
}

void AsyncEnvPool::drain_in_flight() {
  int id = 0;
  for (; in_flight_ > 0; --in_flight_) {
    if (!ready_.pop(id)) rethrow_failure();
    phase_[static_cast<std::size_t>(id)] = Phase::kIdle;
  }
}

void AsyncEnvPool::reset() {
  throw_if_failed();
  drain_in_flight();
  for (int i = 0; i < size(); ++i) {
    auto& s = state_[static_cast<std::size_t>(i)];
    s.episodes = 0;
    s.reward = 0;
    s.done = 0;
    s.truncated = 0;
    s.finished = false;
    reset_env(i);
    phase_[static_cast<std::size_t>(i)] = Phase::kReady;
    (void)ready_.push(i);
  }
  in_flight_ = size();
}

void AsyncEnvPool::send(std::span<const int> actions, std::span<const int> env_ids) {
  throw_if_failed();
  if (actions.size() != env_ids.size()) throw_invalid_argument("async env pool: one action per env id expected");
  for (std::size_t k = 0; k < env_ids.size(); ++k) {
    const int id = env_ids[k];
    if (id < 0 || id >= size())
      throw_invalid_argument("async env pool: env id " + std::to_string(id) + " out of range");
    if (phase_[static_cast<std::size_t>(id)] != Phase::kIdle) {
      throw_invalid_argument("async env pool: env " + std::to_string(id) +
                             " is not idle (sent twice, or not yet returned by recv)");
    }
    if (std::find(env_ids.begin(), env_ids.begin() + static_cast<std::ptrdiff_t>(k), id) !=
        env_ids.begin() + static_cast<std::ptrdiff_t>(k)) {
      throw_invalid_argument("async env pool: env " + std::to_string(id) + " listed twice");
    }
    emu::check_action(envs_[static_cast<std::size_t>(id)]->spec(), actions[k]);
  }
  for (std::size_t k = 0; k < env_ids.size(); ++k) {
    phase_[static_cast<std::size_t>(env_ids[k])] = Phase::kQueued;
    ++in_flight_;
    (void)jobs_.push(Job{env_ids[k], actions[k]});  // capacity N: never full
  }
}

const ReadyBatch& AsyncEnvPool::recv() {
  throw_if_failed();
  if (in_flight_ < options_.batch_size) {
    throw_invalid_argument("async env pool: recv() needs " + std::to_string(options_.batch_size) +
                           " envs sent or ready, " + std::to_string(in_flight_) + " are");
  }
  episodes_.clear();
  for (int k = 0; k < options_.batch_size; ++k) {
    int id = 0;
    if (!ready_.pop(id)) rethrow_failure();
    --in_flight_;
    phase_[static_cast<std::size_t>(id)] = Phase::kIdle;
    const auto& s = state_[static_cast<std::size_t>(id)];
    const auto u = static_cast<std::size_t>(k);
    ids_[u] = id;
    std::memcpy(obs_.data() + u * obs_bytes_, s.obs.data(), obs_bytes_);
    rewards_[u] = s.reward;
    dones_[u] = s.done;
    truncated_[u] = s.truncated;
    if (s.finished) episodes_.push_back(s.episode);
  }
  batch_ = {ids_, obs_, rewards_, dones_, truncated_, episodes_};
  return batch_;
}

}  // namespace xacktr::runtime

// N envs stepped by M worker threads as their actions arrive: EnvPool's asynchronous mode
// (batch_size < num_envs). send() queues (env, action) pairs and returns at once; recv() returns
// the first batch_size envs whose step has finished, in completion order, with their new
// observations gathered into one batch. A slow env (a reset, a busy cartridge frame) then never
// stalls a batch, and every worker stays busy while any env has an action queued.
//
// Usage (one driving thread):
//   AsyncEnvPool pool(std::move(envs), {.threads = 2, .seed = 7, .batch_size = 16});
//   pool.reset();                                   // every env ready with its first observation
//   while (...) {
//     const ReadyBatch& b = pool.recv();             // batch_size envs: ids, obs, rewards, flags
//     pool.send(choose(b.observations), b.env_ids);  // their next actions
//   }
//
// Determinism: env i's k-th episode is reset with episode_seed(seed, i, k) and it steps exactly
// the actions sent to it, in order; so each env's trajectory is independent of the thread count
// and of timing. Only which envs share a batch depends on timing.
// Threading: constructor, reset(), send(), recv() and the destructor from one driving thread.
// Work items travel through two MPMC rings (rings/mpmc_ring.h): jobs (env, action) to the
// workers, ready env ids back. An env's state is written only by the worker that popped its job
// and read by the driver only after popping its id from the ready ring (each ring hand-over is
// a release/acquire pair), so no env is touched by two threads at once.
#pragma once

#include <cstdint>
#include <exception>
#include <memory>
#include <mutex>
#include <span>
#include <thread>
#include <vector>

#include "xacktr/emu/env.h"
#include "xacktr/rings/mpmc_ring.h"
#include "xacktr/runtime/episode_record.h"

namespace xacktr::runtime {

struct AsyncEnvPoolOptions {
  int threads = 1;  // worker threads, 1..256
  std::uint64_t seed = 0;
  int batch_size = 1;  // envs per recv(), 1..num_envs
};

// One recv()'s envs; views valid until the next recv() or reset().
struct ReadyBatch {
  std::span<const int> env_ids;
  std::span<const std::uint8_t> observations;  // batch_size * observation_bytes, in env_ids order
  std::span<const float> rewards;              // of the step just finished (0 after reset)
  std::span<const std::uint8_t> dones;         // 1: that step ended the episode (the obs is the next one's first)
  std::span<const std::uint8_t> truncated;     // 1: ended by a time limit
  std::span<const EpisodeRecord> episodes;     // the episodes those steps ended
};

class AsyncEnvPool {
 public:
  AsyncEnvPool(std::vector<std::unique_ptr<emu::Env>> envs, AsyncEnvPoolOptions options);
  ~AsyncEnvPool();
  AsyncEnvPool(const AsyncEnvPool&) = delete;
  AsyncEnvPool& operator=(const AsyncEnvPool&) = delete;

  [[nodiscard]] int size() const noexcept { return static_cast<int>(envs_.size()); }
  [[nodiscard]] int batch_size() const noexcept { return options_.batch_size; }
  [[nodiscard]] std::size_t observation_bytes() const noexcept { return obs_bytes_; }
  [[nodiscard]] const emu::EnvSpec& spec() const noexcept { return envs_.front()->spec(); }

  // Waits for every env in flight, then starts new episodes everywhere (episode counters from 0)
  // and makes every env ready, in id order.
  void reset();
  // Queues one action per listed env. Each must be idle: returned by recv() and not sent since;
  // else Error(kInvalidArgument) with nothing queued. Actions are checked against the env's.
  void send(std::span<const int> actions, std::span<const int> env_ids);
  // Blocks until batch_size envs are ready and returns them. Error(kInvalidArgument) when fewer
  // than batch_size envs are ready or in flight (it would wait forever). A worker's exception (an
  // env that failed) is rethrown here and by every later call: the pool is then unusable.
  const ReadyBatch& recv();

 private:
  struct Job {
    int env = 0;
    int action = 0;
  };
  struct EnvState {  // written by the worker that steps the env, read by the driver once it is ready
    std::vector<std::uint8_t> obs;
    float reward = 0;
    std::uint8_t done = 0;
    std::uint8_t truncated = 0;
    std::int64_t episodes = 0;
    double episode_return = 0;
    int episode_length = 0;
    bool finished = false;  // `episode` holds the record of the episode this step ended
    EpisodeRecord episode;
  };
  enum class Phase : std::uint8_t { kIdle, kQueued, kReady };

  void worker_main();
  void step_env(const Job& job);
  void reset_env(int i);
  void drain_in_flight();
  [[noreturn]] void rethrow_failure() const;
  void throw_if_failed() const;

  std::vector<std::unique_ptr<emu::Env>> envs_;
  AsyncEnvPoolOptions options_;
  std::size_t obs_bytes_ = 0;
  std::vector<EnvState> state_;
  std::vector<Phase> phase_;  // driver only
  int in_flight_ = 0;         // queued + ready, driver only
  rings::MpmcRing<Job> jobs_;
  rings::MpmcRing<int> ready_;
  mutable std::mutex failure_mutex_;
  std::exception_ptr failure_;       // the first worker exception, under failure_mutex_
  std::atomic<bool> failed_{false};  // set (release) after failure_, before the rings close
  std::vector<std::thread> workers_;
  // The last recv()'s batch.
  std::vector<int> ids_;
  std::vector<std::uint8_t> obs_;
  std::vector<float> rewards_;
  std::vector<std::uint8_t> dones_;
  std::vector<std::uint8_t> truncated_;
  std::vector<EpisodeRecord> episodes_;
  ReadyBatch batch_;
};

}  // namespace xacktr::runtime

// Expert-augmented ACKTR training (paper, Algorithm 1) on N envs with two kinds of threads of
// its own, plus whatever the experience source uses:
//   - the inference thread (the thread that calls run()): asks the ExperienceSource
//     (experience_source.h) for one rollout of T steps per update, acting with its copy of the
//     policy at batch N; the default source, ActorPoolSource, steps in-process envs on actor
//     threads that write observations straight into the rollout;
//   - the learner thread: takes completed rollouts from an SPSC ring, merges an expert
//     minibatch, computes the gradients and the optimizer's update (Learner) and publishes the
//     new parameters through a ParameterChannel; it hands the rollout buffer back through a
//     second SPSC ring.
// Modes, chosen once as the policy lag the run loop allows: kSynchronous — rollout k is acted
// with exactly parameter version k (the paper's synchronous A2C/ACKTR): a run is bit-for-bit
// reproducible from its seed whatever the number of actor threads, and resuming from a
// checkpoint continues bit-for-bit. kPipelined — rollout k is acted with version k-1 or newer
// while the learner works on rollout k-1 (policy lag at most one update), for throughput.
// Threading: construct, run() and the accessors from one thread; stop() from any thread or a
// signal handler (it only stores an atomic flag).
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "xacktr/nn/architecture.h"
#include "xacktr/runtime/communicator.h"
#include "xacktr/runtime/experience_source.h"
#include "xacktr/runtime/expert_source.h"
#include "xacktr/runtime/run_model.h"
#include "xacktr/runtime/train_config.h"
#include "xacktr/runtime/training_log.h"

namespace xacktr::runtime {
namespace detail {
struct TrainerParts;
}  // namespace detail

struct TrainProgress {
  std::int64_t update = 0;
  std::int64_t frames = 0;
  std::int64_t episodes = 0;
  double mean_return = 0;  // last 100 training episodes
  double median_return = 0;
  double frames_per_second = 0;
  bool interrupted = false;  // stop() ended the run before config.total_frames (resume continues it)
};

// Where the time went (seconds of wall time on each thread), for `xacktr train`'s summary and the
// benchmark. The inference thread's parts (acting, inference, waiting) do not overlap; the rest of
// its wall time is bookkeeping (rollout writes, logging, checkpoints, evaluations).
struct TimeBreakdown {
  double acting = 0;               // inference thread: env steps (ExperienceSource::stepping_seconds: waiting
                                   // for the actor threads; with 0 actor threads, stepping the envs itself)
  double inference = 0;            // inference thread: policy forward + action sampling, and the bootstrap values
  double waiting = 0;              // inference thread: waiting for parameters or a free rollout buffer
  double learner = 0;              // learner thread: updates
  double learner_idle = 0;         // learner thread: waiting for rollouts
  double emulation = 0;            // actor threads: stepping the envs (emulation + preprocessing + resets), summed
  std::vector<double> actor_busy;  // the same per stepping share (ExperienceSource::busy_seconds): the inference
                                   // thread's own first when it steps a share (0 actor threads, or synchronous
                                   // mode), which is then also in `acting`; then one per actor thread
  double checkpointing = 0;        // inference thread: writing checkpoints (the periodic ones and the last)
  double evaluating = 0;           // inference thread: periodic and end-of-run evaluations
  double wall = 0;
  std::int64_t shared_forwards = 0;  // updates whose rollout forward was the inference thread's (synchronous)
};

// One runtime-health report, made on the inference thread at every logged update (the cadence of
// the progress rows). Busy fractions and lags cover the interval since the previous report.
struct RingHealth {
  std::string name;
  std::uint32_t depth = 0;  // items queued when sampled
  std::uint32_t capacity = 0;
};
struct ThreadHealth {
  std::string name;
  double busy_fraction = 0;  // share of the interval spent working, 0..1
};
struct HealthReport {
  std::int64_t update = 0;      // the update just logged
  double interval_seconds = 0;  // wall time since the previous report (or the start of run())
  // "rollouts" (full rollouts queued for the learner), "free-rollouts" (buffers back from the
  // learner), "learner-stats" (update reports not yet logged).
  std::vector<RingHealth> rings;
  // "inference" (not blocked on the actor threads, the parameters or a rollout buffer), "learner"
  // (updating), then "actor-0".."actor-{M-1}" (stepping envs).
  std::vector<ThreadHealth> threads;
  std::uint64_t parameter_version = 0;  // newest version the learner has published
  // Over the updates of the interval: (version of the learner's parameters when it took rollout k,
  // which is k) - (version rollout k was acted with, Rollout::policy_version). 0 in synchronous
  // mode, at most 1 in pipelined mode.
  std::uint32_t max_parameter_lag = 0;
  double mean_parameter_lag = 0;
  std::uint32_t ranks = 1;  // processes of a data-parallel run; the threads above are this rank's
};

struct TrainerHooks {
  // Makes one core env (before preprocessing) for env index i; default: emu::make_env(config.env).
  std::function<std::unique_ptr<emu::Env>(int env_index)> make_core_env;
  // Expert minibatches; default: load config.expert_path (none when empty).
  std::unique_ptr<ExpertSource> expert_source;
  // The run's rollouts: a source of config.num_envs envs whose observations are make_core_env's
  // under config.preprocess (else the Trainer throws Error(kInvalidArgument)); it must carry its
  // whole state in save_state for checkpoints. Default: an ActorPoolSource of config.num_envs
  // envs from make_core_env, with expert state resets when the config asks for them.
  std::function<std::unique_ptr<ExperienceSource>(const TrainConfig&)> make_experience_source;
  // Called on the inference thread after every logged update.
  std::function<void(const ProgressRow&)> on_progress;
  // Called on the inference thread after on_progress, with the health of the same update.
  std::function<void(const HealthReport&)> on_health;
  // Called on the inference thread for every finished training episode.
  std::function<void(const EpisodeRecord&)> on_episode;
  // A data-parallel run (communicator.h, docs/scale-out.md): this process's rank; null for one
  // process. Every rank builds a Trainer with the same config and runs it; each holds
  // config.num_envs / ranks envs (and expert_batch / ranks expert samples: both must divide
  // evenly, else Error(kInvalidArgument)), rank 0 alone writes out_dir and evaluates, and every
  // rank ends with the same parameters. make_experience_source then makes the rank's share.
  std::unique_ptr<Communicator> ranks;
  // Synchronous mode: the inference thread's forwards of a rollout (training mode, into the
  // learner's workspace) serve the learner, which then skips its own rollout forward; the
  // parameters come out bit for bit the same either way (tests turn it off to check that).
  bool share_rollout_forward = true;
};

class Trainer {
 public:
  // Builds everything; with resume, loads <out_dir>/checkpoint.xckpt and continues from it.
  // Errors: Error(kInvalidArgument) for a bad config, kBadInput for a damaged checkpoint/dataset.
  Trainer(TrainConfig config, TrainerHooks hooks = {}, bool resume = false);
  ~Trainer();
  Trainer(const Trainer&) = delete;
  Trainer& operator=(const Trainer&) = delete;

  // Trains until config.total_frames or stop(); writes the final checkpoint atomically either way,
  // then (only when the run reached total_frames and evaluations are on) the final evaluation.
  // Returns the progress at the end. A failure inside the run (an evaluation that throws, a
  // checkpoint or log write that fails, an env or learner error) joins every thread, writes a
  // checkpoint when the state is one between updates (never over the previous one with a damaged
  // file: writes are atomic), logs what was kept and rethrows the error.
  TrainProgress run();
  // Request a clean stop (async-signal-safe).
  void stop() noexcept { stop_requested_.store(true, std::memory_order_relaxed); }

  // The current parameters (after run(), or after construction/resume).
  [[nodiscard]] std::span<const float> params() const noexcept;
  [[nodiscard]] const TrainConfig& config() const noexcept { return config_; }
  [[nodiscard]] TimeBreakdown time_breakdown() const noexcept { return breakdown_; }
  [[nodiscard]] std::filesystem::path checkpoint_path() const { return config_.out_dir / "checkpoint.xckpt"; }

  // Writes the checkpoint now (between updates; run() calls it at intervals and at the end).
  // Collective in a data-parallel run.
  void save_checkpoint() const;

 private:
  // out_dir, its stale temp files removed and config.json written (rank 0 only).
  void prepare_run_folder() const;

  TrainConfig config_;
  std::unique_ptr<detail::TrainerParts> impl_;
  bool resuming_ = false;  // constructed from a checkpoint (there is one on disk)
  std::atomic<bool> stop_requested_{false};
  TimeBreakdown breakdown_;
};

}  // namespace xacktr::runtime

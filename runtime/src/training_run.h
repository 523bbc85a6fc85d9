// One call of Trainer::run: the run loop of the paper's Algorithm 1 on the inference thread,
// with the learner on its own thread (LearnerThread). Private to runtime/src.
//
//   until the frame budget or a stop request:
//     acquire parameters of version >= rollout - max_policy_lag   (0: synchronous, 1: pipelined)
//     log the updates finished so far
//     at a checkpoint / evaluation boundary: let the learner catch up, checkpoint, evaluate
//     collect one rollout from the experience source and hand it to the learner
//
// The mode is chosen once, as the policy lag the loop allows; nothing in the loop branches on it.
// Threading: construct and run() on the inference thread; the stop flag may be set from anywhere.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <exception>
#include <optional>

#include "learner_thread.h"
#include "trainer_parts.h"
#include "xacktr/runtime/milestone_log.h"
#include "xacktr/runtime/training_log.h"

namespace xacktr::runtime::detail {

// When the periodic work of a run is due, in updates (computed once, used by the loop and the end).
struct Cadence {
  std::int64_t total_updates = 0;
  std::int64_t log_every = 1;
  std::int64_t checkpoint_every = 1;
  std::int64_t eval_every = 0;  // 0: no evaluations
  [[nodiscard]] bool log_due(std::int64_t u) const { return u % log_every == 0 || u == total_updates; }
  [[nodiscard]] bool checkpoint_due(std::int64_t u) const { return u > 0 && u % checkpoint_every == 0; }
  [[nodiscard]] bool eval_due(std::int64_t u) const { return eval_every > 0 && u > 0 && u % eval_every == 0; }
};

class TrainingRun {
 public:
  // `checkpointed`: update of the checkpoint on disk (-1: none).
  TrainingRun(TrainerParts& parts, const std::atomic<bool>& stop, std::int64_t checkpointed);
  TrainingRun(const TrainingRun&) = delete;
  TrainingRun& operator=(const TrainingRun&) = delete;

  // Trains; fills `breakdown`. Rethrows a failure of either thread after stopping cleanly.
  TrainProgress run(TimeBreakdown& breakdown);

 private:
  using Clock = std::chrono::steady_clock;
  struct HealthMeter {  // interval bookkeeping of the health reports
    Clock::time_point last;
    std::vector<double> actor_busy;  // ExperienceSource::busy_seconds() at `last`
    std::int64_t learner_busy_ns = 0;
    double inference_blocked = 0;  // seconds, at `last`
    std::uint32_t max_lag = 0;     // since `last`
    std::uint64_t lag_sum = 0;
    std::uint64_t lag_count = 0;
  };

  void loop();
  void acquire_parameters(std::int64_t version);
  void periodic_work();
  void drain(std::int64_t target);
  void log_update();
  void record_milestones(const EpisodeRecord& e);
  void report_health();
  void evaluate();  // evaluate_and_log(), timed
  void evaluate_and_log();
  void checkpoint();
  [[noreturn]] void stop_on_failure(const std::exception_ptr& learner_failure);
  void fill_breakdown(TimeBreakdown& breakdown) const;
  [[nodiscard]] double stepping_blocked(const std::vector<double>& busy) const;
  [[nodiscard]] bool driver_share(const std::vector<double>& busy) const;

  TrainerParts& m_;
  const TrainConfig& config_;
  const std::atomic<bool>& stop_;
  const Clock::time_point start_;
  const std::int64_t start_frames_;
  const std::int64_t per_update_;
  const std::int64_t max_policy_lag_;
  // Synchronous runs: the inference thread forwards the rollout into the learner's workspace
  // as it acts (Rollout::forward_in_learner), and the learner skips its own forward.
  const bool shared_forward_;
  const Cadence cadence_;
  const std::uint64_t content_hash_;  // of the training envs' game, which evaluations must match
  const bool tty_;
  const std::vector<double> actor_busy_at_start_;
  const double stepping_at_start_;
  const double inference_at_start_;
  const bool writer_;                       // rank 0: logs, prints, evaluates (TrainerParts::writes_files)
  std::optional<TrainingLog> log_;          // the writer's only
  std::optional<MilestoneLog> milestones_;  // the writer's only, when the env declares milestones
  LearnerThread learner_;
  HealthMeter meter_;
  std::int64_t pushed_ = 0;           // rollouts handed to the learner
  std::int64_t checkpointed_ = -1;    // update of the newest checkpoint on disk
  double waiting_ = 0;                // seconds waiting for parameters or a free buffer
  double checkpointing_ = 0;          // seconds in checkpoint()
  double evaluating_ = 0;             // seconds in evaluate()
  std::int64_t shared_forwards_ = 0;  // TimeBreakdown::shared_forwards
  bool between_rollouts_ = true;      // false while a rollout is half collected
  bool goal_reached_ = false;         // an evaluation reached stop_at_eval_mean (the writer's; agreed on)
  std::exception_ptr failure_;        // the first exception of the loop
};

}  // namespace xacktr::runtime::detail

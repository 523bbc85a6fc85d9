// The trainer's learner thread and the rings between it and the inference thread. Private to
// runtime/src (training_run.cpp).
//
// Two rollout buffers circulate: the inference thread takes a free one (take_free_buffer), fills
// it and hands it over (hand_over); the learner thread merges an expert minibatch, updates,
// publishes parameter version index+1 through the ParameterChannel, reports the update
// (next_outcome) and frees the buffer. A failure on the learner thread (an exception from the
// update) closes every ring and the channel, so the inference thread wakes wherever it waits;
// finish() joins and returns that failure for the trainer to rethrow.
// Threading: construction, every member function and destruction on the inference thread;
// busy_ns() and ring_health() also from any thread.
#pragma once

#include <array>
#include <chrono>
#include <exception>
#include <thread>
#include <vector>

#include "busy_clock.h"
#include "xacktr/rings/spsc_ring.h"
#include "xacktr/runtime/expert_source.h"
#include "xacktr/runtime/learner.h"
#include "xacktr/runtime/parameter_channel.h"
#include "xacktr/runtime/trainer.h"

namespace xacktr::runtime::detail {

// What the learner thread reports per update.
struct UpdateOutcome {
  LearnerStats stats;
  std::uint32_t policy_lag = 0;  // learner's version (= rollout index) - the rollout's policy_version
};

// The expert side of every update: `source` null for none. The Rng and batch belong to the
// learner thread while it runs.
struct ExpertFeed {
  ExpertSource* source = nullptr;
  std::size_t batch = 0;
  Rng* rng = nullptr;
  expert::ExpertBatch* scratch = nullptr;
};

class LearnerThread {
 public:
  // Starts the thread; both buffers are free. `origin`: the start of the health intervals.
  LearnerThread(std::array<Rollout, 2>& rollouts, Learner& learner, ParameterChannel& channel, ExpertFeed expert,
                std::chrono::steady_clock::time_point origin);
  ~LearnerThread();  // finish() if not yet
  LearnerThread(const LearnerThread&) = delete;
  LearnerThread& operator=(const LearnerThread&) = delete;

  // Blocks for a free rollout buffer; false when the learner failed.
  [[nodiscard]] bool take_free_buffer(int& index);
  // Hands a filled buffer to the learner (its r.index must be the next update).
  void hand_over(int index);
  // Blocks for the report of the next update; false when the learner failed.
  [[nodiscard]] bool next_outcome(UpdateOutcome& out);

  // Closes the rollout ring, joins the thread and returns its failure (null when none). Updates
  // already handed over are finished first; their reports stay readable with next_outcome().
  std::exception_ptr finish();

  [[nodiscard]] std::int64_t busy_ns() const noexcept { return clock_.busy_ns(); }
  // Seconds the thread waited for rollouts; exact after finish().
  [[nodiscard]] double idle_seconds() const noexcept { return idle_seconds_; }
  // "rollouts" (full, queued for the learner), "free-rollouts", "learner-stats" (reports not yet read).
  [[nodiscard]] std::vector<RingHealth> ring_health() const;

 private:
  void main_loop();
  void update(Rollout& r);

  std::array<Rollout, 2>& rollouts_;
  Learner& learner_;
  ParameterChannel& channel_;
  ExpertFeed expert_;
  rings::SpscRing<int> full_{2};
  rings::SpscRing<int> free_{2};
  rings::SpscRing<UpdateOutcome> outcomes_{64};
  BusyClock clock_;
  double idle_seconds_ = 0;  // written by the learner thread until the join
  std::exception_ptr failure_;
  std::thread thread_;
};

}  // namespace xacktr::runtime::detail

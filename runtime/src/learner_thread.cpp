#include "learner_thread.h"

#include "wall_clock.h"
#include "xacktr/core/error.h"

namespace xacktr::runtime::detail {

LearnerThread::LearnerThread(std::array<Rollout, 2>& rollouts, Learner& learner, ParameterChannel& channel,
                             ExpertFeed expert, std::chrono::steady_clock::time_point origin)
    : rollouts_(rollouts), learner_(learner), channel_(channel), expert_(expert), clock_(origin) {
  (void)free_.try_push(0);
  (void)free_.try_push(1);
  thread_ = std::thread([this] { main_loop(); });
}

LearnerThread::~LearnerThread() {
  if (thread_.joinable()) (void)finish();
}

bool LearnerThread::take_free_buffer(int& index) { return free_.pop(index); }

void LearnerThread::hand_over(int index) { (void)full_.push(index); }

bool LearnerThread::next_outcome(UpdateOutcome& out) { return outcomes_.pop(out); }

std::exception_ptr LearnerThread::finish() {
  full_.close();
  if (thread_.joinable()) thread_.join();
  return failure_;
}

std::vector<RingHealth> LearnerThread::ring_health() const {
  auto ring = [](std::string name, const auto& q) {
    return RingHealth{std::move(name), static_cast<std::uint32_t>(q.size_approx()),
                      static_cast<std::uint32_t>(q.capacity())};
  };
  return {ring("rollouts", full_), ring("free-rollouts", free_), ring("learner-stats", outcomes_)};
}

void LearnerThread::main_loop() {
  try {
    int index = 0;
    auto idle_from = std::chrono::steady_clock::now();
    while (full_.pop(index)) {
      idle_seconds_ += seconds_since(idle_from);
      update(rollouts_[static_cast<std::size_t>(index)]);
      (void)free_.push(index);
      idle_from = std::chrono::steady_clock::now();
    }
  } catch (...) {
    failure_ = std::current_exception();
    outcomes_.close();
    free_.close();
    channel_.close();
  }
}

void LearnerThread::update(Rollout& r) {
  clock_.begin();
  // The learner's parameters are version r.index now (it has applied updates 0..index-1).
  const auto version = static_cast<std::uint64_t>(r.index);
  const std::uint32_t lag = version > r.policy_version ? static_cast<std::uint32_t>(version - r.policy_version) : 0;
  if (r.forward_in_learner && version != r.policy_version) {
    throw Error(ErrorKind::kInternal, "learner: rollout " + std::to_string(r.index) + " was forwarded with version " +
                                          std::to_string(r.policy_version) + " of the parameters, not " +
                                          std::to_string(version));
  }
  const expert::ExpertBatch* batch = nullptr;
  if (expert_.source != nullptr) {
    expert_.source->next(expert_.batch, *expert_.rng, *expert_.scratch);
    batch = expert_.scratch;
  }
  UpdateOutcome outcome{learner_.update(r, batch), lag};
  // Ended before the publication, so a report made after fetching this version counts all of it.
  clock_.end();
  channel_.publish(learner_.params(), version + 1);
  (void)outcomes_.push(std::move(outcome));
}

}  // namespace xacktr::runtime::detail

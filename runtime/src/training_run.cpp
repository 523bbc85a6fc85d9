#include "training_run.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <string>

#include "wall_clock.h"
#include "xacktr/core/log.h"
#include "xacktr/runtime/evaluate.h"

namespace xacktr::runtime::detail {
namespace {

// What a failed run leaves behind, for its last message.
std::string kept_checkpoint(std::int64_t checkpointed_update) {
  return checkpointed_update >= 0 ? "the checkpoint of update " + std::to_string(checkpointed_update) + " is kept"
                                  : "no checkpoint was written";
}

double busy_share(double busy_seconds, double interval_seconds) {
  if (!(interval_seconds > 0)) return 0.0;
  return std::clamp(busy_seconds / interval_seconds, 0.0, 1.0);
}

// The milestone log of a run whose env declares milestones (the writer's only).
std::optional<MilestoneLog> milestone_log(const TrainerParts& parts, bool writer) {
  if (!writer || parts.milestone_names.empty()) return std::nullopt;
  return std::optional<MilestoneLog>(std::in_place, parts.config.out_dir, parts.milestone_names, parts.book.update);
}

Cadence cadence_of(const TrainConfig& c) {
  const std::int64_t per_update = c.frames_per_update();
  return {.total_updates = (c.total_frames + per_update - 1) / per_update,
          .log_every = c.log_interval_updates,
          .checkpoint_every = c.checkpoint_interval_updates,
          .eval_every = c.eval_interval_updates};
}

ExpertFeed expert_feed(TrainerParts& m) {
  if (!m.hooks.expert_source || !(m.config.expert_coef > 0.0F)) return {};
  return {.source = m.hooks.expert_source.get(),
          .batch = static_cast<std::size_t>(rank_share(m.config.expert_batch, m.ranks.get())),  // this rank's share
          .rng = &m.book.expert_rng,
          .scratch = &m.expert_batch};
}

}  // namespace

TrainingRun::TrainingRun(TrainerParts& parts, const std::atomic<bool>& stop, std::int64_t checkpointed)
    : m_(parts),
      config_(parts.config),
      stop_(stop),
      start_(Clock::now()),
      start_frames_(parts.book.frames),
      per_update_(parts.config.frames_per_update()),
      max_policy_lag_(parts.config.mode == TrainMode::kPipelined ? 1 : 0),
      shared_forward_(parts.config.mode == TrainMode::kSynchronous && parts.hooks.share_rollout_forward),
      cadence_(cadence_of(parts.config)),
      content_hash_(parts.source->content_hash()),
      tty_(parts.config.progress_bar && parts.writes_files() && ::isatty(STDOUT_FILENO) != 0),
      actor_busy_at_start_(parts.source->busy_seconds()),
      stepping_at_start_(parts.source->stepping_seconds()),
      inference_at_start_(parts.policy->seconds()),
      writer_(parts.writes_files()),
      log_(writer_ ? std::optional<TrainingLog>(std::in_place, parts.config.out_dir, parts.book.update) : std::nullopt),
      milestones_(milestone_log(parts, writer_)),
      learner_(parts.rollouts, *parts.learner, *parts.channel, expert_feed(parts), start_),
      meter_{.last = start_, .actor_busy = actor_busy_at_start_},
      pushed_(parts.book.update),
      checkpointed_(checkpointed) {
  // A run resumed after its goal was reached (its final evaluation, say, was cut short) ends at once.
  if (writer_ && config_.stop_at_eval_mean > 0.0) {
    const std::vector<EvalRow> evals = read_eval_csv(config_.out_dir / "eval.csv");
    goal_reached_ = !evals.empty() && evals.back().mean_return >= config_.stop_at_eval_mean;
  }
}

TrainProgress TrainingRun::run(TimeBreakdown& breakdown) {
  try {
    loop();
  } catch (...) {
    failure_ = std::current_exception();
  }
  const auto wait_from = Clock::now();
  std::exception_ptr learner_failure = learner_.finish();
  waiting_ += seconds_since(wait_from);
  if (learner_failure || failure_) stop_on_failure(learner_failure);
  drain(pushed_);
  if (tty_) std::printf("\n");
  checkpoint();
  const bool interrupted = pushed_ < cadence_.total_updates && !goal_reached_;
  if (writer_ && config_.eval_interval_updates > 0 && !interrupted && !goal_reached_ &&
      log_->last_eval_update() != m_.book.update) {
    evaluate();
  }
  fill_breakdown(breakdown);
  const Summary sum = summarize({m_.book.recent_returns.begin(), m_.book.recent_returns.end()});
  return {.update = m_.book.update,
          .frames = m_.book.frames,
          .episodes = m_.book.episodes,
          .mean_return = sum.mean,
          .median_return = sum.median,
          .frames_per_second = static_cast<double>(m_.book.frames - start_frames_) / std::max(1e-9, breakdown.wall),
          .interrupted = interrupted};
}

// The inference thread counts as waiting from the moment it hands a rollout over: the hand-over
// wakes the learner, which may take this thread's core before it could read the clock again, and
// that time is the learner's (so the synchronous busy shares never overlap).
void TrainingRun::loop() {
  auto record = [this](const EpisodeRecord& e) {
    ++m_.book.episodes;
    m_.book.recent_returns.push_back(e.episode_return);
    if (m_.book.recent_returns.size() > kReturnWindow) m_.book.recent_returns.pop_front();
    if (milestones_ && e.milestones != 0) record_milestones(e);
    if (m_.hooks.on_episode) m_.hooks.on_episode(e);
  };
  auto wait_from = Clock::now();
  // Every rank stops at the same update: a stop asked for on any of them, or the writer's goal, is
  // agreed on first (and then whether it was the goal, so that every rank ends as finished).
  while (pushed_ < cadence_.total_updates) {
    if (m_.ranks->any(stop_.load(std::memory_order_relaxed) || goal_reached_)) {
      goal_reached_ = m_.ranks->any(goal_reached_);
      break;
    }
    const std::int64_t need = std::max<std::int64_t>(0, pushed_ - max_policy_lag_);
    acquire_parameters(need);
    int index = 0;
    if (!learner_.take_free_buffer(index)) break;
    waiting_ += seconds_since(wait_from);
    drain(need);  // every update before `need` is finished: log them
    periodic_work();

    Rollout& r = m_.rollouts[static_cast<std::size_t>(index)];
    r.index = pushed_;
    r.policy_version = m_.policy->version();
    between_rollouts_ = false;
    m_.policy->record_into(shared_forward_ ? &m_.learner->rollout_workspace() : nullptr);
    m_.source->collect(r, *m_.policy, pushed_ * per_update_, record);
    r.forward_in_learner = shared_forward_ && m_.policy->recorded_parts() == r.steps;
    wait_from = Clock::now();
    learner_.hand_over(index);
    ++pushed_;
    between_rollouts_ = true;
  }
  waiting_ += seconds_since(wait_from);
}

// The episode ended while the rollout of update pushed_ + 1 was collected.
void TrainingRun::record_milestones(const EpisodeRecord& e) {
  for (const auto& row : milestones_->record(e.milestones, pushed_ + 1, e.frames, m_.book.episodes, e.episode_return)) {
    std::printf("%sfirst %s at %s frames (update %lld, episode %lld, return %g)\n", tty_ ? "\n" : "",
                row.milestone.c_str(), format_count(static_cast<double>(row.frames)).c_str(),
                static_cast<long long>(row.update), static_cast<long long>(row.episodes), row.episode_return);
  }
}

void TrainingRun::acquire_parameters(std::int64_t version) {
  m_.policy->fetch(*m_.channel, static_cast<std::uint64_t>(version));
  m_.policy->fetch_newest(*m_.channel);  // a no-op without policy lag: nothing newer exists yet
}

// Checkpoints and evaluations happen between updates, with every handed-over rollout learned
// (with policy lag the learner may still be one update behind: wait for it).
void TrainingRun::periodic_work() {
  const bool checkpoint_due = cadence_.checkpoint_due(pushed_);
  const bool eval_due = cadence_.eval_due(pushed_);
  if (!checkpoint_due && !eval_due) return;
  if (m_.book.update < pushed_) {
    const auto wait_from = Clock::now();
    m_.policy->fetch(*m_.channel, static_cast<std::uint64_t>(pushed_));
    waiting_ += seconds_since(wait_from);
    drain(pushed_);
  }
  if (m_.book.update != pushed_) return;  // the learner failed: run() reports it
  if (checkpoint_due) checkpoint();
  if (eval_due && writer_ && m_.book.update != log_->last_eval_update()) evaluate();
}

// Consumes the learner's reports up to update `target` (blocking: the caller knows they are
// coming), logging at the configured interval.
void TrainingRun::drain(std::int64_t target) {
  UpdateOutcome outcome;
  while (m_.book.update < target && learner_.next_outcome(outcome)) {
    m_.last_stats = std::move(outcome.stats);
    meter_.max_lag = std::max(meter_.max_lag, outcome.policy_lag);
    meter_.lag_sum += outcome.policy_lag;
    ++meter_.lag_count;
    if (m_.last_stats.forward_reused) ++shared_forwards_;
    ++m_.book.update;
    m_.book.frames += per_update_;
    if (m_.last_stats.report.kind == StepReport::Kind::kSkipped) {
      log_warn("update " + std::to_string(m_.book.update) + " skipped: " + m_.last_stats.report.skip_reason);
    }
    if (cadence_.log_due(m_.book.update)) log_update();
  }
}

void TrainingRun::log_update() {
  const Summary sum = summarize({m_.book.recent_returns.begin(), m_.book.recent_returns.end()});
  const double secs = seconds_since(start_);
  const LearnerStats& s = m_.last_stats;
  const ProgressRow row{.update = m_.book.update,
                        .frames = m_.book.frames,
                        .seconds = secs,
                        .frames_per_second = static_cast<double>(m_.book.frames - start_frames_) / std::max(1e-9, secs),
                        .episodes = m_.book.episodes,
                        .mean_return = sum.mean,
                        .median_return = sum.median,
                        .policy_loss = s.policy_loss,
                        .value_loss = s.value_loss,
                        .entropy = s.entropy,
                        .expert_loss = s.expert_loss,
                        .step_scale = s.report.step_scale,
                        .learning_rate = s.report.learning_rate};
  if (m_.hooks.on_progress) m_.hooks.on_progress(row);
  if (m_.hooks.on_health) report_health();
  if (!writer_) return;
  log_->write(row);
  const double fraction =
      static_cast<double>(m_.book.update) / static_cast<double>(std::max<std::int64_t>(1, cadence_.total_updates));
  const double eta = row.frames_per_second > 0
                         ? static_cast<double>(config_.total_frames - m_.book.frames) / row.frames_per_second
                         : -1;
  std::printf("%s%s%s", tty_ ? "\r" : "", progress_line(row, fraction, eta).c_str(), tty_ ? "" : "\n");
  std::fflush(stdout);
}

// Blocked time of the inference thread so far: waiting for parameters or a buffer, and (with
// stepping threads) for the envs' steps, less the share it stepped itself; `busy` is the source's
// busy_seconds() now.
double TrainingRun::stepping_blocked(const std::vector<double>& busy) const {
  if (m_.source->threads() == 0) return waiting_;
  const double stepping = m_.source->stepping_seconds() - stepping_at_start_;
  const double own = driver_share(busy) ? busy[0] - actor_busy_at_start_[0] : 0.0;
  return waiting_ + std::max(0.0, stepping - own);
}

// Whether busy_seconds() starts with the driving (inference) thread's own share.
bool TrainingRun::driver_share(const std::vector<double>& busy) const {
  return busy.size() > static_cast<std::size_t>(m_.source->threads());
}

void TrainingRun::report_health() {
  const auto now = Clock::now();
  const double interval = std::chrono::duration<double>(now - meter_.last).count();
  HealthReport h;
  h.update = m_.book.update;
  h.interval_seconds = interval;
  h.rings = learner_.ring_health();
  const std::vector<double> actor_busy = m_.source->busy_seconds();
  const double blocked = stepping_blocked(actor_busy);
  h.threads.push_back({"inference", busy_share(interval - (blocked - meter_.inference_blocked), interval)});
  const std::int64_t learner_busy_ns = learner_.busy_ns();
  h.threads.push_back(
      {"learner", busy_share(static_cast<double>(learner_busy_ns - meter_.learner_busy_ns) * 1e-9, interval)});
  // Actors last: a consumer that cuts a long list (the DDS sample keeps 64) loses actors only.
  const std::size_t first_actor = driver_share(actor_busy) ? 1 : 0;  // the inference thread's share is its own
  for (int t = 0; t < m_.source->threads(); ++t) {
    const auto u = static_cast<std::size_t>(t) + first_actor;
    h.threads.push_back({"actor-" + std::to_string(t), busy_share(actor_busy[u] - meter_.actor_busy[u], interval)});
  }
  h.parameter_version = m_.channel->version();
  h.ranks = static_cast<std::uint32_t>(m_.ranks->size());
  h.max_parameter_lag = meter_.max_lag;
  h.mean_parameter_lag =
      meter_.lag_count > 0 ? static_cast<double>(meter_.lag_sum) / static_cast<double>(meter_.lag_count) : 0.0;
  meter_ = {.last = now, .actor_busy = actor_busy, .learner_busy_ns = learner_busy_ns, .inference_blocked = blocked};
  m_.hooks.on_health(h);
}

void TrainingRun::evaluate() {
  const auto from = Clock::now();
  evaluate_and_log();
  evaluating_ += seconds_since(from);
}

// Evaluation envs are made afresh, so they re-read the level or cartridge from disk: one whose
// content differs from the training envs' (the file was edited mid-run) skips the evaluation
// with a warning instead of logging returns of another game.
void TrainingRun::evaluate_and_log() {
  std::unique_ptr<emu::Env> first = m_.make_env(0);
  if (first->content_hash() != content_hash_) {
    log_warn("evaluation at update " + std::to_string(m_.book.update) + " skipped: " + config_.env +
             " now runs other content than this run trained on (the level or cartridge changed on disk)");
    return;
  }
  const EvalResult e = evaluate_policy(
      m_.learner->network(), [&](int i) { return i == 0 && first ? std::move(first) : m_.make_env(0); },
      {.episodes = config_.eval_episodes, .seed = config_.seed ^ static_cast<std::uint64_t>(m_.book.update)});
  log_->write(EvalRow{m_.book.update, m_.book.frames, config_.eval_episodes, e.mean_return, e.median_return});
  std::printf("%seval at update %lld: mean %.3f median %.3f over %d episodes\n", tty_ ? "\n" : "",
              static_cast<long long>(m_.book.update), e.mean_return, e.median_return, config_.eval_episodes);
  if (const std::string m = milestones_text(e); !m.empty()) std::printf("  milestones: %s\n", m.c_str());
  if (config_.stop_at_eval_mean > 0.0 && e.mean_return >= config_.stop_at_eval_mean) {
    goal_reached_ = true;
    std::printf("goal reached: evaluation mean %.3f >= stop_at_eval_mean %g at %lld frames: the run ends\n",
                e.mean_return, config_.stop_at_eval_mean, static_cast<long long>(m_.book.frames));
  }
}

void TrainingRun::checkpoint() {
  const auto from = Clock::now();
  m_.save_checkpoint();
  checkpointed_ = m_.book.update;
  checkpointing_ += seconds_since(from);
}

// The state is a consistent one between updates only if no rollout was half collected: then the
// updates done since the last checkpoint are saved (atomically: a failing write leaves the
// previous checkpoint as it was). A learner failure leaves the learner mid-update: nothing saved.
void TrainingRun::stop_on_failure(const std::exception_ptr& learner_failure) {
  if (learner_failure) {
    log_error("training stopped: the learner failed after update " + std::to_string(m_.book.update) + " (" +
              kept_checkpoint(checkpointed_) + ")");
    std::rethrow_exception(learner_failure);
  }
  std::string kept = kept_checkpoint(checkpointed_);
  // A checkpoint is collective: with other ranks it could wait forever for one that went on.
  if (between_rollouts_ && m_.ranks->size() == 1) {
    try {
      drain(pushed_);
      checkpoint();
      kept = "checkpoint written at update " + std::to_string(m_.book.update);
    } catch (const std::exception& e) {
      log_error(std::string("could not write a checkpoint after the failure: ") + e.what());
    }
  }
  if (tty_) std::printf("\n");
  log_error("training stopped by an error at update " + std::to_string(m_.book.update) + " (" + kept + ")");
  std::rethrow_exception(failure_);
}

void TrainingRun::fill_breakdown(TimeBreakdown& t) const {
  t.wall = seconds_since(start_);
  t.acting = m_.source->stepping_seconds() - stepping_at_start_;
  t.inference = m_.policy->seconds() - inference_at_start_;
  t.waiting = waiting_;
  t.checkpointing = checkpointing_;
  t.evaluating = evaluating_;
  t.learner = static_cast<double>(learner_.busy_ns()) * 1e-9;
  t.learner_idle = learner_.idle_seconds();
  t.shared_forwards = shared_forwards_;
  t.actor_busy = m_.source->busy_seconds();
  t.emulation = 0;
  for (std::size_t i = 0; i < t.actor_busy.size(); ++i) {
    t.actor_busy[i] -= actor_busy_at_start_[i];
    t.emulation += t.actor_busy[i];
  }
}

}  // namespace xacktr::runtime::detail

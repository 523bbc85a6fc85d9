#include "xacktr/runtime/trainer.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <deque>
#include <exception>
#include <string>
#include <thread>

#include "busy_clock.h"
#include "train_checkpoint.h"
#include "wall_clock.h"
#include "xacktr/core/error.h"
#include "xacktr/core/file_io.h"
#include "xacktr/core/log.h"
#include "xacktr/emu/registry.h"
#include "xacktr/expert/dataset_io.h"
#include "xacktr/expert/state_reset.h"
#include "xacktr/nn/losses.h"
#include "xacktr/runtime/actor_pool.h"
#include "xacktr/runtime/evaluate.h"
#include "xacktr/runtime/learner.h"
#include "xacktr/runtime/parameter_channel.h"
#include "xacktr/runtime/spsc_ring.h"

namespace xacktr::runtime {
namespace {

using Clock = std::chrono::steady_clock;
using detail::seconds_since;

// What the learner thread reports per update.
struct UpdateOutcome {
  LearnerStats stats;
  std::uint32_t policy_lag = 0;  // learner's version (= rollout index) - the rollout's policy_version
};

// Interval bookkeeping of the health reports; inference thread only.
struct HealthMeter {
  Clock::time_point last;
  std::vector<double> actor_busy;  // ActorPool::busy_seconds() at `last`
  std::int64_t learner_busy_ns = 0;
  double inference_blocked = 0;  // seconds, at `last`
  std::uint32_t max_lag = 0;     // since `last`
  std::uint64_t lag_sum = 0;
  std::uint64_t lag_count = 0;
};

// Env i of a run: the hooks' core env (tests) or the config's, under the run's preprocessing.
std::unique_ptr<emu::Env> make_agent_env(const TrainerHooks& hooks, const TrainConfig& config, int i) {
  auto core = hooks.make_core_env ? hooks.make_core_env(i) : emu::make_env(config.env);
  return emu::make_preprocessed(std::move(core), config.preprocess);
}

// The paper's network on `probe`'s (preprocessed) observations: frame_stack planes of height x width.
nn::Architecture run_architecture(const emu::Env& probe, const TrainConfig& config) {
  const auto& frame = probe.spec().frame;
  nn::Architecture arch = nn::Architecture::paper(static_cast<int>(probe.spec().action_names.size()));
  arch.in_channels = frame.channels;
  arch.in_height = frame.height;
  arch.in_width = frame.width;
  arch.fc_units = config.fc_units;
  return arch;
}

// What a failed run leaves behind, for its last message.
std::string kept_checkpoint(std::int64_t checkpointed_update) {
  return checkpointed_update >= 0 ? "the checkpoint of update " + std::to_string(checkpointed_update) + " is kept"
                                  : "no checkpoint was written";
}

double busy_share(double busy_seconds, double interval_seconds) {
  if (!(interval_seconds > 0)) return 0.0;
  return std::clamp(busy_seconds / interval_seconds, 0.0, 1.0);
}

}  // namespace

struct Trainer::Impl {
  TrainConfig config;
  TrainerHooks hooks;
  nn::Architecture arch;
  std::unique_ptr<ActorPool> pool;
  std::shared_ptr<const expert::ExpertStateResetter> resetter;

  nn::Network inference_net;
  std::unique_ptr<nn::Workspace> inference_ws;
  std::vector<float> inference_params;
  std::uint64_t inference_version = 0;

  std::unique_ptr<Learner> learner;
  expert::ExpertBatch expert_batch;

  std::array<Rollout, 2> rollouts;
  std::unique_ptr<ParameterChannel> channel;

  // Counters, recent returns and the action, expert and reset RNGs: what the checkpoint carries
  // besides the learner and the envs.
  detail::RunBook book;
  LearnerStats last_stats;

  // Inference-thread time accounting (TimeBreakdown), seconds.
  double acting_seconds = 0;
  double inference_seconds = 0;

  explicit Impl(const TrainConfig& c, TrainerHooks h, const nn::Architecture& a)
      : config(c), hooks(std::move(h)), arch(a), inference_net(a) {
    book.action_rng = Rng(c.seed ^ 0xAC7ULL);
    book.expert_rng = Rng(c.seed ^ 0xE4BE27ULL);
  }

  std::unique_ptr<emu::Env> make_env(int i) const { return make_agent_env(hooks, config, i); }

  void record_episode(const EpisodeRecord& e) {
    ++book.episodes;
    book.recent_returns.push_back(e.episode_return);
    if (book.recent_returns.size() > detail::kReturnWindow) book.recent_returns.pop_front();
    if (hooks.on_episode) hooks.on_episode(e);
  }

  // Runs the policy on a batch of observations (one per env) and writes V into `values`; with
  // `actions`, also samples one action per env (the bootstrap forward samples none).
  void run_policy(std::span<const std::uint8_t> obs, std::span<float> values, std::span<std::int32_t> actions = {}) {
    const auto from = Clock::now();
    inference_net.forward(*inference_ws, obs, pool->size());
    if (!actions.empty()) nn::sample_actions<float>(inference_ws->logits(), book.action_rng, actions);
    const auto v = inference_ws->values();
    std::copy(v.begin(), v.end(), values.begin());
    inference_seconds += seconds_since(from);
  }

  void fetch_params(std::uint64_t at_least) {
    while (inference_version < at_least) {
      if (!channel->wait_for_version(at_least)) return;  // closed
      if (channel->try_fetch(inference_params, inference_version)) inference_net.set_params(inference_params);
    }
  }

  void fetch_newest() {
    if (channel->try_fetch(inference_params, inference_version)) inference_net.set_params(inference_params);
  }

  // Acts T steps into `r`. The actor threads write each step's observations straight into the
  // rollout's slot t+1; only slot 0 is copied, once per rollout, from the pool's own buffer, where
  // the last step of the previous rollout (whose buffer the learner may still be reading) left it.
  void collect_rollout(Rollout& r, std::vector<int>& step_actions) {
    const int n = pool->size();
    const auto nn_ = static_cast<std::size_t>(n);
    const std::size_t batch_bytes = nn_ * r.obs_bytes;
    const std::int64_t per_step_frames = static_cast<std::int64_t>(n) * config.preprocess.frame_skip;
    const std::int64_t per_rollout_frames = per_step_frames * r.steps;
    std::vector<std::int32_t> actions(nn_);
    std::vector<float> values(nn_);
    auto slot = [&](int t) {
      return std::span<std::uint8_t>(r.obs.data() + static_cast<std::size_t>(t) * batch_bytes, batch_bytes);
    };
    std::copy(pool->observations().begin(), pool->observations().end(), slot(0).begin());
    for (int t = 0; t < r.steps; ++t) {
      const auto base = static_cast<std::size_t>(t) * nn_;
      run_policy(slot(t), values, actions);
      for (std::size_t i = 0; i < nn_; ++i) {
        r.actions[base + i] = actions[i];
        r.values[base + i] = values[i];
        step_actions[i] = actions[i];
      }
      const auto step_from = Clock::now();
      if (t + 1 < r.steps) {
        pool->step(step_actions, slot(t + 1));
      } else {
        pool->step(step_actions);
      }
      acting_seconds += seconds_since(step_from);
      for (std::size_t i = 0; i < nn_; ++i) {
        const float reward = pool->rewards()[i];
        r.rewards[base + i] = config.clip_rewards ? expert::reward_sign(reward) : reward;
        r.dones[base + i] = pool->dones()[i];
      }
      // The run's frame counter after this step: every env has acted t+1 steps of rollout r.
      const std::int64_t frames_now = r.index * per_rollout_frames + (t + 1) * per_step_frames;
      for (auto& e : pool->take_finished_episodes()) {
        e.frames = frames_now;
        record_episode(e);
      }
    }
    run_policy(pool->observations(), r.bootstrap_values);
  }
};

Trainer::Trainer(TrainConfig config, TrainerHooks hooks, bool resume) : config_(std::move(config)), resuming_(resume) {
  config_.validate();
  const auto probe = make_agent_env(hooks, config_, 0);
  const auto& frame = probe->spec().frame;
  if (frame.layout != emu::PixelLayout::kPlanar && frame.channels != 1) {
    throw_invalid_argument("training needs a grayscale (stacked) observation");
  }
  const nn::Architecture arch = run_architecture(*probe, config_);
  // A damaged or foreign checkpoint is refused before the envs, the dataset and the learner exist.
  if (resume) detail::check_run_state(checkpoint_path(), arch);
  impl_ = std::make_unique<Impl>(config_, std::move(hooks), arch);
  Impl& m = *impl_;

  std::shared_ptr<const expert::ExpertSampler> sampler;
  if (!m.hooks.expert_source && !config_.expert_path.empty()) {
    const auto dataset = expert::read_dataset(config_.expert_path);
    sampler = std::make_shared<expert::ExpertSampler>(
        dataset, expert::SamplerOptions{.gamma = config_.gamma, .clip_rewards = config_.clip_rewards},
        config_.expert_path);
    if (sampler->observation_spec().bytes() != frame.bytes()) {
      throw_bad_input(config_.expert_path, "expert observations do not match this run's preprocessing");
    }
    m.hooks.expert_source = std::make_unique<SamplerExpertSource>(sampler);
    if (config_.expert_state_resets) {
      m.resetter =
          std::make_shared<expert::ExpertStateResetter>(dataset, expert::StateResetOptions{}, config_.expert_path);
    }
  }

  std::vector<std::unique_ptr<emu::Env>> envs;
  envs.reserve(static_cast<std::size_t>(config_.num_envs));
  for (int i = 0; i < config_.num_envs; ++i) envs.push_back(m.make_env(i));
  ActorPoolOptions pool_options{.threads = config_.actor_threads, .seed = config_.seed};
  if (m.resetter) {
    for (int i = 0; i < config_.num_envs; ++i) m.book.reset_rngs.emplace_back(episode_seed(config_.seed, i, -1));
    const float p = config_.expert_reset_probability;
    pool_options.reset_fn = [&m, p](int i, emu::Env& env, std::uint64_t seed) {
      Rng& rng = m.book.reset_rngs[static_cast<std::size_t>(i)];
      if (rng.uniform_float() < p) {
        (void)m.resetter->reset(env, rng);
      } else {
        env.reset(seed);
      }
    };
  }
  m.pool = std::make_unique<ActorPool>(std::move(envs), std::move(pool_options));

  Rng init_rng(config_.seed);
  m.inference_net.init(init_rng);
  m.inference_net.set_threads(config_.nn_threads);
  m.inference_ws =
      std::make_unique<nn::Workspace>(m.inference_net.layout(), config_.num_envs, nn::WorkspaceMode::kInference);
  m.learner = std::make_unique<Learner>(arch, config_, m.inference_net.params(), config_.seed ^ 0xF15E7ULL);
  for (auto& r : m.rollouts) r.allocate(config_.rollout_steps, config_.num_envs, m.pool->observation_bytes());

  if (resume) {
    const auto path = checkpoint_path();
    detail::load_run_state(path, arch, *m.learner, *m.pool, m.book);
    m.inference_net.set_params(m.learner->params());
    log_info("resumed " + path.string() + " at update " + std::to_string(m.book.update) + ", " +
             std::to_string(m.book.frames) + " frames");
  }
  m.inference_version = static_cast<std::uint64_t>(m.book.update);
  m.channel = std::make_unique<ParameterChannel>(m.inference_net.params(), m.inference_version);
}

Trainer::~Trainer() = default;

RunModel load_run_model(const std::filesystem::path& run_dir) {
  RunModel model;
  model.config = load_train_config(run_dir / "config.json");
  const auto probe = emu::make_preprocessed(emu::make_env(model.config.env), model.config.preprocess);
  const nn::Architecture arch = run_architecture(*probe, model.config);
  const nn::Network net(arch);
  model.params = detail::load_run_params(run_dir / "checkpoint.xckpt", arch, net.params().size());
  model.architecture = arch;
  return model;
}

std::span<const float> Trainer::params() const noexcept { return impl_->learner->params(); }

void Trainer::save_checkpoint() const {
  const Impl& m = *impl_;
  detail::save_run_state(checkpoint_path(), m.arch, *m.learner, *m.pool, m.book);
}

TrainProgress Trainer::run() {
  Impl& m = *impl_;
  const auto start = Clock::now();
  const std::int64_t start_frames = m.book.frames;
  const std::int64_t per_update = config_.frames_per_update();
  const std::int64_t total_updates = (config_.total_frames + per_update - 1) / per_update;
  std::filesystem::create_directories(config_.out_dir);
  if (const std::uintmax_t freed = remove_stale_temp_files(config_.out_dir); freed > 0) {
    log_info("removed " + std::to_string(freed) + " bytes of temp files left in " + config_.out_dir.string() +
             " by killed runs");
  }
  write_text_file_atomic(config_.out_dir / "config.json", train_config_json(config_));
  TrainingLog log(config_.out_dir, m.book.update);
  const bool pipelined = config_.mode == TrainMode::kPipelined;
  const bool tty = config_.progress_bar && ::isatty(STDOUT_FILENO) != 0;

  SpscRing<int> full(2);
  SpscRing<int> free_buffers(2);
  SpscRing<UpdateOutcome> stats_ring(64);
  (void)free_buffers.try_push(0);
  (void)free_buffers.try_push(1);
  const bool has_expert = static_cast<bool>(m.hooks.expert_source) && config_.expert_coef > 0.0F;
  detail::BusyClock learner_clock(start);  // learner thread's busy time, read live by the health reports
  double learner_idle = 0;                 // learner thread only until it is joined
  const std::vector<double> actor_busy_at_start = m.pool->busy_seconds();
  m.acting_seconds = 0;
  m.inference_seconds = 0;

  // A failure on the learner thread (an exception from the update) is kept for run() to rethrow
  // after the join; closing the rings and the channel wakes the inference thread wherever it waits.
  std::exception_ptr learner_failure;
  std::thread learner_thread([&] {
    try {
      int idx = 0;
      auto idle_from = Clock::now();
      while (full.pop(idx)) {
        learner_idle += seconds_since(idle_from);
        learner_clock.begin();
        Rollout& r = m.rollouts[static_cast<std::size_t>(idx)];
        // The learner's parameters are version r.index now (it has applied updates 0..index-1).
        const auto version = static_cast<std::uint64_t>(r.index);
        const std::uint32_t lag =
            version > r.policy_version ? static_cast<std::uint32_t>(version - r.policy_version) : 0;
        const expert::ExpertBatch* batch = nullptr;
        if (has_expert) {
          m.hooks.expert_source->next(static_cast<std::size_t>(config_.expert_batch), m.book.expert_rng,
                                      m.expert_batch);
          batch = &m.expert_batch;
        }
        UpdateOutcome outcome{m.learner->update(r, batch), lag};
        // Ended before the publication, so a report made after fetching this version counts all of it.
        learner_clock.end();
        m.channel->publish(m.learner->params(), version + 1);
        (void)stats_ring.push(std::move(outcome));
        (void)free_buffers.push(idx);
        idle_from = Clock::now();
      }
    } catch (...) {
      learner_failure = std::current_exception();
      stats_ring.close();
      free_buffers.close();
      m.channel->close();
    }
  });

  std::vector<int> step_actions(static_cast<std::size_t>(m.pool->size()));
  std::int64_t pushed = m.book.update;  // rollouts handed to the learner
  double waiting = 0;
  const int actor_threads = m.pool->threads();
  HealthMeter meter{.last = start, .actor_busy = actor_busy_at_start};

  auto report_health = [&] {
    const auto now = Clock::now();
    const double interval = std::chrono::duration<double>(now - meter.last).count();
    HealthReport h;
    h.update = m.book.update;
    h.interval_seconds = interval;
    auto ring = [](std::string name, const auto& q) {
      return RingHealth{std::move(name), static_cast<std::uint32_t>(q.size_approx()),
                        static_cast<std::uint32_t>(q.capacity())};
    };
    h.rings = {ring("rollouts", full), ring("free-rollouts", free_buffers), ring("learner-stats", stats_ring)};
    // Blocked: waiting for parameters or a buffer, and (with actor threads) for the envs' step.
    const double blocked = waiting + (actor_threads > 0 ? m.acting_seconds : 0.0);
    h.threads.push_back({"inference", busy_share(interval - (blocked - meter.inference_blocked), interval)});
    const std::int64_t learner_busy_ns = learner_clock.busy_ns();
    h.threads.push_back(
        {"learner", busy_share(static_cast<double>(learner_busy_ns - meter.learner_busy_ns) * 1e-9, interval)});
    // Actors last: a consumer that cuts a long list (the DDS sample keeps 64) loses actors only.
    const std::vector<double> actor_busy = m.pool->busy_seconds();
    for (int t = 0; t < actor_threads; ++t) {
      const auto u = static_cast<std::size_t>(t);
      h.threads.push_back({"actor-" + std::to_string(t), busy_share(actor_busy[u] - meter.actor_busy[u], interval)});
    }
    h.parameter_version = m.channel->version();
    h.max_parameter_lag = meter.max_lag;
    h.mean_parameter_lag =
        meter.lag_count > 0 ? static_cast<double>(meter.lag_sum) / static_cast<double>(meter.lag_count) : 0.0;
    meter = {.last = now, .actor_busy = actor_busy, .learner_busy_ns = learner_busy_ns, .inference_blocked = blocked};
    m.hooks.on_health(h);
  };

  // Consumes the learner's reports up to update `target` (blocking: the caller knows they are
  // coming), logging at the configured interval.
  auto drain_stats = [&](std::int64_t target) {
    UpdateOutcome outcome;
    while (m.book.update < target && stats_ring.pop(outcome)) {
      m.last_stats = std::move(outcome.stats);
      meter.max_lag = std::max(meter.max_lag, outcome.policy_lag);
      meter.lag_sum += outcome.policy_lag;
      ++meter.lag_count;
      ++m.book.update;
      m.book.frames += per_update;
      if (m.last_stats.report.kind == StepReport::Kind::kSkipped) {
        log_warn("update " + std::to_string(m.book.update) + " skipped: " + m.last_stats.report.skip_reason);
      }
      if (m.book.update % config_.log_interval_updates != 0 && m.book.update != total_updates) continue;
      const Summary sum = summarize({m.book.recent_returns.begin(), m.book.recent_returns.end()});
      const double secs = seconds_since(start);
      ProgressRow row{.update = m.book.update,
                      .frames = m.book.frames,
                      .seconds = secs,
                      .frames_per_second = static_cast<double>(m.book.frames - start_frames) / std::max(1e-9, secs),
                      .episodes = m.book.episodes,
                      .mean_return = sum.mean,
                      .median_return = sum.median,
                      .policy_loss = m.last_stats.policy_loss,
                      .value_loss = m.last_stats.value_loss,
                      .entropy = m.last_stats.entropy,
                      .expert_loss = m.last_stats.expert_loss,
                      .kl_scale = m.last_stats.report.step_scale,
                      .learning_rate = m.last_stats.report.learning_rate};
      log.write(row);
      if (m.hooks.on_progress) m.hooks.on_progress(row);
      if (m.hooks.on_health) report_health();
      const double fraction =
          static_cast<double>(m.book.update) / static_cast<double>(std::max<std::int64_t>(1, total_updates));
      const double eta = row.frames_per_second > 0
                             ? static_cast<double>(config_.total_frames - m.book.frames) / row.frames_per_second
                             : -1;
      std::printf("%s%s%s", tty ? "\r" : "", progress_line(row, fraction, eta).c_str(), tty ? "" : "\n");
      std::fflush(stdout);
    }
  };

  // Evaluation envs are made afresh, so they re-read the level or cartridge from disk: one whose
  // content differs from the training envs' (the file was edited mid-run) skips the evaluation
  // with a warning instead of logging returns of another game.
  const std::uint64_t run_content = m.pool->env(0).content_hash();
  auto run_evaluation = [&] {
    std::unique_ptr<emu::Env> first = m.make_env(0);
    if (first->content_hash() != run_content) {
      log_warn("evaluation at update " + std::to_string(m.book.update) + " skipped: " + config_.env +
               " now runs other content than this run trained on (the level or cartridge changed on disk)");
      return;
    }
    const EvalResult e = evaluate_policy(
        m.learner->network(), [&](int i) { return i == 0 && first ? std::move(first) : m.make_env(0); },
        {.episodes = config_.eval_episodes, .seed = config_.seed ^ static_cast<std::uint64_t>(m.book.update)});
    log.write(EvalRow{m.book.update, m.book.frames, config_.eval_episodes, e.mean_return, e.median_return});
    std::printf("%seval at update %lld: mean %.3f median %.3f over %d episodes\n", tty ? "\n" : "",
                static_cast<long long>(m.book.update), e.mean_return, e.median_return, config_.eval_episodes);
  };

  // The inference thread counts as blocked from the moment it hands a rollout over: the push
  // wakes the learner, which may take this thread's core before it could read the clock again,
  // and that time is the learner's (so the synchronous busy shares never overlap).
  auto wait_from = Clock::now();
  std::exception_ptr failure;    // the first exception of the loop below
  bool between_rollouts = true;  // false while a rollout is half collected (the envs are mid-rollout)
  std::int64_t checkpointed = resuming_ ? m.book.update : -1;  // update of the newest checkpoint on disk
  try {
    while (pushed < total_updates && !stop_requested_.load(std::memory_order_relaxed)) {
      // Policy version for rollout `pushed`: exactly `pushed` (synchronous) or at least pushed-1.
      const std::int64_t need = pipelined ? std::max<std::int64_t>(0, pushed - 1) : pushed;
      m.fetch_params(static_cast<std::uint64_t>(need));
      if (pipelined) m.fetch_newest();
      int idx = 0;
      if (!free_buffers.pop(idx)) break;
      waiting += seconds_since(wait_from);
      // Every update before `need` is finished: log them.
      drain_stats(need);
      const bool boundary =
          pushed > 0 && (pushed % config_.checkpoint_interval_updates == 0 ||
                         (config_.eval_interval_updates > 0 && pushed % config_.eval_interval_updates == 0));
      if (pipelined && boundary) {  // checkpoints and evaluations need the pipeline drained
        wait_from = Clock::now();
        m.fetch_params(static_cast<std::uint64_t>(pushed));
        waiting += seconds_since(wait_from);
        drain_stats(pushed);
      }
      const bool at_checkpoint =
          m.book.update > 0 && m.book.update % config_.checkpoint_interval_updates == 0 && m.book.update == pushed;
      if (at_checkpoint) {
        save_checkpoint();
        checkpointed = m.book.update;
      }
      if (config_.eval_interval_updates > 0 && m.book.update > 0 &&
          m.book.update % config_.eval_interval_updates == 0 && m.book.update == pushed &&
          m.book.update != log.last_eval_update()) {
        run_evaluation();
      }

      Rollout& r = m.rollouts[static_cast<std::size_t>(idx)];
      r.index = pushed;
      r.policy_version = m.inference_version;
      between_rollouts = false;
      m.collect_rollout(r, step_actions);
      wait_from = Clock::now();
      (void)full.push(idx);
      ++pushed;
      between_rollouts = true;
    }
  } catch (...) {
    failure = std::current_exception();
  }
  full.close();
  learner_thread.join();
  waiting += seconds_since(wait_from);
  if (learner_failure) {
    log_error("training stopped: the learner failed after update " + std::to_string(m.book.update) + " (" +
              kept_checkpoint(checkpointed) + ")");
    std::rethrow_exception(learner_failure);
  }
  if (failure) {
    // The state is a consistent one between updates only if no rollout was half collected: then
    // the updates done since the last checkpoint are saved (atomically: a failing write leaves the
    // previous checkpoint as it was).
    std::string kept = kept_checkpoint(checkpointed);
    if (between_rollouts) {
      try {
        drain_stats(pushed);
        save_checkpoint();
        kept = "checkpoint written at update " + std::to_string(m.book.update);
      } catch (const std::exception& e) {
        log_error(std::string("could not write a checkpoint after the failure: ") + e.what());
      }
    }
    if (tty) std::printf("\n");
    log_error("training stopped by an error at update " + std::to_string(m.book.update) + " (" + kept + ")");
    std::rethrow_exception(failure);
  }
  drain_stats(pushed);
  if (tty) std::printf("\n");
  save_checkpoint();
  const bool interrupted = pushed < total_updates;
  if (config_.eval_interval_updates > 0 && !interrupted && log.last_eval_update() != m.book.update) run_evaluation();

  breakdown_.wall = seconds_since(start);
  breakdown_.acting = m.acting_seconds;
  breakdown_.inference = m.inference_seconds;
  breakdown_.waiting = waiting;
  breakdown_.learner = static_cast<double>(learner_clock.busy_ns()) * 1e-9;
  breakdown_.learner_idle = learner_idle;
  breakdown_.actor_busy = m.pool->busy_seconds();
  breakdown_.emulation = 0;
  for (std::size_t t = 0; t < breakdown_.actor_busy.size(); ++t) {
    breakdown_.actor_busy[t] -= actor_busy_at_start[t];
    breakdown_.emulation += breakdown_.actor_busy[t];
  }
  const Summary sum = summarize({m.book.recent_returns.begin(), m.book.recent_returns.end()});
  return {.update = m.book.update,
          .frames = m.book.frames,
          .episodes = m.book.episodes,
          .mean_return = sum.mean,
          .median_return = sum.median,
          .frames_per_second = static_cast<double>(m.book.frames - start_frames) / std::max(1e-9, breakdown_.wall),
          .interrupted = interrupted};
}

}  // namespace xacktr::runtime

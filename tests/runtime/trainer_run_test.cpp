#include <gtest/gtest.h>

#include <filesystem>
#include <vector>

#include "trainer_fixtures.h"
#include "xacktr/core/error.h"
#include "xacktr/runtime/trainer.h"
#include "xacktr/runtime/training_log.h"

// How a run proceeds: pipelined mode's policy lag, runtime health, the time breakdown, stopping
// (at an evaluation goal, on request) and evaluations on content that changed on disk.
namespace xacktr::runtime {
namespace {
void expect_sane_health(const std::vector<HealthReport>& reports, int actor_threads, std::uint32_t max_lag) {
  ASSERT_FALSE(reports.empty());
  std::int64_t previous = 0;
  for (const auto& h : reports) {
    SCOPED_TRACE("update " + std::to_string(h.update));
    EXPECT_GT(h.update, previous);
    previous = h.update;
    EXPECT_GT(h.interval_seconds, 0.0);
    // The learner has published at least the logged update, and at most one more (the rollout
    // acted while this was drained).
    EXPECT_GE(h.parameter_version, static_cast<std::uint64_t>(h.update));
    EXPECT_LE(h.parameter_version, static_cast<std::uint64_t>(h.update) + 1);
    EXPECT_LE(h.max_parameter_lag, max_lag);
    EXPECT_GE(h.mean_parameter_lag, 0.0);
    EXPECT_LE(h.mean_parameter_lag, static_cast<double>(h.max_parameter_lag));
    ASSERT_EQ(h.threads.size(), static_cast<std::size_t>(actor_threads) + 2);
    EXPECT_EQ(h.threads[0].name, "inference");
    EXPECT_EQ(h.threads[1].name, "learner");
    for (int t = 0; t < actor_threads; ++t) {
      EXPECT_EQ(h.threads[static_cast<std::size_t>(t) + 2].name, "actor-" + std::to_string(t));
    }
    for (const auto& t : h.threads) {
      EXPECT_GE(t.busy_fraction, 0.0) << t.name;
      EXPECT_LE(t.busy_fraction, 1.0) << t.name;
    }
    ASSERT_EQ(h.rings.size(), 3U);
    EXPECT_EQ(h.rings[0].name, "rollouts");
    EXPECT_EQ(h.rings[1].name, "free-rollouts");
    EXPECT_EQ(h.rings[2].name, "learner-stats");
    for (const auto& r : h.rings) {
      EXPECT_GT(r.capacity, 0U) << r.name;
      EXPECT_LE(r.depth, r.capacity) << r.name;
    }
  }
}

TEST(Trainer, PipelinedModeTrainsWithPolicyLagAtMostOne) {
  auto c = small_config("pipelined", kUpdates + 2);
  c.mode = TrainMode::kPipelined;
  c.actor_threads = 2;
  auto hooks = fake_hooks(true);
  std::vector<HealthReport> reports;
  hooks.on_health = [&](const HealthReport& h) { reports.push_back(h); };
  Trainer trainer(c, std::move(hooks));
  const TrainProgress p = trainer.run();
  EXPECT_EQ(p.update, kUpdates + 2);
  EXPECT_EQ(p.frames, (kUpdates + 2) * c.frames_per_update());
  const auto rows = read_progress_csv(c.out_dir / "progress.csv");
  EXPECT_EQ(rows.size(), static_cast<std::size_t>(kUpdates + 2));
  EXPECT_EQ(reports.size(), static_cast<std::size_t>(kUpdates + 2));
  expect_sane_health(reports, 2, 1);
  EXPECT_TRUE(std::filesystem::exists(c.out_dir / "checkpoint.xckpt"));
  std::filesystem::remove_all(c.out_dir);
}

// The fake game under another content hash: what an env made after its level file was edited
// looks like.
class OtherContent final : public emu::EnvWrapper {
 public:
  explicit OtherContent(std::unique_ptr<emu::Env> inner) : EnvWrapper(std::move(inner), "other") {}
  [[nodiscard]] std::uint64_t content_hash() const noexcept override { return 0xC4A46EDULL; }
};

// stop_at_eval_mean: the run ends, finished (not interrupted), right after the update following
// the first evaluation that reaches it; resuming that run trains nothing more; a goal not reached
// changes nothing.
TEST(Trainer, StopAtEvalMeanEndsTheRunAsFinishedAndItsResumeStaysDone) {
  TrainConfig c = small_config("goal", 10);
  c.eval_interval_updates = 2;
  c.eval_episodes = 2;
  c.stop_at_eval_mean = 1e-6;  // the fake env rewards action 1: a sampled policy scores
  {
    Trainer trainer(c, fake_hooks(false));
    const TrainProgress p = trainer.run();
    EXPECT_EQ(p.update, 3) << "the evaluation after update 2 reached the goal";
    EXPECT_FALSE(p.interrupted);
    EXPECT_GT(trainer.time_breakdown().evaluating, 0.0);
  }
  const std::vector<EvalRow> rows = read_eval_csv(c.out_dir / "eval.csv");
  ASSERT_EQ(rows.size(), 1U);
  EXPECT_EQ(rows[0].update, 2);
  EXPECT_GE(rows[0].mean_return, c.stop_at_eval_mean);
  {
    Trainer resumed(c, fake_hooks(false), /*resume=*/true);
    const TrainProgress p = resumed.run();
    EXPECT_EQ(p.update, 3);
    EXPECT_FALSE(p.interrupted);
  }
  EXPECT_EQ(read_eval_csv(c.out_dir / "eval.csv").size(), 1U);
  std::filesystem::remove_all(c.out_dir);

  TrainConfig far = small_config("goal-far", 4);
  far.eval_interval_updates = 2;
  far.eval_episodes = 2;
  far.stop_at_eval_mean = 1e9;
  Trainer trainer(far, fake_hooks(false));
  EXPECT_EQ(trainer.run().update, 4);
  std::filesystem::remove_all(far.out_dir);
  TrainConfig no_eval = small_config("goal-no-eval", 1);
  no_eval.stop_at_eval_mean = 1;
  EXPECT_THROW(no_eval.validate(), Error);
}

TEST(Trainer, EvaluationOnChangedContentIsSkippedNotLogged) {
  for (const bool changed : {false, true}) {
    SCOPED_TRACE(changed ? "content changed after start" : "same content");
    TrainConfig c = small_config(changed ? "eval_changed" : "eval_same", 2);
    c.eval_interval_updates = 1;
    c.eval_episodes = 2;
    const int run_envs = c.num_envs + 1;  // the probe and the actor envs
    TrainerHooks hooks = fake_hooks(false);
    auto made = std::make_shared<int>(0);
    hooks.make_core_env = [made, changed, run_envs](int i) -> std::unique_ptr<emu::Env> {
      auto env = std::make_unique<testing::FakeEnv>(36, 36, 17 + 3 * i, 0, 4, 1);
      if (changed && ++*made > run_envs) return std::make_unique<OtherContent>(std::move(env));
      return env;
    };
    const auto out = c.out_dir;
    Trainer trainer(std::move(c), std::move(hooks));
    const TrainProgress p = trainer.run();
    EXPECT_EQ(p.update, 2);
    EXPECT_FALSE(p.interrupted);
    // Without a change: after update 1 and at the end; with one: none, and the run still ends.
    const std::vector<EvalRow> rows = read_eval_csv(out / "eval.csv");
    EXPECT_EQ(rows.size(), changed ? 0U : 2U);
    std::filesystem::remove_all(out);
  }
}

TEST(Trainer, StopEndsTheRunCleanlyWithACheckpoint) {
  auto c = small_config("stop", 1000);
  c.actor_threads = 2;
  auto hooks = fake_hooks(false);
  Trainer* self = nullptr;
  hooks.on_progress = [&](const ProgressRow& row) {
    if (row.update >= 2) self->stop();
  };
  Trainer trainer(c, std::move(hooks));
  self = &trainer;
  const TrainProgress p = trainer.run();
  EXPECT_TRUE(p.interrupted);
  EXPECT_GE(p.update, 2);
  EXPECT_LT(p.update, 10);
  EXPECT_TRUE(std::filesystem::exists(c.out_dir / "checkpoint.xckpt"));
  std::filesystem::remove_all(c.out_dir);
}

TEST(Trainer, SynchronousHealthHasNoParameterLagAndAlternatingThreads) {
  auto c = small_config("health-sync", kUpdates);
  c.actor_threads = 2;
  auto hooks = fake_hooks(true);
  std::vector<HealthReport> reports;
  std::vector<ProgressRow> rows;
  hooks.on_progress = [&](const ProgressRow& r) { rows.push_back(r); };
  hooks.on_health = [&](const HealthReport& h) { reports.push_back(h); };
  Trainer trainer(c, std::move(hooks));
  (void)trainer.run();
  ASSERT_EQ(reports.size(), rows.size());  // one per logged update (log interval 1)
  ASSERT_EQ(reports.size(), static_cast<std::size_t>(kUpdates));
  expect_sane_health(reports, 2, 0);
  double learner_busy = 0;
  double actor_busy = 0;
  for (const auto& h : reports) {
    EXPECT_EQ(h.max_parameter_lag, 0U);
    EXPECT_EQ(h.mean_parameter_lag, 0.0);
    EXPECT_EQ(h.parameter_version, static_cast<std::uint64_t>(h.update));  // nothing in flight
    // Synchronous: the learner works only while the inference thread waits for its parameters,
    // so their busy shares of the same interval cannot add up to more than the whole.
    const double inference = h.threads[0].busy_fraction;
    const double learner = h.threads[1].busy_fraction;
    EXPECT_LE(inference + learner, 1.02);
    learner_busy += learner;
    actor_busy += h.threads[2].busy_fraction + h.threads[3].busy_fraction;
  }
  EXPECT_GT(learner_busy, 0.0);
  EXPECT_GT(actor_busy, 0.0);

  // The time breakdown: every part measured, the inference thread's parts within its wall time.
  const TimeBreakdown t = trainer.time_breakdown();
  EXPECT_GT(t.inference, 0.0);
  EXPECT_GT(t.acting, 0.0);
  EXPECT_GT(t.learner, 0.0);
  EXPECT_GT(t.emulation, 0.0);
  // Synchronous: the inference thread steps the first share itself, then the two actor threads.
  ASSERT_EQ(t.actor_busy.size(), 3U);
  EXPECT_GT(t.actor_busy[0], 0.0);
  EXPECT_DOUBLE_EQ(t.emulation, t.actor_busy[0] + t.actor_busy[1] + t.actor_busy[2]);
  EXPECT_GT(t.checkpointing, 0.0);  // the closing checkpoint at least
  EXPECT_LE(t.acting + t.inference + t.waiting + t.checkpointing + t.evaluating, t.wall);
  EXPECT_LE(t.learner + t.learner_idle, t.wall);
  // Every share is stepped only while the inference thread is in ActorPool::step.
  for (double busy : t.actor_busy) EXPECT_LE(busy, t.acting);
  std::filesystem::remove_all(c.out_dir);
}

}  // namespace
}  // namespace xacktr::runtime

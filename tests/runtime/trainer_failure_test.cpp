// A failure inside Trainer::run (an evaluation that throws, a checkpoint that cannot be written, a
// learner error) stops the run cleanly: the threads are joined, the error reaches the caller, a
// checkpoint is written when the state is one between updates, and no temp file is left behind.
#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <memory>
#include <string>

#include "trainer_fixtures.h"
#include "xacktr/core/error.h"
#include "xacktr/runtime/expert_source.h"

namespace xacktr::runtime {
namespace {

// Runs the trainer, expecting an xacktr::Error of `kind` whose message contains `words`.
void expect_run_fails(Trainer& trainer, ErrorKind kind, const std::string& words) {
  try {
    (void)trainer.run();
    ADD_FAILURE() << "the run did not fail";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), kind) << e.what();
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
  }
}

int temp_files_in(const std::filesystem::path& dir) {
  int n = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().filename().string().find(".tmp.") != std::string::npos) ++n;
  }
  return n;
}

// The evaluation at update 2 re-reads a level that has become unparseable: the run stops with that
// error, after writing a checkpoint of update 2 from which a resume continues bit for bit.
TEST(TrainerFailure, EvaluationErrorStopsTheRunWithACheckpointThatResumes) {
  const auto straight_config = small_config("fail-straight", 4);
  const auto straight = train(straight_config, false);

  TrainConfig failing = small_config("fail-eval", 4);
  failing.eval_interval_updates = 2;
  failing.eval_episodes = 1;
  TrainerHooks hooks = fake_hooks(false);
  const int run_envs = failing.num_envs + 1;  // the probe and the actor envs
  auto made = std::make_shared<int>(0);
  hooks.make_core_env = [made, run_envs](int i) -> std::unique_ptr<emu::Env> {
    if (++*made > run_envs) throw_bad_input("levels/edited.maze", "line 3: unknown tile 'q'");
    return std::make_unique<testing::FakeEnv>(36, 36, 17 + 3 * i, 0, 4, 1);
  };
  {
    Trainer trainer(failing, std::move(hooks));
    expect_run_fails(trainer, ErrorKind::kBadInput, "levels/edited.maze");
  }
  ASSERT_TRUE(std::filesystem::exists(failing.out_dir / "checkpoint.xckpt"));
  EXPECT_EQ(temp_files_in(failing.out_dir), 0);

  TrainConfig resumed = small_config("fail-eval-resumed", 4);
  resumed.out_dir = failing.out_dir;
  EXPECT_TRUE(train(resumed, false, /*resume=*/true) == straight);
  std::filesystem::remove_all(straight_config.out_dir);
  std::filesystem::remove_all(failing.out_dir);
}

// A periodic checkpoint that cannot be written (a directory stands where the file goes, as a full
// disk fails the write) ends the run with an I/O error naming the file; no temp file remains.
TEST(TrainerFailure, CheckpointWriteErrorStopsTheRunNamingTheFile) {
  TrainConfig c = small_config("fail-checkpoint", 4);
  c.checkpoint_interval_updates = 2;
  c.actor_threads = 2;
  std::filesystem::create_directories(c.out_dir / "checkpoint.xckpt");
  {
    Trainer trainer(c, fake_hooks(false));
    expect_run_fails(trainer, ErrorKind::kIo, "checkpoint.xckpt");
  }
  EXPECT_TRUE(std::filesystem::is_directory(c.out_dir / "checkpoint.xckpt"));
  EXPECT_EQ(temp_files_in(c.out_dir), 0);
  std::filesystem::remove_all(c.out_dir);
}

// Expert minibatches that fail at the third update: the learner thread's error reaches run()'s
// caller after the join, in both modes; no checkpoint is written for the half-done update.
class FailingExpertSource final : public ExpertSource {
 public:
  explicit FailingExpertSource(std::unique_ptr<ExpertSource> inner) : inner_(std::move(inner)) {}
  void next(std::size_t k, Rng& rng, expert::ExpertBatch& out) override {
    if (++calls_ == 3) throw_bad_input("expert.xexp", "block 7: checksum mismatch");
    inner_->next(k, rng, out);
  }
  [[nodiscard]] std::size_t steps() const noexcept override { return inner_->steps(); }

 private:
  std::unique_ptr<ExpertSource> inner_;
  std::atomic<int> calls_{0};
};

TEST(TrainerFailure, LearnerErrorReachesTheCallerAfterTheThreadsJoin) {
  for (const TrainMode mode : {TrainMode::kSynchronous, TrainMode::kPipelined}) {
    const std::string name = mode == TrainMode::kPipelined ? "pipelined" : "synchronous";
    SCOPED_TRACE(name);
    TrainConfig c = small_config("fail-learner-" + name, 6);
    c.mode = mode;
    c.actor_threads = 2;
    TrainerHooks hooks = fake_hooks(true);
    hooks.expert_source = std::make_unique<FailingExpertSource>(std::move(hooks.expert_source));
    {
      Trainer trainer(c, std::move(hooks));
      expect_run_fails(trainer, ErrorKind::kBadInput, "expert.xexp");
    }
    EXPECT_FALSE(std::filesystem::exists(c.out_dir / "checkpoint.xckpt"));
    std::filesystem::remove_all(c.out_dir);
  }
}

}  // namespace
}  // namespace xacktr::runtime

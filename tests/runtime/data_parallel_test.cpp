// Data-parallel training on a thread group (communicator.h): the ranks' Trainers each hold their
// share of the envs and end with the parameters one process of all the envs would reach.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <thread>

#include "trainer_fixtures.h"
#include "xacktr/core/error.h"
#include "xacktr/runtime/communicator.h"

namespace xacktr::runtime {
namespace {

struct RankResult {
  std::vector<float> params;
  std::exception_ptr failure;
};

// Runs `ranks` Trainers of `c` on a thread group, one thread each; returns each rank's result.
std::vector<RankResult> train_ranks(int ranks, const TrainConfig& c, bool with_expert, bool resume = false) {
  auto group = make_thread_group(ranks);
  std::vector<RankResult> results(static_cast<std::size_t>(ranks));
  std::vector<std::thread> threads;
  for (int r = 0; r < ranks; ++r) {
    threads.emplace_back([&, r] {
      auto& out = results[static_cast<std::size_t>(r)];
      try {
        TrainerHooks hooks = fake_hooks(with_expert);
        hooks.ranks = std::move(group[static_cast<std::size_t>(r)]);
        Trainer trainer(c, std::move(hooks), resume);
        (void)trainer.run();
        out.params.assign(trainer.params().begin(), trainer.params().end());
      } catch (...) {
        out.failure = std::current_exception();
      }
    });
  }
  for (auto& t : threads) t.join();
  return results;
}

std::vector<float> rank0_params(const std::vector<RankResult>& results) {
  for (const auto& r : results) {
    if (r.failure) std::rethrow_exception(r.failure);
  }
  for (const auto& r : results) EXPECT_EQ(r.params, results[0].params) << "ranks ended with different parameters";
  return results[0].params;
}

double max_abs_difference(const std::vector<float>& a, const std::vector<float>& b) {
  double worst = 0;
  for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, std::abs(static_cast<double>(a[i]) - b[i]));
  return worst;
}

TrainConfig ranks_config(const std::string& name, int updates) {
  TrainConfig c = small_config(name, updates);
  c.kfac.cold_iterations = 1;  // updates 2 and 3 are K-FAC steps
  return c;
}

TEST(DataParallel, TwoRanksReachTheUpdatesOfOneProcessWithAllTheEnvs) {
  const TrainConfig c = ranks_config("dp_vs_one", 3);
  const std::vector<float> one = train(c, /*with_expert=*/true);
  const std::vector<float> two = rank0_params(train_ranks(2, ranks_config("dp_vs_one_2", 3), true));
  ASSERT_EQ(one.size(), two.size());
  // The same math; only rounding differs (the gradient is summed in two halves, the K-FAC
  // statistics' forward runs at another batch size).
  EXPECT_LT(max_abs_difference(one, two), 5e-5);  // measured: 4.8e-6
  EXPECT_NE(one, train(ranks_config("dp_vs_one_other", 4), true)) << "a fourth update must change the parameters";
}

TEST(DataParallel, TwoRankRunsAreBitIdentical) {
  const std::vector<float> a = rank0_params(train_ranks(2, ranks_config("dp_repeat_a", kUpdates), true));
  const std::vector<float> b = rank0_params(train_ranks(2, ranks_config("dp_repeat_b", kUpdates), true));
  EXPECT_EQ(a, b);
}

// Pipelined mode: the learner thread's sums and the inference thread's gathers run at the same
// time on each rank (two communicators); which parameter version a rank acts with depends on
// timing, but the learners stay replicas.
TEST(DataParallel, PipelinedRanksEndWithTheSameParameters) {
  TrainConfig c = ranks_config("dp_pipelined", kUpdates);
  c.mode = TrainMode::kPipelined;
  const std::vector<float> params = rank0_params(train_ranks(2, c, true));
  EXPECT_FALSE(params.empty());
}

TEST(DataParallel, ResumeUnderTwoRanksContinuesBitForBit) {
  const int half = kUpdates / 2;
  const std::vector<float> straight = rank0_params(train_ranks(2, ranks_config("dp_straight", kUpdates), true));
  TrainConfig c = ranks_config("dp_resumed", half);
  (void)rank0_params(train_ranks(2, c, true));
  c.total_frames = static_cast<std::int64_t>(kUpdates) * c.frames_per_update();
  EXPECT_EQ(rank0_params(train_ranks(2, c, true, /*resume=*/true)), straight);
}

TEST(DataParallel, ACheckpointOfAnotherRankCountIsRefused) {
  const TrainConfig c = ranks_config("dp_other_count", 2);
  (void)train(c, true);
  const auto results = train_ranks(2, c, true, /*resume=*/true);
  ASSERT_TRUE(results[0].failure);
  try {
    std::rethrow_exception(results[0].failure);
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBadInput);
    EXPECT_NE(std::string(e.what()).find("written by a run of 1 rank(s), and this run has 2"), std::string::npos)
        << e.what();
  }
}

TEST(DataParallel, EnvsThatDoNotSplitEvenlyAreRefused) {
  TrainConfig c = ranks_config("dp_uneven", 1);
  const auto results = train_ranks(3, c, true);
  for (const auto& r : results) {
    ASSERT_TRUE(r.failure);
    try {
      std::rethrow_exception(r.failure);
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::kInvalidArgument);
      EXPECT_NE(std::string(e.what()).find("multiples of the rank count (3)"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace xacktr::runtime

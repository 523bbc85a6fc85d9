// Data-parallel training over MPI (mpiexec -np 2, ctest mpi.two_ranks): the same checks as
// tests/runtime/data_parallel_test.cpp's thread group, across processes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "trainer_fixtures.h"
#include "xacktr/runtime/communicator.h"

namespace xacktr::runtime {
namespace {

// The shape: 32 envs, 16 per rank (out_dir names this process: rank 0's is the run's).
TrainConfig ranks_config(const std::string& name, int updates) {
  TrainConfig c = small_config(name, 1);
  c.num_envs = 32;
  c.total_frames = static_cast<std::int64_t>(updates) * c.frames_per_update();
  c.kfac.cold_iterations = 1;
  return c;
}

std::vector<float> train_rank(const TrainConfig& c, bool resume = false) {
  TrainerHooks hooks = fake_hooks(/*with_expert=*/true);
  hooks.ranks = make_mpi_communicator();
  Trainer trainer(c, std::move(hooks), resume);
  (void)trainer.run();
  std::vector<float> params(trainer.params().begin(), trainer.params().end());
  auto check = make_mpi_communicator();
  EXPECT_TRUE(
      check->all_equal(std::span(reinterpret_cast<const std::uint8_t*>(params.data()), params.size() * sizeof(float))))
      << "the ranks ended with different parameters";
  return params;
}

TEST(MpiTrainer, TwoRanksOf16EnvsReachTheUpdatesOfOneProcessOf32) {
  const std::vector<float> one = train(ranks_config("mpi_one", 3), true);  // each rank alone, all 32 envs
  const std::vector<float> two = train_rank(ranks_config("mpi_two", 3));
  ASSERT_EQ(one.size(), two.size());
  double worst = 0;
  for (std::size_t i = 0; i < one.size(); ++i) worst = std::max(worst, std::abs(static_cast<double>(one[i]) - two[i]));
  EXPECT_LT(worst, 5e-5);
}

TEST(MpiTrainer, TwoRankRunsAreBitIdenticalAndResumeBitForBit) {
  const std::vector<float> a = train_rank(ranks_config("mpi_a", kUpdates));
  EXPECT_EQ(train_rank(ranks_config("mpi_b", kUpdates)), a);
  TrainConfig c = ranks_config("mpi_resumed", kUpdates / 2);
  (void)train_rank(c);
  c.total_frames = static_cast<std::int64_t>(kUpdates) * c.frames_per_update();
  EXPECT_EQ(train_rank(c, /*resume=*/true), a);
}

}  // namespace
}  // namespace xacktr::runtime

// The MPI communicator (communicator.h) under mpiexec -np 2 (ctest mpi.two_ranks): every rank
// runs these tests in the same order; each collective is matched on the other rank.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <thread>

#include "xacktr/runtime/communicator.h"

namespace xacktr::runtime {
namespace {

Communicator& world() {
  static const std::unique_ptr<Communicator> w = make_mpi_communicator();
  return *w;
}

TEST(MpiCommunicator, RunsOnTwoRanks) {
  EXPECT_TRUE(launched_by_mpirun());
  EXPECT_EQ(world().size(), 2) << "run by ctest as mpiexec -np 2";
  EXPECT_STREQ(world().transport(), "mpi");
}

// A length that does not split evenly into segments, and values whose float sum is exact.
TEST(MpiCommunicator, SumsEveryElementOnEveryRank) {
  std::vector<float> v(1'000'003);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<float>((i % 1000) * (world().rank() + 1));
  world().sum(v);
  for (std::size_t i = 0; i < v.size(); i += 997) ASSERT_EQ(v[i], static_cast<float>((i % 1000) * 3)) << i;
  EXPECT_EQ(v.back(), static_cast<float>(((v.size() - 1) % 1000) * 3));
}

TEST(MpiCommunicator, GathersAndBroadcasts) {
  const std::vector<std::uint8_t> mine(static_cast<std::size_t>(3 + world().rank()),
                                       static_cast<std::uint8_t>(world().rank() + 1));
  const Gathered all = world().all_gather(mine);
  ASSERT_EQ(all.ranks(), 2);
  EXPECT_TRUE(std::ranges::equal(all.part(0), std::vector<std::uint8_t>(3, 1)));
  EXPECT_TRUE(std::ranges::equal(all.part(1), std::vector<std::uint8_t>(4, 2)));
  std::vector<std::uint8_t> data;
  if (world().rank() == 1) data = {4, 5, 6};
  world().broadcast(data, 1);
  EXPECT_EQ(data, (std::vector<std::uint8_t>{4, 5, 6}));
  EXPECT_TRUE(world().any(world().rank() == 1));
  EXPECT_FALSE(world().any(false));
  const auto rank = static_cast<std::uint8_t>(world().rank());
  EXPECT_FALSE(world().all_equal(std::span(&rank, 1)));
}

// Two threads per rank, each on its own communicator, with collectives in flight at once.
TEST(MpiCommunicator, SplitCommunicatorsRunConcurrently) {
  auto second = world().split();
  std::vector<float> a(1000, 1.0F);
  std::vector<float> b(1000, 3.0F);
  std::thread other([&] {
    for (int i = 0; i < 20; ++i) second->sum(b);
  });
  for (int i = 0; i < 20; ++i) world().sum(a);
  other.join();
  EXPECT_EQ(a[999], std::ldexp(1.0F, 20));
  EXPECT_EQ(b[0], 3.0F * std::ldexp(1.0F, 20));
}

}  // namespace
}  // namespace xacktr::runtime

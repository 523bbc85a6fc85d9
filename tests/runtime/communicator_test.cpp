// The communicators' contract (communicator.h) on the single-process and thread-group kinds; the
// MPI one runs the same checks under mpirun (tests/mpi).
#include "xacktr/runtime/communicator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <thread>

#include "xacktr/core/error.h"

namespace xacktr::runtime {
namespace {

// Runs body(rank communicator) on one thread per rank of a group of n.
void on_ranks(int n, const std::function<void(Communicator&)>& body) {
  auto group = make_thread_group(n);
  std::vector<std::thread> threads;
  for (int r = 0; r < n; ++r) threads.emplace_back([&, r] { body(*group[static_cast<std::size_t>(r)]); });
  for (auto& t : threads) t.join();
}

TEST(Communicator, SingleProcessCollectivesReturnTheirInput) {
  auto one = make_single_process_communicator();
  EXPECT_EQ(one->rank(), 0);
  EXPECT_EQ(one->size(), 1);
  std::vector<float> v{1.5F, -2.0F};
  one->sum(v);
  EXPECT_EQ(v, (std::vector<float>{1.5F, -2.0F}));
  const std::vector<std::uint8_t> bytes{1, 2, 3};
  const Gathered all = one->all_gather(bytes);
  ASSERT_EQ(all.ranks(), 1);
  EXPECT_TRUE(std::ranges::equal(all.part(0), bytes));
  EXPECT_TRUE(one->any(true));
  EXPECT_FALSE(one->any(false));
  EXPECT_THROW(one->broadcast(const_cast<std::vector<std::uint8_t>&>(bytes), 1), Error);
}

// Element i of rank r holds a value whose sum depends on the order of the additions in float:
// every rank must get exactly ((v0 + v1) + v2) + v3.
TEST(Communicator, ThreadGroupSumsInRankOrderWithTheSameBitsOnEveryRank) {
  constexpr int kRanks = 4;
  const float values[kRanks] = {1e8F, 1.0F, -1e8F, 1.0F};
  const float expected = ((values[0] + values[1]) + values[2]) + values[3];
  std::vector<std::vector<float>> got(kRanks);
  on_ranks(kRanks, [&](Communicator& c) {
    std::vector<float> v(1000, values[c.rank()]);
    c.sum(v);
    got[static_cast<std::size_t>(c.rank())] = v;
  });
  for (const auto& v : got) EXPECT_EQ(v, std::vector<float>(1000, expected));
}

TEST(Communicator, ThreadGroupGathersBroadcastsAndAgrees) {
  on_ranks(3, [](Communicator& c) {
    const std::vector<std::uint8_t> mine(static_cast<std::size_t>(c.rank()), static_cast<std::uint8_t>(c.rank() + 7));
    Gathered all;
    for (int round = 0; round < 2; ++round) {  // the second into the first's storage
      c.all_gather(mine, all);
      ASSERT_EQ(all.ranks(), 3);
      for (int r = 0; r < 3; ++r) {
        EXPECT_TRUE(std::ranges::equal(
            all.part(r), std::vector<std::uint8_t>(static_cast<std::size_t>(r), static_cast<std::uint8_t>(r + 7))));
      }
    }
    std::vector<std::uint8_t> data;
    if (c.rank() == 2) data = {9, 8, 7, 6};
    c.broadcast(data, 2);
    EXPECT_EQ(data, (std::vector<std::uint8_t>{9, 8, 7, 6}));
    EXPECT_TRUE(c.any(c.rank() == 1));
    EXPECT_FALSE(c.any(false));
    const std::uint8_t same = 5;
    const auto differs = static_cast<std::uint8_t>(c.rank());
    EXPECT_TRUE(c.all_equal(std::span(&same, 1)));
    EXPECT_FALSE(c.all_equal(std::span(&differs, 1)));
  });
}

// A split's messages never meet the parent's: two threads per rank, each with its own
// communicator, run collectives at the same time.
TEST(Communicator, SplitCommunicatorsCarryIndependentStreams) {
  on_ranks(2, [](Communicator& c) {
    auto second = c.split();
    EXPECT_EQ(second->rank(), c.rank());
    std::vector<float> a(64, 1.0F);
    std::vector<float> b(64, 10.0F);
    std::thread other([&] {
      for (int i = 0; i < 50; ++i) second->sum(std::span(b).first(1));
    });
    for (int i = 0; i < 50; ++i) c.sum(std::span(a).first(1));
    other.join();
    EXPECT_EQ(a[0], std::ldexp(1.0F, 50));
    EXPECT_EQ(b[0], 10.0F * std::ldexp(1.0F, 50));
  });
}

TEST(Communicator, ABuildWithoutMpiSaysSo) {
  if (mpi_available()) GTEST_SKIP() << "built with MPI: tests/mpi runs the MPI communicator under mpirun";
  try {
    (void)make_mpi_communicator();
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("built without MPI"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace xacktr::runtime

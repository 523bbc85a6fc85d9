// The background refresh worker lowers its own thread's priority by the configured nice offset
// (capped at 19) before it runs any job, and still computes exactly what an inline run computes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cerrno>
#include <memory>

#include <sys/resource.h>
#include <unistd.h>

#include "xacktr/kfac/refresh_worker.h"

namespace xacktr::kfac {
namespace {

std::unique_ptr<RefreshJob> small_job() {
  auto job = std::make_unique<RefreshJob>();
  Eigen::MatrixXf a = Eigen::MatrixXf::Identity(5, 5) * 2.0F;
  a(3, 1) = 0.5F;  // lower triangle only: the job mirrors it
  job->a.push_back(a);
  job->g.push_back(Eigen::MatrixXf::Identity(3, 3));
  job->methods.push_back(InverseMethod::kEigenExactDamping);
  job->names.emplace_back("layer");
  job->damping = 0.01F;
  return job;
}

TEST(KfacRefreshWorker, LowersItsThreadPriorityByTheOffset) {
#if defined(__linux__)
  errno = 0;
  const int base = getpriority(PRIO_PROCESS, static_cast<id_t>(gettid()));
  ASSERT_EQ(errno, 0);
  const RefreshWorker niced(7);
  EXPECT_EQ(niced.applied_nice_offset(), std::min(7, 19 - base));
#endif
  const RefreshWorker plain(0);
  EXPECT_EQ(plain.applied_nice_offset(), 0);
}

TEST(KfacRefreshWorker, NicedWorkerComputesWhatAnInlineRunComputes) {
  RefreshWorker worker(10);
  worker.submit(small_job());
  EXPECT_TRUE(worker.busy());
  const auto done = worker.take();
  ASSERT_TRUE(done);
  auto inline_job = small_job();
  inline_job->run();
  ASSERT_TRUE(done->result.ok);
  ASSERT_TRUE(inline_job->result.ok);
  EXPECT_TRUE(done->result.layers[0].q_a == inline_job->result.layers[0].q_a);
  EXPECT_TRUE(done->result.layers[0].e_a == inline_job->result.layers[0].e_a);
  EXPECT_FLOAT_EQ(done->a[0](1, 3), 0.5F);  // mirrored
  EXPECT_FALSE(worker.busy());
}

}  // namespace
}  // namespace xacktr::kfac

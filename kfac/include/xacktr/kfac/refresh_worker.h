// Background computation of preconditioner refreshes, so the learner never waits for an
// eigendecomposition unless a refresh is still running when its fixed consumption update comes.
// Which refresh is used at which update is fixed by the schedule, never by thread timing:
// results are bit-identical to computing the same job inline.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Core>

#include "xacktr/kfac/config.h"
#include "xacktr/kfac/preconditioner.h"

namespace xacktr::kfac {

// A snapshot of all layers' factors and, once run, the preconditioners computed from it.
// a, g hold the factors' stored matrices (lower triangles meaningful); run() mirrors them into
// full symmetric form on the thread that runs the job, so making a job costs the learner a plain
// copy into buffers recycled from the previous job.
struct RefreshJob {
  std::vector<Eigen::MatrixXf> a, g;
  std::vector<InverseMethod> methods;
  std::vector<std::string> names;
  float damping = 0.0F;
  LowRankOptions low_rank;
  // Per layer: the installed preconditioner's low-rank basis when the job was made (empty = none),
  // the warm start of kLowRankFactoredDamping layers.
  std::vector<Eigen::MatrixXf> warm_bases;
  std::int64_t consume_at_update = 0;
  PreconditionerSet result;  // filled by run()

  void run();
};

// Threading: submit(), take(), busy() and the destructor only from the owning (learner) thread;
// the worker thread is internal and touches a job only between submit() and the completion that
// take() waits for (handed over under mutex_).
class RefreshWorker {
 public:
  // nice_offset in [0, 19]: the worker thread lowers its own priority by that many nice levels
  // (capped at 19) before it takes any job; the constructor returns once it has tried.
  explicit RefreshWorker(int nice_offset = 0);
  ~RefreshWorker();
  RefreshWorker(const RefreshWorker&) = delete;
  RefreshWorker& operator=(const RefreshWorker&) = delete;

  // Starts computing `job`. Precondition: no job in flight (!busy()).
  void submit(std::unique_ptr<RefreshJob> job);
  // Blocks until the job in flight is done and returns it; nullptr if none was submitted.
  [[nodiscard]] std::unique_ptr<RefreshJob> take();
  [[nodiscard]] bool busy() const;
  // Nice levels the worker thread actually runs below its creator (0 where unsupported).
  [[nodiscard]] int applied_nice_offset() const;

 private:
  void run();
  void lower_priority();

  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::unique_ptr<RefreshJob> job_;  // guarded by mutex_ (contents: owned by the worker until done_)
  bool done_ = false;                // guarded by mutex_
  bool stop_ = false;                // guarded by mutex_
  bool started_ = false;             // guarded by mutex_: the thread has set its priority
  int nice_offset_ = 0;              // requested; read by the thread before it signals started_
  int applied_nice_offset_ = 0;      // guarded by mutex_ (written once before started_)
  std::thread thread_;
};

}  // namespace xacktr::kfac

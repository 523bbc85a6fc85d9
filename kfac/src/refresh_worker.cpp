#include "xacktr/kfac/refresh_worker.h"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <string>
#include <utility>

#include <sys/resource.h>
#include <unistd.h>

#include "xacktr/core/log.h"

#include "xacktr/kfac/factors.h"

namespace xacktr::kfac {

void RefreshJob::run() {
  std::vector<const Eigen::MatrixXf*> pa;
  std::vector<const Eigen::MatrixXf*> pg;
  std::vector<const Eigen::MatrixXf*> pw;
  for (std::size_t i = 0; i < a.size(); ++i) {
    mirror_lower(a[i]);
    mirror_lower(g[i]);
    pa.push_back(&a[i]);
    pg.push_back(&g[i]);
    pw.push_back(i < warm_bases.size() && warm_bases[i].size() > 0 ? &warm_bases[i] : nullptr);
  }
  result = compute_preconditioners(pa, pg, methods, names, damping, low_rank, pw);
}

RefreshWorker::RefreshWorker(int nice_offset) : nice_offset_(nice_offset), thread_([this] { run(); }) {
  std::unique_lock lock(mutex_);
  cv_.wait(lock, [this] { return started_; });
}

int RefreshWorker::applied_nice_offset() const {
  const std::lock_guard lock(mutex_);
  return applied_nice_offset_;
}

// Runs on the worker thread: PRIO_PROCESS with a thread id sets that thread's nice on Linux.
void RefreshWorker::lower_priority() {
  int applied = 0;
#if defined(__linux__)
  if (nice_offset_ > 0) {
    const auto tid = static_cast<id_t>(gettid());
    errno = 0;
    const int base = getpriority(PRIO_PROCESS, tid);
    if (errno == 0) {
      const int target = std::min(19, base + nice_offset_);
      if (target > base && setpriority(PRIO_PROCESS, tid, target) == 0) {
        applied = target - base;
      } else if (target > base) {
        log_warn("kfac: could not lower the refresh thread's priority (" + std::string(std::strerror(errno)) +
                 "); it runs at the learner's");
      }
    }
  }
#endif
  const std::lock_guard lock(mutex_);
  applied_nice_offset_ = applied;
  started_ = true;
}

RefreshWorker::~RefreshWorker() {
  {
    const std::lock_guard lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

void RefreshWorker::submit(std::unique_ptr<RefreshJob> job) {
  {
    const std::lock_guard lock(mutex_);
    job_ = std::move(job);
    done_ = false;
  }
  cv_.notify_all();
}

std::unique_ptr<RefreshJob> RefreshWorker::take() {
  std::unique_lock lock(mutex_);
  if (!job_) return nullptr;
  cv_.wait(lock, [this] { return done_; });
  done_ = false;
  return std::move(job_);
}

bool RefreshWorker::busy() const {
  const std::lock_guard lock(mutex_);
  return job_ != nullptr;
}

void RefreshWorker::run() {
  lower_priority();
  cv_.notify_all();
  std::unique_lock lock(mutex_);
  for (;;) {
    cv_.wait(lock, [this] { return stop_ || (job_ != nullptr && !done_); });
    if (stop_) return;
    RefreshJob* job = job_.get();
    lock.unlock();
    job->run();  // the learner does not touch *job until done_ (take() waits for it)
    lock.lock();
    done_ = true;
    cv_.notify_all();
  }
}

}  // namespace xacktr::kfac

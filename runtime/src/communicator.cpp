// The single-process and thread-group communicators, and what every communicator shares.
#include "xacktr/runtime/communicator.h"

#include <algorithm>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <string>

#include "rank_order_sum.h"
#include "xacktr/core/error.h"

namespace xacktr::runtime {

bool Communicator::any(bool mine) {
  float flag = mine ? 1.0F : 0.0F;
  sum(std::span(&flag, 1));
  return flag > 0.0F;
}

bool Communicator::all_equal(std::span<const std::uint8_t> mine) {
  const Gathered all = all_gather(mine);
  for (int r = 0; r < all.ranks(); ++r) {
    const auto other = all.part(r);
    if (other.size() != mine.size() || !std::equal(other.begin(), other.end(), mine.begin())) return false;
  }
  return true;
}

bool launched_by_mpirun() noexcept {
  return std::getenv("OMPI_COMM_WORLD_SIZE") != nullptr || std::getenv("PMIX_RANK") != nullptr;
}

namespace {

class SingleProcessCommunicator final : public Communicator {
 public:
  [[nodiscard]] int rank() const noexcept override { return 0; }
  [[nodiscard]] int size() const noexcept override { return 1; }
  void sum(std::span<float> /*data*/) override {}
  void all_gather(std::span<const std::uint8_t> mine, Gathered& out) override {
    out.bytes.assign(mine.begin(), mine.end());
    out.offsets = {0, mine.size()};
  }
  void broadcast(std::vector<std::uint8_t>& /*data*/, int root) override {
    if (root != 0) throw_invalid_argument("broadcast: root rank " + std::to_string(root) + " of 1");
  }
  std::unique_ptr<Communicator> split() override { return std::make_unique<SingleProcessCommunicator>(); }
  [[nodiscard]] const char* transport() const noexcept override { return "single process"; }
};

// The meeting point of a thread group: each collective is one exchange in which every rank posts
// its bytes and reads everyone's. Two barriers per exchange: all posted, then all read (so the
// next exchange cannot overwrite a post still being read).
class ThreadGroup {
 public:
  explicit ThreadGroup(int n) : n_(n), posted_(static_cast<std::size_t>(n)) {}

  std::vector<std::vector<std::uint8_t>> exchange(int rank, std::span<const std::uint8_t> mine) {
    std::unique_lock lock(mu_);
    posted_[static_cast<std::size_t>(rank)].assign(mine.begin(), mine.end());
    barrier(lock);
    std::vector<std::vector<std::uint8_t>> all = posted_;
    barrier(lock);
    return all;
  }

  // The k-th split of this group: the same child for every rank that asks for its k-th.
  std::shared_ptr<ThreadGroup> child(std::size_t k) {
    const std::lock_guard lock(mu_);
    while (children_.size() <= k) children_.push_back(std::make_shared<ThreadGroup>(n_));
    return children_[k];
  }
  [[nodiscard]] int size() const noexcept { return n_; }

 private:
  void barrier(std::unique_lock<std::mutex>& lock) {
    const std::uint64_t generation = generation_;
    if (++arrived_ == n_) {
      arrived_ = 0;
      ++generation_;
      cv_.notify_all();
    } else {
      cv_.wait(lock, [&] { return generation_ != generation; });
    }
  }

  const int n_;
  std::mutex mu_;
  std::condition_variable cv_;
  int arrived_ = 0;
  std::uint64_t generation_ = 0;
  std::vector<std::vector<std::uint8_t>> posted_;
  std::vector<std::shared_ptr<ThreadGroup>> children_;
};

class ThreadGroupCommunicator final : public Communicator {
 public:
  ThreadGroupCommunicator(std::shared_ptr<ThreadGroup> group, int rank) : group_(std::move(group)), rank_(rank) {}
  [[nodiscard]] int rank() const noexcept override { return rank_; }
  [[nodiscard]] int size() const noexcept override { return group_->size(); }

  void sum(std::span<float> data) override {
    const auto all = group_->exchange(rank_, detail::bytes_of(data));
    std::vector<std::span<const float>> parts;
    for (const auto& bytes : all) {
      if (bytes.size() != data.size_bytes()) throw_invalid_argument("sum: ranks passed different lengths");
      parts.emplace_back(reinterpret_cast<const float*>(bytes.data()), data.size());
    }
    detail::sum_in_rank_order(parts, data);
  }
  void all_gather(std::span<const std::uint8_t> mine, Gathered& out) override {
    const auto all = group_->exchange(rank_, mine);
    out.bytes.clear();
    out.offsets.assign(1, 0);
    for (const auto& part : all) {
      out.bytes.insert(out.bytes.end(), part.begin(), part.end());
      out.offsets.push_back(out.bytes.size());
    }
  }
  void broadcast(std::vector<std::uint8_t>& data, int root) override {
    if (root < 0 || root >= size()) throw_invalid_argument("broadcast: no rank " + std::to_string(root));
    auto all =
        group_->exchange(rank_, rank_ == root ? std::span<const std::uint8_t>(data) : std::span<const std::uint8_t>());
    data = std::move(all[static_cast<std::size_t>(root)]);
  }
  std::unique_ptr<Communicator> split() override {
    return std::make_unique<ThreadGroupCommunicator>(group_->child(splits_++), rank_);
  }
  [[nodiscard]] const char* transport() const noexcept override { return "threads"; }

 private:
  std::shared_ptr<ThreadGroup> group_;
  int rank_;
  std::size_t splits_ = 0;
};

}  // namespace

std::unique_ptr<Communicator> make_single_process_communicator() {
  return std::make_unique<SingleProcessCommunicator>();
}

std::vector<std::unique_ptr<Communicator>> make_thread_group(int n) {
  if (n < 1) throw_invalid_argument("a thread group needs at least one rank");
  auto group = std::make_shared<ThreadGroup>(n);
  std::vector<std::unique_ptr<Communicator>> ranks;
  ranks.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) ranks.push_back(std::make_unique<ThreadGroupCommunicator>(group, i));
  return ranks;
}

}  // namespace xacktr::runtime

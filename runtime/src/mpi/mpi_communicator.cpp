// The Open MPI communicator (communicator.h), built when CMake finds MPI (XACKTR_HAVE_MPI).
// sum() is a reduce-scatter then an all-gather done by hand, so that the order of the additions
// is ours (rank order, rank_order_sum.h) and not the MPI library's choice of algorithm: rank c
// receives segment c of every rank (MPI_Alltoallv), adds them in rank order and the sums are
// all-gathered (MPI_Allgatherv). Bytes sent per rank: 2 (n-1)/n of the data, as a ring
// all-reduce.
#include <mpi.h>

#include <cstdint>
#include <mutex>
#include <string>

#include "../rank_order_sum.h"
#include "xacktr/core/error.h"
#include "xacktr/runtime/communicator.h"

namespace xacktr::runtime {
namespace {

void check(int code, const char* what) {
  if (code == MPI_SUCCESS) return;
  char text[MPI_MAX_ERROR_STRING];
  int length = 0;
  MPI_Error_string(code, text, &length);
  throw Error(ErrorKind::kIo,
              std::string("MPI ") + what + " failed: " + std::string(text, static_cast<std::size_t>(length)));
}

// MPI is initialized once per process, with full thread support (the learner and inference
// threads of a rank each use their own communicator), and finalized at exit.
class MpiSession {
 public:
  static void ensure() {
    static MpiSession session;
    (void)session;
  }
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;

 private:
  MpiSession() {
    int initialized = 0;
    MPI_Initialized(&initialized);
    if (initialized != 0) return;
    int provided = 0;
    check(MPI_Init_thread(nullptr, nullptr, MPI_THREAD_MULTIPLE, &provided), "initialization");
    owned_ = true;
    if (provided < MPI_THREAD_MULTIPLE) {
      throw_invalid_argument("this MPI library does not support MPI_THREAD_MULTIPLE, which xacktr needs");
    }
    MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN);
  }
  ~MpiSession() {
    int finalized = 0;
    MPI_Finalized(&finalized);
    if (owned_ && finalized == 0) MPI_Finalize();
  }
  bool owned_ = false;
};

std::vector<int> segment_counts(std::size_t length, int ranks) {
  std::vector<int> counts(static_cast<std::size_t>(ranks));
  for (int r = 0; r < ranks; ++r) {
    const std::size_t begin = length * static_cast<std::size_t>(r) / static_cast<std::size_t>(ranks);
    const std::size_t end = length * static_cast<std::size_t>(r + 1) / static_cast<std::size_t>(ranks);
    counts[static_cast<std::size_t>(r)] = static_cast<int>(end - begin);
  }
  return counts;
}

std::vector<int> offsets_of(const std::vector<int>& counts) {
  std::vector<int> offsets(counts.size(), 0);
  for (std::size_t r = 1; r < counts.size(); ++r) offsets[r] = offsets[r - 1] + counts[r - 1];
  return offsets;
}

class MpiCommunicator final : public Communicator {
 public:
  explicit MpiCommunicator(MPI_Comm comm) : comm_(comm) {
    MPI_Comm_rank(comm_, &rank_);
    MPI_Comm_size(comm_, &size_);
    MPI_Comm_set_errhandler(comm_, MPI_ERRORS_RETURN);
  }
  ~MpiCommunicator() override {
    int finalized = 0;
    MPI_Finalized(&finalized);
    if (comm_ != MPI_COMM_WORLD && finalized == 0) MPI_Comm_free(&comm_);
  }
  MpiCommunicator(const MpiCommunicator&) = delete;
  MpiCommunicator& operator=(const MpiCommunicator&) = delete;

  [[nodiscard]] int rank() const noexcept override { return rank_; }
  [[nodiscard]] int size() const noexcept override { return size_; }
  [[nodiscard]] const char* transport() const noexcept override { return "mpi"; }

  void sum(std::span<float> data) override {
    if (size_ == 1) return;
    if (data.size() > static_cast<std::size_t>(INT32_MAX)) throw_invalid_argument("sum: too many values for MPI");
    const std::vector<int> counts = segment_counts(data.size(), size_);
    const std::vector<int> offsets = offsets_of(counts);
    const int mine = counts[static_cast<std::size_t>(rank_)];
    received_.resize(static_cast<std::size_t>(mine) * static_cast<std::size_t>(size_));
    const std::vector<int> mine_each(static_cast<std::size_t>(size_), mine);
    const std::vector<int> mine_offsets = offsets_of(mine_each);
    check(MPI_Alltoallv(data.data(), counts.data(), offsets.data(), MPI_FLOAT, received_.data(), mine_each.data(),
                        mine_offsets.data(), MPI_FLOAT, comm_),
          "all-to-all (sum)");
    std::vector<std::span<const float>> parts;
    parts.reserve(static_cast<std::size_t>(size_));
    for (int r = 0; r < size_; ++r) {
      parts.emplace_back(received_.data() + static_cast<std::size_t>(mine) * static_cast<std::size_t>(r),
                         static_cast<std::size_t>(mine));
    }
    segment_.resize(static_cast<std::size_t>(mine));
    detail::sum_in_rank_order(parts, segment_);
    check(
        MPI_Allgatherv(segment_.data(), mine, MPI_FLOAT, data.data(), counts.data(), offsets.data(), MPI_FLOAT, comm_),
        "all-gather (sum)");
  }

  void all_gather(std::span<const std::uint8_t> mine, Gathered& out) override {
    if (mine.size() > static_cast<std::size_t>(INT32_MAX)) throw_invalid_argument("all_gather: message over 2 GiB");
    const int length = static_cast<int>(mine.size());
    std::vector<int> counts(static_cast<std::size_t>(size_));
    check(MPI_Allgather(&length, 1, MPI_INT, counts.data(), 1, MPI_INT, comm_), "all-gather (sizes)");
    const std::vector<int> offsets = offsets_of(counts);
    const std::size_t total = static_cast<std::size_t>(offsets.back()) + static_cast<std::size_t>(counts.back());
    if (total > static_cast<std::size_t>(INT32_MAX)) throw_invalid_argument("all_gather: over 2 GiB in all");
    out.bytes.resize(total);
    check(
        MPI_Allgatherv(mine.data(), length, MPI_BYTE, out.bytes.data(), counts.data(), offsets.data(), MPI_BYTE, comm_),
        "all-gather");
    out.offsets.assign(offsets.begin(), offsets.end());
    out.offsets.push_back(total);
  }

  void broadcast(std::vector<std::uint8_t>& data, int root) override {
    if (root < 0 || root >= size_) throw_invalid_argument("broadcast: no rank " + std::to_string(root));
    std::uint64_t length = data.size();
    check(MPI_Bcast(&length, 1, MPI_UINT64_T, root, comm_), "broadcast (size)");
    if (length > static_cast<std::uint64_t>(INT32_MAX)) throw_invalid_argument("broadcast: message over 2 GiB");
    data.resize(static_cast<std::size_t>(length));
    check(MPI_Bcast(data.data(), static_cast<int>(length), MPI_BYTE, root, comm_), "broadcast");
  }

  std::unique_ptr<Communicator> split() override {
    MPI_Comm copy = MPI_COMM_NULL;
    check(MPI_Comm_dup(comm_, &copy), "communicator duplication");
    return std::make_unique<MpiCommunicator>(copy);
  }

 private:
  MPI_Comm comm_;
  int rank_ = 0;
  int size_ = 1;
  std::vector<float> received_;
  std::vector<float> segment_;
  std::vector<std::uint8_t> joined_;
};

}  // namespace

std::unique_ptr<Communicator> make_mpi_communicator() {
  MpiSession::ensure();
  return std::make_unique<MpiCommunicator>(MPI_COMM_WORLD);
}

bool mpi_available() noexcept { return true; }

void mpi_abort(int exit_code) noexcept {
  int initialized = 0;
  MPI_Initialized(&initialized);
  if (initialized != 0) MPI_Abort(MPI_COMM_WORLD, exit_code);
}

}  // namespace xacktr::runtime

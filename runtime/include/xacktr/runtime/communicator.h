// The ranks of a data-parallel run and the collectives they use: every rank trains one replica of
// the learner on its own slice of the envs, and per update they sum their gradients and gather
// the few observations K-FAC's statistics are taken from (docs/scale-out.md). Implementations:
//   - make_single_process_communicator(): one rank; every collective returns its input (the
//     trainer without a communicator behaves exactly the same);
//   - make_thread_group(n): n ranks inside one process, one per thread (tests, also under TSan);
//   - make_mpi_communicator(): the processes of an `mpirun` job (Open MPI), when the build has MPI
//     (XACKTR_HAVE_MPI); otherwise it throws Error(kInvalidArgument) saying so.
// Every collective is called by all ranks in the same order with matching sizes; results are
// deterministic: sums are taken in rank order, so every rank gets the same bits run after run,
// whatever the transport chooses.
// Threading: one thread at a time per Communicator object; a rank that needs collectives on two
// threads takes a second object with split() (its own message stream, same ranks).
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

namespace xacktr::runtime {

// Every rank's bytes of an all-gather, concatenated in rank order.
struct Gathered {
  std::vector<std::uint8_t> bytes;
  std::vector<std::size_t> offsets;  // ranks + 1 entries: rank r's part is [offsets[r], offsets[r + 1])
  [[nodiscard]] int ranks() const noexcept { return offsets.empty() ? 0 : static_cast<int>(offsets.size()) - 1; }
  [[nodiscard]] std::span<const std::uint8_t> part(int r) const {
    const auto u = static_cast<std::size_t>(r);
    return std::span(bytes).subspan(offsets[u], offsets[u + 1] - offsets[u]);
  }
};

class Communicator {
 public:
  virtual ~Communicator() = default;
  [[nodiscard]] virtual int rank() const noexcept = 0;
  [[nodiscard]] virtual int size() const noexcept = 0;

  // data <- sum over ranks of every rank's data (same length everywhere), added in rank order.
  virtual void sum(std::span<float> data) = 0;
  // Every rank's bytes (lengths may differ), in rank order, into `out` (its storage reused: a
  // caller on a hot path keeps one Gathered, page faults of fresh buffers cost more than the copy).
  virtual void all_gather(std::span<const std::uint8_t> mine, Gathered& out) = 0;
  [[nodiscard]] Gathered all_gather(std::span<const std::uint8_t> mine) {
    Gathered out;
    all_gather(mine, out);
    return out;
  }
  // data <- root's data on every rank (its length included).
  virtual void broadcast(std::vector<std::uint8_t>& data, int root) = 0;
  // A communicator over the same ranks whose messages never mix with this one's (for a second
  // thread of each rank). Collective: every rank calls it, in the same order.
  [[nodiscard]] virtual std::unique_ptr<Communicator> split() = 0;
  // What the ranks run on, for logs and the run info ("single process", "2 threads", "mpi").
  [[nodiscard]] virtual const char* transport() const noexcept = 0;

  // True on every rank when any rank passes true.
  [[nodiscard]] bool any(bool mine);
  // Whether every rank holds the same bytes (a parameter hash check, say).
  [[nodiscard]] bool all_equal(std::span<const std::uint8_t> mine);
};

[[nodiscard]] std::unique_ptr<Communicator> make_single_process_communicator();
// n communicators (n >= 1), rank i at index i, each to be used from its own thread.
[[nodiscard]] std::vector<std::unique_ptr<Communicator>> make_thread_group(int n);
// The world of the running MPI job (initializes MPI on first use, with MPI_THREAD_MULTIPLE, and
// finalizes it at exit). Error(kInvalidArgument) when this build has no MPI.
[[nodiscard]] std::unique_ptr<Communicator> make_mpi_communicator();
// Whether this build has MPI, and whether this process was started by mpirun (Open MPI's
// OMPI_COMM_WORLD_SIZE, or PMIX_RANK, is set).
[[nodiscard]] bool mpi_available() noexcept;
[[nodiscard]] bool launched_by_mpirun() noexcept;
// Ends every process of the MPI job with `exit_code` (MPI_Abort), for a rank that fails while
// its peers may be waiting in a collective; a no-op when MPI is not initialized.
void mpi_abort(int exit_code) noexcept;

}  // namespace xacktr::runtime

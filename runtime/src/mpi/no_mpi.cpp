// The communicator entry points of a build without MPI (CMake found no MPI, or XACKTR_MPI=OFF).
#include "xacktr/core/error.h"
#include "xacktr/runtime/communicator.h"

namespace xacktr::runtime {

std::unique_ptr<Communicator> make_mpi_communicator() {
  throw_invalid_argument(
      "this xacktr was built without MPI: install libopenmpi-dev and openmpi-bin "
      "(scripts/install-deps.sh does) and rebuild to train across processes");
}

bool mpi_available() noexcept { return false; }

void mpi_abort(int /*exit_code*/) noexcept {}

}  // namespace xacktr::runtime

#include "symmetric_eigen.h"

#include <cstddef>
#include <cstdlib>
#include <mutex>
#include <vector>

#include <Eigen/Eigenvalues>

#ifdef XACKTR_KFAC_SYEVD
#include <dlfcn.h>
#include <limits.h>

// LAPACK's (Fortran) entry point; the trailing size_t are gfortran's hidden lengths of the
// character arguments. The name is the library's own.
// NOLINTBEGIN(readability-identifier-naming)
extern "C" void ssyevd_(const char* jobz, const char* uplo, const int* n, float* a, const int* lda, float* w,
                        float* work, const int* lwork, int* iwork, const int* liwork, int* info, std::size_t jobz_len,
                        std::size_t uplo_len);
// NOLINTEND(readability-identifier-naming)
#endif

namespace xacktr::kfac::detail {
namespace {

bool eigen_solver(const Eigen::MatrixXf& m, Eigen::MatrixXf& vectors, Eigen::VectorXf& values) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXf> solver(m, Eigen::ComputeEigenvectors);
  if (solver.info() != Eigen::Success) return false;
  vectors = solver.eigenvectors();
  values = solver.eigenvalues();
  return vectors.allFinite() && values.allFinite();
}

#ifdef XACKTR_KFAC_SYEVD

// The file of the shared object that defines `symbol`'s address, with symlinks resolved (the
// alternatives' /usr/lib/<multiarch>/liblapack.so.3 becomes e.g. .../openblas-pthread/liblapack.so.3).
std::string defining_file(void* symbol) {
  Dl_info info{};
  if (::dladdr(symbol, &info) == 0 || info.dli_fname == nullptr) return "an unknown library";
  char resolved[PATH_MAX];
  return ::realpath(info.dli_fname, resolved) != nullptr ? std::string(resolved) : std::string(info.dli_fname);
}

template <typename Fn>
Fn* find_symbol(const char* name) {
  return reinterpret_cast<Fn*>(::dlsym(RTLD_DEFAULT, name));  // NOLINT(cppcoreguidelines-pro-type-reinterpret-cast)
}

EigenSolverChoice choose_solver() {
  const std::string file = defining_file(reinterpret_cast<void*>(&ssyevd_));  // NOLINT
  // Every Debian OpenBLAS variant lives in a folder named openblas-<variant>; netlib's reference
  // LAPACK in lapack/. There is one libopenblas.so.0 per process (one soname), so the OpenBLAS
  // found by name is the one behind this LAPACK.
  auto* set_threads = find_symbol<void(int)>("openblas_set_num_threads");
  auto* get_config = find_symbol<const char*()>("openblas_get_config");
  if (file.find("openblas") == std::string::npos || set_threads == nullptr) {
    return {false, "Eigen SelfAdjointEigenSolver (the LAPACK here, " + file + ", is not an OpenBLAS)"};
  }
  set_threads(1);  // the refreshes run on their own thread; a threaded OpenBLAS would spawn more
  const std::string config = get_config != nullptr ? get_config() : "OpenBLAS";
  return {true, "LAPACK ssyevd (" + config + ", " + file + ")"};
}

bool lapack_solver(const Eigen::MatrixXf& m, Eigen::MatrixXf& vectors, Eigen::VectorXf& values) {
  static std::mutex lapack;
  const int n = static_cast<int>(m.rows());
  vectors = m;
  values.resize(n);
  const std::scoped_lock lock(lapack);
  int info = 0, lwork = -1, liwork = -1, iwork_size = 0;
  float work_size = 0.0F;
  ssyevd_("V", "L", &n, vectors.data(), &n, values.data(), &work_size, &lwork, &iwork_size, &liwork, &info, 1, 1);
  if (info != 0) return false;
  lwork = static_cast<int>(work_size) + 1;
  liwork = iwork_size;
  std::vector<float> work(static_cast<std::size_t>(lwork));
  std::vector<int> iwork(static_cast<std::size_t>(liwork));
  ssyevd_("V", "L", &n, vectors.data(), &n, values.data(), work.data(), &lwork, iwork.data(), &liwork, &info, 1, 1);
  return info == 0 && vectors.allFinite() && values.allFinite();
}

#else

EigenSolverChoice choose_solver() { return {false, "Eigen SelfAdjointEigenSolver (built without LAPACK)"}; }

bool lapack_solver(const Eigen::MatrixXf& m, Eigen::MatrixXf& vectors, Eigen::VectorXf& values) {
  return eigen_solver(m, vectors, values);
}

#endif

}  // namespace

const EigenSolverChoice& eigen_solver_choice() {
  static const EigenSolverChoice choice = choose_solver();
  return choice;
}

bool symmetric_eigen(const Eigen::MatrixXf& m, Eigen::MatrixXf& vectors, Eigen::VectorXf& values) {
  if (m.rows() == 0) {
    vectors.resize(0, 0);
    values.resize(0);
    return true;
  }
  return eigen_solver_choice().lapack ? lapack_solver(m, vectors, values) : eigen_solver(m, vectors, values);
}

}  // namespace xacktr::kfac::detail

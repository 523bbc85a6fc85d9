#include "symmetric_eigen.h"

#include <cstddef>
#include <mutex>
#include <vector>

#include <Eigen/Eigenvalues>

#ifdef XACKTR_KFAC_SYEVD
// LAPACK (Fortran) and OpenBLAS entry points; the trailing size_t are gfortran's hidden lengths of
// the character arguments. The names are the libraries' own.
// NOLINTBEGIN(readability-identifier-naming)
extern "C" {
void ssyevd_(const char* jobz, const char* uplo, const int* n, float* a, const int* lda, float* w, float* work,
             const int* lwork, int* iwork, const int* liwork, int* info, std::size_t jobz_len, std::size_t uplo_len);
void openblas_set_num_threads(int num_threads);
}
// NOLINTEND(readability-identifier-naming)
#endif

namespace xacktr::kfac::detail {

#ifdef XACKTR_KFAC_SYEVD

bool symmetric_eigen_uses_lapack() noexcept { return true; }

bool symmetric_eigen(const Eigen::MatrixXf& m, Eigen::MatrixXf& vectors, Eigen::VectorXf& values) {
  static std::mutex lapack;
  const int n = static_cast<int>(m.rows());
  if (n == 0) {
    vectors.resize(0, 0);
    values.resize(0);
    return true;
  }
  vectors = m;
  values.resize(n);
  const std::scoped_lock lock(lapack);
  // Whichever OpenBLAS the loader picked (the build links the serial one), it runs on this thread.
  static const bool one_thread = [] {
    openblas_set_num_threads(1);
    return true;
  }();
  (void)one_thread;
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

bool symmetric_eigen_uses_lapack() noexcept { return false; }

bool symmetric_eigen(const Eigen::MatrixXf& m, Eigen::MatrixXf& vectors, Eigen::VectorXf& values) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXf> solver(m, Eigen::ComputeEigenvectors);
  if (solver.info() != Eigen::Success) return false;
  vectors = solver.eigenvectors();
  values = solver.eigenvalues();
  return vectors.allFinite() && values.allFinite();
}

#endif

}  // namespace xacktr::kfac::detail

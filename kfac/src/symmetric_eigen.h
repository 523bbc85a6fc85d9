// Private: the eigendecomposition of a symmetric float matrix used by the refreshes
// (docs/kfac.md, "Eigendecompositions"). With XACKTR_KFAC_SYEVD the build links the generic
// liblapack.so.3, which the Debian alternatives point at one of the installed LAPACKs; the first
// call looks up which library answers `ssyevd_` and uses it when it is an OpenBLAS (serial,
// pthread or OpenMP variant; set to one thread, divide and conquer, 2.1-2.4x faster than Eigen's QR
// iteration at 513-577 wide), else Eigen's SelfAdjointEigenSolver (netlib's reference LAPACK is
// slower than Eigen). Either way: eigenvalues ascending, eigenvectors as orthonormal columns,
// deterministic for a given build, LAPACK and CPU.
// Threading: callable from any thread; the LAPACK calls are serialised by a process-wide mutex
// (a serial OpenBLAS may not be entered by two threads at once).
#pragma once

#include <string>

#include <Eigen/Core>

namespace xacktr::kfac::detail {

// Only the lower triangle of m is read. Returns false (outputs unspecified) if the solver fails or
// a result is not finite.
[[nodiscard]] bool symmetric_eigen(const Eigen::MatrixXf& m, Eigen::MatrixXf& vectors, Eigen::VectorXf& values);

// Which solver symmetric_eigen uses in this process, decided once at the first call of either.
struct EigenSolverChoice {
  bool lapack = false;      // LAPACK's ssyevd (an OpenBLAS answered), else Eigen's solver
  std::string description;  // e.g. "LAPACK ssyevd (OpenBLAS 0.3.21 ..., /usr/lib/.../liblapack.so.3)"
};
[[nodiscard]] const EigenSolverChoice& eigen_solver_choice();

}  // namespace xacktr::kfac::detail

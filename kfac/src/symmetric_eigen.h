// Private: the eigendecomposition of a symmetric float matrix used by the refreshes. With
// XACKTR_KFAC_SYEVD (the build found Debian's serial OpenBLAS, docs/kfac.md "Eigendecompositions")
// it is LAPACK's ssyevd (divide and conquer, 2.1-2.4x faster than Eigen's QR iteration at 513-577
// wide on this machine), else Eigen's SelfAdjointEigenSolver. Either way: eigenvalues ascending,
// eigenvectors as orthonormal columns, deterministic for a given build and CPU.
// Threading: callable from any thread; the OpenBLAS calls are serialised by a process-wide mutex
// (a serial OpenBLAS may not be entered by two threads at once).
#pragma once

#include <Eigen/Core>

namespace xacktr::kfac::detail {

// Only the lower triangle of m is read. Returns false (outputs unspecified) if the solver fails or
// a result is not finite.
[[nodiscard]] bool symmetric_eigen(const Eigen::MatrixXf& m, Eigen::MatrixXf& vectors, Eigen::VectorXf& values);

// True when symmetric_eigen uses LAPACK's ssyevd.
[[nodiscard]] bool symmetric_eigen_uses_lapack() noexcept;

}  // namespace xacktr::kfac::detail

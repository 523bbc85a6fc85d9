#include "gemm_roof.h"

#include <Eigen/Core>

namespace xacktr::bench {

struct GemmRoof::Operands {
  Eigen::MatrixXf a, b, c;
};

GemmRoof::GemmRoof(int size, int threads)
    : operands_(std::make_unique<Operands>(Operands{Eigen::MatrixXf::Random(size, size),
                                                    Eigen::MatrixXf::Random(size, size), Eigen::MatrixXf(size, size)})),
      size_(size),
      threads_(threads) {}

GemmRoof::~GemmRoof() = default;

void GemmRoof::run() {
  Operands& m = *operands_;
  const int g = size_;
  const int threads = threads_;
#if defined(_OPENMP)
#pragma omp parallel for num_threads(threads) schedule(static)
#endif
  for (int t = 0; t < threads; ++t) {
    const int c0 = g * t / threads;
    const int c1 = g * (t + 1) / threads;
    m.c.middleCols(c0, c1 - c0).noalias() = m.a * m.b.middleCols(c0, c1 - c0);
  }
}

double GemmRoof::flops() const { return 2.0 * size_ * size_ * static_cast<double>(size_); }

}  // namespace xacktr::bench

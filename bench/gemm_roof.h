// The GEMM roof nn_bench measures the network against: a square float GEMM with Eigen's
// single-threaded kernel, its columns split over a team of threads the way nn splits its own
// GEMMs. Built like nn (a shared library with the same ISA variants, docs/CONTRIBUTING.md "ISA
// variants"), so that the roof runs the kernels the network runs. Not thread-safe: one GemmRoof per
// thread.
#pragma once

#include <memory>

namespace xacktr::bench {

class GemmRoof {
 public:
  // Random size x size operands; `threads` >= 1 (OpenMP; 1 without it).
  GemmRoof(int size, int threads);
  ~GemmRoof();
  GemmRoof(const GemmRoof&) = delete;
  GemmRoof& operator=(const GemmRoof&) = delete;

  // One product C = A * B.
  void run();
  // Floating-point operations of one run(): 2 * size^3.
  [[nodiscard]] double flops() const;

 private:
  struct Operands;
  std::unique_ptr<Operands> operands_;
  int size_;
  int threads_;
};

}  // namespace xacktr::bench

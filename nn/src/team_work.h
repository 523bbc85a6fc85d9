#pragma once
// nn's work split over an OpenMP team (parallel.h): contiguous ranges, and the weight-gradient
// GEMMs of backward as per-part partial sums added in a fixed order (so a result depends on the
// team size, never on thread timing). Internal to nn.

#include <Eigen/Dense>
#include <algorithm>
#include <cstddef>
#include <vector>

#include "parallel.h"

namespace xacktr::nn::detail {

// Multiply-adds a layer must have before its work is split across threads.
constexpr double kParallelMinMacs = 1 << 20;

// Threads worth using for `macs` multiply-adds.
inline int team_for(int team, double macs) { return macs >= kParallelMinMacs ? team : 1; }

// Calls body(begin, count, part) for `parts` contiguous pieces of [0, total), in parallel on a team
// of `parts` threads (each running its Eigen calls single-threaded). Returns the parts used.
template <typename Body>
int split_range(int parts, Eigen::Index total, Body&& body) {
  parts = static_cast<int>(std::clamp<Eigen::Index>(parts, 1, std::max<Eigen::Index>(total, 1)));
  [[maybe_unused]] const int team = parts;
  [[maybe_unused]] const bool parallel_worthwhile = parts > 1;
  XACKTR_NN_PARALLEL_CHUNKS
  for (int p = 0; p < parts; ++p) {
    const Eigen::Index begin = total * p / parts;
    const Eigen::Index end = total * (p + 1) / parts;
    body(begin, end - begin, p);
  }
  return parts;
}

// dst = product, or dst += product: the gradient GEMMs either start or accumulate.
template <typename Dst, typename Product>
void assign_or_add(Dst&& dst, const Product& product, bool accumulate) {
  if (accumulate) {
    dst.noalias() += product;
  } else {
    dst.noalias() = product;
  }
}

// dst (=, or += with `accumulate`) G A^T, G = g_out (outputs x columns), A = inputs (inputs x
// columns), split over `parts` threads by columns into partial sums added in part order: part 0
// into dst, part p > 0 into grad_scratch[p - 1] (each at least dst's size). `via_transpose` forms
// each part as (A G^T)^T in scratch[p] (at least dst's size, one per part): Eigen then packs the
// long A as its left operand, read in its storage order, where G A^T packs it as a transposed right
// operand. On the paper net's conv layers and heads (few outputs, long inputs) that makes the GEMMs
// 1.3-1.4x faster; its fc layer's is faster as G A^T (docs/BENCHMARKS.md, "Where the network's time
// goes").
template <typename Scalar, typename Dst, typename GOut, typename Inputs, typename Buffer>
void weight_gradient(Dst dst, const GOut& g_out, const Inputs& inputs, bool via_transpose, int parts,
                     std::vector<Buffer>& scratch, std::vector<Buffer>& grad_scratch, bool accumulate) {
  using Map = Eigen::Map<Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>>;
  const auto partial = [&](int p) {
    return Map(grad_scratch[static_cast<std::size_t>(p - 1)].data(), dst.rows(), dst.cols());
  };
  parts = split_range(parts, g_out.cols(), [&](Eigen::Index b, Eigen::Index c, int p) {
    const auto g = g_out.middleCols(b, c);
    const auto a = inputs.middleCols(b, c);
    if (via_transpose) {
      Map t(scratch[static_cast<std::size_t>(p)].data(), dst.cols(), dst.rows());
      t.noalias() = a * g.transpose();
      if (p == 0) {
        assign_or_add(dst, t.transpose(), accumulate);
      } else {
        partial(p) = t.transpose();
      }
    } else if (p == 0) {
      assign_or_add(dst, g * a.transpose(), accumulate);
    } else {
      partial(p).noalias() = g * a.transpose();
    }
  });
  for (int p = 1; p < parts; ++p) dst += partial(p);
}

}  // namespace xacktr::nn::detail

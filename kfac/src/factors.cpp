#include "xacktr/kfac/factors.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <string>

#include "xacktr/core/error.h"

namespace xacktr::kfac {

void batch_covariance(const Eigen::Ref<const RowMatrixXf>& rows, float scale, Eigen::MatrixXf& out) {
  const Eigen::Index n = rows.cols();
  out.resize(n, n);
  out.setZero();
  // rows^T is column-major (n x rows): a rank-k update of the lower triangle (syrk).
  out.selfadjointView<Eigen::Lower>().rankUpdate(rows.transpose(), scale);
  for (Eigen::Index j = 0; j < n; ++j) {
    for (Eigen::Index i = j + 1; i < n; ++i) out(j, i) = out(i, j);
  }
}

void mirror_lower(Eigen::MatrixXf& m) {
  // 64 x 64 tiles: the strided writes of the transpose stay within a few cache lines' worth.
  constexpr Eigen::Index kTile = 64;
  const Eigen::Index n = m.rows();
  for (Eigen::Index jb = 0; jb < n; jb += kTile) {
    for (Eigen::Index ib = jb; ib < n; ib += kTile) {
      const Eigen::Index j_end = std::min(jb + kTile, n);
      const Eigen::Index i_end = std::min(ib + kTile, n);
      for (Eigen::Index j = jb; j < j_end; ++j) {
        for (Eigen::Index i = std::max(ib, j + 1); i < i_end; ++i) m(j, i) = m(i, j);
      }
    }
  }
}

KroneckerFactors::KroneckerFactors(const LayerShape& shape)
    : a_(Eigen::MatrixXf::Zero(shape.in_with_bias, shape.in_with_bias)),
      g_(Eigen::MatrixXf::Zero(shape.out, shape.out)) {}

namespace {

// True when rows are finite and every partial sum of products in rows^T rows stays far from
// float overflow (rows * max|x|^2 < FLT_MAX / 16), so an in-place rank update cannot produce a
// non-finite value. One vectorisable pass per row: max |x| in 8 lanes, and a sum of x * 0 that is
// NaN as soon as any x is infinite or NaN.
template <typename Rows>
bool bounded_rows(const Rows& rows) {
  if (rows.size() == 0) return true;
  constexpr Eigen::Index kLanes = 8;
  float max_abs[kLanes] = {};
  float poison[kLanes] = {};
  const Eigen::Index cols = rows.cols();
  const Eigen::Index blocked = cols - cols % kLanes;
  for (Eigen::Index r = 0; r < rows.rows(); ++r) {
    const float* x = rows.data() + r * rows.outerStride();
    for (Eigen::Index j = 0; j < blocked; j += kLanes) {
      for (Eigen::Index k = 0; k < kLanes; ++k) {
        const float v = std::fabs(x[j + k]);
        max_abs[k] = v > max_abs[k] ? v : max_abs[k];
        poison[k] += x[j + k] * 0.0F;
      }
    }
    for (Eigen::Index j = blocked; j < cols; ++j) {
      const float v = std::fabs(x[j]);
      max_abs[0] = v > max_abs[0] ? v : max_abs[0];
      poison[0] += x[j] * 0.0F;
    }
  }
  float largest = 0.0F, sum = 0.0F;
  for (Eigen::Index k = 0; k < kLanes; ++k) {
    largest = std::max(largest, max_abs[k]);
    sum += poison[k];
  }
  if (!std::isfinite(sum) || !std::isfinite(largest)) return false;
  const double m = largest;
  return m * m * static_cast<double>(rows.rows()) < static_cast<double>(FLT_MAX) / 16.0;
}

// Lower triangle of target <- w * target + scale * rows^T rows, in place (syrk).
template <typename Rows>
void fold_lower(Eigen::MatrixXf& target, const Rows& rows, float w, float scale) {
  target.triangularView<Eigen::Lower>() *= w;
  target.selfadjointView<Eigen::Lower>().rankUpdate(rows.transpose(), scale);
}

}  // namespace

bool KroneckerFactors::accumulate(const Eigen::Ref<const RowMatrixXf>& a_rows,
                                  const Eigen::Ref<const RowMatrixXf>& g_rows, int batch_size, float decay,
                                  int plain_average_batches, Eigen::MatrixXf& scratch, std::string* reason,
                                  int a_row_stride) {
  const float n_examples = static_cast<float>(batch_size);
  const float w = batches_ < plain_average_batches
                      ? static_cast<float>(static_cast<double>(batches_) / static_cast<double>(batches_ + 1))
                      : decay;
  const Eigen::Index stride = std::max(1, a_row_stride);
  const Eigen::Index offset = std::min<Eigen::Index>(static_cast<Eigen::Index>(batches_ % stride), a_rows.rows() - 1);
  const Eigen::Index used = (a_rows.rows() - offset + stride - 1) / stride;
  // Every stride-th row, without a copy: a row-major map with a multiplied outer stride.
  const Eigen::Map<const RowMatrixXf, 0, Eigen::OuterStride<>> picked(
      a_rows.data() + offset * a_rows.outerStride(), used, a_rows.cols(),
      Eigen::OuterStride<>(a_rows.outerStride() * stride));
  const float a_scale = 1.0F / static_cast<float>(used);
  const float g_scale = 1.0F / n_examples;
  if (bounded_rows(g_rows) && bounded_rows(picked)) {
    // Both batch covariances are finite: fold in place, no batch matrix, no mirroring.
    fold_lower(g_, g_rows, w, (1.0F - w) * g_scale);
    fold_lower(a_, picked, w, (1.0F - w) * a_scale);
    ++batches_;
    return true;
  }
  // Non-finite or huge rows: compute the batch covariances apart and check them first (G, then
  // A into scratch): both must be finite before either is committed.
  Eigen::MatrixXf g_batch;
  batch_covariance(g_rows, g_scale, g_batch);
  if (!g_batch.allFinite()) {
    *reason = "non-finite G-side (output gradient) statistics";
    return false;
  }
  batch_covariance(picked, a_scale, scratch);
  if (!scratch.allFinite()) {
    *reason = "non-finite A-side (input) statistics";
    return false;
  }
  // A convex combination of finite values stays finite.
  a_.triangularView<Eigen::Lower>() = w * a_ + (1.0F - w) * scratch;
  g_.triangularView<Eigen::Lower>() = w * g_ + (1.0F - w) * g_batch;
  ++batches_;
  return true;
}

void put_matrix(ByteWriter& out, const Eigen::MatrixXf& m) {
  out.put_array(std::span<const float>(m.data(), static_cast<std::size_t>(m.size())));
}

void get_matrix(ByteReader& in, Eigen::MatrixXf& m, std::string_view what) {
  const std::size_t at = in.position();
  in.get_array(std::span<float>(m.data(), static_cast<std::size_t>(m.size())), what);
  if (!m.allFinite()) {
    throw_bad_input(in.source(), "at byte " + std::to_string(at) + ": non-finite value in " + std::string(what));
  }
}

void KroneckerFactors::save(ByteWriter& out) const {
  out.put(static_cast<std::int64_t>(batches_));
  put_matrix(out, a());
  put_matrix(out, g());
}

void KroneckerFactors::load(ByteReader& in) {
  const auto batches = in.get_in_range<std::int64_t>(0, INT64_MAX, "factor batch count");
  Eigen::MatrixXf a(a_.rows(), a_.cols());
  Eigen::MatrixXf g(g_.rows(), g_.cols());
  get_matrix(in, a, "A factor");
  get_matrix(in, g, "G factor");
  batches_ = batches;
  a_.swap(a);
  g_.swap(g);
}

}  // namespace xacktr::kfac

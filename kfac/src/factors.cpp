#include "xacktr/kfac/factors.h"

#include <algorithm>
#include <bit>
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

// rows * max|x|^2 (a bound on every |entry| of rows^T rows and on every partial sum in it), or
// +infinity when a value is not finite. One vectorisable pass per row: max |x| in 8 lanes, and a
// sum of x * 0 that is NaN as soon as any x is infinite or NaN.
template <typename Rows>
double product_bound(const Rows& rows) {
  if (rows.size() == 0) return 0.0;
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
  if (!std::isfinite(sum) || !std::isfinite(largest)) return HUGE_VAL;
  const double m = largest;
  return m * m * static_cast<double>(rows.rows());
}

// Every stored value and every partial sum of a fast fold stays below this (far from FLT_MAX).
constexpr double kStoredLimit = static_cast<double>(FLT_MAX) / 16.0;

double max_abs_lower(const Eigen::MatrixXf& m) {
  double largest = 0.0;
  for (Eigen::Index j = 0; j < m.cols(); ++j) {
    largest = std::max(largest, static_cast<double>(m.col(j).tail(m.rows() - j).cwiseAbs().maxCoeff()));
  }
  return largest;
}

// Lower triangle of target += coefficient * rows^T rows, in place (syrk).
template <typename Rows>
void fold_lower(Eigen::MatrixXf& target, const Rows& rows, double coefficient) {
  target.selfadjointView<Eigen::Lower>().rankUpdate(rows.transpose(), static_cast<float>(coefficient));
}

Eigen::MatrixXf scaled_full(const Eigen::MatrixXf& lower, double scale) {
  Eigen::MatrixXf m = lower.selfadjointView<Eigen::Lower>();
  if (scale != 1.0) m *= static_cast<float>(scale);
  return m;
}

}  // namespace

Eigen::MatrixXf KroneckerFactors::a() const { return scaled_full(a_, scale_); }
Eigen::MatrixXf KroneckerFactors::g() const { return scaled_full(g_, scale_); }

void KroneckerFactors::copy_lower(Eigen::MatrixXf& a_out, Eigen::MatrixXf& g_out) const {
  const auto s = static_cast<float>(scale_);
  a_out.resize(a_.rows(), a_.cols());
  g_out.resize(g_.rows(), g_.cols());
  a_out.noalias() = s * a_;  // exact copies at scale 1
  g_out.noalias() = s * g_;
}

bool KroneckerFactors::accumulate(const Eigen::Ref<const RowMatrixXf>& a_rows,
                                  const Eigen::Ref<const RowMatrixXf>& g_rows, int batch_size,
                                  const FoldSettings& settings, Eigen::MatrixXf& scratch, std::string* reason) {
  FoldPlan plan;
  const FoldStart start = begin_fold(a_rows, g_rows, batch_size, settings, scratch, reason, &plan);
  if (start == FoldStart::kInPlace) {
    fold_part(plan, 0);
    fold_part(plan, 1);
  }
  return start != FoldStart::kRejected;
}

KroneckerFactors::FoldStart KroneckerFactors::begin_fold(const Eigen::Ref<const RowMatrixXf>& a_rows,
                                                         const Eigen::Ref<const RowMatrixXf>& g_rows, int batch_size,
                                                         const FoldSettings& settings, Eigen::MatrixXf& scratch,
                                                         std::string* reason, FoldPlan* plan) {
  const float n_examples = static_cast<float>(batch_size);
  const float w = batches_ < settings.plain_average_batches
                      ? static_cast<float>(static_cast<double>(batches_) / static_cast<double>(batches_ + 1))
                      : settings.decay;
  const Eigen::Index stride = std::max(1, settings.a_row_stride);
  const Eigen::Index offset = std::min<Eigen::Index>(static_cast<Eigen::Index>(batches_ % stride), a_rows.rows() - 1);
  const Eigen::Index used = (a_rows.rows() - offset + stride - 1) / stride;
  // Every stride-th row, without a copy: a row-major map with a multiplied outer stride.
  const Eigen::Map<const RowMatrixXf, 0, Eigen::OuterStride<>> picked(
      a_rows.data() + offset * a_rows.outerStride(), used, a_rows.cols(),
      Eigen::OuterStride<>(a_rows.outerStride() * stride));
  const float a_scale = 1.0F / static_cast<float>(used);
  const float g_scale = 1.0F / n_examples;
  // Lazy decay: scale_ *= w, or renormalise (stored *= scale_ * w, scale_ = 1) below kMinScale.
  const double next_scale = scale_ * static_cast<double>(w);
  const bool renormalise = next_scale < kMinScale;
  const double fold = static_cast<double>(1.0F - w) / (renormalise ? 1.0 : next_scale);
  const double keep = renormalise ? next_scale : 1.0;
  // Bounds on the rank update's unscaled partial sums and on the stored values after the fold
  // (stored_bound_: on the values before it).
  const double a_products = product_bound(picked), g_products = product_bound(g_rows);
  const double a_bound = stored_bound_[0] * keep + fold * a_scale * a_products;
  const double g_bound = stored_bound_[1] * keep + fold * g_scale * g_products;
  if (std::max({a_products, g_products, a_bound, g_bound}) < kStoredLimit) {
    // Both batch covariances are finite and nothing can overflow: fold in place, no batch
    // matrix, no mirroring.
    if (renormalise) {
      a_.triangularView<Eigen::Lower>() *= static_cast<float>(next_scale);
      g_.triangularView<Eigen::Lower>() *= static_cast<float>(next_scale);
    }
    scale_ = renormalise ? 1.0 : next_scale;
    stored_bound_ = {a_bound, g_bound};
    const Eigen::Index n = a_.cols();
    *plan = FoldPlan{.a_rows = picked.data(),
                     .a_used = used,
                     .a_stride = picked.outerStride(),
                     .g_rows = g_rows.data(),
                     .g_count = g_rows.rows(),
                     .g_stride = g_rows.outerStride(),
                     .a_coefficient = fold * a_scale,
                     .g_coefficient = fold * g_scale,
                     .split = settings.a_split < 0 ? n : std::min(settings.a_split, n)};
    ++batches_;
    return FoldStart::kInPlace;
  }
  // Non-finite or huge rows: compute the batch covariances apart and check them first (G, then
  // A into scratch): both must be finite before either is committed.
  Eigen::MatrixXf g_batch;
  batch_covariance(g_rows, g_scale, g_batch);
  if (!g_batch.allFinite()) {
    *reason = "non-finite G-side (output gradient) statistics";
    return FoldStart::kRejected;
  }
  batch_covariance(picked, a_scale, scratch);
  if (!scratch.allFinite()) {
    *reason = "non-finite A-side (input) statistics";
    return FoldStart::kRejected;
  }
  // A convex combination of finite values (w * factor + (1 - w) * batch) stays finite. The scale
  // is folded in (restarts at 1).
  const auto old_weight = static_cast<float>(scale_ * static_cast<double>(w));
  a_.triangularView<Eigen::Lower>() = old_weight * a_ + (1.0F - w) * scratch;
  g_.triangularView<Eigen::Lower>() = old_weight * g_ + (1.0F - w) * g_batch;
  scale_ = 1.0;
  stored_bound_ = {max_abs_lower(a_), max_abs_lower(g_)};
  ++batches_;
  return FoldStart::kFolded;
}

void KroneckerFactors::fold_part(const FoldPlan& plan, int part) {
  using Rows = Eigen::Map<const RowMatrixXf, 0, Eigen::OuterStride<>>;
  const Eigen::Index n = a_.cols(), c = plan.split;
  const Rows a(plan.a_rows, plan.a_used, n, Eigen::OuterStride<>(plan.a_stride));
  const auto coefficient = static_cast<float>(plan.a_coefficient);
  if (part == 0) {
    fold_lower(g_, Rows(plan.g_rows, plan.g_count, g_.cols(), Eigen::OuterStride<>(plan.g_stride)), plan.g_coefficient);
    if (c == 0) return;
    // Columns [0, c) of the lower triangle: its top c x c triangle and the block below it.
    a_.topLeftCorner(c, c).selfadjointView<Eigen::Lower>().rankUpdate(a.leftCols(c).transpose(), coefficient);
    if (c < n)
      a_.bottomLeftCorner(n - c, c).noalias() += coefficient * (a.rightCols(n - c).transpose() * a.leftCols(c));
    return;
  }
  if (c < n) {
    a_.bottomRightCorner(n - c, n - c)
        .selfadjointView<Eigen::Lower>()
        .rankUpdate(a.rightCols(n - c).transpose(), coefficient);
  }
}

namespace {

// A factor is stored whole but used through its lower triangle: a file whose upper triangle is not
// the mirror of the lower one, bit for bit (as save writes it), is damaged.
void get_symmetric_matrix(ByteReader& in, Eigen::MatrixXf& m, std::string_view what) {
  const std::size_t at = in.position();
  get_matrix(in, m, what);
  for (Eigen::Index j = 0; j < m.cols(); ++j) {
    for (Eigen::Index i = j + 1; i < m.rows(); ++i) {
      if (std::bit_cast<std::uint32_t>(m(i, j)) != std::bit_cast<std::uint32_t>(m(j, i))) {
        throw_bad_input(in.source(), "at byte " + std::to_string(at) + ": " + std::string(what) + " is not symmetric");
      }
    }
  }
}

}  // namespace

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
  out.put(scale_);
  put_matrix(out, scaled_full(a_, 1.0));
  put_matrix(out, scaled_full(g_, 1.0));
}

void KroneckerFactors::load(ByteReader& in, std::uint32_t version) {
  const auto batches = in.get_in_range<std::int64_t>(0, INT64_MAX, "factor batch count");
  double scale = 1.0;
  if (version >= 5) {
    const std::size_t at = in.position();
    scale = in.get<double>();
    if (!(scale >= kMinScale && scale <= 1.0)) {
      throw_bad_input(in.source(), "at byte " + std::to_string(at) + ": factor scale " + std::to_string(scale) +
                                       " is outside [2^-20, 1]");
    }
  }
  Eigen::MatrixXf a(a_.rows(), a_.cols());
  Eigen::MatrixXf g(g_.rows(), g_.cols());
  get_symmetric_matrix(in, a, "A factor");
  get_symmetric_matrix(in, g, "G factor");
  batches_ = batches;
  scale_ = scale;
  stored_bound_ = {max_abs_lower(a), max_abs_lower(g)};
  a_.swap(a);
  g_.swap(g);
}

}  // namespace xacktr::kfac

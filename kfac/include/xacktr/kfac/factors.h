// Running averages of one layer's Kronecker factors A (input side) and G (output-gradient side).
//
// Conventions (KFC, Grosse & Martens 2016, with T = spatial locations, N = examples):
//   A = 1/(N T) sum_rows a a^T      (rows: N*T im2col patches / inputs, bias column = 1 last)
//   G = 1/N     sum_rows g g^T      (rows: N*T per-location gradients of the per-example sampled
//                                    log-likelihood w.r.t. the layer's pre-activation outputs)
// so that A (x) G = T * mean_t E[a_t a_t^T] (x) mean_t E[g_t g_t^T], the KFC block Fisher under
// independent activations/derivatives, spatial homogeneity and spatially uncorrelated
// derivatives. Baselines' kfac.py splits the same product as (A / T) (x) (T^2 G_mean); only the
// product (and the trace-normalised pi of factored damping) enters the update, so both give
// identical updates. For fc layers T = 1 and both are the plain second moments.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "xacktr/core/binary_io.h"
#include "xacktr/kfac/config.h"

namespace xacktr::kfac {

class KroneckerFactors {
 public:
  explicit KroneckerFactors(const LayerShape& shape);

  // Folds one batch in: new = w * old + (1 - w) * batch with w = n / (n + 1) for the first
  // settings.plain_average_batches batches (n = batches so far) and w = settings.decay afterwards. Returns false,
  // with the reason in *reason, and changes nothing if a batch covariance is not finite.
  // Only the lower triangles are updated (symmetric rank-k updates in place when the rows are
  // finite and small enough that no sum can overflow; otherwise through `scratch`, checked).
  // Lazy decay: the stored matrices are the factors divided by scale() (the product of the w's
  // since the last renormalisation), so a fold is scale *= w and one rank update by
  // (1 - w) / scale, without a pass over the whole matrix for the "w * old"; when scale would fall
  // below kMinScale (and at the first batch, w = 0) the stored matrices are multiplied by it once
  // and it restarts at 1.
  // settings.a_row_stride s >= 1 (conv layers): the batch A uses only rows o, o + s, o + 2s, ... with
  // o = batches() mod s, as 1/rows_used sum a a^T (an estimate of the full-row A; averaged over s
  // consecutive batches of the same data it equals the full one). G always uses every row.
  // `scratch` is caller-owned workspace (resized as needed). Shapes must have been validated.
  struct FoldSettings {
    float decay = 0.99F;
    int plain_average_batches = 1;
    int a_row_stride = 1;
    // Clamped to [0, in_with_bias] (negative: in_with_bias): the column where the in-place A
    // update is cut in two (see begin_fold); the result depends on it, bit for bit, but not on
    // how the parts run.
    Eigen::Index a_split = -1;
  };
  bool accumulate(const Eigen::Ref<const RowMatrixXf>& a_rows, const Eigen::Ref<const RowMatrixXf>& g_rows,
                  int batch_size, const FoldSettings& settings, Eigen::MatrixXf& scratch, std::string* reason);

  // accumulate() in pieces, so that two threads can share one large factor: begin_fold() takes
  // the same arguments and does all but the in-place rank updates. kInPlace: those remain, and
  // fold_part(*plan, 0) and fold_part(*plan, 1) must each run once, in either order or
  // concurrently (they write disjoint parts: part 0 all of G and A's columns [0, split), part 1
  // A's columns [split, n)); the rows must stay valid until then. kFolded: the checked path
  // already folded the batch. kRejected: nothing changed, *reason says why.
  enum class FoldStart { kInPlace, kFolded, kRejected };
  struct FoldPlan {
    const float* a_rows = nullptr;  // the used A rows: a_used x n, row r at a_rows + r * a_stride
    Eigen::Index a_used = 0, a_stride = 0;
    const float* g_rows = nullptr;  // all G rows: g_count x out, row r at g_rows + r * g_stride
    Eigen::Index g_count = 0, g_stride = 0;
    double a_coefficient = 0.0, g_coefficient = 0.0;
    Eigen::Index split = 0;
  };
  [[nodiscard]] FoldStart begin_fold(const Eigen::Ref<const RowMatrixXf>& a_rows,
                                     const Eigen::Ref<const RowMatrixXf>& g_rows, int batch_size,
                                     const FoldSettings& settings, Eigen::MatrixXf& scratch, std::string* reason,
                                     FoldPlan* plan);
  void fold_part(const FoldPlan& plan, int part);

  // The factors as full symmetric matrices (mirrored from the stored lower triangles: a copy).
  [[nodiscard]] Eigen::MatrixXf a() const;
  [[nodiscard]] Eigen::MatrixXf g() const;
  // a_out, g_out (resized as needed: same shapes again allocate nothing) = the factors' lower
  // triangles; their strict upper parts are unspecified (see mirror_lower). One pass each.
  void copy_lower(Eigen::MatrixXf& a_out, Eigen::MatrixXf& g_out) const;
  [[nodiscard]] std::int64_t batches() const noexcept { return batches_; }
  // The lazy-decay scale of the stored matrices, in [kMinScale, 1] (see accumulate).
  [[nodiscard]] double scale() const noexcept { return scale_; }
  static constexpr double kMinScale = 1.0 / (1 << 20);

  void save(ByteWriter& out) const;
  // Reads into a temporary and commits only when complete (throws kBadInput on damage).
  // `version`: the kfac state version; before 5 no scale is stored (it is 1).
  void load(ByteReader& in, std::uint32_t version);

 private:
  // Symmetric; only the lower triangles are maintained (the strict upper parts are not read).
  // The factors are scale_ * a_ and scale_ * g_.
  Eigen::MatrixXf a_;
  Eigen::MatrixXf g_;
  double scale_ = 1.0;
  // Upper bounds on max |stored value| of a_ and g_ (exact after a load or a checked fold,
  // grown by each fast fold's bound): a fast fold happens only while they stay far below
  // FLT_MAX, which lazy decay (stored = factor / scale) needs, as the stored values can exceed
  // every batch's by up to 1 / kMinScale.
  std::array<double, 2> stored_bound_ = {0.0, 0.0};
  std::int64_t batches_ = 0;
};

// Overwrites the strict upper triangle of the square m with the transpose of its lower one, in
// place: the full symmetric matrix a_lower() / g_lower() stand for.
void mirror_lower(Eigen::MatrixXf& m);

// Batch covariance scale * rows^T rows into `out` (symmetric, full storage).
void batch_covariance(const Eigen::Ref<const RowMatrixXf>& rows, float scale, Eigen::MatrixXf& out);

// Writes / reads a float matrix of known shape (reading checks that every value is finite).
void put_matrix(ByteWriter& out, const Eigen::MatrixXf& m);
void get_matrix(ByteReader& in, Eigen::MatrixXf& m, std::string_view what);

}  // namespace xacktr::kfac

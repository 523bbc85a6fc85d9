// One layer's inverse of the damped Kronecker-factored Fisher, computed from a snapshot of its
// factors, and its application to a weight gradient (out x in_with_bias, bias column last).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "xacktr/core/binary_io.h"
#include "xacktr/kfac/config.h"

namespace xacktr::kfac {

struct LayerPreconditioner {
  InverseMethod method = InverseMethod::kEigenExactDamping;
  float damping = 0.0F;
  // kEigenExactDamping: eigenbases and eigenvalues clipped at zero.
  Eigen::MatrixXf q_a, q_g;
  Eigen::VectorXf e_a, e_g;
  // Factored methods: g_inv = (G + sqrt(eps)/pi I)^-1, dense and symmetric (out x out), so the G
  // side of an update is one GEMM. kCholeskyFactoredDamping: l_a = lower Cholesky factor of
  // A + pi sqrt(eps) I. kLowRankFactoredDamping: the A side as (A + pi sqrt(eps) I)^-1 ~
  // diag(d_inv) - w w^T (w: in_with_bias x rank), see InverseMethod; `basis` is the orthonormal
  // Ritz basis (in_with_bias x sketch width) the range finder ended in, the start of the next
  // refresh when LowRankOptions::warm_start.
  Eigen::MatrixXf l_a, g_inv;
  // Factored methods with LowRankOptions::g_tolerance > 0, derived from g_inv (in compute() and
  // load(), never stored): g_inv ~ g_c I + g_v diag(g_s) g_v^T, g_v the eigenvectors of g_inv's
  // k smallest eigenvalues (G's largest), every other eigenvalue replaced by g_c within relative
  // g_tolerance. Empty g_v: the G side uses the dense g_inv (truncating would not be cheaper).
  Eigen::MatrixXf g_v;
  Eigen::VectorXf g_s;
  float g_c = 0.0F;
  Eigen::VectorXf d_inv;
  Eigen::MatrixXf w;
  Eigen::MatrixXf basis;
  float pi = 1.0F;

  // Computes from symmetric factors a, g (full storage). Returns false with *failure set if the
  // solver fails or the result is not finite. `low_rank` is used by kLowRankFactoredDamping only;
  // so is `warm_basis` (the previous refresh's `basis`, nullptr or ignored when its shape does not
  // fit or low_rank.warm_start is off). `same_a`: a kEigenExactDamping preconditioner computed
  // from a bitwise-equal A, whose eigenbasis is reused instead of decomposing a again.
  [[nodiscard]] bool compute(InverseMethod m, const Eigen::MatrixXf& a, const Eigen::MatrixXf& g, float eps,
                             std::string* failure, const LowRankOptions& low_rank = {},
                             const Eigen::MatrixXf* warm_basis = nullptr, const LayerPreconditioner* same_a = nullptr);

  // out = preconditioned gradient (column-major, same shape as grad). `work` is caller-owned
  // scratch. The factored methods split their work into two fixed halves (rows for the A side,
  // columns for the G side), the second on a helper thread when `parallel`; the result does not
  // depend on `parallel`.
  void apply(const Eigen::Ref<const Eigen::MatrixXf>& grad, Eigen::MatrixXf& out, Eigen::MatrixXf& work,
             bool parallel = false) const;

  void save(ByteWriter& out) const;
  // Reads a record for a layer with factor dimensions (dim_a, dim_g) and derives g_v, g_s, g_c
  // with `g_tolerance` (as compute() did: bit-identical); throws kBadInput and leaves *this
  // unchanged on failure.
  void load(ByteReader& in, int dim_a, int dim_g, float g_tolerance);
};

// The solver of the refreshes' symmetric eigendecompositions in this process, chosen at run time
// from the LAPACK the Debian alternatives selected: "LAPACK ssyevd (<OpenBLAS config>, <file>)" or
// "Eigen SelfAdjointEigenSolver (<why>)" (docs/kfac.md, "Eigendecompositions").
[[nodiscard]] const std::string& eigendecomposition_backend();

// pi = sqrt((tr A / dim A) / (tr G / dim G)), 1 when either trace is not positive and finite.
[[nodiscard]] float trace_norm_ratio(const Eigen::MatrixXf& a, const Eigen::MatrixXf& g);

// The preconditioners of all layers computed from one snapshot of the factors.
struct PreconditionerSet {
  std::vector<LayerPreconditioner> layers;
  bool ok = false;
  std::string failure;  // first layer that failed and why, when !ok
};

// Computes every layer from the given factors (same order as `methods`). `warm_bases`: empty, or
// one entry per layer (nullptr = none), see LayerPreconditioner::compute. An exact-damping layer
// whose A equals an earlier exact-damping layer's bit for bit reuses its eigenbasis (identical
// results, one decomposition). Deterministic: the
// inline and the background refresh both call this with the same inputs and produce
// bit-identical results.
[[nodiscard]] PreconditionerSet compute_preconditioners(const std::vector<const Eigen::MatrixXf*>& a,
                                                        const std::vector<const Eigen::MatrixXf*>& g,
                                                        const std::vector<InverseMethod>& methods,
                                                        const std::vector<std::string>& names, float eps,
                                                        const LowRankOptions& low_rank = {},
                                                        const std::vector<const Eigen::MatrixXf*>& warm_bases = {});

// The A side of kLowRankFactoredDamping: from a symmetric a (full storage) and shift > 0, the
// approximation (a + shift I)^-1 ~ diag(d_inv) - w w^T of rank min(options.rank, sketch width).
// Cold start: a Gaussian sketch from options.seed and options.power_iterations subspace
// iterations (power_iterations + 2 products a x sketch). Warm start (warm_basis of shape
// a.rows() x sketch width, used only when options.warm_start): one subspace iteration from that
// basis (2 products). If basis_out is given it receives the final orthonormal Ritz basis (same
// shape), descending Ritz values. Deterministic. Returns false if a solver fails or the result is
// not finite.
[[nodiscard]] bool low_rank_damped_inverse(const Eigen::MatrixXf& a, float shift, const LowRankOptions& options,
                                           Eigen::VectorXf& d_inv, Eigen::MatrixXf& w,
                                           const Eigen::MatrixXf* warm_basis = nullptr,
                                           Eigen::MatrixXf* basis_out = nullptr);

// The sketch width options.rank + options.oversampling clamped to [1, n].
[[nodiscard]] Eigen::Index low_rank_sketch_width(Eigen::Index n, const LowRankOptions& options);

}  // namespace xacktr::kfac

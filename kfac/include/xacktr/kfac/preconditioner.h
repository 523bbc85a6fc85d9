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
  // kCholeskyFactoredDamping: lower Cholesky factors of A + pi sqrt(eps) I, G + sqrt(eps)/pi I.
  Eigen::MatrixXf l_a, l_g;
  float pi = 1.0F;

  // Computes from symmetric factors a, g. Returns false with *failure set if the solver fails
  // or the result is not finite.
  [[nodiscard]] bool compute(InverseMethod m, const Eigen::MatrixXf& a, const Eigen::MatrixXf& g, float eps,
                             std::string* failure);

  // out = preconditioned gradient (column-major, same shape as grad). `work` is caller-owned
  // scratch. kCholeskyFactoredDamping splits the solves into two fixed halves (rows for the A
  // side, columns for the G side), the second on a helper thread when `parallel`; the result
  // does not depend on `parallel`.
  void apply(const Eigen::Ref<const Eigen::MatrixXf>& grad, Eigen::MatrixXf& out, Eigen::MatrixXf& work,
             bool parallel = false) const;

  void save(ByteWriter& out) const;
  // Reads a record for a layer with factor dimensions (dim_a, dim_g); throws kBadInput.
  void load(ByteReader& in, int dim_a, int dim_g);
};

// pi = sqrt((tr A / dim A) / (tr G / dim G)), 1 when either trace is not positive and finite.
[[nodiscard]] float trace_norm_ratio(const Eigen::MatrixXf& a, const Eigen::MatrixXf& g);

// The preconditioners of all layers computed from one snapshot of the factors.
struct PreconditionerSet {
  std::vector<LayerPreconditioner> layers;
  bool ok = false;
  std::string failure;  // first layer that failed and why, when !ok
};

// Computes every layer from the given factors (same order as `methods`). Deterministic: the
// inline and the background refresh both call this and produce bit-identical results.
[[nodiscard]] PreconditionerSet compute_preconditioners(const std::vector<const Eigen::MatrixXf*>& a,
                                                        const std::vector<const Eigen::MatrixXf*>& g,
                                                        const std::vector<InverseMethod>& methods,
                                                        const std::vector<std::string>& names, float eps);

}  // namespace xacktr::kfac

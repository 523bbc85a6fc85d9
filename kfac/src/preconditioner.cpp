#include "xacktr/kfac/preconditioner.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include "symmetric_eigen.h"
#include "two_way.h"
#include "xacktr/core/error.h"
#include "xacktr/core/rng.h"
#include "xacktr/kfac/factors.h"

namespace xacktr::kfac {
namespace {

bool eigen_decompose(const Eigen::MatrixXf& m, Eigen::MatrixXf& q, Eigen::VectorXf& e) {
  if (!detail::symmetric_eigen(m, q, e)) return false;
  e = e.cwiseMax(0.0F);  // clipped at zero before damping
  return true;
}

bool damped_cholesky(const Eigen::MatrixXf& m, float shift, Eigen::MatrixXf& l) {
  Eigen::MatrixXf damped = m;
  damped.diagonal().array() += shift;
  Eigen::LLT<Eigen::MatrixXf> llt(damped);
  if (llt.info() != Eigen::Success) return false;
  l = llt.matrixL();
  return l.allFinite();
}

// inverse = (m + shift I)^-1 from its Cholesky factor, symmetrized (full storage).
bool damped_inverse(const Eigen::MatrixXf& m, float shift, Eigen::MatrixXf& inverse) {
  Eigen::MatrixXf damped = m;
  damped.diagonal().array() += shift;
  const Eigen::LLT<Eigen::MatrixXf> llt(damped);
  if (llt.info() != Eigen::Success) return false;
  inverse = llt.solve(Eigen::MatrixXf::Identity(m.rows(), m.cols()));
  inverse = (0.5F * (inverse + inverse.transpose())).eval();
  return inverse.allFinite();
}

// g_inv ~ c I + v diag(s) v^T (LayerPreconditioner::g_v): g_inv's eigenvalues l_0 <= ... <= l_max;
// the smallest k (G's largest) are kept, the rest replaced by c = 2 l_k l_max / (l_k + l_max),
// whose relative error over [l_k, l_max] is at most (l_max - l_k) / (l_max + l_k) <= tolerance.
// Leaves v empty (dense G side) when tolerance <= 0, the solver fails or k > n / 3.
void truncate_g_inverse(const Eigen::MatrixXf& g_inv, float tolerance, Eigen::MatrixXf& v, Eigen::VectorXf& s,
                        float& c) {
  v.resize(0, 0);
  s.resize(0);
  c = 0.0F;
  const Eigen::Index n = g_inv.rows();
  if (!(tolerance > 0.0F) || n < 3) return;
  Eigen::MatrixXf vectors;
  Eigen::VectorXf l;
  if (!detail::symmetric_eigen(g_inv, vectors, l)) return;
  const float l_max = l(n - 1);
  if (!(l(0) > 0.0F)) return;  // symmetric_eigen's results are finite
  Eigen::Index k = 0;
  while (k < n && (l_max - l(k)) > tolerance * (l_max + l(k))) ++k;
  if (3 * k > n) return;
  const float shared = 2.0F * l(k) * l_max / (l(k) + l_max);
  Eigen::MatrixXf kept = vectors.leftCols(k);
  Eigen::VectorXf weights = l.head(k).array() - shared;
  if (!weights.allFinite() || !std::isfinite(shared)) return;
  v.swap(kept);
  s.swap(weights);
  c = shared;
}

// Replaces the columns of y by an orthonormal basis of their span (thin Householder QR).
bool orthonormalize(Eigen::MatrixXf& y) {
  const Eigen::HouseholderQR<Eigen::MatrixXf> qr(y);
  y = qr.householderQ() * Eigen::MatrixXf::Identity(y.rows(), y.cols());
  return y.allFinite();
}

double trace_mean(const Eigen::MatrixXf& m) {
  double sum = 0.0;
  for (Eigen::Index i = 0; i < m.rows(); ++i) sum += static_cast<double>(m(i, i));
  return sum / static_cast<double>(m.rows());
}

// x^T y (a float GEMM) in double, symmetrised: the small projected matrices of the range finders.
Eigen::MatrixXd symmetric_product(const Eigen::MatrixXf& x, const Eigen::MatrixXf& y) {
  Eigen::MatrixXf product(x.cols(), y.cols());
  product.noalias() = x.transpose() * y;
  const Eigen::MatrixXd d = product.cast<double>();
  return 0.5 * (d + d.transpose());
}

// Randomized subspace iteration (Halko, Martinsson & Tropp 2011, Alg. 4.4) from a fixed
// Gaussian test matrix (options.power_iterations iterations), or one iteration from `start`, then
// Rayleigh-Ritz in the final basis: options.power_iterations + 2 products with a cold, 2 warm.
// theta: the top k Ritz values (descending, clipped at 0), u their Ritz vectors; *basis_out (if
// given): all width Ritz vectors, largest first.
bool subspace_iteration(const Eigen::MatrixXf& a, const LowRankOptions& options, Eigen::Index width, Eigen::Index k,
                        const Eigen::MatrixXf* start, Eigen::VectorXd& theta, Eigen::MatrixXf& u,
                        Eigen::MatrixXf* basis_out) {
  const Eigen::Index n = a.rows();
  Eigen::MatrixXf q(n, width);
  Eigen::MatrixXf y(n, width);
  if (start != nullptr) {
    y.noalias() = a * *start;
  } else {
    Rng rng(options.seed);
    for (Eigen::Index i = 0; i < q.size(); ++i) q.data()[i] = static_cast<float>(rng.normal());
    y.noalias() = a * q;
    for (int it = 0; it < options.power_iterations; ++it) {
      if (!orthonormalize(y)) return false;
      q.noalias() = a * y;
      y.swap(q);
    }
  }
  if (!orthonormalize(y)) return false;
  q.noalias() = a * y;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(symmetric_product(y, q));
  if (eig.info() != Eigen::Success) return false;
  // Ascending eigenvalues: the top k are the last k.
  theta = eig.eigenvalues().tail(k).reverse().cwiseMax(0.0);
  const Eigen::MatrixXf s = eig.eigenvectors().rightCols(k).rowwise().reverse().cast<float>();
  u.noalias() = y * s;
  if (basis_out != nullptr) {
    const Eigen::MatrixXf all = eig.eigenvectors().rowwise().reverse().cast<float>();
    basis_out->resize(n, width);
    basis_out->noalias() = y * all;
  }
  return u.allFinite();
}

// Single-pass Nystrom approximation A ~ Y (Omega^T Y)^-1 Y^T with Y = A Omega from the previous
// refresh's orthonormal basis Omega (Tropp, Yurtsever, Udell & Cevher 2017, Alg. 3, with the
// stabilising shift nu): one product with A where subspace_iteration needs two. Its range is
// range(A Omega), as one subspace iteration's. theta, u: the top k eigenpairs of the
// approximation (descending); *basis_out: an orthonormal basis of range(Y), the next start.
// Returns false (the caller falls back to subspace_iteration) if a factorisation fails.
bool nystrom_from_basis(const Eigen::MatrixXf& a, const Eigen::MatrixXf& omega, Eigen::Index k, Eigen::VectorXd& theta,
                        Eigen::MatrixXf& u, Eigen::MatrixXf* basis_out) {
  const Eigen::Index n = a.rows(), width = omega.cols();
  Eigen::MatrixXf y(n, width);
  y.noalias() = a * omega;
  const double nu =
      std::sqrt(static_cast<double>(n)) * static_cast<double>(FLT_EPSILON) * static_cast<double>(y.norm());
  if (!(nu > 0.0) || !std::isfinite(nu)) return false;
  y += static_cast<float>(nu) * omega;
  const Eigen::LLT<Eigen::MatrixXd> llt(symmetric_product(omega, y));
  if (llt.info() != Eigen::Success) return false;
  // F = Y L^-T (n x width): A + nu I ~ F F^T. Its SVD F = U S V^T through the Gram matrix
  // F^T F = V S^2 V^T (double), U = F V S^-1 for the top k; eigenvalues S^2 - nu.
  Eigen::MatrixXd ft = y.transpose().cast<double>();
  llt.matrixL().solveInPlace(ft);
  const Eigen::MatrixXf f = ft.transpose().cast<float>();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(symmetric_product(f, f));
  if (eig.info() != Eigen::Success) return false;
  const Eigen::VectorXd s2 = eig.eigenvalues().tail(k).reverse();
  if (!(s2.minCoeff() > 0.0)) return false;
  theta = (s2.array() - nu).cwiseMax(0.0);
  Eigen::MatrixXd v = eig.eigenvectors().rightCols(k).rowwise().reverse();
  v = v * s2.cwiseSqrt().cwiseInverse().asDiagonal();
  u.noalias() = f * v.cast<float>();
  if (!u.allFinite()) return false;
  if (basis_out != nullptr) {
    *basis_out = y;
    if (!orthonormalize(*basis_out)) return false;
  }
  return true;
}

}  // namespace

Eigen::Index low_rank_sketch_width(Eigen::Index n, const LowRankOptions& options) {
  return std::clamp<Eigen::Index>(
      static_cast<Eigen::Index>(options.rank) + static_cast<Eigen::Index>(options.oversampling), 1, n);
}

bool low_rank_damped_inverse(const Eigen::MatrixXf& a, float shift, const LowRankOptions& options,
                             Eigen::VectorXf& d_inv, Eigen::MatrixXf& w, const Eigen::MatrixXf* warm_basis,
                             Eigen::MatrixXf* basis_out) {
  const Eigen::Index n = a.rows();
  const Eigen::Index width = low_rank_sketch_width(n, options);
  const Eigen::Index k = std::clamp<Eigen::Index>(options.rank, 1, width);
  const bool warm = options.warm_start && warm_basis != nullptr && warm_basis->rows() == n &&
                    warm_basis->cols() == width && warm_basis->allFinite();
  Eigen::VectorXd theta;    // the top k eigenvalue estimates, descending
  Eigen::MatrixXf u(n, k);  // their orthonormal eigenvector estimates
  if (!(warm && nystrom_from_basis(a, *warm_basis, k, theta, u, basis_out)) &&
      !subspace_iteration(a, options, width, k, warm ? warm_basis : nullptr, theta, u, basis_out)) {
    return false;
  }
  // D = residual diagonal (clipped at 0) + shift; z = D^-1/2 U theta^1/2.
  Eigen::VectorXd d(n);
  Eigen::MatrixXd z(n, k);
  for (Eigen::Index i = 0; i < n; ++i) {
    double fit = 0.0;
    for (Eigen::Index j = 0; j < k; ++j) {
      const double uij = u(i, j);
      fit += theta(j) * uij * uij;
    }
    d(i) = std::max(0.0, static_cast<double>(a(i, i)) - fit) + static_cast<double>(shift);
  }
  const Eigen::VectorXd root_theta = theta.cwiseSqrt();
  for (Eigen::Index j = 0; j < k; ++j) {
    for (Eigen::Index i = 0; i < n; ++i) z(i, j) = static_cast<double>(u(i, j)) * root_theta(j) / std::sqrt(d(i));
  }
  // Woodbury: (D + U theta U^T)^-1 = D^-1 - V M^-1 V^T, V = D^-1/2 z, M = I + z^T z = L L^T,
  // so the correction is W W^T with W^T = L^-1 V^T.
  Eigen::MatrixXd m = Eigen::MatrixXd::Identity(k, k);
  m.selfadjointView<Eigen::Lower>().rankUpdate(z.transpose(), 1.0);
  const Eigen::LLT<Eigen::MatrixXd> llt(m);
  if (llt.info() != Eigen::Success) return false;
  Eigen::MatrixXd vt = (d.cwiseSqrt().cwiseInverse().asDiagonal() * z).transpose();
  llt.matrixL().solveInPlace(vt);
  w = vt.transpose().cast<float>();
  d_inv = d.cwiseInverse().cast<float>();
  return w.allFinite() && d_inv.allFinite();
}

const std::string& eigendecomposition_backend() { return detail::eigen_solver_choice().description; }

float trace_norm_ratio(const Eigen::MatrixXf& a, const Eigen::MatrixXf& g) {
  const double ta = trace_mean(a);
  const double tg = trace_mean(g);
  if (!(ta > 0.0) || !(tg > 0.0) || !std::isfinite(ta) || !std::isfinite(tg)) return 1.0F;
  const auto pi = static_cast<float>(std::sqrt(ta / tg));
  return std::isfinite(pi) && pi > 0.0F ? pi : 1.0F;
}

bool LayerPreconditioner::compute(InverseMethod m, const Eigen::MatrixXf& a, const Eigen::MatrixXf& g, float eps,
                                  std::string* failure, const LowRankOptions& low_rank,
                                  const Eigen::MatrixXf* warm_basis, const LayerPreconditioner* same_a) {
  method = m;
  damping = eps;
  q_a.resize(0, 0);
  q_g.resize(0, 0);
  e_a.resize(0);
  e_g.resize(0);
  l_a.resize(0, 0);
  g_inv.resize(0, 0);
  g_v.resize(0, 0);
  g_s.resize(0);
  g_c = 0.0F;
  d_inv.resize(0);
  w.resize(0, 0);
  basis.resize(0, 0);
  pi = 1.0F;
  if (m == InverseMethod::kEigenExactDamping) {
    if (same_a != nullptr && same_a->method == InverseMethod::kEigenExactDamping && same_a->q_a.rows() == a.rows()) {
      q_a = same_a->q_a;
      e_a = same_a->e_a;
    } else if (!eigen_decompose(a, q_a, e_a)) {
      *failure = "eigendecomposition of A failed or is not finite";
      return false;
    }
    if (!eigen_decompose(g, q_g, e_g)) {
      *failure = "eigendecomposition of G failed or is not finite";
      return false;
    }
    return true;
  }
  pi = trace_norm_ratio(a, g);
  const float root_eps = std::sqrt(eps);
  if (m == InverseMethod::kLowRankFactoredDamping) {
    if (!low_rank_damped_inverse(a, pi * root_eps, low_rank, d_inv, w, warm_basis, &basis)) {
      *failure = "low-rank approximation of the damped A failed or is not finite";
      return false;
    }
  } else if (!damped_cholesky(a, pi * root_eps, l_a)) {
    *failure = "Cholesky factorisation of the damped A failed";
    return false;
  }
  if (!damped_inverse(g, root_eps / pi, g_inv)) {
    *failure = "Cholesky factorisation of the damped G failed";
    return false;
  }
  truncate_g_inverse(g_inv, low_rank.g_tolerance, g_v, g_s, g_c);
  return true;
}

void LayerPreconditioner::apply(const Eigen::Ref<const Eigen::MatrixXf>& grad, Eigen::MatrixXf& out,
                                Eigen::MatrixXf& work, bool parallel) const {
  if (method == InverseMethod::kEigenExactDamping) {
    work.resize(grad.rows(), grad.cols());
    out.resize(grad.rows(), grad.cols());
    out.noalias() = q_g.transpose() * grad;
    work.noalias() = out * q_a;
    for (Eigen::Index j = 0; j < work.cols(); ++j) {
      for (Eigen::Index i = 0; i < work.rows(); ++i) work(i, j) /= e_g(i) * e_a(j) + damping;
    }
    out.noalias() = work * q_a.transpose();
    work.noalias() = q_g * out;
    out.swap(work);
    return;
  }
  // work = dW A_damped^-1, independent per row of dW: kCholeskyFactoredDamping right-solves with
  // L_A^-T L_A^-1; kLowRankFactoredDamping multiplies by diag(d_inv) - w w^T (two GEMMs).
  const bool low_rank = method == InverseMethod::kLowRankFactoredDamping;
  if (low_rank) {
    work.resize(grad.rows(), grad.cols());
  } else {
    work = grad;
  }
  auto a_side = [&](Eigen::Index first, Eigen::Index count) {
    if (count == 0) return;
    auto rows = work.middleRows(first, count);
    if (low_rank) {
      const auto in = grad.middleRows(first, count);
      Eigen::MatrixXf t(count, w.cols());
      t.noalias() = in * w;
      rows.noalias() = in * d_inv.asDiagonal();
      rows.noalias() -= t * w.transpose();
      return;
    }
    l_a.transpose().triangularView<Eigen::Upper>().solveInPlace<Eigen::OnTheRight>(rows);
    l_a.triangularView<Eigen::Lower>().solveInPlace<Eigen::OnTheRight>(rows);
  };
  const Eigen::Index half_rows = work.rows() / 2;
  detail::run_two_way(
      parallel && half_rows > 0, [&] { a_side(0, half_rows); }, [&] { a_side(half_rows, work.rows() - half_rows); });
  // out = G_damped^-1 work, independent per column: one GEMM by the dense inverse, or
  // g_c work + g_v diag(g_s) g_v^T work (two thin GEMMs).
  out.resize(grad.rows(), grad.cols());
  auto g_side = [&](Eigen::Index first, Eigen::Index count) {
    if (count == 0) return;
    const auto in = work.middleCols(first, count);
    auto result = out.middleCols(first, count);
    if (g_v.cols() == 0) {
      result.noalias() = g_inv * in;
      return;
    }
    Eigen::MatrixXf t(g_v.cols(), count);
    t.noalias() = g_v.transpose() * in;
    t = g_s.asDiagonal() * t;
    result = g_c * in;
    result.noalias() += g_v * t;
  };
  const Eigen::Index half_cols = out.cols() / 2;
  detail::run_two_way(
      parallel && half_cols > 0, [&] { g_side(0, half_cols); }, [&] { g_side(half_cols, out.cols() - half_cols); });
}

void LayerPreconditioner::save(ByteWriter& out) const {
  out.put(static_cast<std::uint8_t>(method));
  out.put(damping);
  if (method == InverseMethod::kEigenExactDamping) {
    put_matrix(out, q_a);
    out.put_array(std::span<const float>(e_a.data(), static_cast<std::size_t>(e_a.size())));
    put_matrix(out, q_g);
    out.put_array(std::span<const float>(e_g.data(), static_cast<std::size_t>(e_g.size())));
  } else if (method == InverseMethod::kCholeskyFactoredDamping) {
    out.put(pi);
    put_matrix(out, l_a);
    put_matrix(out, g_inv);
  } else {
    out.put(pi);
    out.put(static_cast<std::uint32_t>(w.cols()));
    out.put_array(std::span<const float>(d_inv.data(), static_cast<std::size_t>(d_inv.size())));
    put_matrix(out, w);
    put_matrix(out, g_inv);
    out.put(static_cast<std::uint32_t>(basis.cols()));
    put_matrix(out, basis);
  }
}

void LayerPreconditioner::load(ByteReader& in, int dim_a, int dim_g, float g_tolerance) {
  LayerPreconditioner next;
  const auto m = in.get_in_range<std::uint8_t>(0, 2, "preconditioner method");
  next.method = static_cast<InverseMethod>(m);
  const std::size_t at = in.position();
  next.damping = in.get<float>();
  if (!std::isfinite(next.damping) || next.damping <= 0.0F) {
    throw_bad_input(in.source(), "at byte " + std::to_string(at) + ": bad preconditioner damping");
  }
  auto get_vector = [&](Eigen::VectorXf& v, int n, std::string_view what) {
    v.resize(n);
    const std::size_t pos = in.position();
    in.get_array(std::span<float>(v.data(), static_cast<std::size_t>(n)), what);
    if (!v.allFinite() || (v.array() < 0.0F).any()) {
      throw_bad_input(in.source(), "at byte " + std::to_string(pos) + ": bad " + std::string(what));
    }
  };
  if (next.method == InverseMethod::kEigenExactDamping) {
    next.q_a.resize(dim_a, dim_a);
    get_matrix(in, next.q_a, "A eigenbasis");
    get_vector(next.e_a, dim_a, "A eigenvalues");
    next.q_g.resize(dim_g, dim_g);
    get_matrix(in, next.q_g, "G eigenbasis");
    get_vector(next.e_g, dim_g, "G eigenvalues");
  } else {
    const std::size_t pos = in.position();
    next.pi = in.get<float>();
    if (!std::isfinite(next.pi) || next.pi <= 0.0F) {
      throw_bad_input(in.source(), "at byte " + std::to_string(pos) + ": bad trace-norm ratio pi");
    }
    if (next.method == InverseMethod::kCholeskyFactoredDamping) {
      next.l_a.resize(dim_a, dim_a);
      get_matrix(in, next.l_a, "A Cholesky factor");
    } else {
      const auto rank =
          in.get_in_range<std::uint32_t>(1, static_cast<std::uint32_t>(dim_a), "low-rank A approximation rank");
      const std::size_t at = in.position();
      get_vector(next.d_inv, dim_a, "low-rank A inverse diagonal");
      if ((next.d_inv.array() <= 0.0F).any()) {
        throw_bad_input(in.source(), "at byte " + std::to_string(at) + ": non-positive low-rank A inverse diagonal");
      }
      next.w.resize(dim_a, static_cast<Eigen::Index>(rank));
      get_matrix(in, next.w, "low-rank A correction");
    }
    next.g_inv.resize(dim_g, dim_g);
    get_matrix(in, next.g_inv, "damped G inverse");
    truncate_g_inverse(next.g_inv, g_tolerance, next.g_v, next.g_s, next.g_c);
    if (next.method == InverseMethod::kLowRankFactoredDamping) {
      const auto width = in.get_in_range<std::uint32_t>(0, static_cast<std::uint32_t>(dim_a), "low-rank A basis width");
      if (width != 0 && width < static_cast<std::uint32_t>(next.w.cols())) {
        in.fail("low-rank A basis width " + std::to_string(width) + " is below the rank " +
                std::to_string(next.w.cols()));
      }
      next.basis.resize(dim_a, static_cast<Eigen::Index>(width));
      get_matrix(in, next.basis, "low-rank A basis");
    }
  }
  *this = std::move(next);
}

PreconditionerSet compute_preconditioners(const std::vector<const Eigen::MatrixXf*>& a,
                                          const std::vector<const Eigen::MatrixXf*>& g,
                                          const std::vector<InverseMethod>& methods,
                                          const std::vector<std::string>& names, float eps,
                                          const LowRankOptions& low_rank,
                                          const std::vector<const Eigen::MatrixXf*>& warm_bases) {
  PreconditionerSet set;
  set.layers.resize(methods.size());
  for (std::size_t i = 0; i < methods.size(); ++i) {
    std::string failure;
    const Eigen::MatrixXf* warm = i < warm_bases.size() ? warm_bases[i] : nullptr;
    // Layers fed by the same inputs (the policy and value heads both read the fc output) have
    // bitwise-equal A factors: decompose them once.
    const LayerPreconditioner* same_a = nullptr;
    for (std::size_t k = 0; k < i && same_a == nullptr; ++k) {
      if (methods[k] == InverseMethod::kEigenExactDamping && methods[i] == InverseMethod::kEigenExactDamping &&
          a[k]->rows() == a[i]->rows() && *a[k] == *a[i]) {
        same_a = &set.layers[k];
      }
    }
    if (!set.layers[i].compute(methods[i], *a[i], *g[i], eps, &failure, low_rank, warm, same_a)) {
      set.failure = "layer '" + names[i] + "': " + failure;
      set.layers.clear();
      return set;
    }
  }
  set.ok = true;
  return set;
}

}  // namespace xacktr::kfac

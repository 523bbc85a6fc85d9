// The preconditioned gradient against dense solves on tiny layers, the factored-damping
// approximation against its stated bound, and the update rule (KL clip, momentum, cold SGD).
#include <gtest/gtest.h>

#include <climits>
#include <cmath>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Eigenvalues>

#include "kfac_test_util.h"
#include "xacktr/kfac/kfac_optimizer.h"
#include "xacktr/kfac/preconditioner.h"

namespace xacktr::kfac {
namespace {

using testing::kron;
using testing::random_inputs;
using testing::random_rows;
using testing::relative_error;
using testing::vec;

KfacConfig config_with(int eigen_max_dim) {
  KfacConfig c;
  c.background_refresh = false;
  c.cold_iterations = 0;
  c.refresh_interval_updates = 1;
  c.refresh_lag_updates = 0;
  c.eigen_max_dim = eigen_max_dim;
  return c;
}

struct Tiny {
  LayerShape shape;
  RowMatrixXf grad;
};

// Fills a layer's factors with a few batches of correlated statistics (non-trivial spectra).
void feed(KfacOptimizer& opt, const LayerShape& s, Rng& rng, int batches) {
  for (int b = 0; b < batches; ++b) {
    const int n = 6;
    RowMatrixXf a = random_inputs(rng, static_cast<Eigen::Index>(n) * s.spatial_locations, s.in_with_bias);
    a.col(0) *= 3.0F;  // anisotropic inputs
    a.col(1) = 0.5F * a.col(0) + 0.1F * a.col(1);
    RowMatrixXf g = random_rows(rng, static_cast<Eigen::Index>(n) * s.spatial_locations, s.out, 0.5F);
    g.col(0) *= 4.0F;
    ASSERT_TRUE(opt.accumulate_statistics(0, a, g, n));
  }
}

class PreconditionerDense : public ::testing::TestWithParam<LayerShape> {};

TEST_P(PreconditionerDense, ExactEigenPathEqualsDenseDampedSolve) {
  const LayerShape s = GetParam();
  Rng rng(11);
  KfacOptimizer opt({s}, config_with(INT_MAX));
  ASSERT_EQ(opt.inverse_method(0), InverseMethod::kEigenExactDamping);
  feed(opt, s, rng, 3);
  ASSERT_TRUE(opt.refresh_now());
  const RowMatrixXf grad = random_rows(rng, s.out, s.in_with_bias);
  RowMatrixXf p;
  ASSERT_TRUE(opt.precondition(0, grad, p));
  const Eigen::MatrixXd a = opt.factors(0).a().cast<double>(), g = opt.factors(0).g().cast<double>();
  Eigen::MatrixXd f = kron(a, g);
  f.diagonal().array() += opt.config().damping;
  const Eigen::VectorXd reference = f.ldlt().solve(vec(grad));
  EXPECT_LT(relative_error(vec(p), reference), 2e-4);
}

// Factored Tikhonov damping: exactly the solve with (A + pi sqrt(eps) I) (x) (G + sqrt(eps)/pi I),
// and within the bound max_ij |1 - D_exact_ij / D_factored_ij| (relative, in norm) of the exact
// damped solve, where D are the damped eigenvalue products.
TEST_P(PreconditionerDense, FactoredPathIsTheFactoredSolveAndWithinItsBoundOfTheExactOne) {
  const LayerShape s = GetParam();
  Rng rng(12);
  KfacOptimizer opt({s}, config_with(0));
  ASSERT_EQ(opt.inverse_method(0), InverseMethod::kCholeskyFactoredDamping);
  feed(opt, s, rng, 3);
  ASSERT_TRUE(opt.refresh_now());
  const RowMatrixXf grad = random_rows(rng, s.out, s.in_with_bias);
  RowMatrixXf p;
  ASSERT_TRUE(opt.precondition(0, grad, p));
  const Eigen::MatrixXd a = opt.factors(0).a().cast<double>(), g = opt.factors(0).g().cast<double>();
  const double eps = opt.config().damping;
  const double pi = std::sqrt((a.trace() / a.rows()) / (g.trace() / g.rows()));
  Eigen::MatrixXd ad = a, gd = g;
  ad.diagonal().array() += pi * std::sqrt(eps);
  gd.diagonal().array() += std::sqrt(eps) / pi;
  const Eigen::VectorXd factored = kron(ad, gd).ldlt().solve(vec(grad));
  EXPECT_LT(relative_error(vec(p), factored), 2e-4);

  Eigen::MatrixXd f = kron(a, g);
  f.diagonal().array() += eps;
  const Eigen::VectorXd exact = f.ldlt().solve(vec(grad));
  const Eigen::VectorXd ea = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(a).eigenvalues().cwiseMax(0.0);
  const Eigen::VectorXd eg = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(g).eigenvalues().cwiseMax(0.0);
  double bound = 0.0;
  for (Eigen::Index i = 0; i < eg.size(); ++i) {
    for (Eigen::Index j = 0; j < ea.size(); ++j) {
      const double d_exact = eg(i) * ea(j) + eps;
      const double d_factored = (eg(i) + std::sqrt(eps) / pi) * (ea(j) + pi * std::sqrt(eps));
      bound = std::max(bound, 1.0 - d_exact / d_factored);
    }
  }
  const double error = relative_error(vec(p), exact);
  EXPECT_LE(error, bound + 1e-4) << "bound " << bound;
  EXPECT_LT(bound, 1.0);
  // Both preconditioners share the eigenbasis, so their product is positive definite and the
  // updates are never more than 90 degrees apart. The deviation itself is large on these
  // deliberately ill-conditioned factors (docs/kfac.md quotes the numbers).
  const double cosine = vec(p).dot(exact) / (vec(p).norm() * exact.norm());
  EXPECT_GT(cosine, 0.0) << "relative error " << error << ", bound " << bound;
  RecordProperty("relative_error", std::to_string(error));
  RecordProperty("bound", std::to_string(bound));
  RecordProperty("cosine", std::to_string(cosine));
}

INSTANTIATE_TEST_SUITE_P(TinyLayers, PreconditionerDense,
                         ::testing::Values(LayerShape{LayerKind::kFullyConnected, 5, 3, 1, "fc"},
                                           LayerShape{LayerKind::kConv, 7, 4, 9, "conv"}));

// One K-FAC update by hand: p = preconditioned gradient, s = min(1, sqrt(kl / (lr^2 p.g))),
// v = s p (K-FAC momentum starts at zero), w -= lr (1 - m) v; then the second update
// v = m v + s2 p2.
void check_update_rule(float kl_clip, bool expect_clipped) {
  Rng rng(13);
  const LayerShape s{LayerKind::kFullyConnected, 4, 3, 1, "fc"};
  KfacConfig c = config_with(INT_MAX);
  c.kl_clip = kl_clip;
  c.refresh_interval_updates = 100;  // one refresh, at update 0
  KfacOptimizer opt({s}, c);
  feed(opt, s, rng, 2);
  RowMatrixXf w = random_rows(rng, s.out, s.in_with_bias);
  const RowMatrixXf w0 = w;
  RowMatrixXf velocity = RowMatrixXf::Zero(s.out, s.in_with_bias);
  for (int k = 0; k < 2; ++k) {
    const RowMatrixXf grad = random_rows(rng, s.out, s.in_with_bias, 0.3F);
    std::vector<ConstMatrixView> grads{ConstMatrixView(grad.data(), grad.rows(), grad.cols())};
    std::vector<MatrixView> weights{MatrixView(w.data(), w.rows(), w.cols())};
    const RowMatrixXf before = w;
    const UpdateReport r = opt.step(grads, weights);
    ASSERT_EQ(r.kind, UpdateReport::Kind::kKfac);
    EXPECT_EQ(r.refreshed, k == 0);
    RowMatrixXf p;
    ASSERT_TRUE(opt.precondition(0, grad, p));
    const double lr = c.learning_rate;
    const double vfv = lr * lr * (p.cast<double>().array() * grad.cast<double>().array()).sum();
    EXPECT_NEAR(r.vfv, vfv, 1e-6 * vfv);
    const double scale = std::min(1.0, std::sqrt(c.kl_clip / vfv));
    EXPECT_NEAR(r.step_scale, scale, 1e-6);
    EXPECT_EQ(r.step_scale < 1.0F, expect_clipped);
    velocity = (k == 0 ? 0.0F : c.momentum) * velocity + static_cast<float>(scale) * p;
    const RowMatrixXf expected = before - c.learning_rate * (1.0F - c.momentum) * velocity;
    EXPECT_LT((w - expected).cwiseAbs().maxCoeff(), 1e-5F);
  }
  EXPECT_GT((w - w0).norm(), 0.0F);
}

// Exact-damping layers with bitwise-equal A factors (the policy and value heads) share one
// eigendecomposition; every layer's preconditioner equals the one computed on its own.
TEST(KfacPreconditioners, LayersWithEqualAFactorsShareTheirEigenbasisWithIdenticalResults) {
  Rng rng(21);
  auto cov = [&](Eigen::Index rows, Eigen::Index n) {
    const RowMatrixXf x = random_rows(rng, rows, n);
    Eigen::MatrixXf m;
    batch_covariance(x, 1.0F / static_cast<float>(rows), m);
    return m;
  };
  const Eigen::MatrixXf a1 = cov(40, 9), a2 = cov(40, 9), g1 = cov(30, 4), g2 = cov(30, 1), g3 = cov(30, 4);
  const std::vector<const Eigen::MatrixXf*> as = {&a1, &a1, &a2};
  const std::vector<const Eigen::MatrixXf*> gs = {&g1, &g2, &g3};
  const std::vector<InverseMethod> methods(3, InverseMethod::kEigenExactDamping);
  const PreconditionerSet set = compute_preconditioners(as, gs, methods, {"policy", "value", "other"}, 0.01F);
  ASSERT_TRUE(set.ok) << set.failure;
  for (std::size_t i = 0; i < 3; ++i) {
    LayerPreconditioner alone;
    std::string failure;
    ASSERT_TRUE(alone.compute(InverseMethod::kEigenExactDamping, *as[i], *gs[i], 0.01F, &failure)) << failure;
    EXPECT_TRUE(set.layers[i].q_a == alone.q_a) << i;
    EXPECT_TRUE(set.layers[i].e_a == alone.e_a) << i;
    EXPECT_TRUE(set.layers[i].q_g == alone.q_g) << i;
    const Eigen::MatrixXf grad = random_rows(rng, gs[i]->rows(), 9);
    Eigen::MatrixXf p_set, p_alone, work;
    set.layers[i].apply(grad, p_set, work);
    alone.apply(grad, p_alone, work);
    EXPECT_TRUE(p_set == p_alone) << i;
  }
  EXPECT_FALSE(set.layers[2].q_a == set.layers[0].q_a);
}

// The process's eigendecomposition (LAPACK ssyevd when an OpenBLAS answers it, else Eigen's
// solver) on a 300-wide covariance with a wide spectrum and a zero block: eigenvalues as Eigen's
// solver in double gives them, orthonormal eigenvectors, A = Q diag(e) Q^T, also run from two
// threads at once (the LAPACK calls are serialised; runs under ThreadSanitizer).
TEST(KfacPreconditioners, EigendecompositionMatchesADoubleReference) {
  SCOPED_TRACE(eigendecomposition_backend());
  Rng rng(77);
  const Eigen::Index n = 300;
  RowMatrixXf x = random_rows(rng, 200, n);  // rank 200 of 300: 100 zero eigenvalues
  for (Eigen::Index j = 0; j < n; ++j) x.col(j) *= std::pow(10.0F, -3.0F * static_cast<float>(j) / n);
  Eigen::MatrixXf a;
  batch_covariance(x, 1.0F / 200.0F, a);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> reference(a.cast<double>());
  const Eigen::VectorXd want = reference.eigenvalues().cwiseMax(0.0);
  const Eigen::MatrixXf g = Eigen::MatrixXf::Identity(3, 3);
  auto check = [&](const LayerPreconditioner& p) {
    ASSERT_EQ(p.e_a.size(), n);
    const double top = want(n - 1);
    EXPECT_LT((p.e_a.cast<double>() - want).cwiseAbs().maxCoeff(), 1e-5 * top);
    const Eigen::MatrixXd q = p.q_a.cast<double>();
    EXPECT_LT((q.transpose() * q - Eigen::MatrixXd::Identity(n, n)).cwiseAbs().maxCoeff(), 1e-4);
    const Eigen::MatrixXd rebuilt = q * p.e_a.cast<double>().asDiagonal() * q.transpose();
    EXPECT_LT((rebuilt - a.cast<double>()).cwiseAbs().maxCoeff(), 5e-5 * top);
  };
  LayerPreconditioner first, second;
  std::string failure_first, failure_second;
  bool ok_second = false;
  std::thread other(
      [&] { ok_second = second.compute(InverseMethod::kEigenExactDamping, a, g, 0.01F, &failure_second); });
  ASSERT_TRUE(first.compute(InverseMethod::kEigenExactDamping, a, g, 0.01F, &failure_first)) << failure_first;
  other.join();
  ASSERT_TRUE(ok_second) << failure_second;
  check(first);
  check(second);
  EXPECT_TRUE(first.q_a == second.q_a);  // deterministic
}

TEST(KfacUpdate, KlClipScaleMatchesTheFormulaWhenClipping) { check_update_rule(1e-6F, true); }
TEST(KfacUpdate, KlClipScaleIsOneInsideTheTrustRegion) { check_update_rule(1e3F, false); }

TEST(KfacUpdate, ColdIterationsAreClippedMomentumSgdThenKfac) {
  Rng rng(14);
  const LayerShape s{LayerKind::kFullyConnected, 3, 2, 1, "fc"};
  KfacConfig c = config_with(INT_MAX);
  c.cold_iterations = 2;
  c.cold_learning_rate = 0.05F;
  c.cold_max_grad_norm = 0.5F;
  KfacOptimizer opt({s}, c);
  feed(opt, s, rng, 1);
  RowMatrixXf w = RowMatrixXf::Zero(s.out, s.in_with_bias);
  RowMatrixXf v = RowMatrixXf::Zero(s.out, s.in_with_bias);
  std::vector<MatrixView> weights{MatrixView(w.data(), w.rows(), w.cols())};
  for (int k = 0; k < 2; ++k) {
    const RowMatrixXf grad = random_rows(rng, s.out, s.in_with_bias, 2.0F);  // norm > 0.5: clipped
    std::vector<ConstMatrixView> grads{ConstMatrixView(grad.data(), grad.rows(), grad.cols())};
    const RowMatrixXf before = w;
    const UpdateReport r = opt.step(grads, weights);
    ASSERT_EQ(r.kind, UpdateReport::Kind::kColdSgd);
    EXPECT_FALSE(opt.has_preconditioner());
    const double norm = grad.cast<double>().norm();
    EXPECT_NEAR(r.gradient_norm, norm, 1e-5 * norm);
    EXPECT_NEAR(r.step_scale, 0.5 / norm, 1e-6);
    v = c.momentum * v + static_cast<float>(0.5 / norm) * grad;
    EXPECT_LT((w - (before - 0.05F * v)).cwiseAbs().maxCoeff(), 1e-6F);
  }
  const RowMatrixXf grad = random_rows(rng, s.out, s.in_with_bias);
  std::vector<ConstMatrixView> grads{ConstMatrixView(grad.data(), grad.rows(), grad.cols())};
  const UpdateReport r = opt.step(grads, weights);
  EXPECT_EQ(r.kind, UpdateReport::Kind::kKfac);
  EXPECT_TRUE(r.refreshed);
}

TEST(KfacUpdate, LinearLearningRateDecay) {
  Rng rng(15);
  const LayerShape s{LayerKind::kFullyConnected, 3, 2, 1, "fc"};
  KfacConfig c = config_with(INT_MAX);
  c.lr_decay_updates = 4;
  KfacOptimizer opt({s}, c);
  feed(opt, s, rng, 1);
  RowMatrixXf w = RowMatrixXf::Zero(s.out, s.in_with_bias);
  const RowMatrixXf grad = random_rows(rng, s.out, s.in_with_bias);
  std::vector<ConstMatrixView> grads{ConstMatrixView(grad.data(), grad.rows(), grad.cols())};
  std::vector<MatrixView> weights{MatrixView(w.data(), w.rows(), w.cols())};
  for (int k = 0; k < 6; ++k) {
    const UpdateReport r = opt.step(grads, weights);
    EXPECT_FLOAT_EQ(r.learning_rate, c.learning_rate * std::max(0.0F, 1.0F - static_cast<float>(k) / 4.0F));
  }
}

// The first preconditioner is computed inline at update cold; later ones are requested at
// r = cold + j interval - lag (j >= 1) and installed at r + lag, computed from the factors as they
// were at update r.
TEST(KfacSchedule, RefreshIsInstalledAtTheFixedUpdateFromTheSnapshotOfItsRequest) {
  const LayerShape s{LayerKind::kFullyConnected, 4, 3, 1, "fc"};
  KfacConfig c = config_with(INT_MAX);
  c.cold_iterations = 3;
  c.refresh_interval_updates = 4;
  c.refresh_lag_updates = 2;
  KfacOptimizer opt({s}, c);
  KfacOptimizer shadow({s}, c);  // same statistics (never stepped), refreshed by hand
  Rng rng(16), shadow_rng(16);
  RowMatrixXf w = RowMatrixXf::Zero(s.out, s.in_with_bias);
  std::vector<MatrixView> weights{MatrixView(w.data(), w.rows(), w.cols())};
  const RowMatrixXf probe = random_rows(rng, s.out, s.in_with_bias);
  shadow_rng = rng;
  std::vector<int> refreshed;
  RowMatrixXf snapshot_precondition;
  for (int u = 0; u < 12; ++u) {
    feed(opt, s, rng, 1);
    feed(shadow, s, shadow_rng, 1);
    if (u == 5) {  // request point for the install at 7
      ASSERT_TRUE(shadow.refresh_now());
      ASSERT_TRUE(shadow.precondition(0, probe, snapshot_precondition));
    }
    const RowMatrixXf grad = random_rows(rng, s.out, s.in_with_bias);
    (void)random_rows(shadow_rng, s.out, s.in_with_bias);
    std::vector<ConstMatrixView> grads{ConstMatrixView(grad.data(), grad.rows(), grad.cols())};
    const UpdateReport r = opt.step(grads, weights);
    if (r.refreshed) refreshed.push_back(u);
    if (u == 7) {
      RowMatrixXf p;
      ASSERT_TRUE(opt.precondition(0, probe, p));
      EXPECT_EQ(p, snapshot_precondition);  // bit-identical: same factors, same computation
    }
  }
  EXPECT_EQ(refreshed, (std::vector<int>{3, 7, 11}));
}

// The zero-copy column-major step() and the row-major one give bit-identical weights over cold,
// exact-damping, factored-damping and low-rank factored updates (the network stores column-major
// matrices).
TEST(KfacUpdate, ColumnMajorStepEqualsRowMajorStep) {
  const std::vector<LayerShape> shapes = {{LayerKind::kConv, 7, 4, 9, "conv"},
                                          {LayerKind::kFullyConnected, 13, 5, 1, "fc"},
                                          {LayerKind::kFullyConnected, 30, 3, 1, "wide"}};
  KfacConfig c;
  c.background_refresh = false;
  c.cold_iterations = 2;
  c.refresh_interval_updates = 2;
  c.refresh_lag_updates = 1;
  c.eigen_max_dim = 10;  // conv: eigen, fc: Cholesky, wide: low-rank (10 + 4 < 30)
  c.low_rank_a_rank = 10;
  c.low_rank_oversampling = 4;
  KfacOptimizer row_opt(shapes, c);
  ASSERT_EQ(row_opt.inverse_method(2), InverseMethod::kLowRankFactoredDamping);
  KfacOptimizer col_opt(shapes, c);
  Rng rng(17);
  std::vector<RowMatrixXf> row_w;
  std::vector<Eigen::MatrixXf> col_w;
  for (const auto& s : shapes) {
    row_w.push_back(random_rows(rng, s.out, s.in_with_bias, 0.1F));
    col_w.emplace_back(row_w.back());
  }
  for (int u = 0; u < 6; ++u) {
    std::vector<RowMatrixXf> grads;
    std::vector<Eigen::MatrixXf> col_grads;
    std::vector<ConstMatrixView> rg;
    std::vector<MatrixView> rw;
    std::vector<ColConstMatrixView> cg;
    std::vector<ColMatrixView> cw;
    for (std::size_t i = 0; i < shapes.size(); ++i) {
      const auto& s = shapes[i];
      const auto rows = static_cast<Eigen::Index>(4) * s.spatial_locations;
      const RowMatrixXf a = random_inputs(rng, rows, s.in_with_bias);
      const RowMatrixXf g = random_rows(rng, rows, s.out, 0.3F);
      ASSERT_TRUE(row_opt.accumulate_statistics(static_cast<int>(i), a, g, 4));
      ASSERT_TRUE(col_opt.accumulate_statistics(static_cast<int>(i), a, g, 4));
      grads.push_back(random_rows(rng, s.out, s.in_with_bias));
      col_grads.emplace_back(grads.back());
    }
    for (std::size_t i = 0; i < shapes.size(); ++i) {
      rg.emplace_back(grads[i].data(), grads[i].rows(), grads[i].cols());
      rw.emplace_back(row_w[i].data(), row_w[i].rows(), row_w[i].cols());
      cg.emplace_back(col_grads[i].data(), col_grads[i].rows(), col_grads[i].cols());
      cw.emplace_back(col_w[i].data(), col_w[i].rows(), col_w[i].cols());
    }
    const UpdateReport r1 = row_opt.step(rg, rw);
    const UpdateReport r2 = col_opt.step(std::span<const ColConstMatrixView>(cg), std::span<ColMatrixView>(cw));
    ASSERT_EQ(r1.kind, r2.kind);
    EXPECT_EQ(r1.kind, u < 2 ? UpdateReport::Kind::kColdSgd : UpdateReport::Kind::kKfac);
    for (std::size_t i = 0; i < shapes.size(); ++i) EXPECT_TRUE(Eigen::MatrixXf(row_w[i]) == col_w[i]) << u;
  }
}

}  // namespace
}  // namespace xacktr::kfac

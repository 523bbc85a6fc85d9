// The low-rank A side of factored damping (kLowRankFactoredDamping): exact when the rank covers
// the factor, close to the exact factored damping on a realistic ReLU-feature factor (stated
// tolerances), deterministic, selected by the config, and usable end to end by the optimizer.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <Eigen/Cholesky>

#include "kfac_test_util.h"
#include "xacktr/core/error.h"
#include "xacktr/kfac/factors.h"
#include "xacktr/kfac/kfac_optimizer.h"
#include "xacktr/kfac/preconditioner.h"

namespace xacktr::kfac {
namespace {

using testing::random_inputs;
using testing::random_rows;

double relative(const Eigen::MatrixXf& x, const Eigen::MatrixXf& reference) {
  return (x.cast<double>() - reference.cast<double>()).norm() / reference.cast<double>().norm();
}

double cosine(const Eigen::MatrixXf& x, const Eigen::MatrixXf& y) {
  const Eigen::MatrixXd a = x.cast<double>(), b = y.cast<double>();
  return a.cwiseProduct(b).sum() / (a.norm() * b.norm());
}

// A = E[a a^T] of ReLU(z M + 0.3) with a latent z of `latent` dims whose scales decay as i^-0.7
// (a few dominant directions, a long tail, full rank after the ReLU), plus the bias input.
// `mix` (latent x in_with_bias - 1) fixes the distribution; without it a new one is drawn.
Eigen::MatrixXf relu_factor(Rng& rng, Eigen::Index in_with_bias, Eigen::Index samples, Eigen::Index latent,
                            const RowMatrixXf* given_mix = nullptr) {
  RowMatrixXf z = random_rows(rng, samples, latent);
  for (Eigen::Index j = 0; j < latent; ++j) z.col(j) *= std::pow(static_cast<float>(j + 1), -0.7F);
  const RowMatrixXf mix = given_mix != nullptr ? *given_mix : random_rows(rng, latent, in_with_bias - 1);
  RowMatrixXf rows(samples, in_with_bias);
  rows.leftCols(in_with_bias - 1) = ((z * mix).array() + 0.3F).cwiseMax(0.0F).matrix();
  rows.col(in_with_bias - 1).setOnes();
  Eigen::MatrixXf a;
  batch_covariance(rows, 1.0F / static_cast<float>(samples), a);
  return a;
}

TEST(KfacLowRank, ExactWhenTheRankCoversTheFactor) {
  // A of rank 20 (20 samples) in 120 dims: 20 eigenpairs and a zero residual diagonal.
  Rng rng(3);
  const RowMatrixXf rows = random_inputs(rng, 20, 120);
  Eigen::MatrixXf a;
  batch_covariance(rows, 1.0F / 20.0F, a);
  const float shift = 0.05F;
  LowRankOptions options;
  options.rank = 24;
  options.oversampling = 8;
  options.power_iterations = 1;
  Eigen::VectorXf d_inv;
  Eigen::MatrixXf w;
  ASSERT_TRUE(low_rank_damped_inverse(a, shift, options, d_inv, w));
  EXPECT_EQ(w.cols(), 24);
  Eigen::MatrixXd damped = a.cast<double>();
  damped.diagonal().array() += shift;
  const Eigen::MatrixXd exact = damped.inverse();
  const Eigen::MatrixXd approx =
      Eigen::MatrixXd(d_inv.cast<double>().asDiagonal()) - w.cast<double>() * w.cast<double>().transpose();
  EXPECT_LT((approx - exact).norm() / exact.norm(), 1e-4);
}

// The accuracy claim of docs/kfac.md on a realistic factor: A from 3,000 ReLU feature rows
// (1025 wide), G from Gaussian output gradients; rank 128 of 1025 (the fc default keeps 256 of
// 3137). Measured: relative error 0.087 (Fisher-distributed gradient) / 0.054 (i.i.d.),
// cosines 0.9968 / 0.9986; tolerances 0.12 and 0.995.
TEST(KfacLowRank, CloseToTheExactFactoredDampingOnAReluFactorNotUnderTsan) {
  Rng rng(5);
  const Eigen::Index in = 1025, out = 96;
  const Eigen::MatrixXf a = relu_factor(rng, in, 3000, 256);
  const RowMatrixXf g_rows = random_rows(rng, 3000, out, 0.05F);
  Eigen::MatrixXf g;
  batch_covariance(g_rows, 1.0F / 3000.0F, g);
  const float eps = 0.01F;
  LayerPreconditioner exact, approx;
  std::string failure;
  ASSERT_TRUE(exact.compute(InverseMethod::kCholeskyFactoredDamping, a, g, eps, &failure)) << failure;
  LowRankOptions options;
  options.rank = 128;
  ASSERT_TRUE(approx.compute(InverseMethod::kLowRankFactoredDamping, a, g, eps, &failure, options)) << failure;
  EXPECT_EQ(approx.pi, exact.pi);
  // Gradients: i.i.d., and Fisher-distributed L_G Z L_A^T (covariance A (x) G, like real ones).
  Eigen::MatrixXf ja = a;
  ja.diagonal().array() += 1e-6F;
  const Eigen::MatrixXf la = Eigen::LLT<Eigen::MatrixXf>(ja).matrixL();
  const Eigen::MatrixXf lg = Eigen::LLT<Eigen::MatrixXf>(g).matrixL();
  const Eigen::MatrixXf iid = random_rows(rng, out, in);
  const Eigen::MatrixXf fisher = lg * Eigen::MatrixXf(random_rows(rng, out, in)) * la.transpose();
  for (const Eigen::MatrixXf* grad : {&fisher, &iid}) {
    Eigen::MatrixXf p_exact, p_approx, work;
    exact.apply(*grad, p_exact, work);
    approx.apply(*grad, p_approx, work);
    const double rel = relative(p_approx, p_exact), cos = cosine(p_approx, p_exact);
    RecordProperty(grad == &fisher ? "fisher_rel" : "iid_rel", std::to_string(rel));
    std::printf("%s: relative error %.4f, cosine %.5f\n", grad == &fisher ? "fisher" : "iid", rel, cos);
    EXPECT_LT(rel, 0.12) << (grad == &fisher ? "fisher" : "iid");
    EXPECT_GT(cos, 0.995) << (grad == &fisher ? "fisher" : "iid");
  }
  // More rank, less error.
  options.rank = 256;
  LayerPreconditioner wider;
  ASSERT_TRUE(wider.compute(InverseMethod::kLowRankFactoredDamping, a, g, eps, &failure, options)) << failure;
  Eigen::MatrixXf p_exact, p_approx, p_wider, work;
  exact.apply(fisher, p_exact, work);
  approx.apply(fisher, p_approx, work);
  wider.apply(fisher, p_wider, work);
  EXPECT_LT(relative(p_wider, p_exact), relative(p_approx, p_exact));
}

// Warm start: a refresh that starts from the previous refresh's Ritz basis (the factor drifted as
// over 10 updates of decay 0.99) is at least as close to the exact factored damping as a cold one
// with a power iteration, at 2 instead of 3 products; with warm_start off the basis is ignored.
TEST(KfacLowRank, WarmStartFromThePreviousBasisIsAsAccurateAsColdNotUnderTsan) {
  Rng rng(11);
  const Eigen::Index in = 1025, out = 32;
  // Ten updates of decay 0.99 replace about 10 % of the running average with new samples of the
  // same distribution.
  const RowMatrixXf mix = random_rows(rng, 256, in - 1);
  const Eigen::MatrixXf a_old = relu_factor(rng, in, 3000, 256, &mix);
  const Eigen::MatrixXf a_new_batch = relu_factor(rng, in, 300, 256, &mix);
  const Eigen::MatrixXf a = 0.9F * a_old + 0.1F * a_new_batch;
  const RowMatrixXf g_rows = random_rows(rng, 2000, out, 0.05F);
  Eigen::MatrixXf g;
  batch_covariance(g_rows, 1.0F / 2000.0F, g);
  const float eps = 0.01F;
  std::string failure;
  LayerPreconditioner exact, previous, cold, warm, ignored;
  ASSERT_TRUE(exact.compute(InverseMethod::kCholeskyFactoredDamping, a, g, eps, &failure)) << failure;
  LowRankOptions options;
  options.rank = 96;
  options.oversampling = 16;
  ASSERT_TRUE(previous.compute(InverseMethod::kLowRankFactoredDamping, a_old, g, eps, &failure, options)) << failure;
  ASSERT_EQ(previous.basis.rows(), in);
  ASSERT_EQ(previous.basis.cols(), 112);
  // The basis is orthonormal.
  const Eigen::MatrixXf gram = previous.basis.transpose() * previous.basis;
  EXPECT_LT((gram - Eigen::MatrixXf::Identity(112, 112)).cwiseAbs().maxCoeff(), 1e-3F);
  ASSERT_TRUE(cold.compute(InverseMethod::kLowRankFactoredDamping, a, g, eps, &failure, options)) << failure;
  ASSERT_TRUE(warm.compute(InverseMethod::kLowRankFactoredDamping, a, g, eps, &failure, options, &previous.basis))
      << failure;
  EXPECT_FALSE(warm.w == cold.w);  // the basis was used
  Eigen::MatrixXf ja = a;
  ja.diagonal().array() += 1e-6F;
  const Eigen::MatrixXf la = Eigen::LLT<Eigen::MatrixXf>(ja).matrixL();
  const Eigen::MatrixXf lg = Eigen::LLT<Eigen::MatrixXf>(g).matrixL();
  const Eigen::MatrixXf fisher = lg * Eigen::MatrixXf(random_rows(rng, out, in)) * la.transpose();
  Eigen::MatrixXf p_exact, p_cold, p_warm, work;
  exact.apply(fisher, p_exact, work);
  cold.apply(fisher, p_cold, work);
  warm.apply(fisher, p_warm, work);
  const double rel_cold = relative(p_cold, p_exact), rel_warm = relative(p_warm, p_exact);
  std::printf("fisher relative error: cold (1 power iteration) %.4f, warm %.4f\n", rel_cold, rel_warm);
  EXPECT_LT(rel_warm, rel_cold * 1.05);
  // Chained warm refreshes (each from the last) do not drift away.
  LayerPreconditioner chained = warm;
  for (int i = 0; i < 3; ++i) {
    LayerPreconditioner next;
    ASSERT_TRUE(next.compute(InverseMethod::kLowRankFactoredDamping, a, g, eps, &failure, options, &chained.basis));
    chained = next;
  }
  Eigen::MatrixXf p_chained;
  chained.apply(fisher, p_chained, work);
  EXPECT_LT(relative(p_chained, p_exact), rel_warm * 1.05);
  // warm_start off, or a basis of the wrong shape: exactly the cold refresh.
  options.warm_start = false;
  ASSERT_TRUE(ignored.compute(InverseMethod::kLowRankFactoredDamping, a, g, eps, &failure, options, &previous.basis));
  EXPECT_TRUE(ignored.w == cold.w);
  options.warm_start = true;
  const Eigen::MatrixXf narrow = previous.basis.leftCols(50);
  ASSERT_TRUE(ignored.compute(InverseMethod::kLowRankFactoredDamping, a, g, eps, &failure, options, &narrow));
  EXPECT_TRUE(ignored.w == cold.w);
}

TEST(KfacLowRank, DeterministicAndSplitIndependent) {
  Rng rng(9);
  const Eigen::MatrixXf a = relu_factor(rng, 301, 400, 64);
  const RowMatrixXf g_rows = random_rows(rng, 400, 17);
  Eigen::MatrixXf g;
  batch_covariance(g_rows, 1.0F / 400.0F, g);
  LowRankOptions options;
  options.rank = 40;
  LayerPreconditioner p1, p2;
  std::string failure;
  ASSERT_TRUE(p1.compute(InverseMethod::kLowRankFactoredDamping, a, g, 0.01F, &failure, options));
  ASSERT_TRUE(p2.compute(InverseMethod::kLowRankFactoredDamping, a, g, 0.01F, &failure, options));
  EXPECT_TRUE(p1.w == p2.w);
  EXPECT_TRUE(p1.d_inv == p2.d_inv);
  EXPECT_TRUE((p1.d_inv.array() > 0.0F).all());
  const Eigen::MatrixXf grad = random_rows(rng, 17, 301);
  Eigen::MatrixXf serial, parallel, work;
  p1.apply(grad, serial, work, false);
  p1.apply(grad, parallel, work, true);
  EXPECT_TRUE(serial == parallel);
  // Save / load round trip of the record.
  std::vector<std::uint8_t> bytes;
  ByteWriter out(bytes);
  p1.save(out);
  LayerPreconditioner loaded;
  ByteReader in(bytes, "record");
  loaded.load(in, 301, 17, options.g_tolerance);
  in.expect_end();
  Eigen::MatrixXf again;
  loaded.apply(grad, again, work);
  EXPECT_TRUE(again == serial);
  // A damaged rank is rejected.
  auto bad = bytes;
  const std::size_t rank_at = 1 + 4 + 4;  // method, damping, pi
  bad[rank_at] = 0;
  bad[rank_at + 1] = 0;
  ByteReader bad_in(bad, "record");
  LayerPreconditioner rejected;
  EXPECT_THROW(rejected.load(bad_in, 301, 17, options.g_tolerance), Error);
}

// The truncated G side (LowRankOptions::g_tolerance): g_inv's eigenvalues outside the kept ones
// are replaced by one value within relative tolerance t, so the G side of any update is within
// relative error t of the dense inverse's (Frobenius norm); a tighter t keeps more eigenpairs, 0
// keeps the dense inverse. Derived again on load, so a loaded record applies bit-identically.
TEST(KfacLowRank, TruncatedGSideIsWithinItsTolerance) {
  Rng rng(23);
  const Eigen::Index out = 96, in = 40;
  // G with a decaying spectrum (output-gradient-like): B diag(i^-1.5) B^T / out.
  RowMatrixXf b = random_rows(rng, out, out);
  for (Eigen::Index j = 0; j < out; ++j) b.col(j) *= std::pow(static_cast<float>(j + 1), -1.5F);
  const Eigen::MatrixXf g = (b * b.transpose()).eval() / static_cast<float>(out);
  const Eigen::MatrixXf a = relu_factor(rng, in, 400, 12);
  const Eigen::MatrixXf grad = random_rows(rng, out, in);
  LowRankOptions dense_options;
  dense_options.g_tolerance = 0.0F;
  LayerPreconditioner dense;
  std::string failure;
  ASSERT_TRUE(dense.compute(InverseMethod::kCholeskyFactoredDamping, a, g, 0.01F, &failure, dense_options));
  EXPECT_EQ(dense.g_v.cols(), 0);
  Eigen::MatrixXf reference, work;
  dense.apply(grad, reference, work);
  Eigen::Index previous_kept = 0;
  for (const float tolerance : {0.2F, 0.05F, 0.01F}) {
    LowRankOptions options;
    options.g_tolerance = tolerance;
    LayerPreconditioner truncated;
    ASSERT_TRUE(truncated.compute(InverseMethod::kCholeskyFactoredDamping, a, g, 0.01F, &failure, options));
    const Eigen::Index kept = truncated.g_v.cols();
    EXPECT_GT(kept, previous_kept) << tolerance;
    EXPECT_LE(3 * kept, out) << tolerance;
    previous_kept = kept;
    Eigen::MatrixXf serial, parallel;
    truncated.apply(grad, serial, work, false);
    truncated.apply(grad, parallel, work, true);
    EXPECT_TRUE(serial == parallel);
    const double error = relative(serial, reference);
    EXPECT_LE(error, tolerance * 1.001 + 1e-5) << tolerance;
    EXPECT_GT(error, 1e-4 * tolerance) << tolerance;  // a real truncation
    std::vector<std::uint8_t> bytes;
    ByteWriter writer(bytes);
    truncated.save(writer);
    LayerPreconditioner loaded;
    ByteReader reader(bytes, "record");
    loaded.load(reader, static_cast<int>(in), static_cast<int>(out), tolerance);
    reader.expect_end();
    Eigen::MatrixXf again;
    loaded.apply(grad, again, work, true);
    EXPECT_TRUE(again == serial) << tolerance;
  }
}

TEST(KfacLowRank, SelectedForWideFactoredLayersOnly) {
  KfacConfig c;
  const LayerShape fc{LayerKind::kFullyConnected, 3137, 512, 1, "fc"};
  const LayerShape small{LayerKind::kFullyConnected, 513, 18, 1, "policy"};
  EXPECT_EQ(select_inverse_method(fc, c), InverseMethod::kLowRankFactoredDamping);
  EXPECT_EQ(select_inverse_method(small, c), InverseMethod::kEigenExactDamping);
  c.low_rank_a_rank = 0;
  EXPECT_EQ(select_inverse_method(fc, c), InverseMethod::kCholeskyFactoredDamping);
  c.low_rank_a_rank = 3110;  // 3110 + 32 >= 3137: no point in a low-rank form
  EXPECT_EQ(select_inverse_method(fc, c), InverseMethod::kCholeskyFactoredDamping);
  c.eigen_max_dim = 0;
  c.low_rank_a_rank = 256;
  EXPECT_EQ(select_inverse_method(small, c), InverseMethod::kLowRankFactoredDamping);
  for (int field = 0; field < 3; ++field) {
    KfacConfig k;
    if (field == 0) k.low_rank_a_rank = -1;
    if (field == 1) k.low_rank_oversampling = -1;
    if (field == 2) k.low_rank_power_iterations = 21;
    EXPECT_THROW(k.validate(), Error) << field;
  }
}

}  // namespace
}  // namespace xacktr::kfac

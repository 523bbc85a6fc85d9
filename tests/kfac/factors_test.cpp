// Kronecker factors against explicitly computed expectations on tiny fc and conv layers, and
// the Kronecker product against the exact block Fisher where theory says they agree.
#include <gtest/gtest.h>

#include <limits>
#include <string>
#include <thread>
#include <vector>

#include "kfac_test_util.h"
#include "xacktr/core/error.h"
#include "xacktr/kfac/kfac_optimizer.h"
#include "xacktr/kfac/sampled_fisher.h"

namespace xacktr::kfac {
namespace {

using testing::kron;
using testing::random_inputs;
using testing::random_rows;

KfacConfig test_config() {
  KfacConfig c;
  c.background_refresh = false;
  c.cold_iterations = 1;             // plain averaging of the first batch only
  c.stats_conv_location_stride = 1;  // every location: the full-row conventions
  return c;
}

// Tiny conv layer written out: input C x H x W (row-major per channel), kernel K x K, stride S,
// no padding. Patch entry order (c, kh, kw), then the bias 1. Output locations (oh, ow).
struct TinyConv {
  int c = 2, h = 5, w = 5, k = 3, s = 1;
  [[nodiscard]] int oh() const { return (h - k) / s + 1; }
  [[nodiscard]] int ow() const { return (w - k) / s + 1; }
  [[nodiscard]] int locations() const { return oh() * ow(); }
  [[nodiscard]] int in_with_bias() const { return c * k * k + 1; }
  // Patch of location t (= y * ow + x) of image `img` (c*h*w values).
  [[nodiscard]] Eigen::VectorXd patch(const std::vector<float>& img, int t) const {
    Eigen::VectorXd p(in_with_bias());
    const int y = t / ow(), x = t % ow();
    int idx = 0;
    for (int ch = 0; ch < c; ++ch) {
      for (int ky = 0; ky < k; ++ky) {
        for (int kx = 0; kx < k; ++kx) p(idx++) = img[static_cast<std::size_t>((ch * h + y * s + ky) * w + x * s + kx)];
      }
    }
    p(idx) = 1.0;
    return p;
  }
  [[nodiscard]] RowMatrixXf im2col(const std::vector<std::vector<float>>& images) const {
    RowMatrixXf rows(static_cast<Eigen::Index>(images.size()) * locations(), in_with_bias());
    for (std::size_t n = 0; n < images.size(); ++n) {
      for (int t = 0; t < locations(); ++t) {
        rows.row(static_cast<Eigen::Index>(n) * locations() + t) = patch(images[n], t).cast<float>().transpose();
      }
    }
    return rows;
  }
};

std::vector<std::vector<float>> random_images(Rng& rng, int n, int size) {
  std::vector<std::vector<float>> images(static_cast<std::size_t>(n),
                                         std::vector<float>(static_cast<std::size_t>(size)));
  for (auto& img : images) {
    for (auto& v : img) v = static_cast<float>(rng.normal());
  }
  return images;
}

TEST(KfacFactors, FullyConnectedFactorsAreTheSecondMoments) {
  Rng rng(1);
  const int n = 7, in = 5, out = 3;
  KfacOptimizer opt({{LayerKind::kFullyConnected, in, out, 1, "fc"}}, test_config());
  const RowMatrixXf a = random_inputs(rng, n, in);
  const RowMatrixXf g = random_rows(rng, n, out);
  ASSERT_TRUE(opt.accumulate_statistics(0, a, g, n));
  // A = E[a a^T], G = E[g g^T] over the n examples, bias as a constant-1 input.
  Eigen::MatrixXd ea = Eigen::MatrixXd::Zero(in, in), eg = Eigen::MatrixXd::Zero(out, out);
  for (int i = 0; i < n; ++i) {
    const Eigen::VectorXd ai = a.row(i).cast<double>().transpose();
    const Eigen::VectorXd gi = g.row(i).cast<double>().transpose();
    ea += ai * ai.transpose() / n;
    eg += gi * gi.transpose() / n;
  }
  EXPECT_LT((opt.factors(0).a().cast<double>() - ea).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_LT((opt.factors(0).g().cast<double>() - eg).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_DOUBLE_EQ(opt.factors(0).a()(in - 1, in - 1), 1.0);  // E[1 * 1]
}

TEST(KfacFactors, ConvFactorsFollowTheKfcSpatialConvention) {
  Rng rng(2);
  const TinyConv conv;
  const int n = 3, out = 4, t_count = conv.locations();
  const auto images = random_images(rng, n, conv.c * conv.h * conv.w);
  const RowMatrixXf a = conv.im2col(images);
  const RowMatrixXf g = random_rows(rng, static_cast<Eigen::Index>(n) * t_count, out);
  KfacOptimizer opt({{LayerKind::kConv, conv.in_with_bias(), out, t_count, "conv"}}, test_config());
  ASSERT_TRUE(opt.accumulate_statistics(0, a, g, n));
  // A = 1/(N T) sum_n sum_t patch patch^T; G = 1/N sum_n sum_t g_t g_t^T (sum over locations).
  Eigen::MatrixXd ea = Eigen::MatrixXd::Zero(conv.in_with_bias(), conv.in_with_bias());
  Eigen::MatrixXd eg = Eigen::MatrixXd::Zero(out, out);
  for (int i = 0; i < n; ++i) {
    for (int t = 0; t < t_count; ++t) {
      const Eigen::VectorXd p = conv.patch(images[static_cast<std::size_t>(i)], t);
      const Eigen::VectorXd gt = g.row(i * t_count + t).cast<double>().transpose();
      ea += p * p.transpose() / (n * t_count);
      eg += gt * gt.transpose() / n;
    }
  }
  EXPECT_LT((opt.factors(0).a().cast<double>() - ea).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_LT((opt.factors(0).g().cast<double>() - eg).cwiseAbs().maxCoeff(), 1e-4);
}

// Linear layer s = W a with a Gaussian output y ~ N(s, I): the output gradient of log p is
// g = y - s, independent of a with E[g g^T] = I. The exact block Fisher is
// E[vec(g a^T) vec(g a^T)^T] = E[a a^T] (x) I = A (x) G. The expectation over y is taken exactly
// with the cubature {sqrt(out) e_k : k} (its second moment is I): every example a_n appears with
// each g = sqrt(out) e_k.
TEST(KfacFactors, KroneckerProductIsTheExactFisherOfALinearGaussianLayer) {
  Rng rng(3);
  const int n = 6, in = 4, out = 3;
  const RowMatrixXf inputs = random_inputs(rng, n, in);
  RowMatrixXf a(n * out, in), g = RowMatrixXf::Zero(n * out, out);
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < out; ++k) {
      a.row(i * out + k) = inputs.row(i);
      g(i * out + k, k) = std::sqrt(static_cast<float>(out));
    }
  }
  KfacOptimizer opt({{LayerKind::kFullyConnected, in, out, 1, "fc"}}, test_config());
  ASSERT_TRUE(opt.accumulate_statistics(0, a, g, n * out));
  Eigen::MatrixXd exact = Eigen::MatrixXd::Zero(in * out, in * out);
  for (int r = 0; r < n * out; ++r) {
    const RowMatrixXf per_example = g.row(r).transpose() * a.row(r);  // dW = g a^T
    const Eigen::VectorXd v = testing::vec(per_example);
    exact += v * v.transpose() / (n * out);
  }
  const Eigen::MatrixXd kfac = kron(opt.factors(0).a().cast<double>(), opt.factors(0).g().cast<double>());
  EXPECT_LT((kfac - exact).cwiseAbs().maxCoeff(), 1e-5 * exact.cwiseAbs().maxCoeff());
}

// Conv layer with output gradients that are spatially uncorrelated and independent of the
// activations (KFC's SUD + IAD assumptions, exact here by the cubature: one location t*, one
// channel k per sample, value sqrt(T out) e_k). The exact block Fisher
// E[vec(sum_t g_t a_t^T) vec(.)^T] then equals A (x) G with KFC's spatial scaling; a G averaged
// over locations instead of summed would be T times too small.
TEST(KfacFactors, KroneckerProductIsTheExactFisherOfAConvLayerUnderKfcAssumptions) {
  Rng rng(4);
  const TinyConv conv{2, 4, 4, 2, 2};  // 2x2 output, 4 locations
  const int images_count = 2, out = 2, t_count = conv.locations();
  const auto images = random_images(rng, images_count, conv.c * conv.h * conv.w);
  const RowMatrixXf patches = conv.im2col(images);
  const int samples = images_count * t_count * out;
  RowMatrixXf a(samples * t_count, conv.in_with_bias());
  RowMatrixXf g = RowMatrixXf::Zero(samples * t_count, out);
  const float c = std::sqrt(static_cast<float>(t_count * out));
  Eigen::MatrixXd exact = Eigen::MatrixXd::Zero(conv.in_with_bias() * out, conv.in_with_bias() * out);
  int sample = 0;
  for (int i = 0; i < images_count; ++i) {
    for (int t_star = 0; t_star < t_count; ++t_star) {
      for (int k = 0; k < out; ++k, ++sample) {
        RowMatrixXf dw = RowMatrixXf::Zero(out, conv.in_with_bias());
        for (int t = 0; t < t_count; ++t) {
          a.row(sample * t_count + t) = patches.row(i * t_count + t);
          if (t == t_star) g(sample * t_count + t, k) = c;
          dw += g.row(sample * t_count + t).transpose() * a.row(sample * t_count + t);
        }
        const Eigen::VectorXd v = testing::vec(dw);
        exact += v * v.transpose() / samples;
      }
    }
  }
  KfacOptimizer opt({{LayerKind::kConv, conv.in_with_bias(), out, t_count, "conv"}}, test_config());
  ASSERT_TRUE(opt.accumulate_statistics(0, a, g, samples));
  const Eigen::MatrixXd kfac = kron(opt.factors(0).a().cast<double>(), opt.factors(0).g().cast<double>());
  EXPECT_LT((kfac - exact).cwiseAbs().maxCoeff(), 1e-5 * exact.cwiseAbs().maxCoeff());
}

// A 3-input, 2-output fc layer's optimizer that averages plainly over `cold` batches, then decays.
KfacOptimizer averaging_fc(int cold, float decay) {
  KfacConfig config = test_config();
  config.cold_iterations = cold;
  config.stats_decay = decay;
  return KfacOptimizer({{LayerKind::kFullyConnected, 3, 2, 1, "fc"}}, config);
}

TEST(KfacFactors, PlainAverageDuringColdIterationsThenExponentialDecay) {
  Rng rng(5);
  KfacOptimizer opt = averaging_fc(3, 0.9F);
  std::vector<Eigen::MatrixXd> batch_a;
  for (int b = 0; b < 5; ++b) {
    const RowMatrixXf a = random_inputs(rng, 4, 3);
    const RowMatrixXf g = random_rows(rng, 4, 2);
    ASSERT_TRUE(opt.accumulate_statistics(0, a, g, 4));
    batch_a.push_back(a.cast<double>().transpose() * a.cast<double>() / 4.0);
  }
  Eigen::MatrixXd expected = (batch_a[0] + batch_a[1] + batch_a[2]) / 3.0;  // plain mean
  expected = 0.9 * expected + 0.1 * batch_a[3];
  expected = 0.9 * expected + 0.1 * batch_a[4];
  EXPECT_LT((opt.factors(0).a().cast<double>() - expected).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_EQ(opt.factors(0).batches(), 5);
}

// Lazy decay over many batches: the stored matrices are renormalised whenever the scale would
// fall below 2^-20 (every ~1,380 batches at decay 0.99), and the factors stay the explicit running
// average throughout, also across a batch that takes the checked (non-fast) path.
TEST(KfacFactors, LazyDecayRenormalisesAndKeepsTheRunningAverage) {
  Rng rng(23);
  KfacOptimizer opt = averaging_fc(2, 0.99F);
  Eigen::MatrixXd expected_a = Eigen::MatrixXd::Zero(3, 3), expected_g = Eigen::MatrixXd::Zero(2, 2);
  int renormalisations = 0;
  double previous_scale = 1.0;
  for (int b = 0; b < 3000; ++b) {
    RowMatrixXf a = random_inputs(rng, 4, 3);
    const RowMatrixXf g = random_rows(rng, 4, 2);
    // Huge (but finite) rows take the checked path, which folds the scale in.
    if (b == 2000) a(0, 0) = 1e19F;
    ASSERT_TRUE(opt.accumulate_statistics(0, a, g, 4));
    const double w = b < 2 ? static_cast<double>(b) / (b + 1) : 0.99;
    expected_a = w * expected_a + (1 - w) * a.cast<double>().transpose() * a.cast<double>() / 4.0;
    expected_g = w * expected_g + (1 - w) * g.cast<double>().transpose() * g.cast<double>() / 4.0;
    if (b == 2000) {
      EXPECT_EQ(opt.factors(0).scale(), 1.0);
    }
    const double scale = opt.factors(0).scale();
    ASSERT_GE(scale, KroneckerFactors::kMinScale);
    ASSERT_LE(scale, 1.0);
    if (scale > previous_scale && b != 2000) ++renormalisations;
    previous_scale = scale;
  }
  EXPECT_EQ(renormalisations, 1);  // near batch 1,380; the 1,000 after the checked one need none
  // Entry by entry (the huge row's entries dwarf the others).
  const Eigen::ArrayXXd got_a = opt.factors(0).a().cast<double>().array();
  const Eigen::ArrayXXd got_g = opt.factors(0).g().cast<double>().array();
  EXPECT_TRUE(((got_a - expected_a.array()).abs() <= 1e-4 * expected_a.array().abs() + 1e-7).all()) << got_a << "\n"
                                                                                                    << expected_a;
  EXPECT_TRUE(((got_g - expected_g.array()).abs() <= 1e-4 * expected_g.array().abs() + 1e-7).all()) << got_g << "\n"
                                                                                                    << expected_g;
  EXPECT_EQ(opt.factors(0).batches(), 3000);
}

// The in-place fold cut at any column: the same running average as the uncut one (to float
// rounding), the two parts concurrently on two threads bit-identical to accumulate() with that
// cut (runs under ThreadSanitizer), and a strided conv A and the checked path work cut as well.
TEST(KfacFactors, FoldCutInTwoPartsIsTheSameAverage) {
  Rng rng(31);
  const LayerShape shape{LayerKind::kConv, 23, 4, 3, "conv"};
  for (const Eigen::Index cut :
       {Eigen::Index{0}, Eigen::Index{1}, Eigen::Index{9}, Eigen::Index{22}, Eigen::Index{23}}) {
    KroneckerFactors whole(shape), serial(shape), threaded(shape);
    Eigen::MatrixXf scratch;
    std::string reason;
    for (int b = 0; b < 6; ++b) {
      RowMatrixXf a = random_inputs(rng, 5 * 3, 23);
      const RowMatrixXf g = random_rows(rng, 5 * 3, 4);
      if (b == 4) a(2, 2) = 1e19F;  // huge: the checked path
      const KroneckerFactors::FoldSettings uncut{.decay = 0.9F, .plain_average_batches = 2, .a_row_stride = 2};
      KroneckerFactors::FoldSettings cut_settings = uncut;
      cut_settings.a_split = cut;
      ASSERT_TRUE(whole.accumulate(a, g, 5, uncut, scratch, &reason));
      ASSERT_TRUE(serial.accumulate(a, g, 5, cut_settings, scratch, &reason));
      KroneckerFactors::FoldPlan plan;
      const auto start = threaded.begin_fold(a, g, 5, cut_settings, scratch, &reason, &plan);
      ASSERT_EQ(start, b == 4 ? KroneckerFactors::FoldStart::kFolded : KroneckerFactors::FoldStart::kInPlace);
      if (start == KroneckerFactors::FoldStart::kInPlace) {
        std::thread second([&] { threaded.fold_part(plan, 1); });
        threaded.fold_part(plan, 0);
        second.join();
      }
      ASSERT_EQ(threaded.a(), serial.a()) << "cut " << cut << " batch " << b;
      ASSERT_EQ(threaded.g(), serial.g());
      const Eigen::ArrayXXf want = whole.a().array(), got = serial.a().array();
      EXPECT_TRUE(((got - want).abs() <= 1e-5F * (want.abs() + 1.0F)).all()) << "cut " << cut << " batch " << b;
      EXPECT_EQ(serial.g(), whole.g());
    }
  }
}

// Conv A from every stride-th patch row: one batch gives 1/rows_used sum over rows o, o+s, ...
// (o = batches so far mod s); the same batch s times in the plain-averaging phase gives exactly
// the full-row A. G always uses every row. Fully connected layers ignore the stride.
void check_strided_conv_a(const KfacConfig& strided, int stride) {
  Rng rng(11);
  const TinyConv conv;  // 9 locations
  const int n = 4, out = 3, t_count = conv.locations();
  const auto images = random_images(rng, n, conv.c * conv.h * conv.w);
  const RowMatrixXf a = conv.im2col(images);
  const RowMatrixXf g = random_rows(rng, static_cast<Eigen::Index>(n) * t_count, out);
  KfacConfig config = strided;
  config.cold_iterations = stride;
  ASSERT_EQ(statistics_location_stride({LayerKind::kConv, conv.in_with_bias(), out, t_count, "conv"}, config), stride);
  KfacOptimizer opt({{LayerKind::kConv, conv.in_with_bias(), out, t_count, "conv"}}, config);
  KfacOptimizer full({{LayerKind::kConv, conv.in_with_bias(), out, t_count, "conv"}}, test_config());
  ASSERT_TRUE(full.accumulate_statistics(0, a, g, n));
  ASSERT_TRUE(opt.accumulate_statistics(0, a, g, n));
  Eigen::MatrixXd first = Eigen::MatrixXd::Zero(a.cols(), a.cols());
  int used = 0;
  for (Eigen::Index r = 0; r < a.rows(); r += stride, ++used) {
    first += a.row(r).cast<double>().transpose() * a.row(r).cast<double>();
  }
  first /= used;
  EXPECT_LT((opt.factors(0).a().cast<double>() - first).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_FLOAT_EQ(opt.factors(0).a()(a.cols() - 1, a.cols() - 1), 1.0F);  // still E[1 * 1]
  EXPECT_LT((opt.factors(0).g() - full.factors(0).g()).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_GT((opt.factors(0).a() - full.factors(0).a()).cwiseAbs().maxCoeff(), 1e-3);  // a real subset
  for (int b = 1; b < stride; ++b) ASSERT_TRUE(opt.accumulate_statistics(0, a, g, n));
  EXPECT_LT((opt.factors(0).a() - full.factors(0).a()).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_LT((opt.factors(0).g() - full.factors(0).g()).cwiseAbs().maxCoeff(), 1e-5);

  KfacOptimizer fc({{LayerKind::kFullyConnected, 4, 2, 1, "fc"}}, config);
  KfacOptimizer fc_full({{LayerKind::kFullyConnected, 4, 2, 1, "fc"}}, test_config());
  const RowMatrixXf fa = random_inputs(rng, 7, 4);
  const RowMatrixXf fg = random_rows(rng, 7, 2);
  ASSERT_TRUE(fc.accumulate_statistics(0, fa, fg, 7));
  ASSERT_TRUE(fc_full.accumulate_statistics(0, fa, fg, 7));
  EXPECT_EQ(fc.factors(0).a(), fc_full.factors(0).a());
}

TEST(KfacFactors, StridedConvAOverOneStrideCycleIsTheFullOne) {
  KfacConfig config = test_config();
  config.stats_conv_location_stride = 3;
  check_strided_conv_a(config, 3);
}

// A conv layer with more locations than stats_conv_max_locations raises its stride to
// ceil(locations / max): 9 locations, at most 1 -> every 9th row.
TEST(KfacFactors, ConvLayersWithManyLocationsRaiseTheirStride) {
  KfacConfig config = test_config();
  config.stats_conv_max_locations = 1;
  check_strided_conv_a(config, 9);
  // The paper's net at the defaults: conv1 (400 locations) every 7th row, conv2 / conv3 every 4th.
  const KfacConfig defaults;
  EXPECT_EQ(statistics_location_stride({LayerKind::kConv, 257, 32, 400, "conv1"}, defaults), 7);
  EXPECT_EQ(statistics_location_stride({LayerKind::kConv, 513, 64, 81, "conv2"}, defaults), 4);
  EXPECT_EQ(statistics_location_stride({LayerKind::kConv, 577, 64, 49, "conv3"}, defaults), 4);
  EXPECT_EQ(statistics_location_stride({LayerKind::kFullyConnected, 3137, 512, 1, "fc"}, defaults), 1);
}

// The rollout subset: the whole batch is every sample (Rng untouched); otherwise `count`
// distinct sorted indices, each included with frequency count / batch. The count is
// round(f * batch), raised to min(stats_min_samples, batch).
TEST(KfacStatisticsSamples, SubsetIsUniformAndTheWholeBatchIsEverything) {
  Rng rng(12);
  std::vector<std::uint32_t> picked;
  const auto before = rng.state();
  choose_statistics_samples(20, 20, rng, picked);
  EXPECT_EQ(rng.state(), before);
  ASSERT_EQ(picked.size(), 20U);
  for (std::uint32_t i = 0; i < 20; ++i) EXPECT_EQ(picked[i], i);
  EXPECT_EQ(statistics_sample_count(640, 0.125F), 80);
  EXPECT_EQ(statistics_sample_count(20, 0.125F), 3);  // round(2.5) away from zero
  EXPECT_EQ(statistics_sample_count(3, 0.01F), 1);    // at least one
  EXPECT_EQ(statistics_sample_count(640, 0.0625F, 32), 40);
  EXPECT_EQ(statistics_sample_count(160, 0.0625F, 32), 32);  // raised to the floor
  EXPECT_EQ(statistics_sample_count(20, 0.0625F, 32), 20);   // a smaller rollout: all of it
  EXPECT_EQ(statistics_sample_count(20, 0.0625F, 0), 1);     // a floor below 1 is 1
  KfacConfig defaults;
  EXPECT_EQ(statistics_sample_count(640, defaults), 40);
  defaults.stats_min_samples = 0;
  EXPECT_THROW(defaults.validate(), Error);
  std::vector<int> counts(20, 0);
  const int draws = 2000;
  for (int d = 0; d < draws; ++d) {
    choose_statistics_samples(20, 5, rng, picked);
    ASSERT_EQ(picked.size(), 5U);
    for (std::size_t i = 0; i < picked.size(); ++i) {
      ASSERT_LT(picked[i], 20U);
      if (i > 0) {
        ASSERT_LT(picked[i - 1], picked[i]);  // sorted and distinct
      }
      ++counts[picked[i]];
    }
  }
  for (const int c : counts) EXPECT_NEAR(c, draws / 4, 100);  // ~5 standard deviations
  EXPECT_THROW(choose_statistics_samples(0, 1, rng, picked), Error);
  EXPECT_THROW(choose_statistics_samples(4, 0, rng, picked), Error);
  EXPECT_THROW(choose_statistics_samples(4, 5, rng, picked), Error);
}

// Factors from random example subsets, plain-averaged over many updates, converge to the factors
// of the whole batch (the subset is an unbiased sample of it): the error shrinks like
// 1/sqrt(updates).
TEST(KfacStatisticsSamples, SubsampledFactorsConvergeToTheFullBatchOnes) {
  Rng rng(13);
  const int batch = 64, in = 6, out = 3, updates = 1600;
  const RowMatrixXf a = random_inputs(rng, batch, in);
  const RowMatrixXf g = random_rows(rng, batch, out);
  KfacConfig config = test_config();
  config.cold_iterations = updates;  // plain mean over all updates
  KfacOptimizer sub({{LayerKind::kFullyConnected, in, out, 1, "fc"}}, config);
  KfacOptimizer full({{LayerKind::kFullyConnected, in, out, 1, "fc"}}, config);
  ASSERT_TRUE(full.accumulate_statistics(0, a, g, batch));
  std::vector<std::uint32_t> picked;
  RowMatrixXf sa;
  RowMatrixXf sg;
  auto a_error = [&] { return (sub.factors(0).a() - full.factors(0).a()).norm() / full.factors(0).a().norm(); };
  double first_error = 0.0;
  double quarter_error = 0.0;
  for (int u = 0; u < updates; ++u) {
    choose_statistics_samples(batch, statistics_sample_count(batch, 0.125F), rng, picked);
    const auto n = static_cast<Eigen::Index>(picked.size());
    sa.resize(n, in);
    sg.resize(n, out);
    for (Eigen::Index i = 0; i < n; ++i) {
      sa.row(i) = a.row(picked[static_cast<std::size_t>(i)]);
      sg.row(i) = g.row(picked[static_cast<std::size_t>(i)]);
    }
    ASSERT_TRUE(sub.accumulate_statistics(0, sa, sg, static_cast<int>(n)));
    if (u == 0) first_error = a_error();
    if (u + 1 == updates / 4) quarter_error = a_error();
  }
  const double g_error = (sub.factors(0).g() - full.factors(0).g()).norm() / full.factors(0).g().norm();
  EXPECT_GT(first_error, 0.3);                // one subset of 8 is a poor estimate...
  EXPECT_LT(a_error(), 0.04);                 // ...1600 of them average out (expected ~0.024)
  EXPECT_LT(a_error(), 0.7 * quarter_error);  // 4x the updates: about half the error
  EXPECT_LT(g_error, 0.06);
}

TEST(KfacFactors, StatisticsScheduleFollowsTheInterval) {
  KfacConfig config = test_config();
  config.stats_interval_updates = 3;
  config.cold_iterations = 0;
  KfacOptimizer opt({{LayerKind::kFullyConnected, 3, 2, 1, "fc"}}, config);
  RowMatrixXf w = RowMatrixXf::Zero(2, 3);
  const RowMatrixXf grad = RowMatrixXf::Ones(2, 3);
  std::vector<ConstMatrixView> gv{ConstMatrixView(grad.data(), 2, 3)};
  std::vector<MatrixView> wv{MatrixView(w.data(), 2, 3)};
  std::vector<bool> due;
  for (int u = 0; u < 7; ++u) {
    due.push_back(opt.statistics_due());
    (void)opt.step(gv, wv);
  }
  EXPECT_EQ(due, (std::vector<bool>{true, false, false, true, false, false, true}));
}

TEST(KfacFactors, ShapeMistakesAreInvalidArguments) {
  Rng rng(6);
  KfacOptimizer opt({{LayerKind::kConv, 5, 2, 3, "conv"}}, test_config());
  const RowMatrixXf g = random_rows(rng, 6, 2);
  EXPECT_THROW((void)opt.accumulate_statistics(0, random_inputs(rng, 5, 5), g, 2), Error);  // rows != N*T
  EXPECT_THROW((void)opt.accumulate_statistics(0, random_inputs(rng, 6, 4), g, 2), Error);  // cols
  EXPECT_THROW((void)opt.accumulate_statistics(1, random_inputs(rng, 6, 5), g, 2), Error);  // layer
  EXPECT_THROW((void)opt.accumulate_statistics(0, random_rows(rng, 6, 5), g, 2), Error);    // bias != 1
  EXPECT_THROW(KfacOptimizer({{LayerKind::kFullyConnected, 5, 2, 3, "fc"}}, test_config()), Error);
  KfacConfig bad = test_config();
  bad.refresh_lag_updates = bad.refresh_interval_updates + 1;
  EXPECT_THROW(KfacOptimizer({{LayerKind::kFullyConnected, 5, 2, 1, "fc"}}, bad), Error);
  for (const float fraction : {0.0F, -0.5F, 1.5F, std::numeric_limits<float>::quiet_NaN()}) {
    bad = test_config();
    bad.stats_sample_fraction = fraction;
    EXPECT_THROW(bad.validate(), Error);
  }
  bad = test_config();
  bad.stats_conv_location_stride = 0;
  EXPECT_THROW(bad.validate(), Error);
  bad = test_config();
  bad.stats_conv_max_locations = 0;
  EXPECT_THROW(bad.validate(), Error);
  bad = test_config();
  bad.stats_interval_updates = 0;
  EXPECT_THROW(bad.validate(), Error);
}

// mirror_lower turns a stored lower triangle into the full symmetric matrix, for sizes around
// and across its 64-wide tiles; the lower triangle itself is left as it was.
TEST(KfacFactors, MirrorLowerEqualsTheSelfadjointView) {
  Rng rng(17);
  for (const Eigen::Index n : {1, 2, 63, 64, 65, 130, 257}) {
    Eigen::MatrixXf m(n, n);
    for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<float>(rng.normal());
    const Eigen::MatrixXf expected = m.selfadjointView<Eigen::Lower>();
    mirror_lower(m);
    EXPECT_TRUE(m == expected) << n;
  }
}

}  // namespace
}  // namespace xacktr::kfac

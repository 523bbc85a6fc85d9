#include "xacktr/nn/layers.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <vector>

#include "nn_test_util.h"

namespace xacktr::nn {
namespace {

using Mat = Eigen::MatrixXd;
using testing::random_vector;

constexpr ConvGeometry kGeom{3, 7, 6, 3, 2, 5};  // C=3, 7x6 input, 3x3 kernel, stride 2, 5 filters

// Direct convolution of an NHWC input with weights in the documented (ky, kx, c) order.
std::vector<double> direct_conv_interleaved(const ConvGeometry& g, const std::vector<double>& in, int batch,
                                            const Mat& w) {
  std::vector<double> out(static_cast<std::size_t>(batch) * g.locations() * g.filters);
  for (int n = 0; n < batch; ++n)
    for (int oy = 0; oy < g.out_height(); ++oy)
      for (int ox = 0; ox < g.out_width(); ++ox)
        for (int f = 0; f < g.filters; ++f) {
          double sum = w(f, g.patch_size());  // bias
          for (int ky = 0; ky < g.kernel; ++ky)
            for (int kx = 0; kx < g.kernel; ++kx)
              for (int c = 0; c < g.in_channels; ++c) {
                const int y = oy * g.stride + ky;
                const int x = ox * g.stride + kx;
                sum += w(f, (ky * g.kernel + kx) * g.in_channels + c) *
                       in[static_cast<std::size_t>(((n * g.in_height + y) * g.in_width + x) * g.in_channels + c)];
              }
          out[static_cast<std::size_t>(((n * g.out_height() + oy) * g.out_width() + ox) * g.filters + f)] = sum;
        }
  return out;
}

Mat patches_with_ones(const ConvGeometry& g, int batch) {
  Mat p(g.patch_size() + 1, static_cast<Eigen::Index>(batch) * g.locations());
  p.setZero();
  p.row(g.patch_size()).setOnes();
  return p;
}

TEST(Im2col, InterleavedTimesWeightsIsTheDirectConvolution) {
  const int batch = 2;
  const auto in = random_vector<double>(static_cast<std::size_t>(batch * kGeom.in_size()), 1);
  const Mat w = Mat::Random(kGeom.filters, kGeom.patch_size() + 1);
  Mat p = patches_with_ones(kGeom, batch);
  im2col_interleaved<double>(kGeom, in.data(), batch, p.data());
  EXPECT_TRUE(p.row(kGeom.patch_size()).isOnes()) << "the bias row must be left alone";
  const Mat out = w * p;
  const auto want = direct_conv_interleaved(kGeom, in, batch, w);
  ASSERT_EQ(static_cast<std::size_t>(out.size()), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) EXPECT_NEAR(out.data()[i], want[i], 1e-12) << i;
}

template <typename Scalar>
void check_planar_u8(const ConvGeometry& g, int batch, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<std::uint8_t> in(static_cast<std::size_t>(batch * g.in_size()));
  for (auto& b : in) b = static_cast<std::uint8_t>(rng.uniform_below(256));
  using M = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  M p = patches_with_ones(g, batch).cast<Scalar>();
  const Scalar scale = Scalar{1} / Scalar{255};
  im2col_planar_u8<Scalar>(g, in.data(), batch, scale, p.data());
  for (int n = 0; n < batch; ++n)
    for (int oy = 0; oy < g.out_height(); ++oy)
      for (int ox = 0; ox < g.out_width(); ++ox)
        for (int c = 0; c < g.in_channels; ++c)
          for (int ky = 0; ky < g.kernel; ++ky)
            for (int kx = 0; kx < g.kernel; ++kx) {
              const std::size_t src = static_cast<std::size_t>(
                  ((n * g.in_channels + c) * g.in_height + oy * g.stride + ky) * g.in_width + ox * g.stride + kx);
              const Eigen::Index col = (n * g.out_height() + oy) * g.out_width() + ox;
              ASSERT_EQ(p((c * g.kernel + ky) * g.kernel + kx, col), scale * static_cast<Scalar>(in[src]))
                  << "kernel " << g.kernel << " sample " << n << " at " << ox << "," << oy << " c" << c;
            }
  EXPECT_TRUE(p.row(g.patch_size()).isOnes());
}

// Every kernel width the lowering specialises (8: the paper's conv1, 4) and the generic one.
TEST(Im2col, PlanarUint8UsesChannelRowColumnOrderAndScales) {
  check_planar_u8<double>({2, 9, 8, 4, 3, 1}, 2, 4);
  check_planar_u8<float>({2, 9, 8, 4, 3, 1}, 2, 5);
  check_planar_u8<double>({4, 20, 24, 8, 4, 1}, 2, 6);  // conv1's 8x8 stride 4, on a small frame
  check_planar_u8<float>({4, 20, 24, 8, 4, 1}, 3, 7);
  check_planar_u8<double>({3, 7, 9, 3, 2, 1}, 2, 8);
  check_planar_u8<float>({1, 6, 6, 5, 1, 1}, 1, 9);
}

// <im2col(x), q> == <x, col2im(q)> for random x, q: col2im is exactly the adjoint.
TEST(Col2im, IsTheAdjointOfIm2col) {
  const int batch = 3;
  const auto x = random_vector<double>(static_cast<std::size_t>(batch * kGeom.in_size()), 2);
  const Eigen::Index cols = static_cast<Eigen::Index>(batch) * kGeom.locations();
  const auto q = random_vector<double>(static_cast<std::size_t>(kGeom.patch_size() * cols), 3);
  Mat p = patches_with_ones(kGeom, batch);
  im2col_interleaved<double>(kGeom, x.data(), batch, p.data());
  std::vector<double> back(x.size(), 99.0);  // overwritten, not added to
  col2im_interleaved<double>(kGeom, q.data(), batch, back.data());
  double lhs = 0;
  for (Eigen::Index j = 0; j < cols; ++j)
    for (int i = 0; i < kGeom.patch_size(); ++i)
      lhs += p(i, j) * q[static_cast<std::size_t>(j * kGeom.patch_size() + i)];
  double rhs = 0;
  for (std::size_t i = 0; i < x.size(); ++i) rhs += x[i] * back[i];
  EXPECT_NEAR(lhs, rhs, 1e-10 * std::abs(lhs));
}

// A conv + ReLU layer on its own: d/dx and d/dW of <c, relu(W * im2col(x))> against finite
// differences, using the same primitives the network uses for its backward pass.
TEST(ConvLayerGradient, InputAndWeightGradientsMatchFiniteDifferences) {
  const int batch = 2;
  auto x = random_vector<double>(static_cast<std::size_t>(batch * kGeom.in_size()), 5);
  Mat w = Mat::Random(kGeom.filters, kGeom.patch_size() + 1) * 0.5;
  const Eigen::Index cols = static_cast<Eigen::Index>(batch) * kGeom.locations();
  const Mat c = Mat::Random(kGeom.filters, cols);
  Mat p = patches_with_ones(kGeom, batch);
  const auto loss = [&](const std::vector<double>& xs, const Mat& ws) {
    Mat pp = patches_with_ones(kGeom, batch);
    im2col_interleaved<double>(kGeom, xs.data(), batch, pp.data());
    Mat y = ws * pp;
    relu_inplace(y.data(), static_cast<std::size_t>(y.size()));
    return (c.array() * y.array()).sum();
  };
  im2col_interleaved<double>(kGeom, x.data(), batch, p.data());
  Mat y = w * p;
  relu_inplace(y.data(), static_cast<std::size_t>(y.size()));
  Mat g = c;
  relu_backward_inplace(y.data(), g.data(), static_cast<std::size_t>(g.size()));
  const Mat dw = g * p.transpose();
  const Mat dp = w.leftCols(kGeom.patch_size()).transpose() * g;
  std::vector<double> dx(x.size());
  col2im_interleaved<double>(kGeom, dp.data(), batch, dx.data());

  const double h = 1e-6;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double saved = x[i];
    x[i] = saved + h;
    const double up = loss(x, w);
    x[i] = saved - h;
    const double down = loss(x, w);
    x[i] = saved;
    ASSERT_NEAR((up - down) / (2 * h), dx[i], 1e-6) << "input " << i;
  }
  for (Eigen::Index i = 0; i < w.size(); ++i) {
    const double saved = w.data()[i];
    w.data()[i] = saved + h;
    const double up = loss(x, w);
    w.data()[i] = saved - h;
    const double down = loss(x, w);
    w.data()[i] = saved;
    ASSERT_NEAR((up - down) / (2 * h), dw.data()[i], 1e-6) << "weight " << i;
  }
}

TEST(Relu, ForwardAndBackward) {
  std::vector<float> x{-2.0F, -0.0F, 0.0F, 0.5F, 3.0F};
  relu_inplace(x.data(), x.size());
  EXPECT_EQ(x, (std::vector<float>{0.0F, 0.0F, 0.0F, 0.5F, 3.0F}));
  std::vector<float> d{1.0F, 2.0F, 3.0F, 4.0F, 5.0F};
  relu_backward_inplace(x.data(), d.data(), d.size());
  EXPECT_EQ(d, (std::vector<float>{0.0F, 0.0F, 0.0F, 4.0F, 5.0F}));
}

}  // namespace
}  // namespace xacktr::nn

#include "xacktr/nn/layers.h"

#include <algorithm>
#include <cstring>

#include "parallel.h"

namespace xacktr::nn {

namespace {

// im2col_planar_u8 with the kernel width a compile-time constant when Kernel > 0, so that the
// k-byte runs are converted with vector instructions (a runtime trip count of 8 left the loop
// scalar: conv1's lowering took a fifth of the forward pass).
template <int Kernel, typename Scalar>
void im2col_planar_u8_impl(const ConvGeometry& g, const std::uint8_t* in, int batch, Scalar scale, Scalar* patches) {
  const int k = Kernel > 0 ? Kernel : g.kernel;
  const int ho = g.out_height();
  const int wo = g.out_width();
  const std::ptrdiff_t rows = static_cast<std::ptrdiff_t>(batch) * ho;
  const std::size_t ld = static_cast<std::size_t>(g.patch_size()) + 1;
  const std::size_t width = g.in_width;
  const std::size_t plane = static_cast<std::size_t>(g.in_height) * width;
  const std::size_t stride = g.stride;
  [[maybe_unused]] const bool parallel_worthwhile =
      static_cast<std::size_t>(rows) * wo * ld >= detail::kParallelMinElements;
  XACKTR_NN_PARALLEL_FOR
  for (std::ptrdiff_t row = 0; row < rows; ++row) {
    const std::ptrdiff_t n = row / ho;
    const auto oy = static_cast<std::size_t>(row % ho);
    const std::uint8_t* top = in + static_cast<std::size_t>(n) * g.in_channels * plane + oy * stride * width;
    Scalar* col = patches + static_cast<std::size_t>(row) * wo * ld;
    for (int ox = 0; ox < wo; ++ox, col += ld) {
      Scalar* dst = col;
      const std::uint8_t* corner = top + static_cast<std::size_t>(ox) * stride;
      for (int c = 0; c < g.in_channels; ++c) {
        const std::uint8_t* src = corner + c * plane;
        for (int ky = 0; ky < k; ++ky, src += width, dst += k) {
          for (int kx = 0; kx < k; ++kx) dst[kx] = scale * static_cast<Scalar>(src[kx]);
        }
      }
    }
  }
}

}  // namespace

template <typename Scalar>
void im2col_planar_u8(const ConvGeometry& g, const std::uint8_t* in, int batch, Scalar scale, Scalar* patches) {
  switch (g.kernel) {
    case 8:  // the paper's conv1
      im2col_planar_u8_impl<8>(g, in, batch, scale, patches);
      break;
    case 4:
      im2col_planar_u8_impl<4>(g, in, batch, scale, patches);
      break;
    default:
      im2col_planar_u8_impl<0>(g, in, batch, scale, patches);
      break;
  }
}

template <typename Scalar>
void im2col_interleaved(const ConvGeometry& g, const Scalar* in, int batch, Scalar* patches) {
  const int k = g.kernel;
  const int ho = g.out_height();
  const int wo = g.out_width();
  const std::size_t run = static_cast<std::size_t>(k) * g.in_channels;  // one kernel row, contiguous
  const std::size_t ld = static_cast<std::size_t>(g.patch_size()) + 1;
  const std::size_t pixel = g.in_channels;
  const std::size_t in_row = pixel * g.in_width;
  const std::ptrdiff_t rows = static_cast<std::ptrdiff_t>(batch) * ho;
  [[maybe_unused]] const bool parallel_worthwhile =
      static_cast<std::size_t>(rows) * wo * ld >= detail::kParallelMinElements;
  XACKTR_NN_PARALLEL_FOR
  for (std::ptrdiff_t row = 0; row < rows; ++row) {
    const std::ptrdiff_t n = row / ho;
    const int oy = static_cast<int>(row % ho);
    const Scalar* sample = in + static_cast<std::size_t>(n) * g.in_height * in_row;
    Scalar* col = patches + static_cast<std::size_t>(row) * wo * ld;
    for (int ox = 0; ox < wo; ++ox, col += ld) {
      const Scalar* src =
          sample + static_cast<std::size_t>(oy * g.stride) * in_row + static_cast<std::size_t>(ox * g.stride) * pixel;
      for (int ky = 0; ky < k; ++ky) std::memcpy(col + ky * run, src + ky * in_row, run * sizeof(Scalar));
    }
  }
}

template <typename Scalar>
void col2im_interleaved(const ConvGeometry& g, const Scalar* d_patches, int batch, Scalar* d_in) {
  const int k = g.kernel;
  const int ho = g.out_height();
  const int wo = g.out_width();
  const std::size_t run = static_cast<std::size_t>(k) * g.in_channels;
  const std::size_t ld = static_cast<std::size_t>(g.patch_size());
  const std::size_t pixel = g.in_channels;
  const std::size_t in_row = pixel * g.in_width;
  const std::size_t sample_size = in_row * g.in_height;
  [[maybe_unused]] const bool parallel_worthwhile =
      static_cast<std::size_t>(batch) * ho * wo * ld >= detail::kParallelMinElements;
  XACKTR_NN_PARALLEL_FOR
  for (std::ptrdiff_t n = 0; n < batch; ++n) {
    Scalar* sample = d_in + static_cast<std::size_t>(n) * sample_size;
    std::fill(sample, sample + sample_size, Scalar{0});
    const Scalar* col = d_patches + static_cast<std::size_t>(n) * ho * wo * ld;
    for (int oy = 0; oy < ho; ++oy) {
      for (int ox = 0; ox < wo; ++ox, col += ld) {
        Scalar* dst =
            sample + static_cast<std::size_t>(oy * g.stride) * in_row + static_cast<std::size_t>(ox * g.stride) * pixel;
        for (int ky = 0; ky < k; ++ky) {
          Scalar* d = dst + ky * in_row;
          const Scalar* s = col + ky * run;
          for (std::size_t i = 0; i < run; ++i) d[i] += s[i];
        }
      }
    }
  }
}

template <typename Scalar>
void relu_inplace(Scalar* x, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) x[i] = std::max(x[i], Scalar{0});
}

template <typename Scalar>
void relu_backward_inplace(const Scalar* y, Scalar* d, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) d[i] = y[i] > Scalar{0} ? d[i] : Scalar{0};
}

// S is a type name, so it cannot be parenthesised.
// NOLINTBEGIN(bugprone-macro-parentheses)
#define XACKTR_NN_INSTANTIATE(S)                                                           \
  template void im2col_planar_u8<S>(const ConvGeometry&, const std::uint8_t*, int, S, S*); \
  template void im2col_interleaved<S>(const ConvGeometry&, const S*, int, S*);             \
  template void col2im_interleaved<S>(const ConvGeometry&, const S*, int, S*);             \
  template void relu_inplace<S>(S*, std::size_t);                                          \
  template void relu_backward_inplace<S>(const S*, S*, std::size_t);
XACKTR_NN_INSTANTIATE(float)
XACKTR_NN_INSTANTIATE(double)
#undef XACKTR_NN_INSTANTIATE
// NOLINTEND(bugprone-macro-parentheses)

}  // namespace xacktr::nn

// AreaResize (xacktr/emu/preprocess.h): OpenCV's INTER_AREA weight tables, built once per shape,
// and the separable filter over them at the kernel level in force (contract: area_resize.h).
#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <opencv2/imgproc.hpp>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "area_resize.h"
#include "xacktr/core/error.h"
#include "xacktr/emu/preprocess.h"

namespace xacktr::emu {
namespace {

using detail::KernelLevel;

// Every function from here to pop_options keeps the float operations as written (area_resize.h).
// The kScalar variants are the same bodies compiled without vectorization.
#pragma GCC push_options
#pragma GCC optimize("fp-contract=off")

// out[c * channels + k] = sum over taps t of line[(first[c] + t) * channels + k] * taps[c * n + t].
template <int kChannels>
[[gnu::always_inline]] inline void horizontal_body(const float* __restrict line, const std::int32_t* __restrict first,
                                                   const float* __restrict taps, int taps_per_column, int columns,
                                                   int channels, float* __restrict out) noexcept {
  const int cn = kChannels > 0 ? kChannels : channels;
  for (int c = 0; c < columns; ++c) {
    const float* w = taps + static_cast<std::ptrdiff_t>(c) * taps_per_column;
    const float* s = line + static_cast<std::ptrdiff_t>(first[c]) * cn;
    for (int k = 0; k < cn; ++k) {
      float acc = s[k] * w[0];
      for (int t = 1; t < taps_per_column; ++t) acc += s[t * cn + k] * w[t];
      out[c * cn + k] = acc;
    }
  }
}

template <int kChannels>
void horizontal_pass(const float* line, const std::int32_t* first, const float* taps, int taps_per_column, int columns,
                     int channels, float* out) noexcept {
  horizontal_body<kChannels>(line, first, taps, taps_per_column, columns, channels, out);
}

template <int kChannels>
[[gnu::optimize("no-tree-vectorize")]] void horizontal_pass_scalar(const float* line, const std::int32_t* first,
                                                                   const float* taps, int taps_per_column, int columns,
                                                                   int channels, float* out) noexcept {
  horizontal_body<kChannels>(line, first, taps, taps_per_column, columns, channels, out);
}

[[gnu::always_inline]] inline void bytes_to_float_body(const std::uint8_t* __restrict in, float* __restrict out,
                                                       int n) noexcept {
  for (int i = 0; i < n; ++i) out[i] = static_cast<float>(in[i]);
}
void bytes_to_float(const std::uint8_t* in, float* out, int n) noexcept { bytes_to_float_body(in, out, n); }
[[gnu::optimize("no-tree-vectorize")]] void bytes_to_float_scalar(const std::uint8_t* in, float* out, int n) noexcept {
  bytes_to_float_body(in, out, n);
}

[[gnu::always_inline]] inline void accumulate_body(const float* __restrict column, float weight, float* __restrict sum,
                                                   int n) noexcept {
  for (int i = 0; i < n; ++i) sum[i] += weight * column[i];
}
void accumulate(const float* column, float weight, float* sum, int n) noexcept {
  accumulate_body(column, weight, sum, n);
}
[[gnu::optimize("no-tree-vectorize")]] void accumulate_scalar(const float* column, float weight, float* sum,
                                                              int n) noexcept {
  accumulate_body(column, weight, sum, n);
}

// The horizontal pass of one source row (`line`: the row as floats, padded) at kScalar or not.
void horizontal_row(bool scalar, int channels, const float* line, const std::int32_t* first, const float* taps,
                    int taps_per_column, int columns, float* out) noexcept {
  switch (channels) {
    case 1:
      return scalar ? horizontal_pass_scalar<1>(line, first, taps, taps_per_column, columns, 1, out)
                    : horizontal_pass<1>(line, first, taps, taps_per_column, columns, 1, out);
    case 3:
      return scalar ? horizontal_pass_scalar<3>(line, first, taps, taps_per_column, columns, 3, out)
                    : horizontal_pass<3>(line, first, taps, taps_per_column, columns, 3, out);
    default:
      return scalar ? horizontal_pass_scalar<0>(line, first, taps, taps_per_column, columns, channels, out)
                    : horizontal_pass<0>(line, first, taps, taps_per_column, columns, channels, out);
  }
}

#if defined(__SSE2__)
// horizontal_pass<1> for four source rows at once: lane r of every vector belongs to row r, so each
// lane does exactly the scalar operations in the scalar order. `line4` has room for
// (src_width + taps_per_column) vectors; out[r] receives `columns` floats.
void horizontal_pass_rows4(const std::uint8_t* const rows[4], int src_width, const std::int32_t* __restrict first,
                           const float* __restrict taps, int taps_per_column, int columns, __m128* __restrict line4,
                           float* const out[4]) noexcept {
  const __m128i zero = _mm_setzero_si128();
  int x = 0;
  for (; x + 4 <= src_width; x += 4) {
    __m128 v[4];
    for (int r = 0; r < 4; ++r) {
      std::int32_t word = 0;
      std::memcpy(&word, rows[r] + x, sizeof word);
      const __m128i bytes = _mm_cvtsi32_si128(word);
      v[r] = _mm_cvtepi32_ps(_mm_unpacklo_epi16(_mm_unpacklo_epi8(bytes, zero), zero));
    }
    _MM_TRANSPOSE4_PS(v[0], v[1], v[2], v[3]);
    for (int k = 0; k < 4; ++k) line4[x + k] = v[k];
  }
  for (; x < src_width; ++x) {
    line4[x] = _mm_setr_ps(static_cast<float>(rows[0][x]), static_cast<float>(rows[1][x]),
                           static_cast<float>(rows[2][x]), static_cast<float>(rows[3][x]));
  }
  for (int k = 0; k < taps_per_column; ++k) line4[src_width + k] = _mm_setzero_ps();
  const auto column = [&](int c) {
    const float* w = taps + static_cast<std::ptrdiff_t>(c) * taps_per_column;
    const __m128* s = line4 + first[c];
    __m128 acc = _mm_mul_ps(s[0], _mm_set1_ps(w[0]));
    for (int t = 1; t < taps_per_column; ++t) acc = _mm_add_ps(acc, _mm_mul_ps(s[t], _mm_set1_ps(w[t])));
    return acc;
  };
  int c = 0;
  for (; c + 4 <= columns; c += 4) {
    __m128 v[4] = {column(c), column(c + 1), column(c + 2), column(c + 3)};
    _MM_TRANSPOSE4_PS(v[0], v[1], v[2], v[3]);
    for (int r = 0; r < 4; ++r) _mm_storeu_ps(out[r] + c, v[r]);
  }
  for (; c < columns; ++c) {
    alignas(16) float lanes[4];
    _mm_store_ps(lanes, column(c));
    for (int r = 0; r < 4; ++r) out[r][c] = lanes[r];
  }
}
#endif

[[gnu::optimize("no-tree-vectorize")]] void round_saturate_scalar(const float* __restrict sum,
                                                                  std::uint8_t* __restrict out, int n) noexcept {
  for (int i = 0; i < n; ++i) {
    const float v = std::nearbyint(sum[i]);
    out[i] = static_cast<std::uint8_t>(v < 0.0F ? 0.0F : (v > 255.0F ? 255.0F : v));
  }
}

#pragma GCC pop_options

}  // namespace

void detail::round_saturate(KernelLevel level, const float* __restrict sum, std::uint8_t* __restrict out,
                            int n) noexcept {
#if defined(__SSE2__)
  if (level != KernelLevel::kScalar) {
    int i = 0;
    for (; i + 4 <= n; i += 4) {
      __m128i v = _mm_cvtps_epi32(_mm_loadu_ps(sum + i));
      v = _mm_packs_epi32(v, v);
      v = _mm_packus_epi16(v, v);
      const auto word = static_cast<std::uint32_t>(_mm_cvtsi128_si32(v));
      std::memcpy(out + i, &word, sizeof word);
    }
    for (; i < n; ++i) {
      const int v = _mm_cvtss_si32(_mm_set_ss(sum[i]));
      out[i] = static_cast<std::uint8_t>(v < 0 ? 0 : (v > 255 ? 255 : v));
    }
    return;
  }
#else
  static_cast<void>(level);
#endif
  round_saturate_scalar(sum, out, n);
}

AreaResize::AreaResize(int src_width, int src_height, int channels, int dst_width, int dst_height)
    : src_width_(src_width),
      src_height_(src_height),
      channels_(channels),
      dst_width_(dst_width),
      dst_height_(dst_height) {
  if (src_width < 1 || src_height < 1 || dst_width < 1 || dst_height < 1 || channels < 1 || channels > 4) {
    throw_invalid_argument("area resize: sizes must be positive and channels 1..4");
  }
  // OpenCV's choice of path: scale = source / destination pixels, as 1 / (dst / src) in double.
  const double scale_x = 1.0 / (static_cast<double>(dst_width) / src_width);
  const double scale_y = 1.0 / (static_cast<double>(dst_height) / src_height);
  if (scale_x < 1.0 || scale_y < 1.0) return;  // enlarging: cv::resize
  const auto integral = [](double scale) { return std::abs(scale - std::nearbyint(scale)) < DBL_EPSILON; };
  if (integral(scale_x) && integral(scale_y)) return;  // OpenCV's integer fast path: cv::resize

  // Weights of the source pixels that cover destination cell d: a partial pixel on the left, whole
  // pixels, a partial pixel on the right, each as its covered fraction of the cell width (the
  // same double expressions, rounded to float, as OpenCV's table).
  struct Tap {
    int dst, src;
    float weight;
  };
  const auto cells = [](int source, int dest, double scale) {
    std::vector<Tap> tab;
    for (int d = 0; d < dest; ++d) {
      const double begin = d * scale;
      const double end = begin + scale;
      const double cell = std::min(scale, source - begin);
      int whole_end = std::min(static_cast<int>(std::floor(end)), source - 1);
      const int whole_begin = std::min(static_cast<int>(std::ceil(begin)), whole_end);
      if (whole_begin - begin > 1e-3)
        tab.push_back({d, whole_begin - 1, static_cast<float>((whole_begin - begin) / cell)});
      for (int s = whole_begin; s < whole_end; ++s) tab.push_back({d, s, static_cast<float>(1.0 / cell)});
      if (end - whole_end > 1e-3) {
        tab.push_back({d, whole_end, static_cast<float>(std::min(std::min(end - whole_end, 1.0), cell) / cell)});
      }
    }
    return tab;
  };
  const std::vector<Tap> xtab = cells(src_width, dst_width, scale_x);
  const std::vector<Tap> ytab = cells(src_height, dst_height, scale_y);

  // Columns: first source pixel and a fixed number of taps (padding weights are 0: adding
  // 0 * pixel = +0 to a non-negative sum changes nothing).
  std::vector<int> count(static_cast<std::size_t>(dst_width), 0);
  first_.assign(static_cast<std::size_t>(dst_width), -1);
  for (const Tap& t : xtab) {
    auto& f = first_[static_cast<std::size_t>(t.dst)];
    if (f < 0) f = t.src;
    if (t.src != f + count[static_cast<std::size_t>(t.dst)])
      throw Error(ErrorKind::kInternal, "area resize: non-contiguous taps");
    ++count[static_cast<std::size_t>(t.dst)];
  }
  taps_per_column_ = *std::max_element(count.begin(), count.end());
  if (taps_per_column_ < 1 || *std::min_element(first_.begin(), first_.end()) < 0) {
    throw Error(ErrorKind::kInternal, "area resize: a destination column without source pixels");
  }
  taps_.assign(static_cast<std::size_t>(dst_width) * static_cast<std::size_t>(taps_per_column_), 0.0F);
  std::fill(count.begin(), count.end(), 0);
  for (const Tap& t : xtab) {
    const auto d = static_cast<std::size_t>(t.dst);
    taps_[d * static_cast<std::size_t>(taps_per_column_) + static_cast<std::size_t>(count[d]++)] = t.weight;
  }
  // Rows: the (source row, weight) list of each destination row, in order.
  row_begin_.assign(static_cast<std::size_t>(dst_height) + 1, 0);
  for (const Tap& t : ytab) {
    row_src_.push_back(t.src);
    row_weight_.push_back(t.weight);
    row_begin_[static_cast<std::size_t>(t.dst) + 1] = static_cast<std::int32_t>(row_src_.size());
  }
  for (std::size_t d = 1; d < row_begin_.size(); ++d) row_begin_[d] = std::max(row_begin_[d], row_begin_[d - 1]);
  // Padding taps read up to taps_per_column_ - 1 pixels past the last column's first pixel.
  const std::size_t padded =
      static_cast<std::size_t>(src_width + taps_per_column_) * static_cast<std::size_t>(channels);
  // line_ also holds the four-row form: (src_width + taps) vectors of 4 floats.
  line_.assign(std::max(padded, static_cast<std::size_t>(src_width + taps_per_column_) * 4U) + 4U, 0.0F);
  const std::size_t row_values = static_cast<std::size_t>(dst_width) * static_cast<std::size_t>(channels);
  const std::size_t src_values = static_cast<std::size_t>(src_width) * static_cast<std::size_t>(channels);
  horizontal_.assign(row_values * static_cast<std::size_t>(src_height), 0.0F);
  sum_.assign(row_values, 0.0F);
  zero_row_.assign(static_cast<std::size_t>(src_height), 0);
  scratch_.assign(src_values * 4U, 0);
  zeros_.assign(src_values, 0);
}

void AreaResize::run(const std::uint8_t* src, std::uint8_t* dst) {
  if (!uses_tables()) {
    const int type = CV_8UC(channels_);
    const cv::Mat in(src_height_, src_width_, type, const_cast<std::uint8_t*>(src));
    cv::Mat out(dst_height_, dst_width_, type, dst);
    cv::resize(in, out, out.size(), 0, 0, cv::INTER_AREA);
    return;
  }
  struct Packed final : RowSource {
    const std::uint8_t* data = nullptr;
    std::size_t row_bytes = 0;
    const std::uint8_t* row(int y, std::uint8_t* /*scratch*/) const noexcept override {
      return data + static_cast<std::size_t>(y) * row_bytes;
    }
  };
  Packed packed;
  packed.data = src;
  packed.row_bytes = static_cast<std::size_t>(src_width_) * static_cast<std::size_t>(channels_);
  run(packed, dst);
}

void AreaResize::run(const RowSource& source, std::uint8_t* dst) {
  if (!uses_tables()) throw Error(ErrorKind::kInternal, "AreaResize::run(RowSource) without tables");
  const KernelLevel level = detail::kernel_level();
  const bool scalar = level == KernelLevel::kScalar;
  const int row_values = dst_width_ * channels_;
  const int src_values = src_width_ * channels_;
  const auto stride = static_cast<std::size_t>(row_values);
  const auto src_stride = static_cast<std::size_t>(src_values);
  // Horizontal pass of every source row into horizontal_ (row-major); all-zero rows are skipped
  // and marked, as their results would be +0 everywhere.
  int y = 0;
#if defined(__SSE2__)
  if (channels_ == 1 && !scalar) {
    for (; y + 4 <= src_height_; y += 4) {
      const std::uint8_t* rows[4];
      float* out[4];
      bool any = false;
      for (int r = 0; r < 4; ++r) {
        const std::size_t yr = static_cast<std::size_t>(y) + static_cast<std::size_t>(r);
        rows[r] = source.row(y + r, scratch_.data() + static_cast<std::size_t>(r) * src_stride);
        zero_row_[yr] = rows[r] == nullptr ? 1 : 0;
        if (rows[r] == nullptr) {
          rows[r] = zeros_.data();
        } else {
          any = true;
        }
        out[r] = horizontal_.data() + yr * stride;
      }
      if (any) {
        horizontal_pass_rows4(rows, src_width_, first_.data(), taps_.data(), taps_per_column_, dst_width_,
                              reinterpret_cast<__m128*>(line_.data()), out);
      }
    }
  }
#endif
  for (; y < src_height_; ++y) {
    const std::uint8_t* row = source.row(y, scratch_.data());
    zero_row_[static_cast<std::size_t>(y)] = row == nullptr ? 1 : 0;
    if (row == nullptr) continue;
    if (scalar) {
      bytes_to_float_scalar(row, line_.data(), src_values);
    } else {
      bytes_to_float(row, line_.data(), src_values);
    }
    horizontal_row(scalar, channels_, line_.data(), first_.data(), taps_.data(), taps_per_column_, dst_width_,
                   horizontal_.data() + static_cast<std::size_t>(y) * stride);
  }
  // Vertical pass; an all-zero row adds weight * 0 = +0 to every sum: nothing.
  for (int dy = 0; dy < dst_height_; ++dy) {
    std::fill(sum_.begin(), sum_.end(), 0.0F);
    for (std::int32_t j = row_begin_[static_cast<std::size_t>(dy)]; j < row_begin_[static_cast<std::size_t>(dy) + 1];
         ++j) {
      const auto sy = static_cast<std::size_t>(row_src_[static_cast<std::size_t>(j)]);
      if (zero_row_[sy] != 0) continue;
      const float* column = horizontal_.data() + sy * stride;
      const float weight = row_weight_[static_cast<std::size_t>(j)];
      if (scalar) {
        accumulate_scalar(column, weight, sum_.data(), row_values);
      } else {
        accumulate(column, weight, sum_.data(), row_values);
      }
    }
    detail::round_saturate(level, sum_.data(), dst + static_cast<std::size_t>(dy) * stride, row_values);
  }
}

}  // namespace xacktr::emu

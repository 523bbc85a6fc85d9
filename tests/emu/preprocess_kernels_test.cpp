// Every preprocessing kernel level (scalar, the SSE2 baseline, AVX2 where the CPU has it) must give
// the same bytes: the byte kernels against their formula, the rounding against round-half-to-even,
// AreaResize and the fused Resize rows against the scalar level on the same random inputs (odd
// widths, heights and widths that are not multiples of the vector widths, 1..4 channels, all-zero
// rows). The levels are forced through the private dispatch override (emu/src/pixel_kernels.h).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <opencv2/imgproc.hpp>

#include "../../emu/src/area_resize.h"
#include "../../emu/src/pixel_kernels.h"
#include "fake_env.h"
#include "xacktr/core/rng.h"
#include "xacktr/emu/preprocess.h"

namespace xacktr::emu {
namespace {

using detail::KernelLevel;

std::vector<KernelLevel> available_levels() {
  std::vector<KernelLevel> levels;
  for (const KernelLevel l : {KernelLevel::kScalar, KernelLevel::kSse2, KernelLevel::kAvx2}) {
    if (detail::kernel_level_available(l)) levels.push_back(l);
  }
  return levels;
}

// Forces a level for one scope; back to the best level on exit (also when an assertion returns).
class ForcedLevel {
 public:
  explicit ForcedLevel(KernelLevel level) {
    EXPECT_TRUE(detail::force_kernel_level(level)) << detail::kernel_level_name(level);
  }
  ~ForcedLevel() { detail::force_kernel_level(std::nullopt); }
  ForcedLevel(const ForcedLevel&) = delete;
  ForcedLevel& operator=(const ForcedLevel&) = delete;
};

// Random bytes with runs of 0 and 255 (saturation and all-zero stretches).
std::vector<std::uint8_t> random_bytes(Rng& rng, std::size_t n) {
  std::vector<std::uint8_t> v(n);
  for (auto& b : v) b = static_cast<std::uint8_t>(rng.uniform_below(256));
  for (std::size_t i = 0; i < n / 4; ++i) v[i] = (i / 13) % 2 == 0 ? 255 : 0;
  return v;
}

std::uint8_t luma(unsigned r, unsigned g, unsigned b) {
  return static_cast<std::uint8_t>((77U * r + 150U * g + 29U * b + 128U) >> 8U);
}

constexpr std::uint8_t kGuard = 0xA5;
constexpr std::size_t kGuardBytes = 40;  // more than one AVX2 vector past the end

TEST(PreprocessKernels, LevelsCanBeForcedAndReleased) {
  EXPECT_TRUE(detail::kernel_level_available(KernelLevel::kScalar));
  EXPECT_TRUE(detail::kernel_level_available(KernelLevel::kSse2));
  const KernelLevel best = detail::best_kernel_level();
  std::string names;
  for (const KernelLevel l : available_levels()) names += std::string(" ") + detail::kernel_level_name(l);
  std::printf("kernel levels tested here:%s (best: %s)\n", names.c_str(), detail::kernel_level_name(best));
  EXPECT_TRUE(detail::kernel_level_available(best));
  EXPECT_EQ(detail::kernel_level(), best);
  for (const KernelLevel l : available_levels()) {
    ASSERT_TRUE(detail::force_kernel_level(l));
    EXPECT_EQ(detail::kernel_level(), l);
  }
  if (!detail::kernel_level_available(KernelLevel::kAvx2)) {
    ASSERT_TRUE(detail::force_kernel_level(KernelLevel::kScalar));
    EXPECT_FALSE(detail::force_kernel_level(KernelLevel::kAvx2));
    EXPECT_EQ(detail::kernel_level(), KernelLevel::kScalar);  // unchanged
  }
  ASSERT_TRUE(detail::force_kernel_level(std::nullopt));
  EXPECT_EQ(detail::kernel_level(), best);
}

TEST(PreprocessKernels, ByteKernelsMatchTheirFormulaAtEveryLevel) {
  Rng rng(11);
  std::vector<std::size_t> lengths;
  for (std::size_t n = 0; n <= 70; ++n) lengths.push_back(n);
  for (const std::size_t n : {95U, 96U, 97U, 160U, 161U, 255U, 487U}) lengths.push_back(n);
  for (const KernelLevel level : available_levels()) {
    SCOPED_TRACE(detail::kernel_level_name(level));
    const ForcedLevel forced(level);
    for (const std::size_t n : lengths) {
      for (const std::size_t offset : {0U, 1U, 3U}) {  // unaligned starts
        const std::vector<std::uint8_t> a = random_bytes(rng, 3 * n + offset);
        const std::vector<std::uint8_t> b = random_bytes(rng, 3 * n + offset);
        std::vector<std::uint8_t> want_luma(n), want_luma_max(n), want_max(3 * n);
        for (std::size_t i = 0; i < n; ++i) {
          const std::uint8_t* p = a.data() + offset + 3 * i;
          const std::uint8_t* q = b.data() + offset + 3 * i;
          want_luma[i] = luma(p[0], p[1], p[2]);
          want_luma_max[i] = luma(std::max(p[0], q[0]), std::max(p[1], q[1]), std::max(p[2], q[2]));
        }
        for (std::size_t i = 0; i < 3 * n; ++i) want_max[i] = std::max(a[offset + i], b[offset + i]);

        // Each output starts at `offset` too and is followed by guard bytes that must survive.
        const auto check = [&](const std::vector<std::uint8_t>& want, const auto& kernel, const char* name) {
          std::vector<std::uint8_t> out(offset + want.size() + kGuardBytes, kGuard);
          kernel(out.data() + offset);
          const std::vector<std::uint8_t> got(out.begin() + static_cast<std::ptrdiff_t>(offset),
                                              out.begin() + static_cast<std::ptrdiff_t>(offset + want.size()));
          EXPECT_EQ(got, want) << name << " n=" << n << " offset=" << offset;
          for (std::size_t i = 0; i < out.size(); ++i) {
            if (i >= offset && i < offset + want.size()) continue;
            ASSERT_EQ(out[i], kGuard) << name << " wrote outside its output: byte " << i << " n=" << n;
          }
        };
        check(
            want_luma, [&](std::uint8_t* out) { detail::luma_row(a.data() + offset, out, n); }, "luma_row");
        check(
            want_luma_max,
            [&](std::uint8_t* out) { detail::luma_of_max_row(a.data() + offset, b.data() + offset, out, n); },
            "luma_of_max_row");
        check(
            want_max, [&](std::uint8_t* out) { detail::max_bytes(a.data() + offset, b.data() + offset, out, 3 * n); },
            "max_bytes");
        if (HasFailure()) return;
      }
    }
  }
}

// saturate_cast<uchar>(x) written out: nearest integer, ties to even, clamped to 0..255.
std::uint8_t round_half_even_saturate(float x) {
  const double f = std::floor(static_cast<double>(x));
  const double frac = static_cast<double>(x) - f;
  double r = f;
  if (frac > 0.5 || (frac == 0.5 && std::fmod(f, 2.0) != 0.0)) r = f + 1.0;
  return static_cast<std::uint8_t>(std::clamp(r, 0.0, 255.0));
}

TEST(PreprocessKernels, RoundSaturateRoundsHalvesToEvenAndClampsAtEveryLevel) {
  std::vector<float> sums;
  for (int k = -3; k <= 258; ++k) {
    const auto f = static_cast<float>(k);
    for (const float x : {f, f + 0.5F, f - 0.5F, std::nextafter(f + 0.5F, f), std::nextafter(f + 0.5F, f + 1.0F),
                          f + 0.25F, f + 0.75F}) {
      sums.push_back(x);
    }
  }
  for (const float x : {-1000.0F, 1000.0F, -0.0F, 1e9F, -1e9F, 255.49998F}) sums.push_back(x);
  Rng rng(5);
  for (int i = 0; i < 999; ++i) sums.push_back(rng.uniform_float() * 300.0F - 20.0F);
  std::vector<std::uint8_t> want(sums.size());
  for (std::size_t i = 0; i < sums.size(); ++i) want[i] = round_half_even_saturate(sums[i]);
  ASSERT_EQ(round_half_even_saturate(2.5F), 2);  // the reference itself
  ASSERT_EQ(round_half_even_saturate(3.5F), 4);
  ASSERT_EQ(round_half_even_saturate(255.5F), 255);
  ASSERT_EQ(round_half_even_saturate(-0.5F), 0);

  for (const KernelLevel level : available_levels()) {
    SCOPED_TRACE(detail::kernel_level_name(level));
    // Every length up to 9 from every start (the vector body and the tail), then all at once.
    for (std::size_t start = 0; start + 9 <= sums.size(); start += 37) {
      for (int n = 0; n <= 9; ++n) {
        std::vector<std::uint8_t> out(static_cast<std::size_t>(n) + kGuardBytes, kGuard);
        detail::round_saturate(level, sums.data() + start, out.data(), n);
        for (int i = 0; i < n; ++i) {
          ASSERT_EQ(out[static_cast<std::size_t>(i)], want[start + static_cast<std::size_t>(i)])
              << "sum " << sums[start + static_cast<std::size_t>(i)];
        }
        for (std::size_t i = static_cast<std::size_t>(n); i < out.size(); ++i) ASSERT_EQ(out[i], kGuard);
      }
    }
    std::vector<std::uint8_t> out(sums.size());
    detail::round_saturate(level, sums.data(), out.data(), static_cast<int>(out.size()));
    EXPECT_EQ(out, want);
  }
}

// ---- AreaResize ----------------------------------------------------------------------------------

struct Shape {
  int sw, sh, dw, dh;
};
// Table-path shapes: the three standard ones, odd widths, heights not a multiple of four (the
// four-row pass's tail), destination widths not a multiple of four, a single row.
constexpr Shape kShapes[] = {{160, 120, 84, 84}, {160, 192, 84, 84}, {161, 123, 84, 84}, {37, 29, 11, 9},
                             {17, 13, 5, 7},     {250, 85, 85, 80},  {7, 6, 3, 5},       {5, 1, 3, 1}};

// Rows of a packed image, with the rows flagged in `zero` reported as all zero (nullptr).
struct ZeroingRows final : AreaResize::RowSource {
  const std::uint8_t* data = nullptr;
  std::size_t row_bytes = 0;
  std::vector<bool> zero;
  const std::uint8_t* row(int y, std::uint8_t* scratch) const noexcept override {
    if (zero[static_cast<std::size_t>(y)]) return nullptr;
    // Every other row through the scratch buffer, as the fused source does.
    const std::uint8_t* r = data + static_cast<std::size_t>(y) * row_bytes;
    if (y % 2 == 0) return r;
    std::memcpy(scratch, r, row_bytes);
    return scratch;
  }
};

TEST(AreaResizeKernels, EveryLevelGivesTheScalarBytes) {
  Rng rng(7);
  int cases = 0;
  for (const Shape& s : kShapes) {
    for (int cn = 1; cn <= 4; ++cn) {
      SCOPED_TRACE(::testing::Message() << s.sw << "x" << s.sh << "x" << cn << " -> " << s.dw << "x" << s.dh);
      const std::size_t row_bytes = static_cast<std::size_t>(s.sw) * static_cast<std::size_t>(cn);
      const std::vector<std::uint8_t> src = random_bytes(rng, row_bytes * static_cast<std::size_t>(s.sh));
      const std::size_t dst_bytes = static_cast<std::size_t>(s.dw * s.dh * cn);
      // Zero rows: alone, in a whole group of four (skipped by the four-row pass), and the last.
      ZeroingRows rows;
      rows.data = src.data();
      rows.row_bytes = row_bytes;
      rows.zero.assign(static_cast<std::size_t>(s.sh), false);
      for (int y = 0; y < s.sh; ++y) rows.zero[static_cast<std::size_t>(y)] = y == 1 || (y >= 4 && y < 8) || y % 7 == 5;
      std::vector<std::uint8_t> zeroed = src;
      for (int y = 0; y < s.sh; ++y) {
        if (rows.zero[static_cast<std::size_t>(y)]) {
          std::fill_n(zeroed.begin() + static_cast<std::ptrdiff_t>(row_bytes) * y, row_bytes, 0);
        }
      }

      AreaResize area(s.sw, s.sh, cn, s.dw, s.dh);
      ASSERT_TRUE(area.uses_tables());
      std::vector<std::uint8_t> want(dst_bytes), want_zeroed(dst_bytes);
      {
        const ForcedLevel scalar(KernelLevel::kScalar);
        area.run(src.data(), want.data());
        area.run(zeroed.data(), want_zeroed.data());
        std::vector<std::uint8_t> got(dst_bytes);
        area.run(rows, got.data());
        ASSERT_EQ(got, want_zeroed) << "scalar: a nullptr row is not an all-zero row";
      }
      for (const KernelLevel level : available_levels()) {
        SCOPED_TRACE(detail::kernel_level_name(level));
        const ForcedLevel forced(level);
        std::vector<std::uint8_t> got(dst_bytes + kGuardBytes, kGuard);
        area.run(src.data(), got.data());
        for (std::size_t i = dst_bytes; i < got.size(); ++i) ASSERT_EQ(got[i], kGuard) << "wrote past the end";
        got.resize(dst_bytes);
        ASSERT_EQ(got, want);
        area.run(rows, got.data());
        ASSERT_EQ(got, want_zeroed);
        ++cases;
      }
    }
  }
  EXPECT_EQ(cases, static_cast<int>(std::size(kShapes)) * 4 * static_cast<int>(available_levels().size()));
}

TEST(AreaResizeKernels, TheScalarLevelIsCvResize) {
  Rng rng(9);
  const ForcedLevel scalar(KernelLevel::kScalar);
  for (const Shape& s : kShapes) {
    for (const int cn : {1, 3}) {
      const std::vector<std::uint8_t> src = random_bytes(rng, static_cast<std::size_t>(s.sw * s.sh * cn));
      std::vector<std::uint8_t> got(static_cast<std::size_t>(s.dw * s.dh * cn)), want(got.size());
      AreaResize(s.sw, s.sh, cn, s.dw, s.dh).run(src.data(), got.data());
      const cv::Mat in(s.sh, s.sw, CV_8UC(cn), const_cast<std::uint8_t*>(src.data()));
      cv::Mat out(s.dh, s.dw, CV_8UC(cn), want.data());
      cv::resize(in, out, out.size(), 0, 0, cv::INTER_AREA);
      ASSERT_EQ(got, want) << s.sw << "x" << s.sh << "x" << cn << " -> " << s.dw << "x" << s.dh;
    }
  }
}

// ---- the wrappers over the kernels ----------------------------------------------------------------

// Wrapper chains over an odd-sized fake core; each exercises a different kernel path.
struct Chain {
  const char* name;
  bool fused;  // what Resize::fused() must say
  std::function<std::unique_ptr<Resize>()> make;
};

std::vector<Chain> chains() {
  const auto core = [] { return std::make_unique<testing::FakeEnv>(45, 31, 1000); };
  const Rect partial{5, 2, 17, 3}, full_width{0, 0, 45, 6};
  return {
      {"max+luma+mask rows (fused)", true,
       [=] {
         return std::make_unique<Resize>(
             std::make_unique<MaskRegion>(std::make_unique<Grayscale>(std::make_unique<ActionRepeat>(core(), 4, true)),
                                          partial),
             19, 13);
       }},
      {"full-width mask: nullptr rows, a whole group of four (fused)", true,
       [=] {
         return std::make_unique<Resize>(
             std::make_unique<MaskRegion>(std::make_unique<Grayscale>(std::make_unique<ActionRepeat>(core(), 3, true)),
                                          full_width),
             22, 15);
       }},
      {"luma rows, no pooling (fused)", true,
       [=] {
         return std::make_unique<Resize>(std::make_unique<Grayscale>(std::make_unique<ActionRepeat>(core(), 2, false)),
                                         23, 17);
       }},
      {"max of single-channel rows (fused)", true,
       [=] {
         return std::make_unique<Resize>(
             std::make_unique<MaskRegion>(std::make_unique<ActionRepeat>(std::make_unique<Grayscale>(core()), 3, true),
                                          partial),
             21, 11);
       }},
      {"RGB frames (unfused, 3 channels)", false,
       [=] { return std::make_unique<Resize>(std::make_unique<ActionRepeat>(core(), 4, true), 20, 14); }},
  };
}

// The frames of every wrapper of the chain, outermost first, after a reset and each step.
std::vector<std::vector<std::uint8_t>> run_chain(const Chain& chain) {
  const std::unique_ptr<Resize> env = chain.make();
  EXPECT_EQ(env->fused(), chain.fused) << chain.name;
  std::vector<std::vector<std::uint8_t>> frames;
  const auto record = [&] {
    for (const Env* e = env.get(); e != nullptr;) {
      const FrameView f = e->frame();
      frames.emplace_back(f.data, f.data + f.spec.bytes());
      const auto* w = dynamic_cast<const EnvWrapper*>(e);
      e = w != nullptr ? &w->inner() : nullptr;
    }
  };
  Rng rng(21);
  env->reset(3);
  record();
  for (int i = 0; i < 12; ++i) {
    env->step(static_cast<int>(rng.uniform_below(4)));
    record();
  }
  return frames;
}

TEST(ResizeKernels, EveryLevelGivesTheScalarFramesOnFusedAndUnfusedChains) {
  for (const Chain& chain : chains()) {
    SCOPED_TRACE(chain.name);
    std::vector<std::vector<std::uint8_t>> want;
    {
      const ForcedLevel scalar(KernelLevel::kScalar);
      want = run_chain(chain);
    }
    for (const KernelLevel level : available_levels()) {
      SCOPED_TRACE(detail::kernel_level_name(level));
      const ForcedLevel forced(level);
      const std::vector<std::vector<std::uint8_t>> got = run_chain(chain);
      ASSERT_EQ(got.size(), want.size());
      for (std::size_t i = 0; i < got.size(); ++i) ASSERT_EQ(got[i], want[i]) << "frame " << i;
    }
  }
}

}  // namespace
}  // namespace xacktr::emu

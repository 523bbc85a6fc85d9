#include <gtest/gtest.h>

#include <array>
#include <set>

#include "xacktr/core/binary_io.h"
#include "xacktr/core/error.h"
#include "xacktr/core/hash.h"
#include "xacktr/core/rng.h"

namespace xacktr {
namespace {

TEST(Rng, SameSeedSameSequenceAndStateRoundTrip) {
  Rng a(123);
  Rng b(123);
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(a.next_u64(), b.next_u64());
  Rng c(0);
  c.set_state(a.state());
  for (int i = 0; i < 100; ++i) ASSERT_EQ(a.next_u64(), c.next_u64());
  EXPECT_NE(Rng(1).next_u64(), Rng(2).next_u64());
}

TEST(Rng, PutGetRoundTripContinuesTheSequence) {
  Rng a(99);
  for (int i = 0; i < 17; ++i) (void)a.next_u64();
  std::vector<std::uint8_t> bytes{0xEE};  // a preceding field: the reader starts mid-blob
  ByteWriter w(bytes);
  put_rng(w, a);
  w.put(std::uint8_t{0x5A});
  ASSERT_EQ(bytes.size(), 1U + 32U + 1U);

  ByteReader r(bytes, "blob");
  ASSERT_EQ(r.get<std::uint8_t>(), 0xEE);
  Rng b = get_rng(r);
  EXPECT_EQ(r.get<std::uint8_t>(), 0x5A);
  r.expect_end();
  EXPECT_EQ(b.state(), a.state());
  for (int i = 0; i < 100; ++i) ASSERT_EQ(a.next_u64(), b.next_u64());
}

TEST(Rng, GetRejectsTruncatedAndAllZeroStateNamingSourceAndOffset) {
  std::vector<std::uint8_t> bytes;
  ByteWriter w(bytes);
  put_rng(w, Rng(5));
  bytes.pop_back();
  ByteReader truncated(bytes, "ckpt.bin");
  try {
    (void)get_rng(truncated);
    FAIL() << "truncated state accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBadInput);
    EXPECT_NE(std::string(e.what()).find("ckpt.bin"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }

  const std::vector<std::uint8_t> zeros(4 + 32, 0);
  ByteReader zero(zeros, "snapshot (x)");
  (void)zero.get<std::uint32_t>();
  try {
    (void)get_rng(zero);
    FAIL() << "all-zero state accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBadInput);
    EXPECT_NE(std::string(e.what()).find("snapshot (x)"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("at byte 4"), std::string::npos) << e.what();
  }
}

TEST(Rng, UniformBelowIsUnbiasedWithinChiSquareBound) {
  Rng rng(7);
  constexpr int kBins = 10;
  constexpr int kDraws = 100000;
  std::array<int, kBins> counts{};
  for (int i = 0; i < kDraws; ++i) ++counts[rng.uniform_below(kBins)];
  double chi2 = 0;
  for (int c : counts) chi2 += (c - kDraws / kBins) * (c - kDraws / kBins) / double(kDraws / kBins);
  EXPECT_LT(chi2, 27.88);  // p = 0.001 for 9 degrees of freedom
  for (int i = 0; i < 1000; ++i) {
    const float f = rng.uniform_float();
    ASSERT_GE(f, 0.0F);
    ASSERT_LT(f, 1.0F);
  }
}

TEST(Hash, SensitiveToEveryByteAndLength) {
  std::vector<std::uint8_t> data(37, 0);
  std::set<std::uint64_t> seen;
  seen.insert(hash64(data));
  for (std::size_t i = 0; i < data.size(); ++i) {
    auto copy = data;
    copy[i] = 1;
    seen.insert(hash64(copy));
  }
  data.pop_back();
  seen.insert(hash64(data));
  EXPECT_EQ(seen.size(), 39U);
  EXPECT_EQ(hex64(0x0123456789abcdefULL), "0123456789abcdef");
  EXPECT_NE(hash64("abc", 1), hash64("abc", 2));
}

}  // namespace
}  // namespace xacktr

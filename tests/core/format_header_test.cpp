#include "xacktr/core/format_header.h"

#include <gtest/gtest.h>

#include "xacktr/core/binary_io.h"
#include "xacktr/core/error.h"

namespace xacktr {
namespace {

std::vector<std::uint8_t> make_blob(std::uint64_t content = 42) {
  std::vector<std::uint8_t> out;
  const auto at = begin_format(out, "TEST", 3, content);
  ByteWriter w(out);
  w.put(std::uint32_t{0xDEADBEEF});
  w.put_string("hello");
  finish_format(out, at);
  return out;
}

const FormatExpectation kExpect{.kind = "TEST", .version = 3, .content_hash = 42};

std::string error_of(std::span<const std::uint8_t> blob, const FormatExpectation& expect = kExpect) {
  try {
    (void)open_format(blob, "blob.bin", expect);
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBadInput);
    return e.what();
  }
  return "";
}

TEST(FormatHeader, RoundTrip) {
  const auto blob = make_blob();
  ASSERT_EQ(blob.size(), kFormatHeaderSize + 4 + 4 + 5);
  const auto opened = open_format(blob, "blob.bin", kExpect);
  EXPECT_EQ(opened.header.version, 3U);
  EXPECT_EQ(opened.header.content_hash, 42U);
  ByteReader r(opened.payload, "blob.bin");
  EXPECT_EQ(r.get<std::uint32_t>(), 0xDEADBEEFU);
  EXPECT_EQ(r.get_string(), "hello");
  r.expect_end();
}

TEST(FormatHeader, RejectsEveryTruncation) {
  const auto blob = make_blob();
  for (std::size_t n = 0; n < blob.size(); ++n) {
    const std::string message = error_of(std::span(blob.data(), n));
    EXPECT_NE(message.find("blob.bin"), std::string::npos) << n;
    EXPECT_NE(message.find("truncated"), std::string::npos) << n << ": " << message;
  }
}

TEST(FormatHeader, RejectsEveryFlippedPayloadBit) {
  const auto blob = make_blob();
  for (std::size_t byte = kFormatHeaderSize; byte < blob.size(); ++byte) {
    for (int bit = 0; bit < 8; ++bit) {
      auto damaged = blob;
      damaged[byte] ^= static_cast<std::uint8_t>(1U << static_cast<unsigned>(bit));
      EXPECT_NE(error_of(damaged).find("checksum"), std::string::npos) << byte << ":" << bit;
    }
  }
}

TEST(FormatHeader, RejectsWrongMagicKindVersionContentAndTrailingBytes) {
  auto blob = make_blob();
  auto bad_magic = blob;
  bad_magic[0] = 'Y';
  EXPECT_NE(error_of(bad_magic).find("bad magic"), std::string::npos);
  EXPECT_NE(error_of(blob, {.kind = "SNAP", .version = 3}).find("expected 'SNAP'"), std::string::npos);
  EXPECT_NE(error_of(blob, {.kind = "TEST", .version = 2}).find("version 3"), std::string::npos);
  EXPECT_NO_THROW((void)open_format(blob, "b", {.kind = "TEST", .version = 4, .min_version = 3}));
  EXPECT_NE(error_of(make_blob(7)).find("belongs to content"), std::string::npos);
  blob.push_back(0);
  EXPECT_NE(error_of(blob).find("unexpected bytes"), std::string::npos);
}

// The reserved field is 0 in every file this build writes; anything else is damage (or a newer
// format), never silently ignored (a fuzzer finding: fuzz/regressions/fuzz_format_header/).
TEST(FormatHeader, RejectsNonZeroReservedBytes) {
  for (std::size_t at = 12; at < 16; ++at) {
    auto blob = make_blob();
    blob[at] = 1;
    EXPECT_NE(error_of(blob).find("header bytes 12..15 (reserved)"), std::string::npos) << at;
  }
}

TEST(ByteReader, RangeChecksNameTheValue) {
  std::vector<std::uint8_t> bytes;
  ByteWriter w(bytes);
  w.put(std::int32_t{17});
  ByteReader r(bytes, "file.x");
  try {
    (void)r.get_in_range<std::int32_t>(0, 10, "room count");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "file.x: at byte 0: room count out of range: 17 (allowed 0..10)");
  }
}

}  // namespace
}  // namespace xacktr

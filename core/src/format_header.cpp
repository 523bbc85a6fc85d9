#include "xacktr/core/format_header.h"

#include <cstring>

#include "xacktr/core/binary_io.h"
#include "xacktr/core/error.h"
#include "xacktr/core/hash.h"

namespace xacktr {
namespace {

constexpr std::array<char, 4> kMagic = {'X', 'A', 'K', 'T'};

std::string kind_text(std::span<const char, 4> kind) { return printable({kind.data(), kind.size()}); }

}  // namespace

std::size_t begin_format(std::vector<std::uint8_t>& out, std::string_view kind, std::uint32_t version,
                         std::uint64_t content_hash) {
  if (kind.size() != 4) throw_invalid_argument("format kind must be 4 characters: '" + std::string(kind) + "'");
  const std::size_t offset = out.size();
  ByteWriter w(out);
  w.put_bytes(std::span(reinterpret_cast<const std::uint8_t*>(kMagic.data()), 4));
  w.put_bytes(std::span(reinterpret_cast<const std::uint8_t*>(kind.data()), 4));
  w.put(version);
  w.put(std::uint32_t{0});
  w.put(content_hash);
  w.put(std::uint64_t{0});  // payload size, patched by finish_format
  w.put(std::uint64_t{0});  // checksum, patched by finish_format
  return offset;
}

void finish_format(std::vector<std::uint8_t>& out, std::size_t header_offset) {
  const std::size_t payload_at = header_offset + kFormatHeaderSize;
  const std::uint64_t size = out.size() - payload_at;
  const std::uint64_t checksum = hash64(std::span(out.data() + payload_at, size));
  std::memcpy(out.data() + header_offset + 24, &size, 8);
  std::memcpy(out.data() + header_offset + 32, &checksum, 8);
}

FormatHeader check_format_header(std::span<const std::uint8_t> head, std::uint64_t total_size, std::string_view source,
                                 const FormatExpectation& expect) {
  const std::string src(source);
  if (head.size() < kFormatHeaderSize || total_size < kFormatHeaderSize) {
    throw_bad_input(src, "truncated: " + std::to_string(std::min<std::uint64_t>(head.size(), total_size)) +
                             " bytes, shorter than the " + std::to_string(kFormatHeaderSize) + "-byte header");
  }
  if (std::memcmp(head.data(), kMagic.data(), 4) != 0) throw_bad_input(src, "not an xacktr file (bad magic)");
  FormatHeader header;
  std::memcpy(header.kind.data(), head.data() + 4, 4);
  if (expect.kind.size() != 4 || std::memcmp(header.kind.data(), expect.kind.data(), 4) != 0) {
    throw_bad_input(src, "is a '" + kind_text(header.kind) + "' blob, expected '" + std::string(expect.kind) + "'");
  }
  ByteReader r(head.subspan(8, kFormatHeaderSize - 8), src);
  header.version = r.get<std::uint32_t>();
  if (const auto reserved = r.get<std::uint32_t>(); reserved != 0) {
    throw_bad_input(src, "header bytes 12..15 (reserved) are " + std::to_string(reserved) +
                             ", not 0: a damaged file, or one from a newer xacktr");
  }
  header.content_hash = r.get<std::uint64_t>();
  const auto size = r.get<std::uint64_t>();
  const std::uint32_t min_version = expect.min_version == 0 ? expect.version : expect.min_version;
  if (header.version < min_version || header.version > expect.version) {
    throw_bad_input(src, "format version " + std::to_string(header.version) + " is not supported (this build reads " +
                             std::to_string(min_version) + ".." + std::to_string(expect.version) + ")");
  }
  const std::uint64_t available = total_size - kFormatHeaderSize;
  if (size > available) {
    throw_bad_input(src, "truncated: header promises " + std::to_string(size) + " payload bytes, " +
                             std::to_string(available) + " present");
  }
  if (size < available) throw_bad_input(src, std::to_string(available - size) + " unexpected bytes after the payload");
  return header;
}

OpenedFormat open_format(std::span<const std::uint8_t> bytes, std::string_view source,
                         const FormatExpectation& expect) {
  const std::string src(source);
  OpenedFormat opened;
  opened.header = check_format_header(bytes, bytes.size(), source, expect);
  const std::size_t size = bytes.size() - kFormatHeaderSize;
  std::uint64_t checksum = 0;
  std::memcpy(&checksum, bytes.data() + 32, sizeof checksum);
  opened.payload = bytes.subspan(kFormatHeaderSize, size);
  if (hash64(opened.payload) != checksum) throw_bad_input(src, "checksum mismatch: the data is damaged");
  if (expect.content_hash && *expect.content_hash != opened.header.content_hash) {
    throw_bad_input(src, "belongs to content " + hex64(opened.header.content_hash) + ", not to this one (" +
                             hex64(*expect.content_hash) + ")");
  }
  return opened;
}

}  // namespace xacktr

// The common header of every xacktr binary file and blob (snapshots, cartridges, checkpoints,
// expert data). Layout, little-endian, 40 bytes, documented in docs/CONTRIBUTING.md:
//   0  char[4] magic "XAKT"
//   4  char[4] kind, e.g. "SNAP", "CART", "CKPT", "EXPT"
//   8  u32     version of that kind's payload layout
//  12  u32     reserved, 0
//  16  u64     content hash: what the payload belongs to (level, cartridge, architecture); 0 = none
//  24  u64     payload size in bytes
//  32  u64     hash64 of the payload (checksum)
//  40  payload
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace xacktr {

inline constexpr std::size_t kFormatHeaderSize = 40;

struct FormatHeader {
  std::array<char, 4> kind{};
  std::uint32_t version = 0;
  std::uint64_t content_hash = 0;
};

// What a reader accepts. `version` must match exactly unless min_version is set.
struct FormatExpectation {
  std::string_view kind;                      // four characters
  std::uint32_t version = 0;                  // newest supported
  std::uint32_t min_version = 0;              // oldest supported (0: same as version)
  std::optional<std::uint64_t> content_hash;  // when set, the blob must belong to this content
};

struct OpenedFormat {
  FormatHeader header;
  std::span<const std::uint8_t> payload;
};

// Appends a header for a payload that is appended later: call begin, write the payload after it
// into `out`, then finish. Lets hot paths (snapshots) serialize into one reused buffer.
std::size_t begin_format(std::vector<std::uint8_t>& out, std::string_view kind, std::uint32_t version,
                         std::uint64_t content_hash);
void finish_format(std::vector<std::uint8_t>& out, std::size_t header_offset);

// The header checks alone, on the first bytes of a blob of `total_size` bytes (the file's size):
// magic, kind, reserved bytes, version, and a payload size that fits exactly. Error(kBadInput)
// as open_format; read_format_file runs it before reading a whole file.
FormatHeader check_format_header(std::span<const std::uint8_t> head, std::uint64_t total_size, std::string_view source,
                                 const FormatExpectation& expect);

// Validates magic, kind, version, size, checksum and content hash; throws Error(kBadInput) naming
// `source` and the first problem found. Trailing bytes after the payload are rejected.
[[nodiscard]] OpenedFormat open_format(std::span<const std::uint8_t> bytes, std::string_view source,
                                       const FormatExpectation& expect);

}  // namespace xacktr

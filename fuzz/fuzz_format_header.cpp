// The common header (core/format_header.h): open_format accepts exactly the blobs begin_format /
// finish_format write. An accepted blob is rebuilt byte for byte from its header fields and payload
// (so no header byte, reserved ones included, goes unchecked); the raw input (checksum not repaired)
// is offered too, so the checksum check itself is exercised.
#include <cstring>

#include "fuzz_support.h"
#include "xacktr/core/format_header.h"

namespace {

void check_open(std::span<const std::uint8_t> bytes) {
  using namespace xacktr;
  char kind[4] = {'S', 'N', 'A', 'P'};
  std::uint32_t version = 1;
  if (bytes.size() >= 12) {
    std::memcpy(kind, bytes.data() + 4, sizeof kind);
    std::memcpy(&version, bytes.data() + 8, sizeof version);
  }
  const FormatExpectation expect{.kind = std::string_view(kind, 4), .version = version};
  OpenedFormat opened;
  if (!fuzz::accepted("fuzz_format_header", [&] { opened = open_format(bytes, "fuzz input", expect); })) return;
  std::vector<std::uint8_t> rebuilt;
  const std::size_t at = begin_format(rebuilt, std::string_view(opened.header.kind.data(), 4), opened.header.version,
                                      opened.header.content_hash);
  rebuilt.insert(rebuilt.end(), opened.payload.begin(), opened.payload.end());
  finish_format(rebuilt, at);
  fuzz::check_same_bytes(rebuilt, bytes, "fuzz_format_header",
                         "an accepted blob differs from the one its fields rebuild");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  check_open({data, size});
  check_open(xacktr::fuzz::repair_checksums({data, size}));
  return 0;
}

#include "xacktr/nn/checkpoint.h"

#include <cmath>
#include <set>

#include "xacktr/core/binary_io.h"
#include "xacktr/core/error.h"
#include "xacktr/core/file_io.h"
#include "xacktr/core/format_header.h"
#include "xacktr/nn/layout.h"

namespace xacktr::nn {
namespace {

constexpr std::size_t kMaxSectionName = 256;
constexpr std::uint32_t kMaxSections = 1U << 16U;

}  // namespace

const CheckpointSection* Checkpoint::find(std::string_view name) const noexcept {
  for (const CheckpointSection& s : sections) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

std::vector<std::uint8_t> encode_checkpoint(const Network& net, std::span<const CheckpointSection> sections) {
  std::set<std::string_view> names;
  for (const CheckpointSection& s : sections) {
    if (s.name.empty() || s.name.size() > kMaxSectionName) {
      throw_invalid_argument("checkpoint section name must be 1.." + std::to_string(kMaxSectionName) + " bytes");
    }
    if (!names.insert(s.name).second) throw_invalid_argument("duplicate checkpoint section '" + s.name + "'");
  }
  if (sections.size() > kMaxSections) throw_invalid_argument("too many checkpoint sections");
  const Architecture& arch = net.architecture();
  std::vector<std::uint8_t> out;
  out.reserve(kFormatHeaderSize + 256 + net.params().size_bytes());
  const std::size_t at = begin_format(out, "CKPT", kCheckpointVersion, arch.hash());
  ByteWriter w(out);
  w.put_string(arch.describe());
  arch.write(w);
  w.put(static_cast<std::uint32_t>(sizeof(float)));
  w.put(static_cast<std::uint64_t>(net.params().size()));
  w.put_array(net.params());
  w.put(static_cast<std::uint32_t>(sections.size()));
  for (const CheckpointSection& s : sections) {
    w.put_string(s.name);
    w.put(static_cast<std::uint64_t>(s.bytes.size()));
    w.put_bytes(s.bytes);
  }
  finish_format(out, at);
  return out;
}

Checkpoint decode_checkpoint(std::span<const std::uint8_t> bytes, std::string_view source) {
  const std::string src(source);
  const OpenedFormat opened = open_format(bytes, src, {.kind = "CKPT", .version = kCheckpointVersion});
  ByteReader r(opened.payload, src);
  Checkpoint ckpt;
  const std::string description = r.get_string(4096);
  ckpt.architecture = Architecture::read(r);
  if (ckpt.architecture.describe() != description || ckpt.architecture.hash() != opened.header.content_hash) {
    throw_bad_input(src, "architecture fields, description '" + description +
                             "' and header content hash disagree: the file is damaged");
  }
  const std::size_t want = NetworkLayout(ckpt.architecture).param_count();
  const auto scalar_bytes = r.get<std::uint32_t>();
  if (scalar_bytes != sizeof(float)) {
    r.fail("parameters are " + std::to_string(scalar_bytes) + "-byte values, this build reads float32 (4)");
  }
  const auto count = r.get<std::uint64_t>();
  if (count != want) {
    r.fail("holds " + std::to_string(count) + " parameters, architecture '" + description + "' has " +
           std::to_string(want));
  }
  const std::size_t params_at = r.position();
  ckpt.params.resize(want);
  r.get_array(std::span(ckpt.params), "parameters");
  for (std::size_t i = 0; i < ckpt.params.size(); ++i) {
    if (!std::isfinite(ckpt.params[i])) {
      throw_bad_input(src, "at byte " + std::to_string(kFormatHeaderSize + params_at + i * sizeof(float)) +
                               ": parameter " + std::to_string(i) + " is not finite");
    }
  }
  const auto sections = r.get_in_range<std::uint32_t>(0, kMaxSections, "section count");
  std::set<std::string> names;
  for (std::uint32_t i = 0; i < sections; ++i) {
    CheckpointSection s;
    s.name = r.get_string(kMaxSectionName);
    if (s.name.empty() || !names.insert(s.name).second) r.fail("empty or duplicate section name '" + s.name + "'");
    const auto size = r.get<std::uint64_t>();
    if (size > r.remaining()) r.fail("section '" + s.name + "' is truncated");
    const auto view = r.get_bytes(static_cast<std::size_t>(size), "section");
    s.bytes.assign(view.begin(), view.end());
    ckpt.sections.push_back(std::move(s));
  }
  r.expect_end();
  return ckpt;
}

void save_checkpoint(const std::filesystem::path& path, const Network& net,
                     std::span<const CheckpointSection> sections) {
  write_file_atomic(path, encode_checkpoint(net, sections));
}

Checkpoint read_checkpoint(const std::filesystem::path& path) {
  const std::vector<std::uint8_t> bytes = read_format_file(path, {.kind = "CKPT", .version = kCheckpointVersion});
  return decode_checkpoint(bytes, path.string());
}

std::vector<CheckpointSection> load_checkpoint(const std::filesystem::path& path, Network& net) {
  Checkpoint ckpt = read_checkpoint(path);
  if (ckpt.architecture != net.architecture()) {
    throw_bad_input(path.string(), "checkpoint is for architecture '" + ckpt.architecture.describe() +
                                       "', not for this network's '" + net.architecture().describe() + "'");
  }
  net.set_params(ckpt.params);
  return std::move(ckpt.sections);
}

}  // namespace xacktr::nn

#include "xacktr/emu/env.h"

#include "xacktr/core/error.h"
#include "xacktr/core/format_header.h"
#include "xacktr/emu/snapshot.h"

namespace xacktr::emu {

int info_index(const EnvSpec& spec, std::string_view name) noexcept {
  for (std::size_t i = 0; i < spec.info_names.size(); ++i) {
    if (spec.info_names[i] == name) return static_cast<int>(i);
  }
  return -1;
}

std::int64_t info_value(const Env& env, std::string_view name) {
  const int index = info_index(env.spec(), name);
  if (index < 0) throw_invalid_argument(env.spec().name + " has no info named '" + std::string(name) + "'");
  return env.info()[static_cast<std::size_t>(index)];
}

std::uint32_t reached_milestones(const Env& env) noexcept {
  const auto& milestones = env.spec().milestones;
  const auto info = env.info();
  std::uint32_t bits = 0;
  for (std::size_t m = 0; m < milestones.size() && m < kMaxMilestones; ++m) {
    const auto index = static_cast<std::size_t>(milestones[m].info_index);
    if (index < info.size() && (info[index] & milestones[m].mask) != 0) bits |= 1U << m;
  }
  return bits;
}

std::vector<std::string> milestone_names(std::span<const Milestone> milestones, std::uint32_t bits) {
  std::vector<std::string> names;
  for (std::size_t m = 0; m < milestones.size() && m < kMaxMilestones; ++m) {
    if (((bits >> m) & 1U) != 0) names.push_back(milestones[m].name);
  }
  return names;
}

std::string milestone_list(std::span<const Milestone> milestones, std::uint32_t bits) {
  std::string list;
  for (const auto& name : milestone_names(milestones, bits)) list += (list.empty() ? "" : ",") + name;
  return list;
}

void check_action(const EnvSpec& spec, int action) {
  if (action < 0 || static_cast<std::size_t>(action) >= spec.action_names.size()) {
    throw_invalid_argument(spec.name + ": action " + std::to_string(action) + " out of range (0.." +
                           std::to_string(spec.action_names.size() - 1) + ")");
  }
}

SnapshotWriter::SnapshotWriter(std::vector<std::uint8_t>& out, std::string_view env_name, std::uint32_t version,
                               std::uint64_t content_hash)
    : out_(&out), header_offset_(begin_format(out, "SNAP", version, content_hash)), writer_(out) {
  writer_.put_string(env_name);
}

void SnapshotWriter::finish() { finish_format(*out_, header_offset_); }

ByteReader open_snapshot(std::span<const std::uint8_t> blob, std::string_view env_name, std::uint32_t version,
                         std::uint64_t content_hash) {
  const std::string source = "snapshot (" + std::string(env_name) + ")";
  const OpenedFormat opened =
      open_format(blob, source, FormatExpectation{.kind = "SNAP", .version = version, .content_hash = content_hash});
  ByteReader reader(opened.payload, source);
  const std::string name = reader.get_string(256);
  if (name != env_name) throw_bad_input(source, "belongs to env '" + name + "'");
  return reader;
}

}  // namespace xacktr::emu

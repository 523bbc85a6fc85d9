#include "xacktr/expert/dataset_io.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>

#include "xacktr/core/binary_io.h"
#include "xacktr/core/error.h"
#include "xacktr/core/file_io.h"
#include "xacktr/core/format_header.h"
#include "xacktr/core/hash.h"

namespace xacktr::expert {
namespace {

constexpr std::uint32_t kMaxTrajectories = 1U << 20U;
constexpr std::uint32_t kMaxSteps = 1U << 24U;
constexpr std::uint32_t kMaxSnapshotBytes = 64U << 20U;
constexpr std::size_t kIndexEntryBytes = 8 + 8 + 4 + 8 + 8;

void put_config(ByteWriter& w, const emu::PreprocessConfig& c) {
  w.put(static_cast<std::int32_t>(c.frame_skip));
  w.put(static_cast<std::uint8_t>(c.max_pool));
  w.put(c.sticky_action_prob);
  w.put(static_cast<std::int32_t>(c.noop_max));
  w.put(static_cast<std::uint8_t>(c.episodic_life));
  w.put(static_cast<std::int32_t>(c.max_episode_steps));
  w.put(static_cast<std::uint8_t>(c.grayscale));
  w.put(static_cast<std::uint8_t>(c.mask_hud));
  w.put(static_cast<std::uint8_t>(c.mask.has_value()));
  const emu::Rect m = c.mask.value_or(emu::Rect{});
  w.put(static_cast<std::int32_t>(m.x));
  w.put(static_cast<std::int32_t>(m.y));
  w.put(static_cast<std::int32_t>(m.width));
  w.put(static_cast<std::int32_t>(m.height));
  w.put(static_cast<std::int32_t>(c.width));
  w.put(static_cast<std::int32_t>(c.height));
  w.put(static_cast<std::int32_t>(c.frame_stack));
}

bool get_bool(ByteReader& r, std::string_view what) { return r.get_in_range<std::uint8_t>(0, 1, what) == 1; }

emu::PreprocessConfig get_config(ByteReader& r) {
  emu::PreprocessConfig c;
  c.frame_skip = r.get_in_range<std::int32_t>(1, 64, "frame_skip");
  c.max_pool = get_bool(r, "max_pool flag");
  c.sticky_action_prob = r.get<double>();
  if (!(c.sticky_action_prob >= 0.0 && c.sticky_action_prob < 1.0)) r.fail("sticky action probability out of range");
  c.noop_max = r.get_in_range<std::int32_t>(0, 1000, "noop_max");
  c.episodic_life = get_bool(r, "episodic_life flag");
  c.max_episode_steps = r.get_in_range<std::int32_t>(0, 1 << 30, "max_episode_steps");
  c.grayscale = get_bool(r, "grayscale flag");
  c.mask_hud = get_bool(r, "mask_hud flag");
  const bool has_mask = get_bool(r, "mask flag");
  emu::Rect m;
  m.x = r.get<std::int32_t>();
  m.y = r.get<std::int32_t>();
  m.width = r.get<std::int32_t>();
  m.height = r.get<std::int32_t>();
  if (has_mask) {
    if (m.width < 0 || m.height < 0) r.fail("negative mask size");
    c.mask = m;
  } else if (m.x != 0 || m.y != 0 || m.width != 0 || m.height != 0) {
    r.fail("a mask rectangle while the mask flag is off");
  }
  c.width = r.get_in_range<std::int32_t>(0, 4096, "width");
  c.height = r.get_in_range<std::int32_t>(0, 4096, "height");
  c.frame_stack = r.get_in_range<std::int32_t>(1, 64, "frame_stack");
  return c;
}

void put_record(ByteWriter& w, const Trajectory& t) {
  w.put(t.seed);
  w.put_string(t.source);
  w.put(static_cast<std::uint32_t>(t.steps()));
  w.put_array(std::span<const std::uint8_t>(t.actions));
  w.put_array(std::span<const float>(t.rewards));
  w.put_array(std::span<const std::uint8_t>(t.flags));
  w.put_array(std::span<const std::uint64_t>(t.frame_hashes));
  for (const auto& snap : t.core_snapshots) {
    w.put(static_cast<std::uint32_t>(snap.size()));
    w.put_bytes(snap);
  }
}

[[noreturn]] void inconsistent(const std::string& source, std::size_t index, const std::string& problem) {
  throw_invalid_argument(source + ": trajectory " + std::to_string(index) + ": " + problem);
}

}  // namespace

void validate_dataset(const ExpertDataset& d, const std::string& source) {
  const DatasetMeta& m = d.meta;
  if (m.env_name.empty()) throw_invalid_argument(source + ": dataset has no env name");
  if (m.num_actions < 1 || m.num_actions > 256) throw_invalid_argument(source + ": num_actions must be 1..256");
  if (m.checkpoint_interval_steps < 1 || m.frame_hash_interval_steps < 1) {
    throw_invalid_argument(source + ": checkpoint and frame hash intervals must be at least 1");
  }
  if (d.trajectories.size() > kMaxTrajectories) throw_invalid_argument(source + ": too many trajectories");
  for (std::size_t i = 0; i < d.trajectories.size(); ++i) {
    const Trajectory& t = d.trajectories[i];
    const std::size_t n = t.steps();
    if (n > kMaxSteps) inconsistent(source, i, "too many steps");
    if (t.rewards.size() != n || t.flags.size() != n)
      inconsistent(source, i, "actions, rewards and flags differ in length");
    for (std::size_t s = 0; s < n; ++s) {
      if (t.actions[s] >= m.num_actions) inconsistent(source, i, "action out of range at step " + std::to_string(s));
      if (!std::isfinite(t.rewards[s])) inconsistent(source, i, "non-finite reward at step " + std::to_string(s));
      if ((t.flags[s] & ~kStepKnownFlags) != 0)
        inconsistent(source, i, "unknown step flags at step " + std::to_string(s));
      if ((t.flags[s] & kStepTerminal) != 0 && s + 1 != n) {
        inconsistent(source, i, "terminal flag before the last step (step " + std::to_string(s) + ")");
      }
      if ((t.flags[s] & kStepTruncated) != 0 && (t.flags[s] & kStepTerminal) == 0) {
        inconsistent(source, i, "truncated flag without terminal at step " + std::to_string(s));
      }
    }
    if (t.frame_hashes.size() != frame_hash_steps(n, m.frame_hash_interval_steps).size()) {
      inconsistent(source, i, "wrong number of frame hashes");
    }
    if (t.core_snapshots.size() != core_snapshot_count(n, m.checkpoint_interval_steps)) {
      inconsistent(source, i, "wrong number of core snapshots");
    }
    for (const auto& snap : t.core_snapshots) {
      if (snap.size() < kFormatHeaderSize || snap.size() > kMaxSnapshotBytes)
        inconsistent(source, i, "bad core snapshot size");
    }
  }
}

std::vector<std::uint8_t> encode_dataset(const ExpertDataset& d) {
  validate_dataset(d, "expert dataset (" + d.meta.env_name + ")");
  const DatasetMeta& m = d.meta;
  std::vector<std::uint8_t> out;
  const std::size_t header = begin_format(out, "EXPT", kExpertFormatVersion, m.content_hash);
  const std::size_t payload_start = out.size();
  ByteWriter w(out);
  w.put_string(m.env_name);
  w.put(static_cast<std::uint32_t>(m.env_options.size()));
  for (const auto& [key, value] : m.env_options) {
    w.put_string(key);
    w.put_string(value);
  }
  put_config(w, m.preprocess);
  w.put(static_cast<std::int32_t>(m.observation.width));
  w.put(static_cast<std::int32_t>(m.observation.height));
  w.put(static_cast<std::int32_t>(m.observation.channels));
  w.put(static_cast<std::uint8_t>(m.observation.layout == emu::PixelLayout::kPlanar ? 1 : 0));
  w.put(static_cast<std::uint32_t>(m.num_actions));
  w.put(m.checkpoint_interval_steps);
  w.put(m.frame_hash_interval_steps);
  w.put(static_cast<std::uint32_t>(d.trajectories.size()));
  // Records first into their own buffer, so the index before them can be written in one pass.
  std::vector<std::uint8_t> records;
  ByteWriter rw(records);
  const std::size_t records_at = out.size() + kIndexEntryBytes * d.trajectories.size() - payload_start;
  for (const Trajectory& t : d.trajectories) {
    const std::size_t record_at = records.size();
    put_record(rw, t);
    w.put(static_cast<std::uint64_t>(records_at + record_at));
    w.put(static_cast<std::uint64_t>(records.size() - record_at));
    w.put(static_cast<std::uint32_t>(t.steps()));
    w.put(t.seed);
    w.put(t.total_reward());
  }
  w.put_bytes(records);
  finish_format(out, header);
  return out;
}

ExpertDataset decode_dataset(std::span<const std::uint8_t> bytes, const std::string& source,
                             const DatasetExpectation& expect) {
  FormatExpectation fe;
  fe.kind = "EXPT";
  fe.version = kExpertFormatVersion;
  fe.content_hash = expect.content_hash;
  const OpenedFormat opened = open_format(bytes, source, fe);
  // Offsets in messages are file offsets: the reader sees the payload, so name the header size.
  ByteReader r(opened.payload, source + " (payload, after the " + std::to_string(kFormatHeaderSize) + "-byte header)");
  ExpertDataset d;
  DatasetMeta& m = d.meta;
  m.content_hash = opened.header.content_hash;
  m.env_name = r.get_string(4096);
  if (m.env_name.empty()) r.fail("empty env name");
  if (expect.env_name && *expect.env_name != m.env_name) {
    throw_bad_input(source, "recorded for env '" + m.env_name + "', expected '" + *expect.env_name + "'");
  }
  const auto option_count = r.get_in_range<std::uint32_t>(0, 256, "option count");
  for (std::uint32_t i = 0; i < option_count; ++i) {
    std::string key = r.get_string(4096);
    std::string value = r.get_string(1U << 16U);
    if (!m.env_options.emplace(std::move(key), std::move(value)).second) r.fail("duplicate env option");
  }
  m.preprocess = get_config(r);
  m.observation.width = r.get_in_range<std::int32_t>(1, 4096, "observation width");
  m.observation.height = r.get_in_range<std::int32_t>(1, 4096, "observation height");
  m.observation.channels = r.get_in_range<std::int32_t>(1, 64, "observation channels");
  m.observation.layout = get_bool(r, "observation layout") ? emu::PixelLayout::kPlanar : emu::PixelLayout::kInterleaved;
  m.num_actions = static_cast<int>(r.get_in_range<std::uint32_t>(1, 256, "action count"));
  m.checkpoint_interval_steps = r.get_in_range<std::uint32_t>(1, kMaxSteps, "checkpoint interval");
  m.frame_hash_interval_steps = r.get_in_range<std::uint32_t>(1, kMaxSteps, "frame hash interval");
  const auto count = r.get_in_range<std::uint32_t>(0, kMaxTrajectories, "trajectory count");
  if (static_cast<std::size_t>(count) * kIndexEntryBytes > r.remaining()) r.fail("truncated: index does not fit");
  struct IndexEntry {
    std::uint64_t offset, length;
    std::uint32_t steps;
    std::uint64_t seed;
    double total_reward;
  };
  std::vector<IndexEntry> index(count);
  for (auto& e : index) {
    e.offset = r.get<std::uint64_t>();
    e.length = r.get<std::uint64_t>();
    e.steps = r.get<std::uint32_t>();
    e.seed = r.get<std::uint64_t>();
    e.total_reward = r.get<double>();
  }
  d.trajectories.resize(count);
  for (std::uint32_t i = 0; i < count; ++i) {
    const std::size_t at = r.position();
    if (index[i].offset != at)
      r.fail("index entry " + std::to_string(i) + " points to byte " + std::to_string(index[i].offset));
    Trajectory& t = d.trajectories[i];
    t.seed = r.get<std::uint64_t>();
    t.source = r.get_string(4096);
    const auto n = r.get_in_range<std::uint32_t>(0, kMaxSteps, "step count");
    if (static_cast<std::size_t>(n) * 6 > r.remaining())
      r.fail("truncated: trajectory " + std::to_string(i) + " steps");
    t.actions.resize(n);
    r.get_array(std::span(t.actions), "actions");
    t.rewards.resize(n);
    r.get_array(std::span(t.rewards), "rewards");
    t.flags.resize(n);
    r.get_array(std::span(t.flags), "flags");
    t.frame_hashes.resize(frame_hash_steps(n, m.frame_hash_interval_steps).size());
    r.get_array(std::span(t.frame_hashes), "frame hashes");
    t.core_snapshots.resize(core_snapshot_count(n, m.checkpoint_interval_steps));
    for (auto& snap : t.core_snapshots) {
      const auto len = r.get_in_range<std::uint32_t>(static_cast<std::uint32_t>(kFormatHeaderSize), kMaxSnapshotBytes,
                                                     "core snapshot size");
      const std::size_t blob_at = r.position();
      const auto blob = r.get_bytes(len, "core snapshot");
      // Each core snapshot carries the content hash in its own header: the file's must agree (the
      // file header's content hash is not covered by the payload checksum).
      std::uint64_t snap_hash = 0;
      std::memcpy(&snap_hash, blob.data() + 16, sizeof snap_hash);
      if (std::memcmp(blob.data(), "XAKTSNAP", 8) != 0) {
        throw_bad_input(source, "core snapshot at payload byte " + std::to_string(blob_at) + " is not a snapshot");
      }
      if (snap_hash != m.content_hash) {
        throw_bad_input(source, "header content hash " + hex64(m.content_hash) + " disagrees with the snapshots' " +
                                    hex64(snap_hash) + " (damaged header)");
      }
      snap.assign(blob.begin(), blob.end());
    }
    const IndexEntry& e = index[i];
    // The total bit for bit: -0.0 equals 0.0 but would not encode back to the file's bytes.
    if (e.length != r.position() - at || e.steps != n || e.seed != t.seed ||
        std::bit_cast<std::uint64_t>(e.total_reward) != std::bit_cast<std::uint64_t>(t.total_reward())) {
      r.fail("index entry " + std::to_string(i) + " does not match its trajectory");
    }
  }
  r.expect_end();
  try {
    validate_dataset(d, source);
  } catch (const Error& error) {
    throw_bad_input(source, std::string("inconsistent dataset: ") + error.what());
  }
  return d;
}

void write_dataset(const std::filesystem::path& path, const ExpertDataset& dataset) {
  const std::vector<std::uint8_t> bytes = encode_dataset(dataset);
  write_file_atomic(path, bytes);
}

namespace {

// An .xexp file, its header checked before the rest is read.
std::vector<std::uint8_t> read_dataset_file(const std::filesystem::path& path) {
  return read_format_file(path, {.kind = "EXPT", .version = kExpertFormatVersion});
}

}  // namespace

ExpertDataset read_dataset(const std::filesystem::path& path, const DatasetExpectation& expect) {
  std::error_code ec;
  if (!std::filesystem::is_directory(path, ec)) {
    return decode_dataset(read_dataset_file(path), path.string(), expect);
  }
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(path, ec)) {
    if (entry.is_regular_file() && entry.path().extension() == kExpertFileExtension) files.push_back(entry.path());
  }
  if (ec) throw_io(path.string(), "cannot list folder: " + ec.message());
  std::sort(files.begin(), files.end());
  if (files.empty()) throw_bad_input(path.string(), std::string("folder holds no ") + kExpertFileExtension + " files");
  ExpertDataset merged;
  for (std::size_t f = 0; f < files.size(); ++f) {
    ExpertDataset part = decode_dataset(read_dataset_file(files[f]), files[f].string(), expect);
    if (f == 0) {
      merged.meta = part.meta;
    } else if (!(part.meta == merged.meta)) {
      throw_bad_input(files[f].string(), "env set-up differs from " + files[0].string() +
                                             " (env name, options, content hash, preprocessing or intervals)");
    }
    for (auto& t : part.trajectories) merged.trajectories.push_back(std::move(t));
  }
  return merged;
}

}  // namespace xacktr::expert

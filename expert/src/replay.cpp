#include "xacktr/expert/replay.h"

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstdio>

#include "xacktr/core/error.h"
#include "xacktr/core/hash.h"
#include "xacktr/emu/preprocess.h"
#include "xacktr/emu/wrapper.h"

namespace xacktr::expert {
namespace {

// A float as printed for a mismatch: shortest exact decimal and its bits (-0, NaN and the last
// bit are visible, unlike std::to_string's six decimals).
std::string exact(float v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g (bits 0x%08x)", static_cast<double>(v), std::bit_cast<std::uint32_t>(v));
  return buf;
}

std::unique_ptr<emu::Env> make_core(std::string_view name, const emu::EnvOptions& options, const EnvMaker& maker) {
  std::unique_ptr<emu::Env> core = maker ? maker(name, options) : emu::make_env(name, options);
  if (!core) throw_invalid_argument("env maker returned no env for '" + std::string(name) + "'");
  return core;
}

bool same_spec(const emu::FrameSpec& a, const emu::FrameSpec& b) {
  return a.width == b.width && a.height == b.height && a.channels == b.channels && a.layout == b.layout;
}

std::string spec_text(const emu::FrameSpec& s) {
  return std::to_string(s.channels) + "x" + std::to_string(s.height) + "x" + std::to_string(s.width);
}

}  // namespace

DatasetMeta make_meta(std::string_view env_name, const emu::EnvOptions& options,
                      const emu::PreprocessConfig& preprocess, const EnvMaker& maker) {
  std::unique_ptr<emu::Env> core = make_core(env_name, options, maker);
  DatasetMeta m;
  m.env_name = std::string(env_name);
  m.env_options = options;
  m.preprocess = preprocess;
  m.content_hash = core->content_hash();
  m.num_actions = static_cast<int>(core->spec().action_names.size());
  if (m.num_actions < 1 || m.num_actions > 256) {
    throw_invalid_argument(m.env_name + ": expert data supports 1..256 actions, env has " +
                           std::to_string(m.num_actions));
  }
  const std::unique_ptr<emu::Env> env = emu::make_preprocessed(std::move(core), preprocess);
  m.observation = env->spec().frame;
  return m;
}

std::unique_ptr<emu::Env> make_dataset_env(const DatasetMeta& meta, const std::string& source, const EnvMaker& maker) {
  std::unique_ptr<emu::Env> core = make_core(meta.env_name, meta.env_options, maker);
  if (core->content_hash() != meta.content_hash) {
    throw_bad_input(source, "recorded on content " + hex64(meta.content_hash) + " but env '" + meta.env_name +
                                "' now runs content " + hex64(core->content_hash()) + " (level or cartridge changed)");
  }
  if (static_cast<int>(core->spec().action_names.size()) != meta.num_actions) {
    throw_bad_input(source, "recorded with " + std::to_string(meta.num_actions) + " actions, env '" + meta.env_name +
                                "' has " + std::to_string(core->spec().action_names.size()));
  }
  std::unique_ptr<emu::Env> env = emu::make_preprocessed(std::move(core), meta.preprocess);
  if (!same_spec(env->spec().frame, meta.observation)) {
    throw_bad_input(source, "recorded observations are " + spec_text(meta.observation) + ", the pipeline now makes " +
                                spec_text(env->spec().frame));
  }
  return env;
}

void replay_trajectory(emu::Env& env, const DatasetMeta& meta, const Trajectory& t, std::size_t index,
                       const std::string& source, const ObservationVisitor& visit) {
  const auto fail = [&](std::size_t step, const std::string& problem) {
    throw_bad_input(source, "trajectory " + std::to_string(index) + ", step " + std::to_string(step) + ": " + problem +
                                " (the env differs from the one that recorded this dataset)");
  };
  const std::vector<std::size_t> hashed = frame_hash_steps(t.steps(), meta.frame_hash_interval_steps);
  if (hashed.size() != t.frame_hashes.size()) fail(0, "wrong number of frame hashes");
  const std::size_t k_interval = meta.checkpoint_interval_steps;
  std::size_t next_hash = 0;
  std::vector<std::uint8_t> snapshot;
  const emu::Env& core = emu::innermost(env);
  env.reset(t.seed);
  for (std::size_t i = 0;; ++i) {
    if (next_hash < hashed.size() && hashed[next_hash] == i) {
      const std::uint64_t h = observation_hash(env.frame());
      if (h != t.frame_hashes[next_hash]) {
        fail(i, "frame hash mismatch: stored " + hex64(t.frame_hashes[next_hash]) + ", replay gives " + hex64(h));
      }
      ++next_hash;
    }
    if (i % k_interval == 0) {
      snapshot.clear();
      core.snapshot_into(snapshot);
      const std::vector<std::uint8_t>& stored = t.core_snapshots.at(i / k_interval);
      if (snapshot != stored) fail(i, "core snapshot differs from the stored one");
    }
    if (visit) visit(i, env);
    if (i == t.steps()) break;
    const emu::StepResult r = env.step(t.actions[i]);
    std::uint8_t flags = 0;
    if (r.terminal) flags |= kStepTerminal;
    if (r.truncated) flags |= kStepTruncated;
    if (r.life_lost) flags |= kStepLifeLost;
    if (std::bit_cast<std::uint32_t>(r.reward) != std::bit_cast<std::uint32_t>(t.rewards[i])) {  // bitwise: -0, NaN
      fail(i, "reward " + exact(r.reward) + " differs from the stored " + exact(t.rewards[i]));
    }
    if (flags != t.flags[i]) {
      fail(i, "step flags " + std::to_string(flags) + " differ from the stored " + std::to_string(t.flags[i]));
    }
  }
}

ReplayReport verify_dataset(const ExpertDataset& dataset, const std::string& source, const FrameCallback& on_frame,
                            const EnvMaker& maker) {
  ReplayReport report;
  const std::unique_ptr<emu::Env> env = make_dataset_env(dataset.meta, source, maker);
  for (std::size_t i = 0; i < dataset.trajectories.size(); ++i) {
    const Trajectory& t = dataset.trajectories[i];
    ObservationVisitor visit;
    if (on_frame) visit = [&](std::size_t obs, const emu::Env& e) { on_frame(i, obs, e); };
    replay_trajectory(*env, dataset.meta, t, i, source, visit);
    ++report.trajectories;
    report.steps += t.steps();
    report.frame_hashes_checked += t.frame_hashes.size();
    report.snapshots_checked += t.core_snapshots.size();
  }
  return report;
}

DatasetStats dataset_stats(const ExpertDataset& dataset) {
  DatasetStats s;
  s.env_name = dataset.meta.env_name;
  s.trajectories = dataset.trajectories.size();
  bool first = true;
  for (const Trajectory& t : dataset.trajectories) {
    const double ret = t.total_reward();
    s.steps += t.steps();
    s.lengths.push_back(t.steps());
    s.returns.push_back(ret);
    if (t.ended_terminal()) ++s.terminal;
    if (t.ended_truncated()) ++s.truncated;
    if (ret > 0.0) ++s.positive_return;
    for (const auto& snap : t.core_snapshots) s.snapshot_bytes += snap.size();
    s.min_length = first ? t.steps() : std::min(s.min_length, t.steps());
    s.max_length = first ? t.steps() : std::max(s.max_length, t.steps());
    s.min_return = first ? ret : std::min(s.min_return, ret);
    s.max_return = first ? ret : std::max(s.max_return, ret);
    s.mean_return += ret;
    first = false;
  }
  if (s.trajectories > 0) {
    s.mean_return /= static_cast<double>(s.trajectories);
    s.mean_length = static_cast<double>(s.steps) / static_cast<double>(s.trajectories);
  }
  return s;
}

std::string format_stats(const DatasetStats& s, bool per_trajectory) {
  char line[256];
  std::string out = "env: " + s.env_name + "\n";
  std::snprintf(line, sizeof line, "trajectories: %zu (terminal %zu, truncated %zu, positive return %zu)\n",
                s.trajectories, s.terminal, s.truncated, s.positive_return);
  out += line;
  std::snprintf(line, sizeof line, "steps: %zu (length min %zu, mean %.1f, max %zu)\n", s.steps, s.min_length,
                s.mean_length, s.max_length);
  out += line;
  std::snprintf(line, sizeof line, "return: min %g, mean %g, max %g\n", s.min_return, s.mean_return, s.max_return);
  out += line;
  std::snprintf(line, sizeof line, "core snapshots: %zu bytes", s.snapshot_bytes);
  out += line;
  if (per_trajectory) {
    for (std::size_t i = 0; i < s.lengths.size(); ++i) {
      std::snprintf(line, sizeof line, "\n  %4zu: %6zu steps, return %g", i, s.lengths[i], s.returns[i]);
      out += line;
    }
  }
  return out;
}

}  // namespace xacktr::expert

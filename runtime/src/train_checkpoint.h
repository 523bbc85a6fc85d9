// The run-state checkpoint of a Trainer (<out_dir>/checkpoint.xckpt, kind "TRUN"; layout in
// docs/training.md). Private to runtime/src: trainer.cpp writes and reads it, load_run_model
// reads its parameters.
#pragma once

#include <cstdint>
#include <deque>
#include <filesystem>
#include <span>
#include <vector>

#include "xacktr/core/rng.h"
#include "xacktr/nn/architecture.h"
#include "xacktr/runtime/experience_source.h"
#include "xacktr/runtime/learner.h"

namespace xacktr::runtime::detail {

// Version 2 added the per-env visited rooms/cells (EpisodeRecord::cells_visited), version 3 the
// optimizer's name before its state (version 2 is K-FAC's), version 4 the rank count of a
// data-parallel run before the source state (1 for one process; older versions are 1), version
// 5 each env's milestones at its episode's start after the source state's reset generators
// (older versions: none; actor_pool_source.cpp). Trainer resume reads versions 2..this;
// load_run_model (parameters only, which sit at the same place in every version) reads 1..this.
inline constexpr std::uint32_t kRunStateVersion = 5;
inline constexpr std::uint32_t kOldestResumableVersion = 2;
inline constexpr std::uint32_t kOldestModelVersion = 1;
inline constexpr std::size_t kReturnWindow = 100;

// The trainer's bookkeeping that a checkpoint carries besides the learner and the experience
// source (the envs).
struct RunBook {
  std::int64_t update = 0;  // completed updates == parameter version
  std::int64_t frames = 0;
  std::int64_t episodes = 0;
  std::deque<double> recent_returns;  // at most kReturnWindow
  Rng action_rng;
  Rng expert_rng;
};

// A TRUN file's bytes, its header checked before the rest is read (read_format_file).
[[nodiscard]] std::vector<std::uint8_t> read_run_state_file(const std::filesystem::path& path);

// The whole state as a TRUN file's bytes, of a run of `ranks` ranks. Between updates only: the
// learner thread must not be running an update. Collective in a data-parallel run (the source
// gathers every rank's envs).
[[nodiscard]] std::vector<std::uint8_t> run_state_bytes(const nn::Architecture& arch, const Learner& learner,
                                                        const ExperienceSource& source, const RunBook& book, int ranks);

// Checks `bytes` (read from `path`) as a checkpoint of `arch` (header, size, checksum, content
// hash, version) without restoring anything: the Trainer calls it before it builds envs and the
// learner, so a damaged file is refused in milliseconds. Error(kBadInput) as load_run_state.
void check_run_state(const std::filesystem::path& path, std::span<const std::uint8_t> bytes,
                     const nn::Architecture& arch);

// Restores what run_state_bytes wrote (`bytes`, read from `path`) into a freshly built trainer's
// parts (same architecture, source, rank count). Error(kBadInput) naming `path` for a damaged,
// foreign or old-version file or one of another rank count. On failure the parts may be partly
// restored: the caller (the Trainer constructor) then throws away the whole trainer.
void load_run_state(const std::filesystem::path& path, std::span<const std::uint8_t> bytes,
                    const nn::Architecture& arch, Learner& learner, ExperienceSource& source, RunBook& book, int ranks);

// The parameters of a checkpoint whose network must be `arch` (its text and hash);
// Error(kBadInput) naming `path` otherwise.
[[nodiscard]] std::vector<float> load_run_params(const std::filesystem::path& path, const nn::Architecture& arch,
                                                 std::size_t param_count);

}  // namespace xacktr::runtime::detail

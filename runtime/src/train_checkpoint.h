// The run-state checkpoint of a Trainer (<out_dir>/checkpoint.xckpt, kind "TRUN"; layout in
// docs/training.md). Private to runtime/src: trainer.cpp writes and reads it, load_run_model
// reads its parameters.
#pragma once

#include <cstdint>
#include <deque>
#include <filesystem>
#include <vector>

#include "xacktr/core/rng.h"
#include "xacktr/nn/architecture.h"
#include "xacktr/runtime/experience_source.h"
#include "xacktr/runtime/learner.h"

namespace xacktr::runtime::detail {

// Version 2 added the per-env visited rooms/cells (EpisodeRecord::cells_visited), version 3 the
// optimizer's name before its state (version 2 is K-FAC's). Trainer resume reads versions 2 and
// 3; load_run_model (parameters only, which sit at the same place in every version) reads 1..this.
inline constexpr std::uint32_t kRunStateVersion = 3;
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

// Writes the whole state atomically (write_file_atomic). Between updates only: the learner
// thread must not be running an update.
void save_run_state(const std::filesystem::path& path, const nn::Architecture& arch, const Learner& learner,
                    const ExperienceSource& source, const RunBook& book);

// Checks `path` as a checkpoint of `arch` (header, size, checksum, content hash, version) without
// restoring anything: the Trainer calls it before it builds envs and the learner, so a damaged
// file is refused in milliseconds. Error(kBadInput/kIo) as load_run_state.
void check_run_state(const std::filesystem::path& path, const nn::Architecture& arch);

// Restores what save_run_state wrote into a freshly built trainer's parts (same architecture,
// source). Error(kBadInput) naming `path` for a damaged, foreign or old-version
// file; Error(kIo) when it cannot be read. On failure the parts may be partly restored: the
// caller (the Trainer constructor) then throws away the whole trainer.
void load_run_state(const std::filesystem::path& path, const nn::Architecture& arch, Learner& learner,
                    ExperienceSource& source, RunBook& book);

// The parameters of a checkpoint whose network must be `arch` (its text and hash);
// Error(kBadInput) naming `path` otherwise.
[[nodiscard]] std::vector<float> load_run_params(const std::filesystem::path& path, const nn::Architecture& arch,
                                                 std::size_t param_count);

}  // namespace xacktr::runtime::detail

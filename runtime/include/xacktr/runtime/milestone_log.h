// <run>/milestones.csv: when training first reached each milestone of its env (EnvSpec::milestones:
// the cartridge's first key, door and jewel), one row per milestone, appended and flushed the
// moment the first episode that reached it ends:
//   update,frames,episodes,milestone,episode_return
// update: the update whose rollout the episode ended in (1 = the first); frames: the run's frame
// counter when it ended; episodes: the run's finished episodes, that one included.
// Threading: one writer thread (the trainer's driving thread); the reader is a free function.
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

namespace xacktr::runtime {

struct MilestoneRow {
  std::int64_t update = 0;
  std::int64_t frames = 0;
  std::int64_t episodes = 0;
  std::string milestone;
  double episode_return = 0;
  friend bool operator==(const MilestoneRow&, const MilestoneRow&) = default;
};

class MilestoneLog {
 public:
  // Opens <dir>/milestones.csv for `names` (the env's milestones in bit order). A run resumed from
  // the checkpoint of update U passes U: rows above it are dropped (the file rewritten atomically),
  // the others count as reached. Error(kBadInput) for a damaged file, Error(kIo) on failure.
  MilestoneLog(const std::filesystem::path& dir, std::vector<std::string> names,
               std::int64_t keep_through_update = std::numeric_limits<std::int64_t>::max());
  // Writes a row for each milestone in `bits` (bit m: names[m]) not reached before, in bit order,
  // and returns those rows.
  std::vector<MilestoneRow> record(std::uint32_t bits, std::int64_t update, std::int64_t frames, std::int64_t episodes,
                                   double episode_return);
  // Bit m set once names[m] has been reached.
  [[nodiscard]] std::uint32_t reached() const noexcept { return reached_; }

 private:
  std::filesystem::path path_;
  std::vector<std::string> names_;
  std::uint32_t reached_ = 0;
  std::ofstream out_;
};

[[nodiscard]] std::string milestones_csv_header();
// The rows of a milestones.csv; none when the file does not exist. Error(kBadInput) naming
// file:line for a malformed row.
[[nodiscard]] std::vector<MilestoneRow> read_milestones_csv(const std::filesystem::path& path);

}  // namespace xacktr::runtime

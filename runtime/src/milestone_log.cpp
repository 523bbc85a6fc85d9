#include "xacktr/runtime/milestone_log.h"

#include <algorithm>
#include <cstdio>
#include <sstream>

#include "xacktr/core/error.h"
#include "xacktr/core/file_io.h"
#include "xacktr/emu/env.h"

namespace xacktr::runtime {
namespace {

MilestoneRow parse_row(const std::string& line, const std::string& where) {
  MilestoneRow r;
  long long update = 0, frames = 0, episodes = 0;
  char name[64] = {};
  int used = 0;
  if (std::sscanf(line.c_str(), "%lld,%lld,%lld,%63[a-z0-9_],%lf%n", &update, &frames, &episodes, name,
                  &r.episode_return, &used) != 5 ||
      static_cast<std::size_t>(used) != line.size() || update < 0 || frames < 0 || episodes < 0) {
    throw_bad_input(where, "not a milestone row (update,frames,episodes,milestone,episode_return): '" + line + "'");
  }
  r.update = update;
  r.frames = frames;
  r.episodes = episodes;
  r.milestone = name;
  return r;
}

std::string row_text(const MilestoneRow& r) {
  char line[160];
  std::snprintf(line, sizeof line, "%lld,%lld,%lld,%s,%.6g", static_cast<long long>(r.update),
                static_cast<long long>(r.frames), static_cast<long long>(r.episodes), r.milestone.c_str(),
                r.episode_return);
  return line;
}

}  // namespace

std::string milestones_csv_header() { return "update,frames,episodes,milestone,episode_return"; }

std::vector<MilestoneRow> read_milestones_csv(const std::filesystem::path& path) {
  std::vector<MilestoneRow> rows;
  if (!std::filesystem::exists(path)) return rows;
  std::istringstream in(read_text_file(path));
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    const std::string where = path.string() + ":" + std::to_string(n);
    if (n == 1) {
      if (line != milestones_csv_header()) throw_bad_input(where, "unexpected header (not an xacktr milestone log?)");
      continue;
    }
    if (!line.empty()) rows.push_back(parse_row(line, where));
  }
  return rows;
}

MilestoneLog::MilestoneLog(const std::filesystem::path& dir, std::vector<std::string> names,
                           std::int64_t keep_through_update)
    : path_(dir / "milestones.csv"), names_(std::move(names)) {
  if (names_.size() > emu::kMaxMilestones) throw_invalid_argument("more than 32 milestones");
  std::filesystem::create_directories(dir);
  const auto rows = read_milestones_csv(path_);
  std::string kept = milestones_csv_header() + "\n";
  for (const auto& r : rows) {
    if (r.update > keep_through_update) continue;
    kept += row_text(r) + "\n";
    const auto at = std::find(names_.begin(), names_.end(), r.milestone);
    if (at != names_.end()) reached_ |= 1U << static_cast<unsigned>(at - names_.begin());
  }
  write_text_file_atomic(path_, kept);
  out_.open(path_, std::ios::app);
  if (!out_) throw_io(path_.string(), "cannot open for appending");
}

std::vector<MilestoneRow> MilestoneLog::record(std::uint32_t bits, std::int64_t update, std::int64_t frames,
                                               std::int64_t episodes, double episode_return) {
  std::vector<MilestoneRow> rows;
  for (std::size_t m = 0; m < names_.size(); ++m) {
    const std::uint32_t bit = 1U << m;
    if ((bits & bit) == 0 || (reached_ & bit) != 0) continue;
    reached_ |= bit;
    rows.push_back({update, frames, episodes, names_[m], episode_return});
    out_ << row_text(rows.back()) << '\n' << std::flush;
    if (!out_) throw_io(path_.string(), "write failed");
  }
  return rows;
}

}  // namespace xacktr::runtime

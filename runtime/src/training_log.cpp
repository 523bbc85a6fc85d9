#include "xacktr/runtime/training_log.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <sstream>

#include "xacktr/core/error.h"
#include "xacktr/core/file_io.h"

namespace xacktr::runtime {
namespace {

// Drops the rows of a log whose update (first column) is above `keep_through_update`, rewriting
// the file atomically when any goes; a row whose update does not parse goes too. Returns the
// largest update kept (-1 for none).
std::int64_t truncate_log(const std::filesystem::path& path, std::int64_t keep_through_update) {
  if (!std::filesystem::is_regular_file(path)) return -1;
  std::istringstream in(read_text_file(path));
  std::string kept, line;
  std::int64_t last = -1;
  bool dropped = false;
  for (int n = 0; std::getline(in, line); ++n) {
    long long update = 0;
    const bool keep = n == 0 || (std::sscanf(line.c_str(), "%lld,", &update) == 1 && update <= keep_through_update);
    if (!keep) {
      dropped = true;
      continue;
    }
    if (n > 0) last = std::max<std::int64_t>(last, update);
    kept += line + '\n';
  }
  if (dropped) write_text_file_atomic(path, kept);
  return last;
}

std::ofstream open_append(const std::filesystem::path& path, const std::string& header) {
  const bool fresh = !std::filesystem::exists(path) || std::filesystem::file_size(path) == 0;
  std::ofstream out(path, std::ios::app);
  if (!out) throw_io(path.string(), "cannot open for appending");
  if (fresh) out << header << '\n' << std::flush;
  return out;
}

// `headers`: the accepted first lines (the current one first); all have the same column count.
std::vector<std::vector<double>> read_numeric_csv(const std::filesystem::path& path,
                                                  const std::vector<std::string>& headers) {
  const std::string& header = headers.front();
  std::vector<std::vector<double>> rows;
  std::istringstream in(read_text_file(path));
  std::string line;
  int line_number = 0;
  const auto columns = static_cast<std::size_t>(std::count(header.begin(), header.end(), ',') + 1);
  while (std::getline(in, line)) {
    ++line_number;
    if (line_number == 1) {
      if (std::find(headers.begin(), headers.end(), line) == headers.end()) {
        throw_bad_input(path.string() + ":1", "unexpected header (not an xacktr log?)");
      }
      continue;
    }
    if (line.empty()) continue;
    std::vector<double> row;
    std::istringstream fields(line);
    std::string field;
    while (std::getline(fields, field, ',')) {
      try {
        std::size_t used = 0;
        row.push_back(std::stod(field, &used));
        if (used != field.size()) throw std::invalid_argument(field);
      } catch (const std::exception&) {
        throw_bad_input(path.string() + ":" + std::to_string(line_number), "'" + field + "' is not a number");
      }
    }
    if (row.size() != columns) {
      throw_bad_input(path.string() + ":" + std::to_string(line_number),
                      std::to_string(row.size()) + " fields, expected " + std::to_string(columns));
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

}  // namespace

std::string progress_csv_header() {
  return "update,frames,seconds,fps,episodes,mean_return,median_return,policy_loss,value_loss,entropy,"
         "expert_loss,step_scale,learning_rate";
}

namespace {

// The header progress.csv had before the step scale got its name (kl_scale), which runs resumed
// from then keep: read like the new one.
std::string older_progress_csv_header() {
  std::string h = progress_csv_header();
  return h.replace(h.find("step_scale"), 10, "kl_scale");
}

}  // namespace

std::string eval_csv_header() { return "update,frames,episodes,mean_return,median_return"; }

TrainingLog::TrainingLog(const std::filesystem::path& dir, std::int64_t keep_through_update) : dir_(dir) {
  std::filesystem::create_directories(dir);
  (void)truncate_log(dir / "progress.csv", keep_through_update);
  last_eval_update_ = truncate_log(dir / "eval.csv", keep_through_update);
  progress_ = open_append(dir / "progress.csv", progress_csv_header());
  eval_ = open_append(dir / "eval.csv", eval_csv_header());
}

void TrainingLog::write(const ProgressRow& r) {
  char line[512];
  std::snprintf(line, sizeof line, "%lld,%lld,%.3f,%.1f,%lld,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g",
                static_cast<long long>(r.update), static_cast<long long>(r.frames), r.seconds, r.frames_per_second,
                static_cast<long long>(r.episodes), r.mean_return, r.median_return, r.policy_loss, r.value_loss,
                r.entropy, r.expert_loss, r.step_scale, r.learning_rate);
  progress_ << line << '\n' << std::flush;
  if (!progress_) throw_io((dir_ / "progress.csv").string(), "write failed");
}

void TrainingLog::write(const EvalRow& r) {
  char line[256];
  std::snprintf(line, sizeof line, "%lld,%lld,%d,%.6g,%.6g", static_cast<long long>(r.update),
                static_cast<long long>(r.frames), r.episodes, r.mean_return, r.median_return);
  eval_ << line << '\n' << std::flush;
  if (!eval_) throw_io((dir_ / "eval.csv").string(), "write failed");
  last_eval_update_ = r.update;
}

std::vector<ProgressRow> read_progress_csv(const std::filesystem::path& path) {
  std::vector<ProgressRow> out;
  for (const auto& v : read_numeric_csv(path, {progress_csv_header(), older_progress_csv_header()})) {
    ProgressRow r;
    r.update = static_cast<std::int64_t>(v[0]);
    r.frames = static_cast<std::int64_t>(v[1]);
    r.seconds = v[2];
    r.frames_per_second = v[3];
    r.episodes = static_cast<std::int64_t>(v[4]);
    r.mean_return = v[5];
    r.median_return = v[6];
    r.policy_loss = v[7];
    r.value_loss = v[8];
    r.entropy = v[9];
    r.expert_loss = v[10];
    r.step_scale = v[11];
    r.learning_rate = v[12];
    out.push_back(r);
  }
  return out;
}

std::vector<EvalRow> read_eval_csv(const std::filesystem::path& path) {
  std::vector<EvalRow> out;
  if (!std::filesystem::exists(path)) return out;
  for (const auto& v : read_numeric_csv(path, {eval_csv_header()})) {
    out.push_back(
        {static_cast<std::int64_t>(v[0]), static_cast<std::int64_t>(v[1]), static_cast<int>(v[2]), v[3], v[4]});
  }
  return out;
}

Summary summarize(std::vector<double> values) {
  if (values.empty()) return {};
  const double mean = std::accumulate(values.begin(), values.end(), 0.0) / static_cast<double>(values.size());
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  const double median = n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
  return {mean, median};
}

namespace {

std::string format_duration(double s) {
  char buf[32];
  if (!(s >= 0) || s > 1e7) return "--";
  const auto t = static_cast<long>(s);
  if (t >= 3600) {
    std::snprintf(buf, sizeof buf, "%ldh%02ldm", t / 3600, (t / 60) % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%ldm%02lds", t / 60, t % 60);
  }
  return buf;
}

}  // namespace

std::string progress_line(const ProgressRow& row, double fraction, double eta_seconds) {
  const double clamped = std::isfinite(fraction) ? std::clamp(fraction, 0.0, 1.0) : 0.0;
  char bar[21];
  const int filled = static_cast<int>(clamped * 20);
  for (int i = 0; i < 20; ++i) bar[i] = i < filled ? '#' : '.';
  bar[20] = '\0';
  char line[512];
  std::snprintf(line, sizeof line,
                "[%s] %5.1f%% update %lld frames %s %s fps episodes %lld return mean %.3f median %.3f | pl %.3f "
                "vl %.3f ent %.3f exp %.3f scale %.2f | ETA %s",
                bar, 100 * clamped, static_cast<long long>(row.update),
                format_count(static_cast<double>(row.frames)).c_str(), format_count(row.frames_per_second).c_str(),
                static_cast<long long>(row.episodes), row.mean_return, row.median_return, row.policy_loss,
                row.value_loss, row.entropy, row.expert_loss, row.step_scale, format_duration(eta_seconds).c_str());
  return line;
}

std::string format_count(double v) {
  char buf[32];
  if (v >= 1e6) {
    std::snprintf(buf, sizeof buf, "%.2fM", v / 1e6);
  } else if (v >= 1e3) {
    std::snprintf(buf, sizeof buf, "%.1fk", v / 1e3);
  } else {
    std::snprintf(buf, sizeof buf, "%.0f", v);
  }
  return buf;
}

}  // namespace xacktr::runtime

// The run folder's logs: progress.csv (one row per log interval) and eval.csv (one row per
// evaluation), plain CSV with a header row, appended and flushed row by row so that a crash
// loses at most the row being written. docs/training.md lists the columns.
// Threading: one writer thread (the trainer's driving thread).
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

namespace xacktr::runtime {

struct ProgressRow {
  std::int64_t update = 0;
  std::int64_t frames = 0;  // raw frames so far
  double seconds = 0;       // wall time since the run (or resume) started
  double frames_per_second = 0;
  std::int64_t episodes = 0;
  double mean_return = 0;  // over the last 100 finished training episodes
  double median_return = 0;
  double policy_loss = 0;
  double value_loss = 0;
  double entropy = 0;
  double expert_loss = 0;
  // The last update's step scale (StepReport::step_scale): K-FAC's KL trust-region factor, or the
  // gradient-norm clip factor of a first-order step; 1 = not cut.
  double step_scale = 0;
  double learning_rate = 0;
};

struct EvalRow {
  std::int64_t update = 0;
  std::int64_t frames = 0;
  int episodes = 0;
  double mean_return = 0;
  double median_return = 0;
};

[[nodiscard]] std::string progress_csv_header();
[[nodiscard]] std::string eval_csv_header();

class TrainingLog {
 public:
  // Creates or appends to <dir>/progress.csv and <dir>/eval.csv, after dropping their rows of
  // updates above keep_through_update (a run resumed from the checkpoint of update U writes the
  // updates after U again; a fresh run passes 0). Error(kIo) on failure.
  explicit TrainingLog(const std::filesystem::path& dir,
                       std::int64_t keep_through_update = std::numeric_limits<std::int64_t>::max());
  void write(const ProgressRow& row);
  void write(const EvalRow& row);
  // The update of the newest evaluation row (-1 when there is none), so that a resumed run does
  // not evaluate the checkpoint's update a second time.
  [[nodiscard]] std::int64_t last_eval_update() const noexcept { return last_eval_update_; }

 private:
  std::filesystem::path dir_;
  std::int64_t last_eval_update_ = -1;
  std::ofstream progress_;
  std::ofstream eval_;
};

// Reads the logs back (for plots); Error(kBadInput) with file:line on a malformed row. A missing
// eval.csv gives no rows.
[[nodiscard]] std::vector<ProgressRow> read_progress_csv(const std::filesystem::path& path);
[[nodiscard]] std::vector<EvalRow> read_eval_csv(const std::filesystem::path& path);

// Mean and median of the values (0, 0 for none).
struct Summary {
  double mean = 0;
  double median = 0;
};
[[nodiscard]] Summary summarize(std::vector<double> values);

// A count for people: "1.23M", "45.6k", "512".
[[nodiscard]] std::string format_count(double v);

// The console's progress line for `row`: a 20-character bar filled to `fraction` (clamped to
// [0, 1]), the update, frames ("1.23M", "45.6k"), frames per second, episodes, the returns, the
// losses, the KL scale and the ETA ("1h02m", "3m07s"; "--" when `eta_seconds` is negative, not
// finite or above 10^7). No newline or carriage return.
[[nodiscard]] std::string progress_line(const ProgressRow& row, double fraction, double eta_seconds);

}  // namespace xacktr::runtime

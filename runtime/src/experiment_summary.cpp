// summarize_experiment: per setting, over its seeds, the final evaluations, the frames to the
// first success and to the threshold, wall time and speed (summary.md, summary.csv), and the
// training curves with their min-max band (curves.png).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <opencv2/imgcodecs.hpp>

#include "xacktr/core/error.h"
#include "xacktr/core/file_io.h"
#include "xacktr/runtime/experiment.h"
#include "xacktr/runtime/milestone_log.h"
#include "xacktr/runtime/plot.h"
#include "xacktr/runtime/training_log.h"

namespace xacktr::runtime {
namespace {

struct RunSummary {
  std::uint64_t seed = 0;
  RunState state = RunState::kPending;
  std::vector<ProgressRow> rows;
  std::optional<FinalEvaluation> eval;
  std::optional<std::int64_t> first_success_frames;  // first logged training mean above 0
  std::optional<std::int64_t> threshold_frames;      // first logged training mean >= threshold
  double wall_seconds = 0;                           // over every segment (resumes restart the clock)
  std::optional<std::vector<MilestoneRow>> firsts;   // milestones.csv; none when the run has no such file
};

RunSummary summarize_run(const ExperimentSpec& spec, const ExperimentRun& run) {
  RunSummary s{.seed = run.seed, .state = run_state(run.dir)};
  if (std::filesystem::exists(run.dir / "progress.csv")) s.rows = read_progress_csv(run.dir / "progress.csv");
  if (s.state == RunState::kFinished) s.eval = read_final_evaluation(run.dir / "final_eval.json");
  if (std::filesystem::exists(run.dir / "milestones.csv")) s.firsts = read_milestones_csv(run.dir / "milestones.csv");
  double segment_end = 0;
  for (const auto& r : s.rows) {
    if (r.seconds < segment_end) s.wall_seconds += segment_end;  // a resume restarted the clock
    segment_end = r.seconds;
    if (!s.first_success_frames && r.mean_return > 0.0) s.first_success_frames = r.frames;
    if (!s.threshold_frames && spec.threshold && r.episodes >= kMinEpisodesForCurve &&
        r.mean_return >= *spec.threshold) {
      s.threshold_frames = r.frames;
    }
  }
  s.wall_seconds += segment_end;
  return s;
}

struct Range {
  double mean = 0, lo = 0, hi = 0;
  int n = 0;
};
Range range_of(const std::vector<double>& v) {
  if (v.empty()) return {};
  Range r{.lo = *std::min_element(v.begin(), v.end()), .hi = *std::max_element(v.begin(), v.end())};
  for (const double x : v) r.mean += x / static_cast<double>(v.size());
  r.n = static_cast<int>(v.size());
  return r;
}

std::string frames_text(const std::optional<std::int64_t>& f) {
  return f ? format_count(static_cast<double>(*f)) : "not reached";
}

// The frames of the runs that reached `field`, sorted.
std::vector<std::int64_t> reached_frames(const std::vector<RunSummary>& runs,
                                         std::optional<std::int64_t> RunSummary::*field) {
  std::vector<std::int64_t> got;
  for (const auto& r : runs) {
    if (r.*field) got.push_back(*(r.*field));
  }
  std::sort(got.begin(), got.end());
  return got;
}

// "median [min-max] (k of n)" of the reached frames, or "not reached (0 of n)".
std::string reached_text(const std::vector<RunSummary>& runs, std::optional<std::int64_t> RunSummary::*field) {
  const auto got = reached_frames(runs, field);
  const std::string of = " (" + std::to_string(got.size()) + " of " + std::to_string(runs.size()) + ")";
  if (got.empty()) return "not reached" + of;
  return frames_text(got[got.size() / 2]) + " [" + frames_text(got.front()) + "–" + frames_text(got.back()) + "]" + of;
}

// The median of the reached frames as a CSV field, "" when no run reached it.
std::string median_frames_field(const std::vector<RunSummary>& runs, std::optional<std::int64_t> RunSummary::*field) {
  const auto got = reached_frames(runs, field);
  return got.empty() ? std::string() : std::to_string(got[got.size() / 2]);
}

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

// Per setting, the mean over seeds of the training mean return at each logged frame count (with
// enough episodes), with the min-max over seeds as its band; where runs are of unequal length
// (a grid in progress), a point averages the runs that got there.
ChartSeries curve_of(const std::string& name, const std::vector<RunSummary>& runs, const cv::Scalar& color) {
  std::map<std::int64_t, std::vector<double>> at;
  std::size_t started = 0;
  for (const auto& r : runs) {
    started += r.rows.empty() ? 0 : 1;
    for (const auto& row : r.rows) {
      if (row.episodes >= kMinEpisodesForCurve) at[row.frames].push_back(row.mean_return);
    }
  }
  ChartSeries series{.name = name + " (" + std::to_string(started) + " of " + std::to_string(runs.size()) + " runs)",
                     .color = color};
  for (const auto& [frames, values] : at) {
    const Range v = range_of(values);
    series.points.emplace_back(static_cast<double>(frames), v.mean);
    series.band_low.push_back(v.lo);
    series.band_high.push_back(v.hi);
  }
  return series;
}

// The milestone names of the runs (training logs and final evaluations), in order of appearance.
std::vector<std::string> milestone_names(const std::map<std::string, std::vector<RunSummary>>& by_setting) {
  std::vector<std::string> names;
  auto add = [&](const std::string& n) {
    if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
  };
  for (const auto& [setting, runs] : by_setting) {
    for (const auto& r : runs) {
      if (r.eval) {
        for (const auto& [name, count] : r.eval->milestones) add(name);
      }
      if (r.firsts) {
        for (const auto& row : *r.firsts) add(row.milestone);
      }
    }
  }
  return names;
}

std::string first_reached_text(const RunSummary& r, const std::string& name) {
  if (!r.firsts) return "not recorded";
  for (const auto& row : *r.firsts) {
    if (row.milestone == name) return format_count(static_cast<double>(row.frames));
  }
  return "not reached";
}

std::string eval_reached_text(const RunSummary& r, const std::string& name) {
  if (!r.eval) return "–";
  for (const auto& [n, count] : r.eval->milestones) {
    if (n == name) return std::to_string(count) + " of " + std::to_string(r.eval->episodes);
  }
  return "not counted";
}

// Per run: the training frames at which an episode first reached each milestone (milestones.csv)
// and the final-evaluation episodes that reached it; "" when no run has milestones.
std::string milestone_table(const ExperimentSpec& spec,
                            const std::map<std::string, std::vector<RunSummary>>& by_setting) {
  const auto names = milestone_names(by_setting);
  if (names.empty()) return {};
  std::string list;
  for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
  std::string md = "\nMilestones per run (the env's " + list +
                   "): the training frames at which an episode first reached each (milestones.csv), and the "
                   "final-evaluation episodes that reached it.\n\n| setting | seed |";
  std::string rule = "|---|---|";
  for (const auto& n : names) {
    md.append(" first ").append(n).append(" (training) | ").append(n).append(" (final eval) |");
    rule += "---|---|";
  }
  md += "\n" + rule + "\n";
  for (const auto& s : spec.settings) {
    for (const auto& r : by_setting.at(s.name)) {
      md += "| " + s.name + " | " + std::to_string(r.seed) + " |";
      for (const auto& n : names) md += " " + first_reached_text(r, n) + " | " + eval_reached_text(r, n) + " |";
      md += "\n";
    }
  }
  return md;
}

// One setting over its seeds: the final evaluations of its finished runs, the wall time and speed
// of its started ones.
struct SettingSummary {
  int finished = 0;
  Range mean, median, wall_seconds, frames_per_second;
};

SettingSummary summarize_setting(const std::vector<RunSummary>& rs) {
  std::vector<double> means, medians, walls, speeds;
  SettingSummary s;
  for (const auto& r : rs) {
    if (r.eval) {
      ++s.finished;
      means.push_back(r.eval->mean_return);
      medians.push_back(r.eval->median_return);
    }
    if (!r.rows.empty() && r.wall_seconds > 0) {
      walls.push_back(r.wall_seconds);
      speeds.push_back(static_cast<double>(r.rows.back().frames) / r.wall_seconds);
    }
  }
  s.mean = range_of(means);
  s.median = range_of(medians);
  s.wall_seconds = range_of(walls);
  s.frames_per_second = range_of(speeds);
  return s;
}

const char* const kCsvHeader =
    "setting,runs,finished,eval_mean,eval_mean_min,eval_mean_max,eval_median,eval_median_min,eval_median_max,"
    "first_success_frames_median,threshold_frames_median,wall_seconds_mean,frames_per_second_mean\n";

std::string csv_row(const std::string& name, const std::vector<RunSummary>& rs, const SettingSummary& s) {
  const Range &m = s.mean, &d = s.median;
  return name + "," + std::to_string(rs.size()) + "," + std::to_string(s.finished) + "," + num(m.mean) + "," +
         num(m.lo) + "," + num(m.hi) + "," + num(d.mean) + "," + num(d.lo) + "," + num(d.hi) + "," +
         median_frames_field(rs, &RunSummary::first_success_frames) + "," +
         median_frames_field(rs, &RunSummary::threshold_frames) + "," + num(s.wall_seconds.mean) + "," +
         num(s.frames_per_second.mean) + "\n";
}

std::string mean_range_text(const SettingSummary& s, const Range& r) {
  return s.finished > 0 ? num(r.mean) + " [" + num(r.lo) + "–" + num(r.hi) + "]" : "–";
}

std::string setting_md_row(const ExperimentSpec& spec, const std::string& name, const std::vector<RunSummary>& rs,
                           const SettingSummary& s) {
  return "| " + name + " | " + std::to_string(s.finished) + " of " + std::to_string(rs.size()) + " | " +
         mean_range_text(s, s.mean) + " | " + mean_range_text(s, s.median) + " | " +
         reached_text(rs, &RunSummary::first_success_frames) + " | " +
         (spec.threshold ? reached_text(rs, &RunSummary::threshold_frames) : std::string("–")) + " | " +
         num(s.wall_seconds.mean / 60.0) + " min | " + num(s.frames_per_second.mean) + " |\n";
}

// The summary's title, the command and what its columns mean.
std::string summary_preamble(const ExperimentSpec& spec, const std::string& command) {
  return "# " + spec.name + "\n\n```\n" + command + "\n```\n\n" +
         "Final evaluation: " + std::to_string(spec.eval_episodes) + " episodes per run, " +
         (spec.eval_greedy ? "greedy" : "sampled") + " actions, on episode seeds derived from eval seed " +
         std::to_string(spec.eval_seed) +
         ", which no training episode used (training episodes derive theirs from the run seed). Frames to the first " +
         "success and to the threshold: the first logged training mean of the last 100 episodes above 0" +
         (spec.threshold ? " and at least " + num(*spec.threshold) + " (with at least 10 episodes)" : std::string()) +
         ", median [min–max] over the seeds that reached it.\n\n";
}

std::string per_run_table(const ExperimentSpec& spec,
                          const std::map<std::string, std::vector<RunSummary>>& by_setting) {
  std::string md =
      "\nPer run:\n\n| setting | seed | state | frames | eval mean | eval median | first success | threshold |\n"
      "|---|---|---|---|---|---|---|---|\n";
  for (const auto& s : spec.settings) {
    for (const auto& r : by_setting.at(s.name)) {
      const char* state = r.state == RunState::kFinished ? "finished" : r.rows.empty() ? "not started" : "unfinished";
      md += "| " + s.name + " | " + std::to_string(r.seed) + " | " + state + " | " +
            (r.rows.empty() ? "0" : frames_text(r.rows.back().frames)) + " | " +
            (r.eval ? num(r.eval->mean_return) : "–") + " | " + (r.eval ? num(r.eval->median_return) : "–") + " | " +
            frames_text(r.first_success_frames) + " | " +
            (spec.threshold ? frames_text(r.threshold_frames) : std::string("–")) + " |\n";
    }
  }
  return md;
}

}  // namespace

void summarize_experiment(const ExperimentSpec& spec, const std::filesystem::path& out, const std::string& command) {
  std::map<std::string, std::vector<RunSummary>> by_setting;
  for (const auto& s : spec.settings) by_setting[s.name];  // every setting has a row, run or not
  for (const auto& run : experiment_runs(spec, out)) by_setting[run.setting].push_back(summarize_run(spec, run));

  std::string csv = kCsvHeader;
  std::string md = summary_preamble(spec, command) +
                   "| setting | finished | eval mean [min–max] | eval median [min–max] | first success | threshold | "
                   "wall (mean) | frames/s |\n|---|---|---|---|---|---|---|---|\n";
  Chart chart{.title = "training return (mean of the last 100 episodes): mean over seeds, band min-max",
              .x_label = "frames",
              .y_label = "return"};
  const std::vector<cv::Scalar> colors = {{200, 90, 20},  {30, 120, 220}, {40, 160, 40}, {60, 40, 200},
                                          {150, 60, 150}, {20, 160, 170}, {90, 90, 90}};
  for (std::size_t si = 0; si < spec.settings.size(); ++si) {
    const std::string& name = spec.settings[si].name;
    const auto& rs = by_setting.at(name);
    const SettingSummary s = summarize_setting(rs);
    csv += csv_row(name, rs, s);
    md += setting_md_row(spec, name, rs, s);
    chart.series.push_back(curve_of(name, rs, colors[si % colors.size()]));
  }
  md += per_run_table(spec, by_setting) + milestone_table(spec, by_setting);
  write_text_file_atomic(out / "summary.csv", csv);
  write_text_file_atomic(out / "summary.md", md);
  if (!cv::imwrite((out / "curves.png").string(), render_chart(chart))) {
    throw_io((out / "curves.png").string(), "cannot write PNG");
  }
}

}  // namespace xacktr::runtime

// Training-curve pictures drawn with OpenCV: a line chart with axes, ticks, labels and a legend.
#pragma once

#include <cstdint>
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace xacktr::runtime {

struct ChartSeries {
  std::string name;
  cv::Scalar color;                 // BGR
  std::vector<cv::Point2d> points;  // data coordinates, x ascending
  bool markers = false;             // draw points as markers instead of a line
  // Optional band drawn translucent under the line: y from band_low[i] to band_high[i] at
  // points[i].x (both empty, or both points.size()), e.g. the min-max over seeds.
  std::vector<double> band_low;
  std::vector<double> band_high;
};

struct Chart {
  std::string title;
  std::string x_label;
  std::string y_label;
  std::vector<ChartSeries> series;
  int width = 960;
  int height = 600;
};

// Renders the chart (white background); empty series are listed in the legend but not drawn.
[[nodiscard]] cv::Mat render_chart(const Chart& chart);

// A training mean or median "of the last 100 episodes" is drawn only once this many episodes
// have finished: before that it is one or two lucky episodes, not a curve.
inline constexpr std::int64_t kMinEpisodesForCurve = 10;

// Reads <run_dir>/progress.csv and eval.csv and draws return vs frames: training mean and
// median (last 100 episodes, from kMinEpisodesForCurve episodes on) as lines, evaluation mean
// and median as markers. Writes PNG.
// Error(kBadInput/kIo) naming the file on a missing or malformed log.
void plot_run(const std::filesystem::path& run_dir, const std::filesystem::path& out_png);

// "Nice" axis ticks covering [lo, hi] (about `target` of them), e.g. 0, 0.2, 0.4 ...
[[nodiscard]] std::vector<double> nice_ticks(double lo, double hi, int target = 6);

}  // namespace xacktr::runtime

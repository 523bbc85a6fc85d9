#include "xacktr/runtime/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "xacktr/core/error.h"
#include "xacktr/runtime/training_log.h"

namespace xacktr::runtime {
namespace {

std::string format_tick(double v, double step) {
  char buf[32];
  const double a = std::abs(v);
  if (a >= 1e6) {
    std::snprintf(buf, sizeof buf, "%gM", v / 1e6);
  } else if (a >= 1e4) {
    std::snprintf(buf, sizeof buf, "%gk", v / 1e3);
  } else {
    const int decimals = step >= 1 ? 0 : std::min(6, static_cast<int>(std::ceil(-std::log10(step))));
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  }
  return buf;
}

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
const cv::Scalar kAxis(40, 40, 40);
const cv::Scalar kGrid(225, 225, 225);

}  // namespace

std::vector<double> nice_ticks(double lo, double hi, int target) {
  if (!(hi > lo)) hi = lo + 1.0;
  const double raw = (hi - lo) / std::max(1, target);
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  double step = magnitude;
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0}) {
    step = m * magnitude;
    if (step >= raw) break;
  }
  std::vector<double> ticks;
  for (double t = std::ceil(lo / step - 1e-9) * step; t <= hi + step * 1e-9; t += step) {
    ticks.push_back(std::abs(t) < step * 1e-9 ? 0.0 : t);
  }
  return ticks;
}

namespace {

// The data ranges of a chart and the plot rectangle they map onto.
struct Frame {
  cv::Rect plot;
  double x_lo = 0, x_hi = 1, y_lo = 0, y_hi = 1;
  [[nodiscard]] cv::Point to_px(cv::Point2d p) const {
    return {plot.x + static_cast<int>(std::lround((p.x - x_lo) / (x_hi - x_lo) * plot.width)),
            plot.y + plot.height - static_cast<int>(std::lround((p.y - y_lo) / (y_hi - y_lo) * plot.height))};
  }
};

// Every point and band of every series, with 5 % of headroom above and below; 0..1 when empty.
Frame data_frame(const Chart& chart, cv::Rect plot) {
  double x_lo = INFINITY;
  double x_hi = -INFINITY;
  double y_lo = INFINITY;
  double y_hi = -INFINITY;
  for (const auto& s : chart.series) {
    for (const auto& p : s.points) {
      x_lo = std::min(x_lo, p.x);
      x_hi = std::max(x_hi, p.x);
      y_lo = std::min(y_lo, p.y);
      y_hi = std::max(y_hi, p.y);
    }
    for (const double y : s.band_low) y_lo = std::min(y_lo, y);
    for (const double y : s.band_high) y_hi = std::max(y_hi, y);
  }
  if (!std::isfinite(x_lo)) {
    x_lo = 0;
    x_hi = 1;
    y_lo = 0;
    y_hi = 1;
  }
  if (x_hi <= x_lo) x_hi = x_lo + 1;
  if (y_hi <= y_lo) {
    y_hi = y_lo + 0.5;
    y_lo -= 0.5;
  }
  const double y_pad = 0.05 * (y_hi - y_lo);
  return {.plot = plot, .x_lo = x_lo, .x_hi = x_hi, .y_lo = y_lo - y_pad, .y_hi = y_hi + y_pad};
}

void draw_grid(cv::Mat& img, const Frame& f) {
  const auto x_ticks = nice_ticks(f.x_lo, f.x_hi);
  const auto y_ticks = nice_ticks(f.y_lo, f.y_hi);
  const double x_step = x_ticks.size() > 1 ? x_ticks[1] - x_ticks[0] : 1;
  const double y_step = y_ticks.size() > 1 ? y_ticks[1] - y_ticks[0] : 1;
  const cv::Rect& plot = f.plot;
  for (double t : x_ticks) {
    if (t < f.x_lo || t > f.x_hi) continue;
    const int x = f.to_px({t, f.y_lo}).x;
    cv::line(img, {x, plot.y}, {x, plot.y + plot.height}, kGrid, 1);
    const std::string label = format_tick(t, x_step);
    int baseline = 0;
    const auto size = cv::getTextSize(label, kFont, 0.45, 1, &baseline);
    cv::putText(img, label, {x - size.width / 2, plot.y + plot.height + 20}, kFont, 0.45, kAxis, 1, cv::LINE_AA);
  }
  for (double t : y_ticks) {
    if (t < f.y_lo || t > f.y_hi) continue;
    const int y = f.to_px({f.x_lo, t}).y;
    cv::line(img, {plot.x, y}, {plot.x + plot.width, y}, kGrid, 1);
    const std::string label = format_tick(t, y_step);
    int baseline = 0;
    const auto size = cv::getTextSize(label, kFont, 0.45, 1, &baseline);
    cv::putText(img, label, {plot.x - size.width - 8, y + size.height / 2}, kFont, 0.45, kAxis, 1, cv::LINE_AA);
  }
  cv::rectangle(img, plot, kAxis, 1);
}

// Bands first (translucent), then lines, markers and single points on top.
void draw_series(cv::Mat& img, const Chart& chart, const Frame& f) {
  for (const auto& s : chart.series) {
    if (s.band_low.size() != s.points.size() || s.band_high.size() != s.points.size() || s.points.size() < 2) continue;
    std::vector<cv::Point> band;
    for (std::size_t i = 0; i < s.points.size(); ++i) band.push_back(f.to_px({s.points[i].x, s.band_high[i]}));
    for (std::size_t i = s.points.size(); i-- > 0;) band.push_back(f.to_px({s.points[i].x, s.band_low[i]}));
    cv::Mat layer = img.clone();
    cv::fillPoly(layer, std::vector<std::vector<cv::Point>>{band}, s.color, cv::LINE_AA);
    cv::addWeighted(layer, 0.2, img, 0.8, 0.0, img);
  }
  for (const auto& s : chart.series) {
    if (s.markers) {
      for (const auto& p : s.points) cv::circle(img, f.to_px(p), 5, s.color, cv::FILLED, cv::LINE_AA);
    } else if (s.points.size() >= 2) {
      std::vector<cv::Point> poly;
      poly.reserve(s.points.size());
      for (const auto& p : s.points) poly.push_back(f.to_px(p));
      cv::polylines(img, poly, false, s.color, 2, cv::LINE_AA);
    } else if (s.points.size() == 1) {
      cv::circle(img, f.to_px(s.points[0]), 3, s.color, cv::FILLED, cv::LINE_AA);
    }
  }
}

// The title, the x label and the y label (rotated) in the margins left of and below `plot`.
void draw_labels(cv::Mat& img, const Chart& chart, const cv::Rect& plot) {
  int baseline = 0;
  const auto title_size = cv::getTextSize(chart.title, kFont, 0.7, 2, &baseline);
  cv::putText(img, chart.title, {(chart.width - title_size.width) / 2, 32}, kFont, 0.7, kAxis, 2, cv::LINE_AA);
  const auto x_size = cv::getTextSize(chart.x_label, kFont, 0.55, 1, &baseline);
  cv::putText(img, chart.x_label, {plot.x + (plot.width - x_size.width) / 2, chart.height - 22}, kFont, 0.55, kAxis, 1,
              cv::LINE_AA);
  // Vertical y label: draw horizontally on a strip, rotate, paste.
  const auto y_size = cv::getTextSize(chart.y_label, kFont, 0.55, 1, &baseline);
  cv::Mat strip(y_size.height + baseline + 4, y_size.width + 4, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::putText(strip, chart.y_label, {2, y_size.height + 2}, kFont, 0.55, kAxis, 1, cv::LINE_AA);
  cv::Mat rotated;
  cv::rotate(strip, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
  const int y0 = std::max(0, plot.y + (plot.height - rotated.rows) / 2);
  if (rotated.rows <= img.rows - y0 && rotated.cols < plot.x)
    rotated.copyTo(img(cv::Rect(8, y0, rotated.cols, rotated.rows)));
}

void draw_legend(cv::Mat& img, const Chart& chart, const cv::Rect& plot) {
  int legend_y = plot.y + 18;
  for (const auto& s : chart.series) {
    const int lx = plot.x + 12;
    if (s.markers) {
      cv::circle(img, {lx + 12, legend_y - 5}, 5, s.color, cv::FILLED, cv::LINE_AA);
    } else {
      cv::line(img, {lx, legend_y - 5}, {lx + 24, legend_y - 5}, s.color, 2, cv::LINE_AA);
    }
    cv::putText(img, s.name, {lx + 32, legend_y}, kFont, 0.5, kAxis, 1, cv::LINE_AA);
    legend_y += 22;
  }
}

}  // namespace

cv::Mat render_chart(const Chart& chart) {
  cv::Mat img(chart.height, chart.width, CV_8UC3, cv::Scalar(255, 255, 255));
  const int left = 90;
  const int right = 30;
  const int top = 50;
  const int bottom = 70;
  const Frame frame = data_frame(chart, cv::Rect(left, top, chart.width - left - right, chart.height - top - bottom));
  draw_grid(img, frame);
  draw_series(img, chart, frame);
  draw_labels(img, chart, frame.plot);
  draw_legend(img, chart, frame.plot);
  return img;
}

void plot_run(const std::filesystem::path& run_dir, const std::filesystem::path& out_png) {
  const auto progress = read_progress_csv(run_dir / "progress.csv");
  const auto evals = read_eval_csv(run_dir / "eval.csv");
  Chart chart;
  chart.title = "xacktr: " + run_dir.filename().string();
  chart.x_label = "frames";
  chart.y_label = "episode return";
  ChartSeries mean{"training mean (last 100 episodes)", cv::Scalar(200, 90, 30), {}, false};
  ChartSeries median{"training median", cv::Scalar(40, 160, 40), {}, false};
  ChartSeries eval_mean{"evaluation mean", cv::Scalar(30, 30, 220), {}, true};
  ChartSeries eval_median{"evaluation median", cv::Scalar(160, 40, 160), {}, true};
  for (const auto& r : progress) {
    if (r.episodes < kMinEpisodesForCurve) continue;
    mean.points.emplace_back(static_cast<double>(r.frames), r.mean_return);
    median.points.emplace_back(static_cast<double>(r.frames), r.median_return);
  }
  for (const auto& e : evals) {
    eval_mean.points.emplace_back(static_cast<double>(e.frames), e.mean_return);
    eval_median.points.emplace_back(static_cast<double>(e.frames), e.median_return);
  }
  chart.series = {mean, median};
  if (!evals.empty()) {
    chart.series.push_back(eval_mean);
    chart.series.push_back(eval_median);
  }
  if (!cv::imwrite(out_png.string(), render_chart(chart))) throw_io(out_png.string(), "cannot write PNG");
}

}  // namespace xacktr::runtime

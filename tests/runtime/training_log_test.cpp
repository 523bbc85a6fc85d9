#include "xacktr/runtime/training_log.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>

#include "testdata.h"
#include "xacktr/core/error.h"
#include "xacktr/core/file_io.h"
#include "xacktr/runtime/plot.h"

namespace xacktr::runtime {
namespace {

TEST(TrainingLog, ProgressLineShowsBarCountsAndEta) {
  const ProgressRow row{.update = 120,
                        .frames = 1'234'567,
                        .frames_per_second = 45'600,
                        .episodes = 77,
                        .mean_return = 0.5,
                        .median_return = 1,
                        .policy_loss = -0.012,
                        .value_loss = 0.25,
                        .entropy = 0.875,
                        .expert_loss = 0.125,
                        .step_scale = 0.75};
  EXPECT_EQ(progress_line(row, 0.25, 187),
            "[#####...............]  25.0% update 120 frames 1.23M 45.6k fps episodes 77 return mean 0.500 median "
            "1.000 | pl -0.012 vl 0.250 ent 0.875 exp 0.125 scale 0.75 | ETA 3m07s");
  const std::string hours = progress_line(ProgressRow{.frames = 999}, 1.0, 3720);
  EXPECT_EQ(hours.substr(0, 29), "[####################] 100.0%");
  EXPECT_NE(hours.find("frames 999 0 fps"), std::string::npos) << hours;
  EXPECT_NE(hours.find("ETA 1h02m"), std::string::npos) << hours;
  for (const double eta : {-1.0, 2e7, std::nan("")}) {
    const std::string line = progress_line(ProgressRow{}, 0.5, eta);
    EXPECT_EQ(line.substr(line.size() - 6), "ETA --") << eta;
  }
  // Out-of-range fractions are clamped, never an overrun bar.
  EXPECT_EQ(progress_line(ProgressRow{}, 3.0, 0).substr(0, 29), "[####################] 100.0%");
  EXPECT_EQ(progress_line(ProgressRow{}, -1.0, 0).substr(0, 29), "[....................]   0.0%");
  EXPECT_EQ(progress_line(ProgressRow{}, std::nan(""), 0).substr(0, 29), "[....................]   0.0%");
}

TEST(TrainingLog, RowsRoundTripAndAppendAcrossReopen) {
  const auto dir = testing::fresh_temp_dir("log");
  {
    TrainingLog log(dir);
    log.write(ProgressRow{.update = 1, .frames = 2560, .seconds = 1.5, .episodes = 0});
    log.write(EvalRow{.update = 1, .frames = 2560, .episodes = 5, .mean_return = 0.4, .median_return = 0.5});
  }
  {
    TrainingLog log(dir);  // resume appends, no second header
    log.write(ProgressRow{.update = 2,
                          .frames = 5120,
                          .episodes = 3,
                          .mean_return = 0.25,
                          .median_return = 0.5,
                          .policy_loss = -0.125,
                          .step_scale = 0.75,
                          .learning_rate = 0.125});
  }
  const auto rows = read_progress_csv(dir / "progress.csv");
  ASSERT_EQ(rows.size(), 2U);
  EXPECT_EQ(rows[1].update, 2);
  EXPECT_EQ(rows[1].frames, 5120);
  EXPECT_DOUBLE_EQ(rows[1].mean_return, 0.25);
  EXPECT_DOUBLE_EQ(rows[1].policy_loss, -0.125);
  EXPECT_DOUBLE_EQ(rows[1].step_scale, 0.75);
  const auto evals = read_eval_csv(dir / "eval.csv");
  ASSERT_EQ(evals.size(), 1U);
  EXPECT_EQ(evals[0].episodes, 5);
  EXPECT_DOUBLE_EQ(evals[0].median_return, 0.5);
  std::filesystem::remove_all(dir);
}

// A resume from the checkpoint of update 3 drops the rows a killed run logged after it, so the
// updates it trains again are not logged twice; a fresh run (0) starts both logs anew.
TEST(TrainingLog, ReopeningDropsTheRowsAfterTheKeptUpdate) {
  const auto dir = testing::fresh_temp_dir("log-truncate");
  {
    TrainingLog log(dir);
    EXPECT_EQ(log.last_eval_update(), -1);
    for (int u = 1; u <= 5; ++u) log.write(ProgressRow{.update = u, .frames = u * 10});
    log.write(EvalRow{.update = 2, .episodes = 1});
    log.write(EvalRow{.update = 4, .episodes = 1});
    EXPECT_EQ(log.last_eval_update(), 4);
  }
  {
    TrainingLog log(dir, 3);
    EXPECT_EQ(log.last_eval_update(), 2);
    log.write(ProgressRow{.update = 4, .frames = 41});
  }
  const auto rows = read_progress_csv(dir / "progress.csv");
  ASSERT_EQ(rows.size(), 4U);
  for (std::size_t i = 0; i < rows.size(); ++i) EXPECT_EQ(rows[i].update, static_cast<std::int64_t>(i) + 1);
  EXPECT_EQ(rows.back().frames, 41);
  ASSERT_EQ(read_eval_csv(dir / "eval.csv").size(), 1U);
  { const TrainingLog fresh(dir, 0); }
  EXPECT_TRUE(read_progress_csv(dir / "progress.csv").empty());
  EXPECT_TRUE(read_eval_csv(dir / "eval.csv").empty());
  std::filesystem::remove_all(dir);
}

// Runs logged before the step scale got its name keep their header (a resume appends to it).
TEST(TrainingLog, LogsWithTheOlderKlScaleHeaderStillRead) {
  const auto dir = testing::fresh_temp_dir("oldlog");
  {
    std::ofstream out(dir / "progress.csv");
    out << "update,frames,seconds,fps,episodes,mean_return,median_return,policy_loss,value_loss,entropy,"
           "expert_loss,kl_scale,learning_rate\n1,2,3,4,5,6,7,8,9,10,11,0.5,13\n";
  }
  const auto rows = read_progress_csv(dir / "progress.csv");
  ASSERT_EQ(rows.size(), 1U);
  EXPECT_DOUBLE_EQ(rows[0].step_scale, 0.5);
  EXPECT_NE(progress_csv_header().find(",step_scale,"), std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST(TrainingLog, MalformedRowsNameFileAndLine) {
  const auto dir = testing::fresh_temp_dir("badlog");
  {
    std::ofstream out(dir / "progress.csv");
    out << progress_csv_header() << "\n1,2,3,4,5,6,7,8,9,10,11,12,13\n1,2,x,4,5,6,7,8,9,10,11,12,13\n";
  }
  try {
    (void)read_progress_csv(dir / "progress.csv");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("progress.csv:3"), std::string::npos) << e.what();
  }
  {
    std::ofstream out(dir / "eval.csv");
    out << "something else\n";
  }
  EXPECT_THROW((void)read_eval_csv(dir / "eval.csv"), Error);
  std::filesystem::remove_all(dir);
}

TEST(Summary, MeanAndMedian) {
  EXPECT_DOUBLE_EQ(summarize({3, 1, 2}).median, 2);
  EXPECT_DOUBLE_EQ(summarize({4, 1, 2, 3}).median, 2.5);
  EXPECT_DOUBLE_EQ(summarize({4, 1, 2, 3}).mean, 2.5);
  EXPECT_DOUBLE_EQ(summarize({}).mean, 0);
}

TEST(Plot, NiceTicksCoverTheRangeWithRoundSteps) {
  const auto t = nice_ticks(0, 1, 5);
  ASSERT_EQ(t.size(), 6U);
  EXPECT_DOUBLE_EQ(t[1], 0.2);
  const auto big = nice_ticks(0, 5e6, 5);
  EXPECT_DOUBLE_EQ(big[1], 1e6);
}

// Rows of fewer than kMinEpisodesForCurve episodes are not drawn: such a run's picture is the
// picture of a run without rows (same folder name, so the same title).
TEST(Plot, TrainingCurvesStartAtTenEpisodes) {
  const auto parent = testing::fresh_temp_dir("plot-episodes");
  const auto few = parent / "a" / "run";
  const auto none = parent / "b" / "run";
  {
    TrainingLog log(few);
    for (int u = 1; u < kMinEpisodesForCurve; ++u) {
      log.write(ProgressRow{.update = u, .frames = u * 2560, .episodes = u, .mean_return = 1.0, .median_return = 1.0});
    }
    const TrainingLog empty(none);
  }
  plot_run(few, parent / "few.png");
  plot_run(none, parent / "none.png");
  EXPECT_TRUE(read_file(parent / "few.png") == read_file(parent / "none.png"));
  {
    TrainingLog log(few);
    log.write(ProgressRow{.update = 10, .frames = 25600, .episodes = 10, .mean_return = 1.0, .median_return = 1.0});
    log.write(ProgressRow{.update = 11, .frames = 28160, .episodes = 11, .mean_return = 1.0, .median_return = 1.0});
  }
  plot_run(few, parent / "ten.png");
  EXPECT_FALSE(read_file(parent / "ten.png") == read_file(parent / "none.png"));
  std::filesystem::remove_all(parent);
}

TEST(Plot, RunPlotHasTheRightSizeAndDrawsTheCurves) {
  const auto dir = testing::fresh_temp_dir("plot");
  {
    TrainingLog log(dir);
    for (int u = 1; u <= 50; ++u) {
      log.write(ProgressRow{.update = u,
                            .frames = u * 2560,
                            .episodes = u,
                            .mean_return = u / 50.0,
                            .median_return = u > 25 ? 1.0 : 0.0});
    }
    log.write(EvalRow{.update = 25, .frames = 64000, .episodes = 5, .mean_return = 0.6, .median_return = 1});
  }
  const auto png = dir / "curve.png";
  plot_run(dir, png);
  // The PNG's own header: signature, then IHDR with big-endian width and height. (Decoding it
  // with cv::imread would drag an uninstrumented codec library into the TSan run.)
  const auto bytes = read_file(png);
  ASSERT_GT(bytes.size(), 1000U);
  const std::uint8_t signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  EXPECT_EQ(std::memcmp(bytes.data(), signature, 8), 0);
  auto be32 = [&](std::size_t at) {
    return (static_cast<std::uint32_t>(bytes[at]) << 24U) | (static_cast<std::uint32_t>(bytes[at + 1]) << 16U) |
           (static_cast<std::uint32_t>(bytes[at + 2]) << 8U) | bytes[at + 3];
  };
  EXPECT_EQ(be32(16), 960U);
  EXPECT_EQ(be32(20), 600U);

  // The picture itself: the mean curve's colour (BGR 200,90,30) and the eval markers' (30,30,220).
  Chart chart;
  chart.series = {{"mean", cv::Scalar(200, 90, 30), {}, false}, {"eval", cv::Scalar(30, 30, 220), {}, true}};
  for (int u = 1; u <= 50; ++u) chart.series[0].points.emplace_back(u * 2560.0, u / 50.0);
  chart.series[1].points.emplace_back(64000.0, 0.6);
  const cv::Mat img = render_chart(chart);
  ASSERT_EQ(img.cols, 960);
  ASSERT_EQ(img.rows, 600);
  int mean_pixels = 0;
  int eval_pixels = 0;
  for (int y = 0; y < img.rows; ++y) {
    for (int x = 0; x < img.cols; ++x) {
      const auto& p = img.at<cv::Vec3b>(y, x);
      if (p == cv::Vec3b(200, 90, 30)) ++mean_pixels;
      if (p == cv::Vec3b(30, 30, 220)) ++eval_pixels;
    }
  }
  EXPECT_GT(mean_pixels, 500);
  EXPECT_GT(eval_pixels, 40);
  EXPECT_THROW(plot_run(dir / "missing", png), Error);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace xacktr::runtime

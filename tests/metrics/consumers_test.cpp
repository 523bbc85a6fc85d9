#include "xacktr/metrics/consumers.h"

#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <sstream>
#include <string>
#include <thread>

#include "csv_parse.h"
#include "metrics_test_support.h"
#include "xacktr/core/error.h"
#include "xacktr/metrics/exporter.h"

namespace xacktr::metrics {
namespace {

class ConsumersTest : public ::testing::Test {
 protected:
  void SetUp() override { testing::use_loopback_config(); }
};

TEST_F(ConsumersTest, CsvHeaderAndRowsHaveTheDocumentedColumns) {
  EXPECT_EQ(csv_header(),
            "topic,run_id,source_timestamp_ns,update,frames,frames_per_second,episodes,mean_return,median_return,"
            "policy_loss,value_loss,entropy,expert_loss,step_scale,learning_rate,elapsed_seconds,env_id,"
            "episode_return,length_steps,cells_visited,rings,threads,parameter_version,max_parameter_lag,"
            "mean_parameter_lag,metrics_published,metrics_dropped,ranks,milestones");
  ProgressSample p;
  p.update = 7;
  p.frames = 56000;
  p.frames_per_second = 1234.5;
  p.episodes = 12;
  p.mean_return = -20.25;
  p.median_return = -21;
  p.policy_loss = 0.1;  // shortest round-trip form: "0.1", not 0.10000000000000001
  p.value_loss = 0.5;
  p.entropy = 1.75;
  p.expert_loss = 0.03125;
  p.step_scale = 1;
  p.learning_rate = 0.00025;
  p.elapsed_seconds = 42.5;
  EXPECT_EQ(
      csv_row({"run-a", 1700000000123456789, p}),
      "TrainingProgress,run-a,1700000000123456789,7,56000,1234.5,12,-20.25,-21,0.1,0.5,1.75,0.03125,1,0.00025,42.5,"
      ",,,,,,,,,,,,");
  EXPECT_EQ(csv_row({"run-a", 5, EpisodeEndSample{3, 900, 2.5, 210, 17, "key,jewel"}}),
            "EpisodeEnd,run-a,5,,900,,,,,,,,,,,,3,2.5,210,17,,,,,,,,,\"key,jewel\"");
  HealthSample h;
  h.update = 9;
  h.rings = {{"rollouts", 3, 64}, {"frames", 0, 8}};
  h.threads = {{"learner", 0.5F}, {"actor-0", 0.25F}};
  h.parameter_version = 9;
  h.max_parameter_lag = 2;
  h.mean_parameter_lag = 0.75;
  h.metrics_published = 100;
  h.metrics_dropped = 4;
  h.ranks = 2;
  EXPECT_EQ(
      csv_row({"run-b", 6, h}),
      "RuntimeHealth,run-b,6,9,,,,,,,,,,,,,,,,,rollouts=3/64;frames=0/8,learner=0.5;actor-0=0.25,9,2,0.75,100,4,2,");
}

TEST_F(ConsumersTest, CsvQuotesFieldsWithSeparatorsAndQuotes) {
  HealthSample h;
  h.rings = {{"a,b", 1, 2}};
  h.threads = {{"say \"hi\"", 1.0F}};
  const std::string row = csv_row({"run,with\"quote", 1, h});
  const auto fields = testing::parse_csv_line(row);
  ASSERT_EQ(fields.size(), 29U);
  EXPECT_EQ(fields[1], "run,with\"quote");
  EXPECT_EQ(fields[20], "a,b=1/2");
  EXPECT_EQ(fields[21], "say \"hi\"=1");
  EXPECT_NE(row.find("\"run,with\"\"quote\""), std::string::npos) << row;
}

TEST_F(ConsumersTest, WatchStateShowsLatestPerRunAndRecentEpisodes) {
  WatchState state(2);
  ProgressSample old_p;
  old_p.update = 1;
  ProgressSample p = testing::expected_progress()[2];
  state.add({"run-x", 1, old_p});
  state.add({"run-x", 2, p});
  state.add({"run-y", 3, testing::expected_health()[1]});
  for (const auto& e : testing::expected_episodes()) state.add({"run-x", 4, e});
  EXPECT_EQ(state.runs(), 2U);
  const std::string plain = state.render(false);
  EXPECT_EQ(plain.find("\x1b"), std::string::npos);
  EXPECT_NE(plain.find("run-x"), std::string::npos);
  EXPECT_NE(plain.find(std::to_string(p.frames)), std::string::npos) << plain;  // latest sample
  EXPECT_NE(plain.find("rollouts 10/64"), std::string::npos) << plain;          // health of run-y
  EXPECT_NE(plain.find("actor-1 33%"), std::string::npos) << plain;
  EXPECT_NE(plain.find("update 2 ranks 1 params v102 lag max 3 mean 1.14"), std::string::npos) << plain;
  // Only the 2 most recent episode ends (env ids 13 and 10), newest first.
  const auto e13 = plain.find("    13 ");
  const auto e10 = plain.find("    10 ");
  ASSERT_NE(e13, std::string::npos) << plain;
  ASSERT_NE(e10, std::string::npos) << plain;
  EXPECT_LT(e13, e10);
  EXPECT_EQ(plain.find("     7 "), std::string::npos) << plain;
  EXPECT_EQ(state.render(true).rfind("\x1b[H\x1b[2J", 0), 0U);
}

TEST_F(ConsumersTest, RecordStopsOnFlagWithHeaderOnly) {
  const auto out = std::filesystem::temp_directory_path() / (testing::test_run_id("record-flag") + ".csv");
  std::atomic<bool> stop{true};
  RecordOptions o;
  o.domain_id = testing::test_domain_id();
  o.run_filter = testing::test_run_id("record-flag");
  o.out = out;
  o.until.stop = &stop;
  EXPECT_EQ(record_metrics(o), static_cast<int>(ExitCode::kInterrupted));
  const auto lines = testing::read_lines(out.string());
  ASSERT_EQ(lines.size(), 1U);
  EXPECT_EQ(lines[0], csv_header());
  std::filesystem::remove(out);
  o.out = "/nonexistent-dir/x.csv";
  EXPECT_THROW(record_metrics(o), Error);
}

// watch_metrics and record_metrics against an exporter in this process, stopping after N samples.
TEST_F(ConsumersTest, WatchAndRecordReceiveUntilMaxSamples) {
  const std::string run = testing::test_run_id("watch-record");
  const auto csv = std::filesystem::temp_directory_path() / (run + ".csv");
  std::ostringstream screen;
  WatchOptions w;
  w.domain_id = testing::test_domain_id();
  w.run_filter = run;
  w.out = &screen;
  w.ansi = false;
  w.refresh = std::chrono::milliseconds(0);
  w.until.max_samples = 10;
  w.until.timeout = std::chrono::seconds(10);
  RecordOptions r;
  r.domain_id = w.domain_id;
  r.run_filter = run;
  r.out = csv;
  r.until = w.until;
  std::atomic<int> finished{0};
  int watch_code = -1;
  int record_code = -1;
  std::thread watcher([&] {
    watch_code = watch_metrics(w);
    finished.fetch_add(1, std::memory_order_release);  // pairs with the acquire load below
  });
  std::thread recorder([&] {
    record_code = record_metrics(r);
    finished.fetch_add(1, std::memory_order_release);
  });
  ExporterOptions o;
  o.run_id = run;
  o.domain_id = w.domain_id;
  Exporter exporter(o);
  ASSERT_TRUE(exporter.wait_for_readers(std::chrono::seconds(10), 2));
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (finished.load(std::memory_order_acquire) < 2 && std::chrono::steady_clock::now() < deadline) {
    for (const auto& e : testing::expected_episodes()) exporter.publish(e);
    exporter.publish(testing::expected_progress()[3]);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));  // publishing pace, not a wait
  }
  watcher.join();
  recorder.join();
  EXPECT_EQ(watch_code, 0);
  EXPECT_EQ(record_code, 0);
  const std::string text = screen.str();
  EXPECT_NE(text.find(run.substr(0, 24)), std::string::npos) << text;
  EXPECT_NE(text.find("recent episode ends"), std::string::npos);
  const auto lines = testing::read_lines(csv.string());
  ASSERT_EQ(lines.size(), 11U);
  for (std::size_t i = 1; i < lines.size(); ++i) EXPECT_EQ(testing::parse_csv_line(lines[i])[1], run);
  std::filesystem::remove(csv);
}

}  // namespace
}  // namespace xacktr::metrics

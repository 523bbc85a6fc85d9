#include "xacktr/metrics/exporter.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "metrics_test_support.h"
#include "xacktr/core/error.h"
#include "xacktr/core/file_io.h"
#include "xacktr/metrics/dds_entity.h"
#include "xacktr/metrics/subscriber.h"

namespace xacktr::metrics {
namespace {

class ExporterTest : public ::testing::Test {
 protected:
  void SetUp() override { testing::use_loopback_config(); }
};

// Without CYCLONEDDS_URI the metrics stay on this machine: the built-in default is the shipped
// loopback configuration, element for element.
TEST(DdsDefaults, TheDefaultConfigurationIsTheShippedLoopbackOne) {
#ifdef XACKTR_METRICS_LOOPBACK_CONFIG
  const std::string file = read_text_file(XACKTR_METRICS_LOOPBACK_CONFIG);
  const auto from = file.find("<CycloneDDS");
  ASSERT_NE(from, std::string::npos);
  std::string shipped = file.substr(from);
  while (!shipped.empty() && (shipped.back() == '\n' || shipped.back() == ' ')) shipped.pop_back();
  EXPECT_EQ(std::string(dds::loopback_config()), shipped);
#else
  GTEST_SKIP() << "built without the loopback config path";
#endif
}

TEST_F(ExporterTest, RejectsBadOptions) {
  ExporterOptions o;
  EXPECT_THROW(Exporter{o}, Error);  // empty run id
  o.run_id = std::string(kMaxRunIdBytes + 1, 'r');
  EXPECT_THROW(Exporter{o}, Error);
  o.run_id = "ok";
  o.domain_id = 231;
  EXPECT_THROW(Exporter{o}, Error);
  o.domain_id = testing::test_domain_id();
  o.queue_capacity = 0;
  EXPECT_THROW(Exporter{o}, Error);
}

// No reader anywhere: every write (also the reliable, transient-local episode events) completes
// at once, nothing is dropped with a queue large enough, and stop() drains the queue.
TEST_F(ExporterTest, PublishesWithoutSubscribers) {
  ExporterOptions o;
  o.run_id = testing::test_run_id("no-subscriber");
  o.domain_id = testing::test_domain_id();
  o.queue_capacity = 512;
  Exporter exporter(o);
  ASSERT_TRUE(exporter.available());
  int queued = 0;
  for (const auto& e : testing::expected_episodes()) queued += exporter.publish(e) ? 1 : 0;
  for (const auto& p : testing::expected_progress()) queued += exporter.publish(p) ? 1 : 0;
  for (auto h : testing::expected_health()) queued += exporter.publish(std::move(h)) ? 1 : 0;
  for (std::uint32_t i = 0; i < 300; ++i) queued += exporter.publish(EpisodeEndSample{i, i, 1.0, 1, 1}) ? 1 : 0;
  EXPECT_EQ(queued, 311);
  exporter.stop();
  const ExporterCounters c = exporter.counters();
  EXPECT_EQ(c.published, 311U);
  EXPECT_EQ(c.dropped, 0U);
  EXPECT_EQ(c.write_failed, 0U);
  EXPECT_FALSE(exporter.publish(ProgressSample{}));  // after stop: dropped, counted
  EXPECT_EQ(exporter.counters().dropped, 1U);
}

// A queue of 4 cannot absorb a burst from four producer threads: publish() returns false instead
// of waiting, and every sample is accounted for as published or dropped.
TEST_F(ExporterTest, FullQueueDropsAndCounts) {
  ExporterOptions o;
  o.run_id = testing::test_run_id("full-queue");
  o.domain_id = testing::test_domain_id();
  o.queue_capacity = 4;
  Exporter exporter(o);
  ASSERT_TRUE(exporter.available());
  constexpr int kThreads = 4;
  constexpr int kPerThread = 2000;
  std::atomic<std::uint64_t> rejected{0};
  std::vector<std::thread> producers;
  for (int t = 0; t < kThreads; ++t) {
    producers.emplace_back([&, t] {
      std::uint64_t mine = 0;
      for (int i = 0; i < kPerThread; ++i) {
        ProgressSample p;
        p.update = static_cast<std::uint64_t>(t * kPerThread + i);
        if (!exporter.publish(p)) ++mine;
      }
      rejected.fetch_add(mine, std::memory_order_relaxed);  // read after join()
    });
  }
  for (auto& p : producers) p.join();
  exporter.stop();
  const ExporterCounters c = exporter.counters();
  EXPECT_GT(c.dropped, 0U);
  EXPECT_EQ(c.dropped, rejected.load(std::memory_order_relaxed));
  EXPECT_EQ(c.published + c.dropped + c.write_failed, static_cast<std::uint64_t>(kThreads * kPerThread));
  EXPECT_GT(c.published, 0U);
}

// DDS cannot start (CYCLONEDDS_URI names a broken file): one warning, then publish() is a
// non-blocking no-op that counts drops; training code needs no special case.
TEST_F(ExporterTest, UnavailableDdsWarnsOnceAndDrops) {
  const auto broken =
      std::filesystem::temp_directory_path() / ("xacktr-broken-dds-" + testing::test_run_id("x") + ".xml");
  {
    std::ofstream f(broken);
    f << "<CycloneDDS><Domain><General><NoSuchElement>oops</NoSuchElement></General>";
  }
  ::setenv("CYCLONEDDS_URI", ("file://" + broken.string()).c_str(), 1);
  ExporterOptions o;
  o.run_id = testing::test_run_id("unavailable");
  o.domain_id = (testing::test_domain_id() % 100U) + 101U;  // a domain no other test here created
  ::testing::internal::CaptureStderr();
  std::uint64_t accepted = 0;
  {
    Exporter exporter(o);
    EXPECT_FALSE(exporter.available());
    for (const auto& p : testing::expected_progress()) accepted += exporter.publish(p) ? 1 : 0;
    for (int i = 0; i < 1000; ++i) accepted += exporter.publish(EpisodeEndSample{}) ? 1 : 0;
    accepted += exporter.publish(testing::expected_health()[0]) ? 1 : 0;
    EXPECT_FALSE(exporter.wait_for_readers(std::chrono::seconds(5)));  // returns at once
    const ExporterCounters c = exporter.counters();
    EXPECT_EQ(c.published, 0U);
    EXPECT_EQ(c.dropped, 1005U);
  }
  const std::string err = ::testing::internal::GetCapturedStderr();
  testing::use_loopback_config();
  std::filesystem::remove(broken);
  EXPECT_EQ(accepted, 0U);
  const std::string warning = "xacktr warn: metrics: DDS export disabled";
  const auto first = err.find(warning);
  ASSERT_NE(first, std::string::npos) << err;
  EXPECT_EQ(err.find(warning, first + 1), std::string::npos) << "more than one warning:\n" << err;
  EXPECT_NE(err.find("dds_create_participant"), std::string::npos) << err;
}

// In-process round trip (two participants of one domain): every field arrives intact, the run
// filter hides other runs, and the health sample carries the exporter's counters.
TEST_F(ExporterTest, InProcessRoundTripWithRunFilter) {
  const std::string run = testing::test_run_id("in-process");
  SubscriberOptions so;
  so.domain_id = testing::test_domain_id();
  so.run_filter = run;
  Subscriber subscriber(so);
  ExporterOptions o;
  o.run_id = run;
  o.domain_id = so.domain_id;
  Exporter exporter(o);
  ExporterOptions other_options = o;
  other_options.run_id = run + "-other";
  Exporter other(other_options);
  ASSERT_TRUE(exporter.available());
  ASSERT_TRUE(exporter.wait_for_readers(std::chrono::seconds(5)));
  ASSERT_TRUE(other.wait_for_readers(std::chrono::seconds(5)));
  ASSERT_TRUE(subscriber.wait_for_writers(std::chrono::seconds(5), 2));

  const auto progress = testing::expected_progress();
  const auto episodes = testing::expected_episodes();
  const auto health = testing::expected_health();
  for (const auto& p : progress) {
    exporter.publish(p);
    other.publish(p);
  }
  for (const auto& e : episodes) exporter.publish(e);
  exporter.publish(health[0]);
  exporter.stop();  // everything written before we wait for it
  other.stop();

  std::vector<ReceivedSample> got;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (got.size() < progress.size() + episodes.size() + 1 && std::chrono::steady_clock::now() < deadline) {
    subscriber.wait_take(std::chrono::milliseconds(200), got);
  }
  std::vector<ProgressSample> got_progress;
  std::vector<EpisodeEndSample> got_episodes;
  std::vector<HealthSample> got_health;
  for (const auto& s : got) {
    EXPECT_EQ(s.run_id, run);
    EXPECT_GT(s.source_timestamp_ns, 0);
    if (s.topic() == Topic::kProgress) got_progress.push_back(std::get<ProgressSample>(s.data));
    if (s.topic() == Topic::kEpisodeEnd) got_episodes.push_back(std::get<EpisodeEndSample>(s.data));
    if (s.topic() == Topic::kHealth) got_health.push_back(std::get<HealthSample>(s.data));
  }
  EXPECT_EQ(got_progress, progress);
  EXPECT_EQ(got_episodes, episodes);
  ASSERT_EQ(got_health.size(), 1U);
  HealthSample want = health[0];
  want.metrics_published = progress.size() + episodes.size();  // written before the health sample
  want.metrics_dropped = 0;
  EXPECT_EQ(got_health[0], want);
}

// A health sample as `xacktr train` makes it for a large run (inference and learner first, then
// one entry per actor thread), beyond the IDL bounds: it arrives with the lists cut to 16 rings and
// 64 threads, names cut to 31 bytes, and every kept value bit-exact.
TEST_F(ExporterTest, HealthBeyondTheIdlBoundsArrivesCut) {
  const std::string run = testing::test_run_id("health-bounds");
  SubscriberOptions so;
  so.domain_id = testing::test_domain_id();
  so.run_filter = run;
  Subscriber subscriber(so);
  ExporterOptions o;
  o.run_id = run;
  o.domain_id = so.domain_id;
  Exporter exporter(o);
  ASSERT_TRUE(exporter.available());
  ASSERT_TRUE(exporter.wait_for_readers(std::chrono::seconds(5)));
  ASSERT_TRUE(subscriber.wait_for_writers(std::chrono::seconds(5)));

  HealthSample sent;
  sent.update = 1234567;
  for (std::uint32_t i = 0; i < kMaxRings + 4; ++i) {
    sent.rings.push_back({"ring-" + std::to_string(i) + std::string(40, 'r'), i, 2 * i + 1});
  }
  sent.threads.push_back({"inference", 0.375F});
  sent.threads.push_back({"learner", 1.0F / 3.0F});
  for (int t = 0; t < 70; ++t) sent.threads.push_back({"actor-" + std::to_string(t), static_cast<float>(t) / 70.0F});
  sent.threads[5].name = std::string(kMaxNameBytes + 9, 'n');
  sent.parameter_version = (1ULL << 40U) + 3;
  sent.max_parameter_lag = 1;
  sent.mean_parameter_lag = 2.0 / 3.0;
  ASSERT_TRUE(exporter.publish(sent));
  exporter.stop();

  std::vector<ReceivedSample> got;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (got.empty() && std::chrono::steady_clock::now() < deadline) {
    subscriber.wait_take(std::chrono::milliseconds(200), got);
  }
  ASSERT_EQ(got.size(), 1U);
  ASSERT_EQ(got[0].topic(), Topic::kHealth);
  HealthSample want = sent;
  want.rings.resize(kMaxRings);
  for (auto& r : want.rings) r.name.resize(std::min(r.name.size(), kMaxNameBytes));
  want.threads.resize(kMaxThreads);
  want.threads[5].name.resize(kMaxNameBytes);
  want.metrics_published = 0;  // nothing written before it
  want.metrics_dropped = 0;
  const auto& h = std::get<HealthSample>(got[0].data);
  EXPECT_EQ(h, want);
  EXPECT_EQ(h.threads[0].name, "inference");
  EXPECT_EQ(h.threads[1].name, "learner");
  EXPECT_EQ(h.threads.back().name, "actor-61");
}

// EpisodeEnd is transient-local with a late-joiner history of episode_history samples per run: a
// subscriber that starts after the episodes were written still receives the last N of them.
TEST_F(ExporterTest, LateSubscriberGetsRecentEpisodeEnds) {
  ExporterOptions o;
  o.run_id = testing::test_run_id("late-joiner");
  o.domain_id = testing::test_domain_id();
  o.episode_history = 4;
  Exporter exporter(o);
  ASSERT_TRUE(exporter.available());
  const auto episodes = testing::expected_episodes();  // 5: the first one falls out of the history
  for (const auto& e : episodes) exporter.publish(e);
  exporter.stop();  // all written; the writers live on until the exporter is destroyed
  ASSERT_EQ(exporter.counters().published, episodes.size());

  SubscriberOptions so;
  so.domain_id = o.domain_id;
  so.run_filter = o.run_id;
  Subscriber subscriber(so);
  std::vector<ReceivedSample> got;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (got.size() < 4 && std::chrono::steady_clock::now() < deadline) {
    subscriber.wait_take(std::chrono::milliseconds(200), got);
  }
  ASSERT_EQ(got.size(), 4U);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(std::get<EpisodeEndSample>(got[i].data), episodes[i + 1]);
}

}  // namespace
}  // namespace xacktr::metrics

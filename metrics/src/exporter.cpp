#include "xacktr/metrics/exporter.h"

#include <atomic>
#include <cstdlib>
#include <optional>
#include <string>
#include <thread>
#include <type_traits>
#include <utility>

#include "convert.h"
#include "topics.h"
#include "xacktr/core/error.h"
#include "xacktr/core/log.h"
#include "xacktr/metrics/dds_entity.h"
#include "xacktr/rings/mpmc_ring.h"

namespace xacktr::metrics {

namespace {

// The DDS side of an exporter; created by the constructor, then used only by the exporter
// thread (matched-count queries from other threads are thread-safe in Cyclone).
struct DdsWriters {
  DdsWriters(std::uint32_t domain_id, std::int32_t episode_history)
      : participant(static_cast<dds_domainid_t>(domain_id)),
        topics(detail::make_endpoints<dds::Writer>(
            participant, [&](bool event, bool /*for_topic*/) { return event ? episode_history : 1; })) {}

  template <Topic T>
  const auto& writer() const {
    return std::get<static_cast<std::size_t>(T)>(topics).endpoint;
  }

  // Declared parent first: members are destroyed in reverse order, children before parent.
  dds::Participant participant;
  detail::Endpoints<dds::Writer> topics;
};

}  // namespace

struct Exporter::Impl {
  explicit Impl(ExporterOptions o) : options(std::move(o)), ring(options.queue_capacity) {}

  void run() {
    SampleData item;
    detail::HealthBuffer health_buffer;
    while (ring.pop(item)) {
      dds_return_t rc = DDS_RETCODE_OK;
      if (const auto* p = std::get_if<ProgressSample>(&item)) {
        xacktr_TrainingProgress s{};
        detail::to_dds(options.run_id, *p, s);
        rc = dds->writer<Topic::kProgress>().write(s);
      } else if (const auto* e = std::get_if<EpisodeEndSample>(&item)) {
        xacktr_EpisodeEnd s{};
        detail::to_dds(options.run_id, *e, s);
        rc = dds->writer<Topic::kEpisodeEnd>().write(s);
      } else {
        auto& h = std::get<HealthSample>(item);
        h.metrics_published = published.load(std::memory_order_relaxed);
        h.metrics_dropped = dropped.load(std::memory_order_relaxed);
        rc = dds->writer<Topic::kHealth>().write(health_buffer.fill(options.run_id, h));
      }
      if (rc == DDS_RETCODE_OK) {
        // Relaxed: a statistic; readers need no ordering with the write.
        published.fetch_add(1, std::memory_order_relaxed);
      } else {
        if (write_failed.fetch_add(1, std::memory_order_relaxed) == 0) {
          log_warn(std::string("metrics: dds_write failed (further failures are only counted): ") + dds_strretcode(rc));
        }
      }
    }
  }

  template <class T>
  bool push(T&& sample) noexcept {
    if (!available || !ring.try_push(SampleData(std::forward<T>(sample)))) {
      // Relaxed: a statistic, read by counters() without ordering requirements.
      dropped.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    return true;
  }

  ExporterOptions options;
  rings::MpmcRing<SampleData> ring;
  std::optional<DdsWriters> dds;  // empty when DDS could not start; destroyed with Impl
  bool available = false;         // dds.has_value(), set before the exporter thread starts
  std::atomic<std::uint64_t> published{0};
  std::atomic<std::uint64_t> dropped{0};
  std::atomic<std::uint64_t> write_failed{0};
  std::thread thread;
  bool stopped = false;  // owner thread only
};

Exporter::Exporter(ExporterOptions options) {
  if (options.run_id.empty() || options.run_id.size() > kMaxRunIdBytes) {
    throw_invalid_argument("metrics: run id must be 1.." + std::to_string(kMaxRunIdBytes) + " bytes, got " +
                           std::to_string(options.run_id.size()));
  }
  if (options.queue_capacity == 0) throw_invalid_argument("metrics: exporter queue capacity must be positive");
  if (options.episode_history < 1) throw_invalid_argument("metrics: episode history depth must be positive");
  detail::check_domain_id(options.domain_id);
  impl_ = std::make_unique<Impl>(std::move(options));
  try {
    impl_->dds.emplace(impl_->options.domain_id, impl_->options.episode_history);
  } catch (const Error& e) {
    impl_->dds.reset();
    log_warn("metrics: DDS export disabled, training continues without it (domain " +
             std::to_string(impl_->options.domain_id) + ", CYCLONEDDS_URI=" +
             (std::getenv("CYCLONEDDS_URI") != nullptr ? std::getenv("CYCLONEDDS_URI") : "<unset>") + "): " + e.what());
    impl_->ring.close();
    return;
  }
  impl_->available = true;
  impl_->thread = std::thread([impl = impl_.get()] { impl->run(); });
}

Exporter::~Exporter() { stop(); }

bool Exporter::available() const noexcept { return impl_->available; }

bool Exporter::publish(const ProgressSample& sample) noexcept { return impl_->push(sample); }
bool Exporter::publish(const EpisodeEndSample& sample) noexcept { return impl_->push(sample); }
bool Exporter::publish(HealthSample sample) noexcept { return impl_->push(std::move(sample)); }

ExporterCounters Exporter::counters() const noexcept {
  // Relaxed loads pair with the relaxed increments: values are statistics, not synchronization.
  return {impl_->published.load(std::memory_order_relaxed), impl_->dropped.load(std::memory_order_relaxed),
          impl_->write_failed.load(std::memory_order_relaxed)};
}

const std::string& Exporter::run_id() const noexcept { return impl_->options.run_id; }

bool Exporter::wait_for_readers(std::chrono::milliseconds timeout, std::uint32_t readers) const {
  if (!impl_->dds) return false;
  const auto& d = *impl_->dds;
  return detail::wait_for_match(
      d.participant, detail::endpoint_entities(d.topics), DDS_PUBLICATION_MATCHED_STATUS, timeout,
      [&] { return detail::all_endpoints(d.topics, [&](const auto& w) { return w.matched_readers() >= readers; }); });
}

void Exporter::stop() noexcept {
  if (impl_->stopped) return;
  impl_->stopped = true;
  impl_->ring.close();
  if (impl_->thread.joinable()) impl_->thread.join();
}

}  // namespace xacktr::metrics

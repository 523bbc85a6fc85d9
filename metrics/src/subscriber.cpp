#include "xacktr/metrics/subscriber.h"

#include <string>
#include <utility>

#include "convert.h"
#include "topics.h"
#include "xacktr/core/error.h"
#include "xacktr/metrics/dds_entity.h"

namespace xacktr::metrics {

struct Subscriber::Impl {
  // Same reliability and durability as the writers (topics.h); the readers keep a deeper history
  // than the writers so that nothing is overwritten between two takes.
  explicit Impl(const SubscriberOptions& o)
      : options(o),
        participant(static_cast<dds_domainid_t>(o.domain_id)),
        topics(detail::make_endpoints<dds::Reader>(participant,
                                                   [&](bool event, bool for_topic) {
                                                     if (event) return o.episode_history;
                                                     return for_topic ? 1 : o.progress_history;
                                                   })),
        ready(std::apply(
            [](const auto&... t) {
              return std::array<dds::ReadCondition, detail::kTopicCount>{
                  dds::ReadCondition(t.endpoint, DDS_ANY_STATE)...};
            },
            topics)),
        waitset(participant) {
    for (std::size_t i = 0; i < ready.size(); ++i) waitset.attach(ready[i], static_cast<dds_attach_t>(i));
  }

  [[nodiscard]] bool wanted(const char* run_id) const {
    return options.run_filter.empty() || options.run_filter == run_id;
  }

  template <class C>
  std::size_t take(const dds::Reader<C>& reader, std::vector<ReceivedSample>& out) {
    std::size_t added = 0;
    while (reader.take([&](const C& sample, const dds_sample_info_t& info) {
      if (!wanted(sample.run_id)) return;
      out.push_back({detail::from_bounded(sample.run_id), info.source_timestamp, detail::from_dds(sample)});
      ++added;
    }) > 0) {
    }
    return added;
  }

  // Every topic's new samples, in topic order.
  std::size_t take_all(std::vector<ReceivedSample>& out) {
    return std::apply([&](const auto&... t) { return (take(t.endpoint, out) + ...); }, topics);
  }

  SubscriberOptions options;
  // Parent first: destroyed last.
  dds::Participant participant;
  detail::Endpoints<dds::Reader> topics;
  std::array<dds::ReadCondition, detail::kTopicCount> ready;  // element i: topic i has samples
  dds::WaitSet waitset;
};

Subscriber::Subscriber(const SubscriberOptions& options) {
  detail::check_domain_id(options.domain_id);
  if (options.progress_history < 1 || options.episode_history < 1) {
    throw_invalid_argument("metrics: subscriber history depths must be positive");
  }
  impl_ = std::make_unique<Impl>(options);
}

Subscriber::~Subscriber() = default;

std::size_t Subscriber::wait_take(std::chrono::milliseconds timeout, std::vector<ReceivedSample>& out) {
  dds_attach_t triggered[detail::kTopicCount];
  if (impl_->waitset.wait(timeout, triggered) == 0) return 0;
  return impl_->take_all(out);
}

bool Subscriber::wait_for_writers(std::chrono::milliseconds timeout, std::uint32_t writers) const {
  const auto& d = *impl_;
  return detail::wait_for_match(
      d.participant, detail::endpoint_entities(d.topics), DDS_SUBSCRIPTION_MATCHED_STATUS, timeout,
      [&] { return detail::all_endpoints(d.topics, [&](const auto& r) { return r.matched_writers() >= writers; }); });
}

}  // namespace xacktr::metrics

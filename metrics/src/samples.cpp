#include "xacktr/metrics/samples.h"

#include <chrono>
#include <string>

#include "topics.h"
#include "xacktr/core/error.h"

namespace xacktr::metrics {

std::string_view topic_dds_name(Topic topic) noexcept {
  switch (topic) {
    case Topic::kProgress:
      return detail::TopicRow<Topic::kProgress>::kName;
    case Topic::kEpisodeEnd:
      return detail::TopicRow<Topic::kEpisodeEnd>::kName;
    case Topic::kHealth:
      return detail::TopicRow<Topic::kHealth>::kName;
  }
  return "?";
}

std::string_view topic_short_name(Topic topic) noexcept {
  std::string_view name = topic_dds_name(topic);
  return name.substr(name.find('/') + 1);
}

namespace detail {

void check_domain_id(std::uint32_t domain_id) {
  // Cyclone's default port mapping (7400 + 250 * domain + ...) must stay below 65536.
  if (domain_id > 230) throw_invalid_argument("metrics: DDS domain id " + std::to_string(domain_id) + " is above 230");
}

bool wait_for_match(const dds::Participant& participant, std::span<const dds::Entity* const> endpoints,
                    std::uint32_t status, std::chrono::milliseconds timeout, const std::function<bool()>& done) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  dds::WaitSet waitset(participant);
  dds_attach_t token = 0;
  for (const dds::Entity* e : endpoints) {
    dds::check(dds_set_status_mask(e->handle(), status), "dds_set_status_mask");
    waitset.attach(*e, token++);
  }
  dds_attach_t triggered[8];
  while (!done()) {
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) return done();
    // Reading a matched status (in done()) resets its trigger, so a match between the check and
    // the wait still wakes the wait: no lost wake-ups.
    (void)waitset.wait(deadline - now, triggered);
  }
  return true;
}

}  // namespace detail
}  // namespace xacktr::metrics

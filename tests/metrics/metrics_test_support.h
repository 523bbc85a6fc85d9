// Shared by the metrics tests and the second-process helper (metrics_peer.cpp): the DDS set-up
// every test uses and a deterministic set of samples whose every field is distinct.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "xacktr/metrics/samples.h"

namespace xacktr::metrics::testing {

// Points Cyclone at the shipped loopback-only configuration (overriding any CYCLONEDDS_URI of the
// caller's shell: tests never send traffic beyond 127.0.0.1). Call before any DDS entity exists.
inline void use_loopback_config() {
#ifdef XACKTR_METRICS_LOOPBACK_CONFIG
  ::setenv("CYCLONEDDS_URI", "file://" XACKTR_METRICS_LOOPBACK_CONFIG, 1);
#endif
}

// A domain of its own per test process (ctest runs test processes in parallel): 1..100, which
// keeps Cyclone's ports (7400 + 250 * domain + ...) below Linux's ephemeral range. Two processes
// that still collide cannot confuse each other: every test filters on a run id naming its pid.
inline std::uint32_t test_domain_id() { return 1U + static_cast<std::uint32_t>(::getpid()) % 100U; }

inline std::string test_run_id(const std::string& name) { return name + "-" + std::to_string(::getpid()); }

inline std::vector<ProgressSample> expected_progress() {
  std::vector<ProgressSample> v;
  for (std::uint64_t u = 1; u <= 4; ++u) {
    ProgressSample p;
    const double d = static_cast<double>(u);
    p.update = u;
    p.frames = 8000 * u + 3;
    p.frames_per_second = 1234.5 + d / 3.0;  // not exactly representable: checks bit-exact transfer
    p.episodes = 10 * u + 1;
    p.mean_return = -21.0 + d * 0.1;
    p.median_return = -20.5 + d * 0.7;
    p.policy_loss = 0.01 * d - 0.3;
    p.value_loss = 1.0 / (d + 7.0);
    p.entropy = 1.79 - d * 0.013;
    p.expert_loss = 0.25 / d;
    p.step_scale = 1.0 / (1.0 + d);
    p.learning_rate = 2.5e-4 / d;
    p.elapsed_seconds = 3.75 * d;
    v.push_back(p);
  }
  return v;
}

inline std::vector<EpisodeEndSample> expected_episodes() {
  std::vector<EpisodeEndSample> v;
  for (std::uint32_t i = 0; i < 5; ++i) {
    EpisodeEndSample e;
    e.env_id = 3 * i + 1;
    e.frames = 1000ULL * i + 17;
    e.episode_return = 1.5 * i - 0.125 + 1.0 / 3.0;
    e.length_steps = 200 + 13 * i;
    e.cells_visited = 40 + i;
    // None, two, and the most the wire holds (63 bytes).
    e.milestones = i == 4 ? std::string(63, 'k') : i % 2 == 1 ? "key,jewel" : "";
    v.push_back(e);
  }
  return v;
}

inline std::vector<HealthSample> expected_health() {
  std::vector<HealthSample> v;
  for (std::uint64_t u = 1; u <= 2; ++u) {
    HealthSample h;
    h.update = u;
    h.rings = {{"rollouts", static_cast<std::uint32_t>(5 * u), 64}, {"frames,raw", 7, 128}};
    h.threads = {{"learner", 0.875F}, {"actor-0", 0.25F + 0.125F * static_cast<float>(u)}, {"actor-1", 1.0F / 3.0F}};
    h.parameter_version = 100 + u;
    h.max_parameter_lag = static_cast<std::uint32_t>(u + 1);
    h.mean_parameter_lag = 0.5 * static_cast<double>(u) + 1.0 / 7.0;
    v.push_back(h);
  }
  return v;
}

}  // namespace xacktr::metrics::testing

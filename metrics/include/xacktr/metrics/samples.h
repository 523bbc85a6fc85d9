// The metrics a training run publishes, as plain C++ values (no DDS types). They mirror the IDL
// in metrics/idl/xacktr_metrics.idl field by field; docs/metrics.md documents every field.
// The run id is not part of these: the Exporter adds its own run id to every sample it writes.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <type_traits>
#include <variant>
#include <vector>

namespace xacktr::metrics {

// Bounds from the IDL: longer strings are cut to these many bytes, longer lists to these many
// entries when written (a run id that is too long is rejected by the Exporter).
inline constexpr std::size_t kMaxRunIdBytes = 63;
inline constexpr std::size_t kMaxNameBytes = 31;
inline constexpr std::size_t kMaxRings = 16;
inline constexpr std::size_t kMaxThreads = 64;

// Topic "xacktr/TrainingProgress": one sample per learner update.
struct ProgressSample {
  std::uint64_t update = 0;
  std::uint64_t frames = 0;
  double frames_per_second = 0.0;
  std::uint64_t episodes = 0;
  double mean_return = 0.0;
  double median_return = 0.0;
  double policy_loss = 0.0;
  double value_loss = 0.0;
  double entropy = 0.0;
  double expert_loss = 0.0;
  double step_scale = 0.0;  // StepReport::step_scale of the update
  double learning_rate = 0.0;
  double elapsed_seconds = 0.0;
  friend bool operator==(const ProgressSample&, const ProgressSample&) = default;
};

// Topic "xacktr/EpisodeEnd": one sample per finished episode.
struct EpisodeEndSample {
  std::uint32_t env_id = 0;
  std::uint64_t frames = 0;
  double episode_return = 0.0;
  std::uint32_t length_steps = 0;
  std::uint32_t cells_visited = 0;
  // The env's milestones (EnvSpec::milestones) the episode reached, comma-separated: "key,jewel";
  // "" for none (up to 63 bytes on the wire).
  std::string milestones;
  friend bool operator==(const EpisodeEndSample&, const EpisodeEndSample&) = default;
};

struct RingDepth {
  std::string name;
  std::uint32_t depth = 0;
  std::uint32_t capacity = 0;
  friend bool operator==(const RingDepth&, const RingDepth&) = default;
};

struct ThreadBusy {
  std::string name;
  float busy_fraction = 0.0F;
  friend bool operator==(const ThreadBusy&, const ThreadBusy&) = default;
};

// Topic "xacktr/RuntimeHealth": periodic. Building one allocates (names, lists): publish it from a
// monitoring thread, not per step. metrics_published/metrics_dropped are filled in by the
// Exporter when it writes the sample (the values given here are ignored).
struct HealthSample {
  std::uint64_t update = 0;
  std::vector<RingDepth> rings;
  std::vector<ThreadBusy> threads;
  std::uint64_t parameter_version = 0;
  std::uint32_t max_parameter_lag = 0;
  double mean_parameter_lag = 0.0;
  std::uint64_t metrics_published = 0;
  std::uint64_t metrics_dropped = 0;
  std::uint32_t ranks = 1;  // processes of a data-parallel run (rank 0 publishes)
  friend bool operator==(const HealthSample&, const HealthSample&) = default;
};

enum class Topic : std::uint8_t { kProgress, kEpisodeEnd, kHealth };

// The DDS topic name ("xacktr/TrainingProgress", ...) and the short name used in CSV and the
// watch table ("TrainingProgress", "EpisodeEnd", "RuntimeHealth").
[[nodiscard]] std::string_view topic_dds_name(Topic topic) noexcept;
[[nodiscard]] std::string_view topic_short_name(Topic topic) noexcept;

// Alternative i holds the samples of Topic i (ReceivedSample::topic() relies on it).
using SampleData = std::variant<ProgressSample, EpisodeEndSample, HealthSample>;
template <Topic T>
using SampleOf = std::variant_alternative_t<static_cast<std::size_t>(T), SampleData>;
static_assert(std::is_same_v<SampleOf<Topic::kProgress>, ProgressSample> &&
                  std::is_same_v<SampleOf<Topic::kEpisodeEnd>, EpisodeEndSample> &&
                  std::is_same_v<SampleOf<Topic::kHealth>, HealthSample> && std::variant_size_v<SampleData> == 3,
              "Topic and SampleData must list the topics in the same order");

// What a subscriber receives: the data plus the writer's run id and DDS source timestamp.
struct ReceivedSample {
  std::string run_id;
  std::int64_t source_timestamp_ns = 0;  // writer's clock, ns since the Unix epoch
  SampleData data;
  [[nodiscard]] Topic topic() const noexcept { return static_cast<Topic>(data.index()); }
};

}  // namespace xacktr::metrics

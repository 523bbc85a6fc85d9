#include "xacktr/metrics/consumers.h"

#include <charconv>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>
#include <type_traits>

#include "xacktr/core/error.h"
#include "xacktr/metrics/subscriber.h"

namespace xacktr::metrics {

namespace {

template <class T>
std::string number(T value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);  // shortest round-trip
  return std::string(buffer, result.ptr);
}

// RFC 4180: quote a field that contains a separator, a quote or a line break.
std::string csv_field(const std::string& text) {
  if (text.find_first_of(",\"\r\n") == std::string::npos) return text;
  std::string quoted = "\"";
  for (char c : text) {
    if (c == '"') quoted += '"';
    quoted += c;
  }
  quoted += '"';
  return quoted;
}

std::string rings_cell(const HealthSample& h) {
  std::string cell;
  for (const auto& r : h.rings) {
    if (!cell.empty()) cell += ';';
    cell += r.name + "=" + number(r.depth) + "/" + number(r.capacity);
  }
  return cell;
}

std::string threads_cell(const HealthSample& h) {
  std::string cell;
  for (const auto& t : h.threads) {
    if (!cell.empty()) cell += ';';
    cell += t.name + "=" + number(t.busy_fraction);
  }
  return cell;
}

constexpr const char* kColumns[] = {"topic",
                                    "run_id",
                                    "source_timestamp_ns",
                                    "update",
                                    "frames",
                                    "frames_per_second",
                                    "episodes",
                                    "mean_return",
                                    "median_return",
                                    "policy_loss",
                                    "value_loss",
                                    "entropy",
                                    "expert_loss",
                                    "step_scale",
                                    "learning_rate",
                                    "elapsed_seconds",
                                    "env_id",
                                    "episode_return",
                                    "length_steps",
                                    "cells_visited",
                                    "rings",
                                    "threads",
                                    "parameter_version",
                                    "max_parameter_lag",
                                    "mean_parameter_lag",
                                    "metrics_published",
                                    "metrics_dropped",
                                    "ranks",
                                    "milestones"};
constexpr std::size_t kColumnCount = std::size(kColumns);

std::size_t column(std::string_view name) {
  for (std::size_t i = 0; i < kColumnCount; ++i)
    if (name == kColumns[i]) return i;
  return kColumnCount;  // unreachable for the names used below
}

// Runs the subscribe loop shared by watch and record: calls on_batch(samples) after each wait,
// on_idle() after each wait (also when nothing arrived). Returns the exit code.
template <class OnBatch, class OnIdle>
int subscribe_loop(std::uint32_t domain_id, const std::string& run_filter, const StopConditions& until,
                   OnBatch&& on_batch, OnIdle&& on_idle) {
  SubscriberOptions options;
  options.domain_id = domain_id;
  options.run_filter = run_filter;
  Subscriber subscriber(options);
  const auto start = std::chrono::steady_clock::now();
  std::size_t received = 0;
  std::vector<ReceivedSample> batch;
  constexpr auto kPoll = std::chrono::milliseconds(100);  // stop-flag latency
  while (true) {
    // Acquire: pairs with the release store of whoever sets the flag (no data is handed over; this
    // only keeps the flag's meaning simple).
    if (until.stop != nullptr && until.stop->load(std::memory_order_acquire)) {
      return static_cast<int>(ExitCode::kInterrupted);
    }
    auto wait = kPoll;
    if (until.timeout.count() > 0) {
      const auto left = until.timeout -
                        std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - start);
      if (left.count() <= 0) return static_cast<int>(ExitCode::kOk);
      if (left < wait) wait = left;
    }
    batch.clear();
    subscriber.wait_take(wait, batch);
    if (until.max_samples > 0 && received + batch.size() > until.max_samples) {
      batch.resize(until.max_samples - received);
    }
    received += batch.size();
    if (!batch.empty()) on_batch(batch);
    on_idle();
    if (until.max_samples > 0 && received >= until.max_samples) return static_cast<int>(ExitCode::kOk);
  }
}

}  // namespace

std::string csv_header() {
  std::string line;
  for (std::size_t i = 0; i < kColumnCount; ++i) {
    if (i > 0) line += ',';
    line += kColumns[i];
  }
  return line;
}

std::string csv_row(const ReceivedSample& sample) {
  std::string cells[kColumnCount];
  auto set = [&](std::string_view name, std::string value) { cells[column(name)] = std::move(value); };
  set("topic", std::string(topic_short_name(sample.topic())));
  set("run_id", csv_field(sample.run_id));
  set("source_timestamp_ns", number(sample.source_timestamp_ns));
  std::visit(
      [&](const auto& d) {
        using T = std::decay_t<decltype(d)>;
        if constexpr (std::is_same_v<T, ProgressSample>) {
          set("update", number(d.update));
          set("frames", number(d.frames));
          set("frames_per_second", number(d.frames_per_second));
          set("episodes", number(d.episodes));
          set("mean_return", number(d.mean_return));
          set("median_return", number(d.median_return));
          set("policy_loss", number(d.policy_loss));
          set("value_loss", number(d.value_loss));
          set("entropy", number(d.entropy));
          set("expert_loss", number(d.expert_loss));
          set("step_scale", number(d.step_scale));
          set("learning_rate", number(d.learning_rate));
          set("elapsed_seconds", number(d.elapsed_seconds));
        } else if constexpr (std::is_same_v<T, EpisodeEndSample>) {
          set("env_id", number(d.env_id));
          set("frames", number(d.frames));
          set("episode_return", number(d.episode_return));
          set("length_steps", number(d.length_steps));
          set("cells_visited", number(d.cells_visited));
          set("milestones", csv_field(d.milestones));
        } else {
          set("update", number(d.update));
          set("rings", csv_field(rings_cell(d)));
          set("threads", csv_field(threads_cell(d)));
          set("parameter_version", number(d.parameter_version));
          set("max_parameter_lag", number(d.max_parameter_lag));
          set("mean_parameter_lag", number(d.mean_parameter_lag));
          set("metrics_published", number(d.metrics_published));
          set("metrics_dropped", number(d.metrics_dropped));
          set("ranks", number(d.ranks));
        }
      },
      sample.data);
  std::string line;
  for (std::size_t i = 0; i < kColumnCount; ++i) {
    if (i > 0) line += ',';
    line += cells[i];
  }
  return line;
}

void WatchState::add(const ReceivedSample& sample) {
  Run& run = runs_[sample.run_id];
  if (const auto* p = std::get_if<ProgressSample>(&sample.data)) {
    run.has_progress = true;
    run.progress = *p;
  } else if (const auto* h = std::get_if<HealthSample>(&sample.data)) {
    run.has_health = true;
    run.health = *h;
  } else {
    recent_.push_back(sample);
    while (recent_.size() > recent_limit_) recent_.pop_front();
  }
}

std::string WatchState::render(bool ansi) const {
  std::string s;
  if (ansi) s += "\x1b[H\x1b[2J";  // cursor home, clear screen
  auto line = [&](const char* format, auto... args) {
    char buffer[512];
    std::snprintf(buffer, sizeof buffer, format, args...);
    s += buffer;
    s += '\n';
  };
  const char* bold = ansi ? "\x1b[1m" : "";
  const char* plain = ansi ? "\x1b[0m" : "";
  line("%sxacktr metrics: %zu run(s)%s", bold, runs_.size(), plain);
  line("%s%-24s %8s %12s %9s %8s %9s %9s %9s %9s %8s %9s %6s %9s%s", bold, "run", "update", "frames", "frames/s",
       "episodes", "mean ret", "med ret", "pol loss", "val loss", "entropy", "exp loss", "kl", "lr", plain);
  for (const auto& [id, run] : runs_) {
    if (!run.has_progress) {
      line("%-24.24s %8s", id.c_str(), "-");
      continue;
    }
    const auto& p = run.progress;
    line("%-24.24s %8llu %12llu %9.1f %8llu %9.3f %9.3f %9.4f %9.4f %8.4f %9.4f %6.3f %9.2e", id.c_str(),
         static_cast<unsigned long long>(p.update), static_cast<unsigned long long>(p.frames), p.frames_per_second,
         static_cast<unsigned long long>(p.episodes), p.mean_return, p.median_return, p.policy_loss, p.value_loss,
         p.entropy, p.expert_loss, p.step_scale, p.learning_rate);
  }
  bool any_health = false;
  for (const auto& [id, run] : runs_) {
    if (!run.has_health) continue;
    if (!any_health) line("%s%s%s", bold, "health", plain);
    any_health = true;
    const auto& h = run.health;
    std::string rings;
    for (const auto& r : h.rings)
      rings += " " + r.name + " " + std::to_string(r.depth) + "/" + std::to_string(r.capacity);
    std::string threads;
    for (const auto& t : h.threads) {
      char busy[32];
      std::snprintf(busy, sizeof busy, " %.0f%%", 100.0 * static_cast<double>(t.busy_fraction));
      threads += " " + t.name + busy;
    }
    line(
        "%-24.24s update %llu ranks %u params v%llu lag max %u mean %.2f | rings:%s | busy:%s | exported %llu "
        "dropped %llu",
        id.c_str(), static_cast<unsigned long long>(h.update), h.ranks,
        static_cast<unsigned long long>(h.parameter_version), h.max_parameter_lag, h.mean_parameter_lag, rings.c_str(),
        threads.c_str(), static_cast<unsigned long long>(h.metrics_published),
        static_cast<unsigned long long>(h.metrics_dropped));
  }
  line("%srecent episode ends%s", bold, plain);
  line("%-24s %6s %12s %10s %8s %6s  %s", "run", "env", "frames", "return", "length", "cells", "milestones");
  for (auto it = recent_.rbegin(); it != recent_.rend(); ++it) {
    const auto& e = std::get<EpisodeEndSample>(it->data);
    line("%-24.24s %6u %12llu %10.2f %8u %6u  %s", it->run_id.c_str(), e.env_id,
         static_cast<unsigned long long>(e.frames), e.episode_return, e.length_steps, e.cells_visited,
         e.milestones.c_str());
  }
  return s;
}

int watch_metrics(const WatchOptions& options) {
  std::ostream& out = options.out != nullptr ? *options.out : std::cout;
  WatchState state(options.recent_episodes);
  bool dirty = true;
  auto last_draw = std::chrono::steady_clock::now() - options.refresh;
  auto draw = [&] {
    out << state.render(options.ansi) << std::flush;
    dirty = false;
    last_draw = std::chrono::steady_clock::now();
  };
  const int code = subscribe_loop(
      options.domain_id, options.run_filter, options.until,
      [&](const std::vector<ReceivedSample>& batch) {
        for (const auto& s : batch) state.add(s);
        dirty = true;
      },
      [&] {
        if (dirty && std::chrono::steady_clock::now() - last_draw >= options.refresh) draw();
      });
  if (dirty) draw();
  return code;
}

int record_metrics(const RecordOptions& options) {
  std::ofstream file(options.out, std::ios::binary | std::ios::trunc);
  if (!file) throw_io(options.out.string(), "cannot open for writing");
  file << csv_header() << '\n';
  auto check = [&] {
    if (!file) throw_io(options.out.string(), "write failed");
  };
  const int code = subscribe_loop(
      options.domain_id, options.run_filter, options.until,
      [&](const std::vector<ReceivedSample>& batch) {
        for (const auto& s : batch) file << csv_row(s) << '\n';
        file.flush();  // a record interrupted by Ctrl-C keeps every complete row
        check();
      },
      [] {});
  file.flush();
  check();
  return code;
}

}  // namespace xacktr::metrics

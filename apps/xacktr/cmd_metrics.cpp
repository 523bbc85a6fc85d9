// xacktr metrics watch|record: consumers of the DDS metrics topics (docs/metrics.md).
#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstdlib>

#include "commands.h"
#include "xacktr/metrics/consumers.h"

namespace xacktr::cli {
namespace {

std::atomic<bool> g_stop_metrics{false};
extern "C" void handle_metrics_signal(int /*signal*/) { g_stop_metrics.store(true); }

struct MetricsArgs {
  std::uint32_t domain = 0;
  std::string run;
  std::string out;
  bool plain = false;
  double seconds = 0;
};

metrics::StopConditions stop_conditions(const MetricsArgs& a) {
  metrics::StopConditions until;
  until.stop = &g_stop_metrics;
  if (a.seconds > 0) until.timeout = std::chrono::milliseconds(static_cast<long>(a.seconds * 1000));
  std::signal(SIGINT, handle_metrics_signal);
  std::signal(SIGTERM, handle_metrics_signal);
  return until;
}

// The exit code of watch/record (130 when stopped by SIGINT/SIGTERM): main() returns a
// CLI::RuntimeError's code as the process exit code.
void exit_with(int rc) {
  if (rc != 0) throw CLI::RuntimeError(rc);
}

}  // namespace

void add_metrics_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("metrics", "Watch or record training metrics published over Cyclone DDS");
  cmd->require_subcommand(1);
  auto a = std::make_shared<MetricsArgs>();
  auto common = [a](CLI::App* sub) {
    sub->add_option("--domain", a->domain, "DDS domain id")->check(CLI::Range(0, 230));
    sub->add_option("--run", a->run, "Only this run id");
    sub->add_option("--seconds", a->seconds, "Stop after this many seconds (default: until Ctrl-C)");
  };
  auto* watch = cmd->add_subcommand("watch", "Live table of training progress and recent episodes");
  common(watch);
  watch->add_flag("--plain", a->plain, "Append tables instead of redrawing the screen");
  watch->callback([a] {
    metrics::WatchOptions o;
    o.domain_id = a->domain;
    o.run_filter = a->run;
    o.ansi = !a->plain;
    o.until = stop_conditions(*a);
    exit_with(metrics::watch_metrics(o));
  });
  auto* record = cmd->add_subcommand("record", "Write every received sample to a CSV file");
  common(record);
  record->add_option("--out", a->out, "CSV file")->required();
  record->callback([a] {
    metrics::RecordOptions o;
    o.domain_id = a->domain;
    o.run_filter = a->run;
    o.out = a->out;
    o.until = stop_conditions(*a);
    exit_with(metrics::record_metrics(o));
  });
}

}  // namespace xacktr::cli

// Child processes of the xacktr tool itself (the experiment runner's runs): spawned from
// /proc/self/exe (this binary, even if its file was replaced since) with their output appended to
// a log file, reaped without blocking.
// Threading: one thread (the runner's).
#pragma once

#include <sys/types.h>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace xacktr::cli {

// Starts `xacktr ARGS...` with stdout and stderr appended to `log`; Error(kIo) when it cannot.
[[nodiscard]] pid_t spawn_self(const std::vector<std::string>& args, const std::filesystem::path& log);

struct ChildExit {
  pid_t pid = 0;
  int code = 0;  // the exit code, or 128 + signal when a signal ended it
};
// A child that has ended since the last call, if any (does not block).
[[nodiscard]] std::optional<ChildExit> reap_child();

// SIGINT and SIGTERM set a flag (read by stop_requested) instead of ending the process; the
// children get the signal from the terminal themselves, or from forward_stop.
void catch_stop_signals();
[[nodiscard]] bool stop_requested() noexcept;
void forward_stop(const std::vector<pid_t>& children);

}  // namespace xacktr::cli

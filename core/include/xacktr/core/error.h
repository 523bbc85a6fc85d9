// The project's one error type and the CLI exit codes it maps to (docs/CONTRIBUTING.md).
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

namespace xacktr {

// Process exit codes of the `xacktr` tool. Stable: scripts may test them.
enum class ExitCode : int {
  kOk = 0,
  kFailure = 1,   // a run failed for a reason other than those below
  kUsage = 2,     // bad command-line arguments
  kBadInput = 3,  // an input file (level, cartridge, snapshot, checkpoint, expert data) is damaged
  kIo = 4,        // a file could not be read or written
  kInterrupted = 130,
};

enum class ErrorKind { kInvalidArgument, kBadInput, kIo, kInternal };

// Thrown for every failure a caller can act on. The message names the file (when there is one)
// and the problem, e.g. "levels/a.maze:3:7: unknown tile 'q'".
class Error : public std::runtime_error {
 public:
  Error(ErrorKind kind, const std::string& message) : std::runtime_error(message), kind_(kind) {}
  [[nodiscard]] ErrorKind kind() const noexcept { return kind_; }
  [[nodiscard]] ExitCode exit_code() const noexcept;

 private:
  ErrorKind kind_;
};

// Text as a message may show it: every byte outside printable ASCII (0x20..0x7e) becomes '?', so
// no message puts raw bytes of a damaged file on a terminal.
[[nodiscard]] std::string printable(std::string_view text);

// The problem is passed through printable(); the source (a path the user gave) is not.
[[noreturn]] void throw_bad_input(const std::string& source, const std::string& problem);
[[noreturn]] void throw_invalid_argument(const std::string& message);
[[noreturn]] void throw_io(const std::string& path, const std::string& problem);

}  // namespace xacktr

#include "xacktr/core/error.h"

namespace xacktr {

ExitCode Error::exit_code() const noexcept {
  switch (kind_) {
    case ErrorKind::kInvalidArgument:
      return ExitCode::kUsage;
    case ErrorKind::kBadInput:
      return ExitCode::kBadInput;
    case ErrorKind::kIo:
      return ExitCode::kIo;
    case ErrorKind::kInternal:
      break;
  }
  return ExitCode::kFailure;
}

std::string printable(std::string_view text) {
  std::string out(text);
  for (char& c : out) {
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) > 0x7e) c = '?';
  }
  return out;
}

void throw_bad_input(const std::string& source, const std::string& problem) {
  throw Error(ErrorKind::kBadInput, source + ": " + printable(problem));
}

void throw_invalid_argument(const std::string& message) { throw Error(ErrorKind::kInvalidArgument, message); }

void throw_io(const std::string& path, const std::string& problem) {
  throw Error(ErrorKind::kIo, path + ": " + problem);
}

}  // namespace xacktr

#include "xacktr/core/file_io.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>

#include "xacktr/core/error.h"

namespace xacktr {
namespace {

[[noreturn]] void throw_errno(const std::filesystem::path& path, const std::string& what) {
  throw_io(path.string(), what + ": " + std::strerror(errno));
}

}  // namespace

namespace {

// Opens a regular file of at most max_bytes for reading, positioned at 0; its size in `size`.
// Before opening: a FIFO would block the open until a writer comes, a directory or a device has no
// meaningful size, and a huge file is refused before any byte is read.
std::ifstream open_regular(const std::filesystem::path& path, std::size_t max_bytes, std::size_t& size) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) throw_io(path.string(), "cannot open for reading: no such file");
  if (!std::filesystem::is_regular_file(status)) {
    const char* what = std::filesystem::is_directory(status) ? "a directory"
                       : std::filesystem::is_fifo(status)    ? "a FIFO"
                       : std::filesystem::is_character_file(status) || std::filesystem::is_block_file(status)
                           ? "a device"
                           : "not a regular file";
    throw_io(path.string(), std::string("cannot read it as a file: it is ") + what);
  }
  if (const auto on_disk = std::filesystem::file_size(path, ec); !ec && on_disk > max_bytes) {
    throw_io(path.string(),
             "too large: " + std::to_string(on_disk) + " bytes (limit " + std::to_string(max_bytes) + ")");
  }
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw_io(path.string(), "cannot open for reading");
  const auto end = in.tellg();
  if (end < 0) throw_io(path.string(), "cannot determine size (not a regular file?)");
  size = static_cast<std::size_t>(end);
  if (size > max_bytes) {
    throw_io(path.string(), "too large: " + std::to_string(size) + " bytes (limit " + std::to_string(max_bytes) + ")");
  }
  in.seekg(0);
  return in;
}

void read_into(std::ifstream& in, const std::filesystem::path& path, std::span<std::uint8_t> out) {
  if (!out.empty() && !in.read(reinterpret_cast<char*>(out.data()), static_cast<std::streamsize>(out.size()))) {
    throw_io(path.string(), "read failed");
  }
}

}  // namespace

std::vector<std::uint8_t> read_file(const std::filesystem::path& path, std::size_t max_bytes) {
  std::size_t size = 0;
  std::ifstream in = open_regular(path, max_bytes, size);
  std::vector<std::uint8_t> bytes(size);
  read_into(in, path, bytes);
  return bytes;
}

std::vector<std::uint8_t> read_format_file(const std::filesystem::path& path, const FormatExpectation& expect,
                                           std::size_t max_bytes) {
  std::size_t size = 0;
  std::ifstream in = open_regular(path, max_bytes, size);
  std::vector<std::uint8_t> bytes(std::min(size, kFormatHeaderSize));
  read_into(in, path, bytes);
  (void)check_format_header(bytes, size, path.string(), expect);
  bytes.resize(size);
  read_into(in, path, std::span(bytes).subspan(kFormatHeaderSize));
  return bytes;
}

std::string read_text_file(const std::filesystem::path& path) {
  auto bytes = read_file(path, std::size_t{1} << 28U);
  return {bytes.begin(), bytes.end()};
}

void write_file_atomic(const std::filesystem::path& path, std::span<const std::uint8_t> bytes) {
  const std::filesystem::path tmp = path.string() + ".tmp." + std::to_string(::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw_errno(tmp, "cannot create");
  std::size_t written = 0;
  while (written < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + written, bytes.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int saved = errno;
      ::close(fd);
      ::unlink(tmp.c_str());
      errno = saved;
      throw_errno(path, "write failed (the previous file, if any, is unchanged)");
    }
    written += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const int saved = errno;
    ::unlink(tmp.c_str());
    errno = saved;
    throw_errno(path, "flush failed (the previous file, if any, is unchanged)");
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int saved = errno;
    ::unlink(tmp.c_str());
    errno = saved;
    throw_errno(path, "rename into place failed");
  }
  // Make the rename itself durable.
  const auto dir = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  const int dir_fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd >= 0) {
    (void)::fsync(dir_fd);
    ::close(dir_fd);
  }
}

namespace {

// The pid of a write_file_atomic temp file name ("checkpoint.xckpt.tmp.4242" -> 4242), 0 if none.
pid_t temp_file_pid(const std::string& name) {
  const auto at = name.rfind(".tmp.");
  if (at == std::string::npos || at + 5 >= name.size()) return 0;
  const std::string digits = name.substr(at + 5);
  if (digits.find_first_not_of("0123456789") != std::string::npos || digits.size() > 9) return 0;
  return static_cast<pid_t>(std::strtol(digits.c_str(), nullptr, 10));
}

}  // namespace

void write_text_file_atomic(const std::filesystem::path& path, std::string_view text) {
  write_file_atomic(path, std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()));
}

std::uintmax_t remove_stale_temp_files(const std::filesystem::path& dir) {
  std::error_code ec;
  std::uintmax_t freed = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    if (!entry.is_regular_file(ec)) continue;
    const pid_t pid = temp_file_pid(entry.path().filename().string());
    if (pid <= 0 || pid == ::getpid() || ::kill(pid, 0) == 0 || errno != ESRCH) continue;
    const std::uintmax_t size = entry.file_size(ec);
    if (!std::filesystem::remove(entry.path(), ec) || ec)
      throw_io(entry.path().string(), "cannot remove stale temp file");
    freed += size;
  }
  return freed;
}

}  // namespace xacktr

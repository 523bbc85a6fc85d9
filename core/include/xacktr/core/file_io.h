// Whole-file reading and atomic writing. Every xacktr output file that a crash must not damage
// (checkpoints, expert data, logs' final form) goes through write_file_atomic.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "xacktr/core/format_header.h"

namespace xacktr {

// Throws Error(kIo) naming the path when it cannot be opened or read, or is larger than max_bytes.
[[nodiscard]] std::vector<std::uint8_t> read_file(const std::filesystem::path& path,
                                                  std::size_t max_bytes = std::size_t{1} << 32U);
[[nodiscard]] std::string read_text_file(const std::filesystem::path& path);
// A binary xacktr file (format_header.h), its header checked before the rest is read
// (check_format_header against the file's size: a wrong kind, version or a size the file does not
// have is refused after 40 bytes, whatever the file's length). Error(kBadInput) naming the path
// for those, Error(kIo) as read_file. The caller still opens it (open_format: the checksum).
[[nodiscard]] std::vector<std::uint8_t> read_format_file(const std::filesystem::path& path,
                                                         const FormatExpectation& expect,
                                                         std::size_t max_bytes = std::size_t{1} << 32U);

// Writes to "<path>.tmp.<pid>", flushes it to disk (fsync), then renames it over `path`: readers
// see either the old file or the complete new one, never a partial write. Throws Error(kIo).
void write_file_atomic(const std::filesystem::path& path, std::span<const std::uint8_t> bytes);
// The same for text (JSON, CSV, Markdown).
void write_text_file_atomic(const std::filesystem::path& path, std::string_view text);

// Deletes the "<name>.tmp.<pid>" files that write_file_atomic leaves in `dir` when its process is
// killed mid-write: those whose pid names no running process (a live pid, possibly reused, keeps
// its file). Returns the number of bytes freed; a missing dir frees none. Throws Error(kIo) only
// when a stale file cannot be removed.
std::uintmax_t remove_stale_temp_files(const std::filesystem::path& dir);

}  // namespace xacktr

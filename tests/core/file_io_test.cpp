#include "xacktr/core/file_io.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fstream>
#include <string>
#include <vector>

#include "xacktr/core/error.h"

namespace xacktr {
namespace {

TEST(FileIo, AtomicWriteReplacesAndLeavesNoTempFile) {
  const auto dir = std::filesystem::temp_directory_path() / ("xacktr_fileio_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto path = dir / "out.bin";
  const std::vector<std::uint8_t> first = {1, 2, 3};
  const std::vector<std::uint8_t> second(100000, 9);
  write_file_atomic(path, first);
  EXPECT_EQ(read_file(path), first);
  write_file_atomic(path, second);
  EXPECT_EQ(read_file(path), second);
  int entries = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++entries;
  EXPECT_EQ(entries, 1);
  std::filesystem::remove_all(dir);
}

TEST(FileIo, MissingFileAndUnwritableDirectoryAreIoErrorsNamingThePath) {
  try {
    (void)read_file("/nonexistent/x.bin");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kIo);
    EXPECT_NE(std::string(e.what()).find("/nonexistent/x.bin"), std::string::npos);
  }
  EXPECT_THROW(write_file_atomic("/nonexistent/dir/x.bin", std::vector<std::uint8_t>{1}), Error);
}

// Temp files of killed writers go; a live process's, other names and the real files stay. A pid
// above the kernel's pid_max can never be running.
TEST(FileIo, StaleTempFilesOfDeadProcessesAreRemoved) {
  const auto dir = std::filesystem::temp_directory_path() / ("xacktr_stale_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  long pid_max = 4194304;
  if (std::ifstream in("/proc/sys/kernel/pid_max"); in) in >> pid_max;
  const std::string dead = std::to_string(pid_max + 1);
  const std::vector<std::uint8_t> bytes(1000, 7);
  for (const std::string& name : std::vector<std::string>{"checkpoint.xckpt.tmp." + dead, "config.json.tmp." + dead,
                                                          "checkpoint.xckpt.tmp." + std::to_string(::getpid()),
                                                          "checkpoint.xckpt", "notes.tmp.abc", "x.tmp."}) {
    std::ofstream(dir / name, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), 1000);
  }
  EXPECT_EQ(remove_stale_temp_files(dir), 2000U);
  EXPECT_FALSE(std::filesystem::exists(dir / ("checkpoint.xckpt.tmp." + dead)));
  EXPECT_FALSE(std::filesystem::exists(dir / ("config.json.tmp." + dead)));
  EXPECT_TRUE(std::filesystem::exists(dir / ("checkpoint.xckpt.tmp." + std::to_string(::getpid()))));
  EXPECT_TRUE(std::filesystem::exists(dir / "checkpoint.xckpt"));
  EXPECT_TRUE(std::filesystem::exists(dir / "notes.tmp.abc"));
  EXPECT_TRUE(std::filesystem::exists(dir / "x.tmp."));
  EXPECT_EQ(remove_stale_temp_files(dir / "missing"), 0U);
  std::filesystem::remove_all(dir);
}

// Inputs that are not regular files are refused at once, naming what they are: a FIFO does not
// block the read, a directory does not claim a size, /dev/zero is not read.
TEST(FileIo, NonRegularFilesAreRefusedNamingWhatTheyAre) {
  const auto dir = std::filesystem::temp_directory_path() / ("xacktr_nonregular_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const auto fifo = dir / "level.maze";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  auto message_of = [](const std::filesystem::path& p) {
    try {
      (void)read_file(p);
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::kIo);
      return std::string(e.what());
    }
    return std::string("read");
  };
  EXPECT_NE(message_of(fifo).find("level.maze: cannot read it as a file: it is a FIFO"), std::string::npos);
  EXPECT_NE(message_of(dir).find("it is a directory"), std::string::npos);
  EXPECT_NE(message_of("/dev/zero").find("it is a device"), std::string::npos);
  EXPECT_NE(message_of(dir / "missing").find("no such file"), std::string::npos);
  std::ofstream(dir / "big.bin") << std::string(100, 'x');
  EXPECT_EQ(message_of(dir / "big.bin"), "read");
  EXPECT_THROW((void)read_file(dir / "big.bin", 99), Error);
  std::filesystem::remove_all(dir);
}

// read_format_file checks the header against the file's size before it reads the rest: a 1 GiB
// sparse file with a wrong kind (or a size its header does not promise) is refused at once.
TEST(FileIo, FormatFilesAreJudgedByTheirHeaderBeforeTheyAreRead) {
  const auto dir = std::filesystem::temp_directory_path() / ("xacktr_fmt_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::vector<std::uint8_t> blob;
  const std::size_t at = begin_format(blob, "TEST", 2, 7);
  blob.insert(blob.end(), {1, 2, 3});
  finish_format(blob, at);
  write_file_atomic(dir / "ok.bin", blob);
  const FormatExpectation expect{.kind = "TEST", .version = 2};
  EXPECT_EQ(read_format_file(dir / "ok.bin", expect), blob);
  auto bad_input = [&](const std::filesystem::path& p, const FormatExpectation& e) {
    try {
      (void)read_format_file(p, e);
    } catch (const Error& err) {
      EXPECT_EQ(err.kind(), ErrorKind::kBadInput);
      EXPECT_NE(std::string(err.what()).find(p.string()), std::string::npos) << err.what();
      return std::string(err.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(bad_input(dir / "ok.bin", {.kind = "CKPT", .version = 2}).find("expected 'CKPT'"), std::string::npos);
  EXPECT_NE(bad_input(dir / "ok.bin", {.kind = "TEST", .version = 3}).find("format version 2"), std::string::npos);
  const auto huge = dir / "huge.bin";
  write_file_atomic(huge, blob);
  std::filesystem::resize_file(huge, std::uintmax_t{1} << 30U);  // sparse: the header stays, the size grows
  EXPECT_NE(bad_input(huge, expect).find("unexpected bytes after the payload"), std::string::npos);
  EXPECT_NE(bad_input(huge, {.kind = "CKPT", .version = 2}).find("expected 'CKPT'"), std::string::npos);
  write_file_atomic(dir / "short.bin", std::vector<std::uint8_t>(blob.begin(), blob.begin() + 20));
  EXPECT_NE(bad_input(dir / "short.bin", expect).find("truncated: 20 bytes"), std::string::npos);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace xacktr

#include "testdata.h"

#include <unistd.h>

#include <cstdlib>
#include <cstring>

namespace xacktr::testing {

std::filesystem::path source_dir() { return XACKTR_SOURCE_DIR; }

std::filesystem::path testdata_dir() {
  if (const char* dir = std::getenv("XACKTR_TESTDATA"); dir != nullptr && *dir != '\0') return dir;
  return source_dir().parent_path() / "shared" / "testdata";
}

std::optional<std::filesystem::path> find_testdata(const std::string& relative) {
  auto path = testdata_dir() / relative;
  std::error_code ec;
  if (std::filesystem::is_regular_file(path, ec)) return path;
  return std::nullopt;
}

std::filesystem::path fresh_temp_dir(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() / ("xacktr_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

bool running_in_ci() {
  const char* ci = std::getenv("CI");
  return ci != nullptr && (std::strcmp(ci, "true") == 0 || std::strcmp(ci, "1") == 0);
}

}  // namespace xacktr::testing

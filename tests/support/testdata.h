// Locating test data from elsewhere (../shared/testdata/, or $XACKTR_TESTDATA).
#pragma once

#include <filesystem>
#include <optional>
#include <string>

namespace xacktr::testing {

// The shared test-data folder: $XACKTR_TESTDATA when set, else <project>/../shared/testdata.
[[nodiscard]] std::filesystem::path testdata_dir();

// Full path of `relative` inside the test-data folder, or nullopt when the file is absent.
[[nodiscard]] std::optional<std::filesystem::path> find_testdata(const std::string& relative);

// The project source folder (for content shipped in the repo, e.g. roms-free-levels/).
[[nodiscard]] std::filesystem::path source_dir();

// An empty folder <temp>/xacktr_<name>_<pid> (removed first if it exists), for one test's files.
[[nodiscard]] std::filesystem::path fresh_temp_dir(const std::string& name);

// True when running under CI (CI=true): absent test data is then a failure, not a skip.
[[nodiscard]] bool running_in_ci();

}  // namespace xacktr::testing

// Resolves `relative` into `var` or skips the test (fails under CI) with a message naming it.
#define XACKTR_REQUIRE_TESTDATA(var, relative)                                                            \
  std::filesystem::path var;                                                                              \
  do {                                                                                                    \
    auto found_ = ::xacktr::testing::find_testdata(relative);                                             \
    if (!found_) {                                                                                        \
      const std::string msg_ =                                                                            \
          std::string("test data missing: ") + (::xacktr::testing::testdata_dir() / (relative)).string(); \
      if (::xacktr::testing::running_in_ci()) FAIL() << msg_;                                             \
      GTEST_SKIP() << msg_;                                                                               \
    }                                                                                                     \
    var = *found_;                                                                                        \
  } while (false)

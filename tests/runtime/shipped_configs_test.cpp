// The configs the project ships (configs/*.json, configs/paper/, configs/experiments/) load: every
// train config and every run of every experiment spec passes the config schema, so a renamed
// or range-checked key cannot leave a shipped file that fails only when someone runs it.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>

#include "testdata.h"
#include "xacktr/runtime/experiment.h"
#include "xacktr/runtime/train_config.h"

namespace xacktr::runtime {
namespace {

std::vector<std::filesystem::path> json_files(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() == ".json") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

TEST(ShippedConfigs, TrainConfigsLoad) {
  const auto configs = testing::source_dir() / "configs";
  auto files = json_files(configs);
  for (const auto& f : json_files(configs / "paper")) files.push_back(f);
  ASSERT_GE(files.size(), 4U);
  for (const auto& f : files) {
    SCOPED_TRACE(f.string());
    EXPECT_NO_THROW((void)load_train_config(f));
  }
}

TEST(ShippedConfigs, EveryExperimentRunConfigLoads) {
  const auto specs = json_files(testing::source_dir() / "configs" / "experiments");
  ASSERT_GE(specs.size(), 5U);
  const auto out = std::filesystem::temp_directory_path() / ("xacktr_shipped_specs_" + std::to_string(::getpid()));
  for (const auto& path : specs) {
    SCOPED_TRACE(path.string());
    const ExperimentSpec spec = load_experiment_spec(path);
    const auto dataset = spec.dataset_env.empty() ? std::filesystem::path() : out / "dataset.xexp";
    const auto runs = experiment_runs(spec, out);
    EXPECT_FALSE(runs.empty());
    for (const auto& run : runs) {
      SCOPED_TRACE(run.dir.string());
      EXPECT_NO_THROW((void)write_run_config(spec, run, dataset));  // the runner's own check of each run
    }
  }
  std::filesystem::remove_all(out);
}

}  // namespace
}  // namespace xacktr::runtime

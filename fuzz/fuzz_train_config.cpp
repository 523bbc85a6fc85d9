// The training config reader (runtime/train_config.h): an accepted config, written as JSON and read
// again, is the same config, and a valid one.
#include "fuzz_support.h"
#include "xacktr/runtime/train_config.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace xacktr;
  runtime::TrainConfig config;
  if (!fuzz::accepted("fuzz_train_config", [&] {
        config = runtime::parse_train_config(fuzz::as_text({data, size}), "fuzz.json");
      })) {
    return 0;
  }
  const std::string json = runtime::train_config_json(config);
  const runtime::TrainConfig again = runtime::parse_train_config(json, "written");
  fuzz::check(runtime::train_config_json(again) == json, "fuzz_train_config", "write -> read -> write differs");
  config.validate();  // the reader validated it: throwing here escapes as a finding
  return 0;
}

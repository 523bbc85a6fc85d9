// The actions-file parser (emu/action_list.h, `xacktr render --actions`) against the console's 18
// ALE actions: an accepted list, formatted and parsed again, is the same list.
#include "fuzz_support.h"
#include "xacktr/emu/action_list.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace xacktr;
  static const emu::EnvSpec spec = fuzz::console_env()->spec();
  std::vector<int> actions;
  if (!fuzz::accepted("fuzz_action_list", [&] {
        actions = emu::parse_action_list(fuzz::as_text({data, size}), "fuzz.actions", spec);
      })) {
    return 0;
  }
  const std::string text = emu::format_action_list(actions, spec);
  fuzz::check(emu::parse_action_list(text, "formatted", spec) == actions, "fuzz_action_list",
              "format -> parse differs");
  return 0;
}

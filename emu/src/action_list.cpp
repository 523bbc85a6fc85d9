#include "xacktr/emu/action_list.h"

#include "xacktr/core/error.h"

namespace xacktr::emu {
namespace {

// The action a trimmed token names (a name first, else a decimal index), or -1.
int action_of(std::string_view token, const EnvSpec& spec) {
  for (std::size_t i = 0; i < spec.action_names.size(); ++i) {
    if (spec.action_names[i] == token) return static_cast<int>(i);
  }
  if (token.empty() || token.size() > 5 || token.find_first_not_of("0123456789") != std::string_view::npos) return -1;
  int index = 0;
  for (const char c : token) index = index * 10 + (c - '0');
  return static_cast<std::size_t>(index) < spec.action_names.size() ? index : -1;
}

}  // namespace

std::vector<int> parse_action_list(std::string_view text, const std::string& source, const EnvSpec& spec) {
  std::vector<int> actions;
  int line_number = 0;
  while (!text.empty()) {
    const std::size_t end = text.find('\n');
    std::string_view line = text.substr(0, end);
    text.remove_prefix(end == std::string_view::npos ? text.size() : end + 1);
    ++line_number;
    if (const auto hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string_view::npos) continue;
    const auto last = line.find_last_not_of(" \t\r");
    const std::string_view token = line.substr(first, last - first + 1);
    const int action = action_of(token, spec);
    if (action < 0) {
      throw_bad_input(source + ":" + std::to_string(line_number),
                      "'" + std::string(token.substr(0, 64)) + "' is not an action of " + spec.name + " (0.." +
                          std::to_string(spec.action_names.size() - 1) + " or a name)");
    }
    actions.push_back(action);
  }
  return actions;
}

std::string format_action_list(const std::vector<int>& actions, const EnvSpec& spec) {
  std::string text;
  for (const int action : actions) {
    check_action(spec, action);
    text += spec.action_names[static_cast<std::size_t>(action)];
    text += '\n';
  }
  return text;
}

}  // namespace xacktr::emu

// Action lists as text (`xacktr render --actions FILE`, scripted inputs): one action per line, as
// an index or one of the env's action names; '#' starts a comment; blank lines are skipped.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "xacktr/emu/env.h"

namespace xacktr::emu {

// Parses the text; Error(kBadInput) naming "source:line" and the token for anything that is not an
// action of `spec`.
[[nodiscard]] std::vector<int> parse_action_list(std::string_view text, const std::string& source, const EnvSpec& spec);

// The inverse: one action name per line. Error(kInvalidArgument) for an action out of range.
[[nodiscard]] std::string format_action_list(const std::vector<int>& actions, const EnvSpec& spec);

}  // namespace xacktr::emu

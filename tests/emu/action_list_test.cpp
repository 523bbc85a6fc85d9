// Action lists as text: names and indices, comments and blank lines, exact errors with file:line.
#include "xacktr/emu/action_list.h"

#include <gtest/gtest.h>

#include "xacktr/core/error.h"

namespace xacktr::emu {
namespace {

EnvSpec four_actions() {
  EnvSpec spec;
  spec.name = "test:four";
  spec.action_names = {"NOOP", "FIRE", "UP", "RIGHT"};
  return spec;
}

std::string error_of(std::string_view text) {
  try {
    (void)parse_action_list(text, "moves.txt", four_actions());
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBadInput);
    return e.what();
  }
  return "";
}

TEST(ActionList, NamesIndicesCommentsAndBlankLines) {
  const auto actions = parse_action_list("# a comment\nRIGHT\n  2  \n\n1 # fire\r\nNOOP", "moves.txt", four_actions());
  EXPECT_EQ(actions, (std::vector<int>{3, 2, 1, 0}));
  EXPECT_TRUE(parse_action_list("", "empty", four_actions()).empty());
}

TEST(ActionList, AnythingElseIsRejectedWithFileAndLine) {
  EXPECT_NE(error_of("UP\nLEFT\n").find("moves.txt:2"), std::string::npos);
  EXPECT_NE(error_of("UP\nLEFT\n").find("'LEFT' is not an action of test:four (0..3 or a name)"), std::string::npos);
  EXPECT_NE(error_of("4").find("moves.txt:1"), std::string::npos);
  EXPECT_NE(error_of("-1").find("'-1'"), std::string::npos);
  EXPECT_NE(error_of("99999999999999").find("moves.txt:1"), std::string::npos);
  EXPECT_NE(error_of("up").find("'up'"), std::string::npos) << "names are case-sensitive";
}

TEST(ActionList, ErrorsNeverEchoRawBytes) {
  const std::string message = error_of(std::string("UP\n\x01\xff\x7f", 6));
  EXPECT_NE(message.find("'\?\?\?'"), std::string::npos) << message;
}

TEST(ActionList, FormatIsTheInverseOfParse) {
  const std::vector<int> actions = {0, 3, 3, 1, 2};
  const std::string text = format_action_list(actions, four_actions());
  EXPECT_EQ(text, "NOOP\nRIGHT\nRIGHT\nFIRE\nUP\n");
  EXPECT_EQ(parse_action_list(text, "formatted", four_actions()), actions);
  EXPECT_THROW((void)format_action_list({4}, four_actions()), Error);
}

}  // namespace
}  // namespace xacktr::emu

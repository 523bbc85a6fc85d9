// Error messages: bad-input problems never carry raw bytes, the source path is kept as given.
#include "xacktr/core/error.h"

#include <gtest/gtest.h>

#include <string>

namespace xacktr {
namespace {

TEST(Error, PrintableReplacesEveryByteOutsidePrintableAscii) {
  EXPECT_EQ(printable("plain text ~!"), "plain text ~!");
  EXPECT_EQ(printable(std::string("a\0b\x1f\x7f\xff\n", 7)), "a?b????");
  EXPECT_EQ(printable(""), "");
}

TEST(Error, BadInputProblemsArePrintableAndNameTheSource) {
  try {
    throw_bad_input("d\xc3\xa9j\xc3\xa0.xexp", std::string("env name 'x\x01\x02y' unknown"));
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBadInput);
    EXPECT_EQ(std::string(e.what()), "d\xc3\xa9j\xc3\xa0.xexp: env name 'x??y' unknown");
    EXPECT_EQ(e.exit_code(), ExitCode::kBadInput);
  }
}

}  // namespace
}  // namespace xacktr

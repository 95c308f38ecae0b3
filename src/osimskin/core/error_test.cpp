// Error messages that quote hostile input. Regressions: a NUL byte in a name cut the message
// short, and binary garbage was echoed raw to the terminal (and as invalid UTF-8 into JSON).
#include "osimskin/core/error.hpp"

#include <gtest/gtest.h>

namespace osimskin {
namespace {

using namespace std::string_literals;

TEST(Printable, KeepsTextAndUtf8AndEscapesControlBytesAndInvalidSequences) {
  EXPECT_EQ(printable("pelvis_tilt\tline two\n"), "pelvis_tilt\tline two\n");
  EXPECT_EQ(printable("Fémur, Ünterschenkel, 股骨, 🦴"), "Fémur, Ünterschenkel, 股骨, 🦴");
  EXPECT_EQ(printable("a\0b"s), "a\\x00b");
  EXPECT_EQ(printable("\x1b[31mred"), "\\x1b[31mred");  // a terminal escape is not obeyed
  EXPECT_EQ(printable("\x7f"), "\\x7f");
  EXPECT_EQ(printable("\xff\xfe"), "\\xff\\xfe");                    // not UTF-8 at all
  EXPECT_EQ(printable("\xc0\xaf"), "\\xc0\\xaf");                    // overlong '/'
  EXPECT_EQ(printable("\xed\xa0\x80"), "\\xed\\xa0\\x80");           // a UTF-16 surrogate
  EXPECT_EQ(printable("\xf4\x90\x80\x80"), "\\xf4\\x90\\x80\\x80");  // above U+10FFFF
  EXPECT_EQ(printable("caf\xc3"), "caf\\xc3");                       // cut in the middle of a sequence
  EXPECT_EQ(printable("\xe9t\xe9 (ISO-8859-1)"), "\\xe9t\\xe9 (ISO-8859-1)");
}

TEST(Printable, AnInputErrorIsWholeAndPrintableWhateverItQuotes) {
  const InputError e("model\0.osim"s, "line 3", "expected a number, got \"1\0\xff\""s);
  const std::string what = e.what();
  EXPECT_EQ(what, "model\\x00.osim:3: expected a number, got \"1\\x00\\xff\"");
  EXPECT_EQ(e.message(), "expected a number, got \"1\0\xff\""s);  // the raw parts stay for callers
}

}  // namespace
}  // namespace osimskin

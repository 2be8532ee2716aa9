// The one quoting rule for echoed bytes (engine/core/text.h).
#include <gtest/gtest.h>

#include <string>

#include "engine/core/text.h"

using namespace rescan;

TEST(Text, ControlBytesBecomeHexEscapes) {
  EXPECT_EQ(text::printable("plain name_0.ply"), "plain name_0.ply");
  EXPECT_EQ(text::printable("a\nb"), "a\\x0ab");
  EXPECT_EQ(text::printable("\x1b[31mred"), "\\x1b[31mred");
  EXPECT_EQ(text::printable(std::string("nul\0x", 5)), "nul\\x00x");
  EXPECT_EQ(text::printable("del\x7f"), "del\\x7f");
}

TEST(Text, Utf8LettersStayButBrokenOrC1SequencesAreEscaped) {
  EXPECT_EQ(text::printable("caf\xc3\xa9"), "caf\xc3\xa9");          // U+00E9
  EXPECT_EQ(text::printable("\xe2\x82\xac"), "\xe2\x82\xac");        // U+20AC
  EXPECT_EQ(text::printable("\xc2\x9b" "2J"), "\\xc2\\x9b2J");        // U+009B, a C1 control (CSI)
  EXPECT_EQ(text::printable("\xff\xfe"), "\\xff\\xfe");               // not UTF-8
  EXPECT_EQ(text::printable("\xc3"), "\\xc3");                        // truncated sequence
  EXPECT_EQ(text::printable("\xc0\xaf"), "\\xc0\\xaf");               // overlong '/'
}

TEST(Text, QuotedCutsLongTokensOnACharacterBoundary) {
  EXPECT_EQ(text::quoted("x"), "'x'");
  EXPECT_EQ(text::quoted("abcdef", 3), "'abc'...");
  EXPECT_EQ(text::quoted("ab\xc3\xa9", 3), "'ab'...");
  EXPECT_EQ(text::quoted("a\tb"), "'a\\x09b'");
}

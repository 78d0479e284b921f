#include "base/quote.hpp"

#include <string_view>

#include <gtest/gtest.h>

namespace sf {
namespace {

TEST(QuoteText, EscapesControlCharactersAndBackslashesOnly) {
  EXPECT_EQ(escape_text(std::string_view("a\nb\rc\td\\e\x01\x1f\x7f\0f", 14)),
            "a\\nb\\rc\\td\\\\e\\x01\\x1f\\x7f\\x00f");
  EXPECT_EQ(escape_text("caf\xc3\xa9 'x' ~"), "caf\xc3\xa9 'x' ~");  // UTF-8 and quotes as they are
  EXPECT_EQ(quote_text("a\nb"), "'a\\nb'");
  EXPECT_EQ(escape_text("abc\ndef", 4), "abc\\n...");
  EXPECT_EQ(escape_text("abc", 3), "abc");
}

}  // namespace
}  // namespace sf

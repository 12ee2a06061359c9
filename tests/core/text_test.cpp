// TextScanner: line ends, tokens, and the number parsing every reader relies on.
#include <gtest/gtest.h>

#include "core/text.hpp"

namespace ps {
namespace {

TEST(TextScanner, HandlesEveryLineEnding) {
  TextScanner scanner("a\nb\r\nc\rd", "f.txt");
  std::vector<std::string> lines;
  while (scanner.next_line()) lines.emplace_back(scanner.line());
  EXPECT_EQ(lines, (std::vector<std::string>{"a", "b", "c", "d"}));
  EXPECT_EQ(scanner.line_number(), 4);
}

TEST(TextScanner, EmptyTextHasNoLines) {
  TextScanner scanner("", "f.txt");
  EXPECT_FALSE(scanner.next_line());
}

TEST(TextScanner, TokensSplitOnSpacesAndTabsWithColumns) {
  TextScanner scanner(" \tOFFSET\t1.5  -2 ", "f.txt");
  ASSERT_TRUE(scanner.next_line());
  std::string_view token;
  ASSERT_TRUE(scanner.next_token(token));
  EXPECT_EQ(token, "OFFSET");
  EXPECT_EQ(scanner.column_of(token), 3);
  ASSERT_TRUE(scanner.next_token(token));
  EXPECT_DOUBLE_EQ(*scanner.parse_double(token), 1.5);
  ASSERT_TRUE(scanner.next_token(token));
  EXPECT_DOUBLE_EQ(*scanner.parse_double(token), -2.0);
  EXPECT_FALSE(scanner.next_token(token));
}

TEST(TextScanner, TokensAcrossLines) {
  TextScanner scanner("a\n\n  b c\n", "f.txt");
  std::string_view token;
  std::vector<std::string> tokens;
  while (scanner.next_token_any(token)) tokens.emplace_back(token);
  EXPECT_EQ(tokens, (std::vector<std::string>{"a", "b", "c"}));
}

TEST(TextScanner, RejectsBadNumbersWithPosition) {
  TextScanner scanner("x 0.0-7.5 nan inf 1e999 -inf abc +-5 +3 1e-400", "bad.bvh");
  ASSERT_TRUE(scanner.next_line());
  std::string_view token;
  ASSERT_TRUE(scanner.next_token(token));
  for (const char* bad : {"0.0-7.5", "nan", "inf", "1e999", "-inf", "abc", "+-5"}) {
    ASSERT_TRUE(scanner.next_token(token));
    const auto value = scanner.parse_double(token);
    ASSERT_FALSE(value.has_value()) << bad;
    EXPECT_EQ(value.error().kind, ErrorKind::bad_input);
    EXPECT_EQ(value.error().file, "bad.bvh");
    EXPECT_EQ(value.error().line, 1);
    EXPECT_EQ(value.error().column, scanner.column_of(token));
    EXPECT_NE(value.error().message.find(bad), std::string::npos) << value.error().message;
  }
  ASSERT_TRUE(scanner.next_token(token));
  EXPECT_DOUBLE_EQ(*scanner.parse_double(token), 3.0);
  ASSERT_TRUE(scanner.next_token(token));
  // Underflow to a denormal or zero is out of range for from_chars: rejected, not a crash.
  EXPECT_FALSE(scanner.parse_double(token).has_value());
}

TEST(TextScanner, Integers) {
  TextScanner scanner("12 -1 1e3 99999999999999999999", "f");
  ASSERT_TRUE(scanner.next_line());
  std::string_view token;
  ASSERT_TRUE(scanner.next_token(token));
  EXPECT_EQ(*scanner.parse_integer(token), 12);
  ASSERT_TRUE(scanner.next_token(token));
  EXPECT_EQ(*scanner.parse_integer(token), -1);
  ASSERT_TRUE(scanner.next_token(token));
  EXPECT_FALSE(scanner.parse_integer(token).has_value());
  ASSERT_TRUE(scanner.next_token(token));
  EXPECT_FALSE(scanner.parse_integer(token).has_value());
}

TEST(Text, QuotedEscapesControlBytesAndCuts) {
  EXPECT_EQ(quoted(std::string_view("a\x01z", 3)), "'a\\x01z'");
  EXPECT_EQ(quoted(std::string(50, 'x')), "'" + std::string(40, 'x') + "...'");
  EXPECT_TRUE(looks_binary(std::string_view("ab\0c", 4)));
  EXPECT_FALSE(looks_binary("a\tb\r\nc \xC3\xA9"));
  // Every byte value at every place of a block and of the tail: flagged exactly when it
  // is a control character other than \t \n \v \f \r.
  for (const std::size_t size : {std::size_t{1}, std::size_t{63}, std::size_t{64}, std::size_t{200}}) {
    for (const std::size_t at : {std::size_t{0}, size / 2, size - 1}) {
      for (int value = 0; value < 256; ++value) {
        std::string text(size, 'x');
        text[at] = static_cast<char>(value);
        const bool control = value < 0x20 && !(value >= '\t' && value <= '\r');
        ASSERT_EQ(looks_binary(text), control) << "byte " << value << " at " << at << " of " << size;
      }
    }
  }
}

TEST(Error, DescribeNamesFileLineColumn) {
  EXPECT_EQ((Error{ErrorKind::bad_input, "bad", "f.bvh", 3, 7}).describe(), "f.bvh:3:7: bad");
  EXPECT_EQ((Error{ErrorKind::io, "gone", "f.bvh", 0, 0}).describe(), "f.bvh: gone");
  EXPECT_EQ((Error{ErrorKind::usage, "oops", "", 0, 0}).describe(), "oops");
  EXPECT_EQ(exit_code(ErrorKind::usage), 2);
  EXPECT_EQ(exit_code(ErrorKind::bad_input), 3);
  EXPECT_EQ(exit_code(ErrorKind::io), 4);
  EXPECT_EQ(exit_code(ErrorKind::unsupported), 5);
}

TEST(Utf8, FindsTheFirstMalformedByte) {
  EXPECT_EQ(invalid_utf8_at(""), std::string_view::npos);
  EXPECT_EQ(invalid_utf8_at("plain \xC3\xA9 \xE2\x82\xAC \xF0\x9F\x98\x80"), std::string_view::npos);
  EXPECT_EQ(invalid_utf8_at("\xD6il_gauche"), 0U);            // Latin-1
  EXPECT_EQ(invalid_utf8_at("ab\xC3"), 2U);                   // cut short
  EXPECT_EQ(invalid_utf8_at("a\xC0\xAF"), 1U);               // overlong '/'
  EXPECT_EQ(invalid_utf8_at("a\xED\xA0\x80"), 1U);          // a surrogate
  EXPECT_EQ(invalid_utf8_at("a\xF4\x90\x80\x80"), 1U);      // past U+10FFFF
  EXPECT_EQ(invalid_utf8_at("\xC3\xA9\x80"), 2U);            // stray continuation
}

TEST(Utf8, ValidUtf8ReplacesEachMalformedByte) {
  EXPECT_EQ(valid_utf8("caf\xC3\xA9"), "caf\xC3\xA9");
  EXPECT_EQ(valid_utf8("caf\xE9"), "caf\xEF\xBF\xBD");
  EXPECT_EQ(valid_utf8("\xC3"), "\xEF\xBF\xBD");
  EXPECT_EQ(invalid_utf8_at(valid_utf8("\xFF\xFE\xC3\xA9\xED\xA0\x80")), std::string_view::npos);
}

TEST(Utf8, QuotedEscapesBytesThatAreNotUtf8) {
  EXPECT_EQ(quoted("\xD6il"), "'\\xD6il'");
  EXPECT_EQ(quoted("\xC3\xA9t\xC3\xA9"), "'\xC3\xA9t\xC3\xA9'");
}

}  // namespace
}  // namespace ps

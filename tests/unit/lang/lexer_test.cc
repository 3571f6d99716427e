// Lexical errors, through the parser (the scanner has no separate public interface).
#include <gtest/gtest.h>

#include "lang/parser.h"

namespace hcc::lang {
namespace {

std::vector<Diagnostic> lex_errors(const std::string& text) {
  SourceManager sources;
  Diagnostics diags(sources, 50);
  int id = sources.add("t.hcc", text);
  parse(sources, id, diags);
  return {diags.all().begin(), diags.all().end()};
}

TEST(Lexer, UnterminatedCommentPointsAtItsStart) {
  auto d = lex_errors("x = 1,\n  /* never closed\n\n");
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].message, "unterminated comment: '/*' has no matching '*/'");
  EXPECT_EQ(d[0].range.begin.line, 2);
  EXPECT_EQ(d[0].range.begin.column, 3);
}

TEST(Lexer, UnterminatedString) {
  auto d = lex_errors("print(\"abc)\n");
  ASSERT_GE(d.size(), 1u);
  EXPECT_EQ(d[0].message, "unterminated string: missing closing '\"' on this line");
  EXPECT_EQ(d[0].range.begin.column, 7);
}

TEST(Lexer, NumbersOutOfRange) {
  auto d = lex_errors("x = 1e999");
  ASSERT_EQ(d.size(), 1u);
  EXPECT_NE(d[0].message.find("number out of range"), std::string::npos);
  d = lex_errors("x = 99999999999999999999");
  ASSERT_EQ(d.size(), 1u);
  EXPECT_NE(d[0].message.find("integer literal out of range"), std::string::npos);
  d = lex_errors("x = 12abc");
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].message, "malformed number '12abc'");
}

TEST(Lexer, InvalidCharactersAndBinaryGarbage) {
  auto d = lex_errors("x = 1 # 2");
  ASSERT_GE(d.size(), 1u);
  EXPECT_EQ(d[0].message, "invalid character '#'");
  std::string garbage;
  for (int i = 0; i < 4096; ++i) garbage.push_back(static_cast<char>((i * 131) % 256));
  d = lex_errors(garbage);
  EXPECT_FALSE(d.empty());
  EXPECT_LE(d.size(), 51u);  // capped
  d = lex_errors(std::string("x = 1\0y", 7));
  ASSERT_GE(d.size(), 1u);
  EXPECT_EQ(d[0].message, "invalid character (byte 0x00)");
}

TEST(Lexer, SingleAmpersandHint) {
  auto d = lex_errors("if a & b then x = 1");
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].message, "unexpected '&': write '&&' or 'and' for logical and");
}

}  // namespace
}  // namespace hcc::lang

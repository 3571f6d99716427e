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

TEST(Lexer, LeadingDotNumberIsAnErrorAtTheDot) {
  auto e = lex_errors("var x = .5e2;");
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].message, "a number cannot start with '.': write 0.5e2");
  EXPECT_EQ(e[0].range.begin.column, 9);
  EXPECT_EQ(e[0].range.end.column, 10);
  EXPECT_TRUE(lex_errors("var a[3]; var y = a[0]; forall i in 0..2 do a[i] = 1.5;").empty());
}

TEST(Lexer, HccAllowNeedsToOpenTheCommentAndKnownNames) {
  // A comment that mentions the tag later is just a comment; an unknown name is warned.
  EXPECT_TRUE(lex_errors("// see hcc-allow: nothing here\nvar x;").empty());
  auto e = lex_errors("var x; // hcc-allow: overdetermined, no-such-warning\n");
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].severity, Severity::kWarning);
  EXPECT_NE(e[0].message.find("unknown warning 'no-such-warning'"), std::string::npos);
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

#include "lang/parser.h"

#include <gtest/gtest.h>

#include "lang/ast_dump.h"
#include "tests/unit/lang/test_util.h"

namespace hcc::lang {
namespace {

std::string parse_dump(const std::string& text, int* errors = nullptr) {
  SourceManager sources;
  Diagnostics diags(sources, 50);
  int id = sources.add("t.hcc", text);
  Program p = parse(sources, id, diags);
  if (errors) *errors = diags.error_count();
  return dump(p);
}

TEST(Parser, CommaBindsLoosestSoWaitsRunInParallel) {
  // The paper's command lines: two agents in parallel, the second starting at t = 5.
  std::string d = parse_dump(
      "wait 1 do M.Base.BaseController.BaseDrive (11, 2.0, 0.0, 2, 5),\n"
      "wait 5 do M.Base.BaseController.BaseDrive (15, 3.0, 1.0, 2, 5)\n");
  EXPECT_EQ(d,
            "wait 1 @1:1\n"
            "  tell M.Base.BaseController.BaseDrive(11, 2, 0, 2, 5) @1:11\n"
            "wait 5 @2:1\n"
            "  tell M.Base.BaseController.BaseDrive(15, 3, 1, 2, 5) @2:11\n");
}

TEST(Parser, IfThenCommaRunsSecondAgentUnconditionally) {
  EXPECT_EQ(parse_dump("if c then a = 1, b = 2"),
            "if c @1:1\n  tell (a = 1) @1:11\ntell (b = 2) @1:18\n");
}

TEST(Parser, DanglingElseBelongsToNearestIf) {
  EXPECT_EQ(parse_dump("if a then if b then x = 1 else x = 2"),
            "if a @1:1\n  if b @1:11\n    tell (x = 1) @1:21\n  else\n    tell (x = 2) @1:32\n");
}

TEST(Parser, OperatorPrecedence) {
  EXPECT_EQ(parse_dump("x = -a ^ 2 * b + c"), "tell (x = (((-(a ^ 2)) * b) + c)) @1:1\n");
  EXPECT_EQ(parse_dump("if y = 0 && prev(v) < 0 || !k then z = 1"),
            "if (((y = 0) && (prev(v) < 0)) || (!k)) @1:1\n  tell (z = 1) @1:36\n");
  EXPECT_EQ(parse_dump("x = c ? 1 : d ? 2 : 3"), "tell (x = (c ? 1 : (d ? 2 : 3))) @1:1\n");
  EXPECT_EQ(parse_dump("b = p && q || r"), "tell (b = ((p && q) || r)) @1:1\n");
  EXPECT_EQ(parse_dump("moving = v > 0"), "tell (moving = (v > 0)) @1:1\n");
  EXPECT_EQ(parse_dump("(x = a) && b"), "tell ((x = a) && b) @1:1\n");
  int errors = 0;
  parse_dump("if x = y == z then k = 1", &errors);  // equality does not chain
  EXPECT_EQ(errors, 1);
  EXPECT_EQ(parse_dump("x = 2 ^ 3 ^ 2"), "tell (x = (2 ^ (3 ^ 2))) @1:1\n");
  EXPECT_EQ(parse_dump("if not a and b or c then z = 1"),
            "if (((!a) && b) || c) @1:1\n  tell (z = 1) @1:26\n");
}

TEST(Parser, DerivativesAndPostfix) {
  EXPECT_EQ(parse_dump("a.b[2].c' = v"), "tell (a.b[2].c' = v) @1:1\n");
  EXPECT_EQ(parse_dump("x'' = 1"), "tell (x'' = 1) @1:1\n");
}

TEST(Parser, NamedArgumentsAreRecognisedUnlessParenthesised) {
  EXPECT_EQ(parse_dump("Ball b(h0 = 1.5, 2);"), "object Ball b(h0 = 1.5, 2) @1:1\n");
  EXPECT_EQ(parse_dump("o.m((x = 1))"), "tell o.m((x = 1)) @1:1\n");
}

TEST(Parser, NumbersAndRanges) {
  EXPECT_EQ(parse_dump("forall i in 0..5 do x[i] = 1.5e-3"),
            "forall i in 0..5 @1:1\n  tell (x[i] = 0.0015) @1:21\n");
}

TEST(Parser, DeclarationsAndAgentsInABody) {
  std::string d = parse_dump(
      "class A(k: int = 2, s: real) extends B(k) {\n"
      "  var real x = 1, y[3]; discrete bool f;\n"
      "  W w1(r = 1), w2;\n"
      "  method go(v) { x' = v }\n"
      "  function sq(z) = z * z;\n"
      "  always x' = 1, hence { y[0] = 2 },\n"
      "  when x > 3 do f = true, every x > 1 do print(\"up\"), do x' = 0 watching f;\n"
      "  unless f then y[1] = 0, new q in q = 1\n"
      "}\n");
  EXPECT_EQ(d,
            "class A(k: int = 2, s: real) extends B(k) @1:1\n"
            "  var real x = 1, y[3] @2:3\n"
            "  discrete bool f @2:25\n"
            "  object W w1(r = 1), w2 @3:3\n"
            "  method go(v) @4:3\n"
            "    tell (x' = v) @4:18\n"
            "  function sq(z) = (z * z) @5:3\n"
            "  always @6:3\n"
            "    tell (x' = 1) @6:10\n"
            "  hence @6:18\n"
            "    block @6:24\n"
            "      tell (y[0] = 2) @6:26\n"
            "  when (x > 3) @7:3\n"
            "    tell (f = true) @7:17\n"
            "  every (x > 1) @7:27\n"
            "    tell print(\"up\") @7:42\n"
            "  watching f @7:55\n"
            "    tell (x' = 0) @7:58\n"
            "  unless f @8:3\n"
            "    tell (y[1] = 0) @8:17\n"
            "  new q @8:27\n"
            "    tell (q = 1) @8:36\n");
}

TEST(Parser, RecoversAndReportsSeveralErrors) {
  int errors = 0;
  parse_dump("class A { var ; x = 1; }\nclass B { y = = 2; }\nclass C { var z; }\n", &errors);
  EXPECT_EQ(errors, 2);
}

TEST(Parser, DeepNestingIsADiagnosticNotACrash) {
  int errors = 0;
  std::string deep = "x = " + std::string(5000, '(') + "1" + std::string(5000, ')');
  parse_dump(deep, &errors);
  EXPECT_EQ(errors, 1);
  std::string chain = "x = 1";
  for (int i = 0; i < 3000; ++i) chain += " + 1";
  parse_dump(chain, &errors);
  EXPECT_EQ(errors, 1);
  std::string agents;
  for (int i = 0; i < 3000; ++i) agents += "always ";
  parse_dump(agents + "x = 1", &errors);
  EXPECT_EQ(errors, 1);
}

TEST(Parser, EmptyAndCommentOnlyFilesAreValid) {
  int errors = -1;
  EXPECT_EQ(parse_dump("", &errors), "");
  EXPECT_EQ(errors, 0);
  EXPECT_EQ(parse_dump("// nothing\n/* at all */\n", &errors), "");
  EXPECT_EQ(errors, 0);
}

std::vector<Diagnostic> parse_diags(const std::string& text) {
  SourceManager sources;
  Diagnostics diags(sources, 50);
  int id = sources.add("t.hcc", text);
  parse(sources, id, diags);
  return {diags.all().begin(), diags.all().end()};
}

TEST(ParserHints, MisspeltKeywordsAtTheWordWithTheParsersViewAsANote) {
  auto d = parse_diags("var x;\nwehn x > 1 do x = 2;");
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].message, "unknown name 'wehn'; did you mean the keyword 'when'?");
  EXPECT_EQ(d[0].range.begin.line, 2);
  EXPECT_EQ(d[0].range.begin.column, 1);
  ASSERT_EQ(d[0].notes.size(), 1u);
  EXPECT_NE(d[0].notes[0].message.find("unexpected '>'"), std::string::npos);
  // A word that starts an expression, or a capitalised (class) name, gets no keyword.
  auto e = parse_diags("var war; war = 1 +;");
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].message.find("keyword"), std::string::npos) << e[0].message;
  auto f = parse_diags("class Var { } Var v(1 +);");
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].message.find("keyword"), std::string::npos) << f[0].message;
  // The lookahead itself misspelt where a keyword is expected.
  auto g = parse_diags("var x; if x > 0 thne x = 1;");
  ASSERT_EQ(g.size(), 1u);
  EXPECT_EQ(g[0].message, "unknown name 'thne'; did you mean the keyword 'then'?");
}

TEST(ParserHints, ChainedComparisons) {
  auto d = parse_diags("var x; var bool b; b = f(x) <= x < (1 + 2);");
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].message, "chained comparison: write f(x) <= x && x < (1 + 2)");
  // Not chained: separated by && or inside different brackets.
  auto e = parse_diags("var x; var bool b; b = 0 < x && (x < 1) < 2 + ;");
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].message.find("chained"), std::string::npos) << e[0].message;
}

}  // namespace
}  // namespace hcc::lang
